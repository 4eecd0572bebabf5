// Interval arithmetic on the GPU, the rules of `sdfray_eval::Interval` and
// `sdfray_eval::DirInterval` (interval.rs) written in WGSL: `Iv` a closed
// range `[lo, hi]` that may also be NaN (`nan`), `DIv` a range of the value
// with a range of its derivative along a segment (forward mode). The tape's
// opcodes are lowered over these by `lower.rs` (`di_*` calls, one per
// value), so the opcode formulas are still the CPU's own kernels; this file
// only defines the number type. Bounds are rounded outward. Where the GPU's
// arithmetic is looser than the CPU's (division and `sqrt` to 2.5–3 ulp in
// Vulkan, transcendental functions to the precision WGSL allows), the
// widening is larger than the CPU's, so the bounds stay valid and are at
// most slightly looser.

struct Iv {
    lo: f32,
    hi: f32,
    nan: bool,
}

struct DIv {
    v: Iv,
    d: Iv,
}

const IV_PI: f32 = 3.14159265358979;
const IV_FRAC_PI_2: f32 = 1.57079632679490;
const IV_TAU: f32 = 6.28318530717959;
// Widening of transcendental functions: relative (2^-15, about 256 ulp:
// WGSL allows `exp` 3 + 2·|x| ulp) and absolute (2^-11 for `sin` and
// `cos`, the accuracy WGSL requires on [-π, π]; 2^-20 for the others).
const IV_REL: f32 = 3.0517578e-5;
const IV_ABS: f32 = 9.5367432e-7;
const IV_TRIG: f32 = 4.8828125e-4;

fn iv_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) < 0x7f800000u;
}

// One ulp down, except that +0 stays (a result that rounded to a signed
// zero keeps the sign of its exact value) and non-finite values stay.
fn iv_dn(x: f32) -> f32 {
    let b = bitcast<u32>(x);
    if (b == 0u || !iv_finite(x)) {
        return x;
    }
    if (b == 0x80000000u) {
        return bitcast<f32>(0x80000001u);
    }
    return bitcast<f32>(select(b + 1u, b - 1u, (b & 0x80000000u) == 0u));
}
fn iv_upr(x: f32) -> f32 {
    let b = bitcast<u32>(x);
    if (b == 0x80000000u || !iv_finite(x)) {
        return x;
    }
    if (b == 0u) {
        return bitcast<f32>(1u);
    }
    return bitcast<f32>(select(b - 1u, b + 1u, (b & 0x80000000u) == 0u));
}
fn iv_dn4(x: f32) -> f32 {
    return iv_dn(iv_dn(iv_dn(iv_dn(x))));
}
fn iv_up4(x: f32) -> f32 {
    return iv_upr(iv_upr(iv_upr(iv_upr(x))));
}
// Library functions: a relative and an absolute margin, then four ulp.
fn iv_dn_lib(x: f32, absolute: f32) -> f32 {
    if (!iv_finite(x)) {
        return x;
    }
    return iv_dn4(x - abs(x) * IV_REL - absolute);
}
fn iv_up_lib(x: f32, absolute: f32) -> f32 {
    if (!iv_finite(x)) {
        return x;
    }
    return iv_up4(x + abs(x) * IV_REL + absolute);
}

// `Interval::with_nan`: NaN bounds make the interval unbounded and NaN-possible.
fn iv(lo: f32, hi: f32, nan: bool) -> Iv {
    var r = Iv(lo, hi, nan);
    if (sdf_is_nan(lo)) {
        r.lo = -sdf_inf();
        r.nan = true;
    }
    if (sdf_is_nan(hi)) {
        r.hi = sdf_inf();
        r.nan = true;
    }
    return r;
}
fn iv_point(v: f32) -> Iv {
    return iv(v, v, false);
}
fn iv_all() -> Iv {
    return Iv(-sdf_inf(), sdf_inf(), true);
}
fn iv_hull(a: Iv, b: Iv) -> Iv {
    return Iv(min(a.lo, b.lo), max(a.hi, b.hi), a.nan || b.nan);
}
fn iv_is_point(a: Iv) -> bool {
    return a.lo == a.hi && !a.nan;
}
fn iv_mag(a: Iv) -> f32 {
    return max(abs(a.lo), abs(a.hi));
}
fn iv_bool(yes: bool, no: bool, nan: bool) -> Iv {
    if (nan) {
        return iv(0.0, 1.0, false);
    }
    if (yes) {
        return iv_point(1.0);
    }
    if (no) {
        return iv_point(0.0);
    }
    return iv(0.0, 1.0, false);
}
// Whether the interval contains `c + k·period` for some whole k (near
// misses count: that widens).
fn iv_periodic(a: Iv, c: f32, period: f32) -> bool {
    let k = ceil((a.lo - c) / period);
    let x = c + k * period;
    return x <= a.hi + 1e-5 * (1.0 + abs(a.hi)) || (x - period) >= a.lo - 1e-5 * (1.0 + abs(a.lo));
}

fn iv_add(a: Iv, b: Iv) -> Iv {
    return iv(iv_dn(a.lo + b.lo), iv_upr(a.hi + b.hi), a.nan || b.nan);
}
fn iv_sub(a: Iv, b: Iv) -> Iv {
    return iv(iv_dn(a.lo - b.hi), iv_upr(a.hi - b.lo), a.nan || b.nan);
}
fn iv_neg(a: Iv) -> Iv {
    return Iv(-a.hi, -a.lo, a.nan);
}
// The hull of four products or quotients; a NaN one (0·∞, ∞/∞) counts as 0.
struct Hull4 {
    lo: f32,
    hi: f32,
    nan: bool,
}
fn iv_hull4(p: vec4<f32>, nan: bool) -> Hull4 {
    var h = Hull4(sdf_inf(), -sdf_inf(), nan);
    for (var i = 0; i < 4; i++) {
        let v = p[i];
        if (sdf_is_nan(v)) {
            h.nan = true;
            h.lo = min(h.lo, 0.0);
            h.hi = max(h.hi, 0.0);
        } else {
            h.lo = min(h.lo, v);
            h.hi = max(h.hi, v);
        }
    }
    return h;
}
fn iv_mul(a: Iv, b: Iv) -> Iv {
    var h = iv_hull4(vec4<f32>(a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi), a.nan || b.nan);
    let a_inf = !iv_finite(a.lo) || !iv_finite(a.hi);
    let b_inf = !iv_finite(b.lo) || !iv_finite(b.hi);
    if ((a_inf && b.lo <= 0.0 && b.hi >= 0.0) || (b_inf && a.lo <= 0.0 && a.hi >= 0.0)) {
        h.nan = true;
    }
    return iv(iv_dn(h.lo), iv_upr(h.hi), h.nan);
}
fn iv_div(a: Iv, b: Iv) -> Iv {
    if (b.lo <= 0.0 && b.hi >= 0.0) {
        return Iv(-sdf_inf(), sdf_inf(), a.nan || b.nan || (a.lo <= 0.0 && a.hi >= 0.0));
    }
    let h = iv_hull4(vec4<f32>(a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi), a.nan || b.nan);
    // Division is within 2.5 ulp in Vulkan (correctly rounded on the CPU).
    return iv(iv_dn4(h.lo), iv_up4(h.hi), h.nan);
}
fn iv_abs(a: Iv) -> Iv {
    if (a.lo >= 0.0) {
        return a;
    }
    if (a.hi <= 0.0) {
        return iv_neg(a);
    }
    return Iv(0.0, iv_mag(a), a.nan);
}
fn iv_sqrt(a: Iv) -> Iv {
    if (a.hi < 0.0) {
        return iv_all();
    }
    return iv(iv_dn4(sqrt(max(a.lo, 0.0))), iv_up4(sqrt(a.hi)), a.nan || a.lo < 0.0);
}
fn iv_square(x: Iv) -> Iv {
    let a = iv_abs(x);
    return iv(iv_dn(a.lo * a.lo), iv_upr(a.hi * a.hi), x.nan);
}
fn iv_min(a: Iv, b: Iv) -> Iv {
    let r = Iv(min(a.lo, b.lo), min(a.hi, b.hi), a.nan || b.nan);
    // A NaN operand lets the point evaluation return the other operand.
    if (r.nan) {
        return iv_hull(iv_hull(r, a), b);
    }
    return r;
}
fn iv_max(a: Iv, b: Iv) -> Iv {
    let r = Iv(max(a.lo, b.lo), max(a.hi, b.hi), a.nan || b.nan);
    if (r.nan) {
        return iv_hull(iv_hull(r, a), b);
    }
    return r;
}
fn iv_exp(a: Iv) -> Iv {
    let r = iv(iv_dn_lib(exp(a.lo), 0.0), iv_up_lib(exp(a.hi), 0.0), a.nan);
    return Iv(max(r.lo, 0.0), r.hi, r.nan);
}
fn iv_ln(a: Iv) -> Iv {
    if (a.hi < 0.0) {
        return iv_all();
    }
    var lo = -sdf_inf();
    if (a.lo > 0.0) {
        lo = iv_dn_lib(log(a.lo), IV_ABS);
    }
    return iv(lo, iv_up_lib(log(a.hi), IV_ABS), a.nan || a.lo < 0.0);
}
fn iv_trig_widen(lo: f32, hi: f32, nan: bool) -> Iv {
    let e = 2.0 * IV_TRIG;
    let cap = 1.0 + IV_TRIG;
    return iv(max(iv_dn4(lo - e), -cap), min(iv_up4(hi + e), cap), nan);
}
fn iv_sin(a: Iv) -> Iv {
    if (!(a.hi - a.lo < IV_TAU)) {
        return iv(-1.0, 1.0, a.nan || !iv_finite(a.lo) || !iv_finite(a.hi));
    }
    let x = sin(a.lo);
    let y = sin(a.hi);
    var lo = min(x, y);
    var hi = max(x, y);
    if (iv_periodic(a, IV_FRAC_PI_2, IV_TAU)) {
        hi = 1.0;
    }
    if (iv_periodic(a, -IV_FRAC_PI_2, IV_TAU)) {
        lo = -1.0;
    }
    return iv_trig_widen(lo, hi, a.nan);
}
fn iv_cos(a: Iv) -> Iv {
    if (!(a.hi - a.lo < IV_TAU)) {
        return iv(-1.0, 1.0, a.nan || !iv_finite(a.lo) || !iv_finite(a.hi));
    }
    let x = cos(a.lo);
    let y = cos(a.hi);
    var lo = min(x, y);
    var hi = max(x, y);
    if (iv_periodic(a, 0.0, IV_TAU)) {
        hi = 1.0;
    }
    if (iv_periodic(a, IV_PI, IV_TAU)) {
        lo = -1.0;
    }
    return iv_trig_widen(lo, hi, a.nan);
}
fn iv_tan(a: Iv) -> Iv {
    if (!(a.hi - a.lo < IV_PI) || iv_periodic(a, IV_FRAC_PI_2, IV_PI)) {
        return iv_all();
    }
    return iv(iv_dn_lib(tan(a.lo), IV_ABS), iv_up_lib(tan(a.hi), IV_ABS), a.nan);
}
fn iv_asin(a: Iv) -> Iv {
    let nan = a.nan || a.lo < -1.0 || a.hi > 1.0;
    if (a.hi < -1.0 || a.lo > 1.0) {
        return iv_all();
    }
    let lo = max(a.lo, -1.0);
    let hi = min(a.hi, 1.0);
    let c = iv(iv_dn_lib(asin(lo), IV_ABS), iv_up_lib(asin(hi), IV_ABS), false);
    return Iv(c.lo, c.hi, nan || c.nan);
}
fn iv_acos(a: Iv) -> Iv {
    let nan = a.nan || a.lo < -1.0 || a.hi > 1.0;
    if (a.hi < -1.0 || a.lo > 1.0) {
        return iv_all();
    }
    let lo = max(a.lo, -1.0);
    let hi = min(a.hi, 1.0);
    return iv(max(iv_dn_lib(acos(hi), IV_ABS), 0.0), iv_up_lib(acos(lo), IV_ABS), nan);
}
fn iv_atan(a: Iv) -> Iv {
    return iv(iv_dn_lib(atan(a.lo), IV_ABS), iv_up_lib(atan(a.hi), IV_ABS), a.nan);
}
fn iv_floor(a: Iv) -> Iv {
    return iv(floor(a.lo), floor(a.hi), a.nan);
}
fn iv_atan2(y: Iv, x: Iv) -> Iv {
    if (x.lo > 0.0) {
        let r = iv_atan(iv_div(y, x));
        return iv(max(r.lo, -IV_FRAC_PI_2), min(r.hi, IV_FRAC_PI_2), r.nan || x.nan);
    }
    return iv(-iv_upr(IV_PI), iv_upr(IV_PI), y.nan || x.nan);
}
// x^m for a whole m ≥ 0 by repeated multiplication.
fn iv_powi(x: f32, m: i32) -> f32 {
    var r = 1.0;
    for (var i = 0; i < m; i++) {
        r *= x;
    }
    return r;
}
fn iv_pow(x: Iv, e: Iv) -> Iv {
    if (iv_is_point(e) && e.lo == trunc(e.lo) && abs(e.lo) <= 64.0) {
        let n = i32(e.lo);
        var base = x;
        if (n % 2 == 0) {
            base = iv_abs(x);
        }
        let m = abs(n);
        let a = iv_powi(base.lo, m);
        let b = iv_powi(base.hi, m);
        // m roundings of the products, m + 4 ulp of margin.
        let rel = f32(m + 4) * 1.2e-7;
        var lo = min(a, b);
        var hi = max(a, b);
        if (iv_finite(lo)) {
            lo = iv_dn(lo - abs(lo) * rel);
        }
        if (iv_finite(hi)) {
            hi = iv_upr(hi + abs(hi) * rel);
        }
        var r = iv(lo, hi, x.nan);
        if (n % 2 == 0 && base.lo == 0.0) {
            r.lo = 0.0;
        }
        if (n < 0) {
            r = iv_div(iv_point(1.0), r);
        }
        return r;
    }
    if (x.lo > 0.0) {
        return iv_exp(iv_mul(e, iv_ln(x)));
    }
    return iv_all();
}
fn iv_lt(a: Iv, b: Iv) -> Iv {
    return iv_bool((a.hi < b.lo), (a.lo >= b.hi), a.nan || b.nan);
}
fn iv_le(a: Iv, b: Iv) -> Iv {
    return iv_bool((a.hi <= b.lo), (a.lo > b.hi), a.nan || b.nan);
}
fn iv_eq(a: Iv, b: Iv) -> Iv {
    return iv_bool(iv_is_point(a) && iv_is_point(b) && (a.lo == b.lo), (a.hi < b.lo) || (b.hi < a.lo), a.nan || b.nan);
}
fn iv_not(a: Iv) -> Iv {
    return iv_bool(iv_is_point(a) && (a.lo == 0.0), (a.lo > 0.0) || (a.hi < 0.0), a.nan);
}
fn iv_select_lt(a: Iv, b: Iv, if_lt: Iv, if_ge: Iv) -> Iv {
    if (a.nan || b.nan) {
        return iv_hull(if_lt, if_ge);
    }
    if (a.hi < b.lo) {
        return if_lt;
    }
    if (a.lo >= b.hi) {
        return if_ge;
    }
    return iv_hull(if_lt, if_ge);
}
fn iv_repeat(a: Iv, period: f32, inv: f32, count: f32) -> Iv {
    if (a.nan) {
        return iv_all();
    }
    let k_lo = clamp(floor(a.lo * inv + 0.5), -count, count);
    let k_hi = clamp(floor(a.hi * inv + 0.5), -count, count);
    if (k_lo == k_hi) {
        // The cell index is monotone in x: every point shares it.
        return iv_sub(a, iv_point(k_lo * period));
    }
    if (!(iv_finite(k_lo) && iv_finite(k_hi))) {
        return iv_all();
    }
    let slack = abs(period) * 4e-7 * (1.0 + max(abs(k_lo), abs(k_hi)));
    let lo = min(a.lo - k_lo * period, -0.5 * period) - slack;
    let hi = max(a.hi - k_hi * period, 0.5 * period) + slack;
    return iv(iv_dn(lo), iv_upr(hi), false);
}

// Forward-mode intervals: `DirInterval`'s rules.
fn di_k(v: f32) -> DIv {
    return DIv(iv(v, v, sdf_is_nan(v)), iv_point(0.0));
}
fn di_chain(a: DIv, v: Iv, dv: Iv) -> DIv {
    return DIv(v, iv_mul(a.d, dv));
}
fn di_step(v: Iv) -> DIv {
    if (iv_is_point(v)) {
        return DIv(v, iv_point(0.0));
    }
    return DIv(v, iv_all());
}
fn di_add(a: DIv, b: DIv) -> DIv {
    return DIv(iv_add(a.v, b.v), iv_add(a.d, b.d));
}
fn di_sub(a: DIv, b: DIv) -> DIv {
    return DIv(iv_sub(a.v, b.v), iv_sub(a.d, b.d));
}
fn di_mul(a: DIv, b: DIv) -> DIv {
    return DIv(iv_mul(a.v, b.v), iv_add(iv_mul(a.d, b.v), iv_mul(a.v, b.d)));
}
fn di_div(a: DIv, b: DIv) -> DIv {
    return DIv(iv_div(a.v, b.v), iv_div(iv_sub(iv_mul(a.d, b.v), iv_mul(a.v, b.d)), iv_square(b.v)));
}
fn di_neg(a: DIv) -> DIv {
    return DIv(iv_neg(a.v), iv_neg(a.d));
}
fn di_abs(a: DIv) -> DIv {
    if (a.v.lo >= 0.0) {
        return a;
    }
    if (a.v.hi <= 0.0) {
        return di_neg(a);
    }
    return DIv(iv_abs(a.v), iv_hull(a.d, iv_neg(a.d)));
}
fn di_sqrt(a: DIv) -> DIv {
    let r = iv_sqrt(a.v);
    if (iv_is_point(a.d) && a.d.lo == 0.0) {
        return DIv(r, a.d);
    }
    return di_chain(a, r, iv_div(iv_point(1.0), iv_mul(iv_point(2.0), r)));
}
fn di_square(a: DIv) -> DIv {
    return DIv(iv_square(a.v), iv_mul(iv_mul(iv_point(2.0), a.v), a.d));
}
fn di_min(a: DIv, b: DIv) -> DIv {
    if (a.v.hi < b.v.lo && !a.v.nan && !b.v.nan) {
        return a;
    }
    if (b.v.hi < a.v.lo && !a.v.nan && !b.v.nan) {
        return b;
    }
    return DIv(iv_min(a.v, b.v), iv_hull(a.d, b.d));
}
fn di_max(a: DIv, b: DIv) -> DIv {
    if (a.v.lo > b.v.hi && !a.v.nan && !b.v.nan) {
        return a;
    }
    if (b.v.lo > a.v.hi && !a.v.nan && !b.v.nan) {
        return b;
    }
    return DIv(iv_max(a.v, b.v), iv_hull(a.d, b.d));
}
fn di_exp(a: DIv) -> DIv {
    let e = iv_exp(a.v);
    return di_chain(a, e, e);
}
fn di_ln(a: DIv) -> DIv {
    return di_chain(a, iv_ln(a.v), iv_div(iv_point(1.0), a.v));
}
fn di_sin(a: DIv) -> DIv {
    return di_chain(a, iv_sin(a.v), iv_cos(a.v));
}
fn di_cos(a: DIv) -> DIv {
    return di_chain(a, iv_cos(a.v), iv_neg(iv_sin(a.v)));
}
fn di_tan(a: DIv) -> DIv {
    let t = iv_tan(a.v);
    return di_chain(a, t, iv_add(iv_point(1.0), iv_square(t)));
}
fn di_asin(a: DIv) -> DIv {
    let d = iv_div(iv_point(1.0), iv_sqrt(iv_sub(iv_point(1.0), iv_square(a.v))));
    return di_chain(a, iv_asin(a.v), d);
}
fn di_acos(a: DIv) -> DIv {
    let d = iv_div(iv_point(1.0), iv_sqrt(iv_sub(iv_point(1.0), iv_square(a.v))));
    return di_chain(a, iv_acos(a.v), iv_neg(d));
}
fn di_atan(a: DIv) -> DIv {
    return di_chain(a, iv_atan(a.v), iv_div(iv_point(1.0), iv_add(iv_point(1.0), iv_square(a.v))));
}
fn di_floor(a: DIv) -> DIv {
    return di_step(iv_floor(a.v));
}
fn di_atan2(y: DIv, x: DIv) -> DIv {
    let v = iv_atan2(y.v, x.v);
    if (y.v.lo <= 0.0 && y.v.hi >= 0.0 && x.v.lo <= 0.0) {
        return DIv(v, iv_all());
    }
    let r2 = iv_add(iv_square(x.v), iv_square(y.v));
    return DIv(v, iv_div(iv_sub(iv_mul(y.d, x.v), iv_mul(x.d, y.v)), r2));
}
fn di_pow(a: DIv, e: DIv) -> DIv {
    if (iv_is_point(e.v) && iv_is_point(e.d) && e.d.lo == 0.0) {
        let n = e.v.lo;
        let v = iv_pow(a.v, e.v);
        let dv = iv_mul(iv_point(n), iv_pow(a.v, iv_point(n - 1.0)));
        return DIv(v, iv_mul(a.d, dv));
    }
    return di_exp(di_mul(e, di_ln(a)));
}
fn di_lt(a: DIv, b: DIv) -> DIv {
    return di_step(iv_lt(a.v, b.v));
}
fn di_le(a: DIv, b: DIv) -> DIv {
    return di_step(iv_le(a.v, b.v));
}
fn di_eq(a: DIv, b: DIv) -> DIv {
    return di_step(iv_eq(a.v, b.v));
}
fn di_not(a: DIv) -> DIv {
    return di_step(iv_not(a.v));
}
fn di_select_lt(a: DIv, b: DIv, if_lt: DIv, if_ge: DIv) -> DIv {
    let c = iv_select_lt(a.v, b.v, iv_point(1.0), iv_point(0.0));
    if (iv_is_point(c)) {
        if (c.lo == 1.0) {
            return if_lt;
        }
        return if_ge;
    }
    return DIv(iv_hull(if_lt.v, if_ge.v), iv_hull(if_lt.d, if_ge.d));
}
fn di_repeat(a: DIv, period: f32, inv: f32, count: f32) -> DIv {
    return DIv(iv_repeat(a.v, period, inv, count), a.d);
}
// A primitive 1-Lipschitz in its point: |df/dt| ≤ |dp/dt|, whatever the
// formula's own derivative did (even NaN from `sqrt` at 0).
fn di_unit(r: DIv, a: DIv, b: DIv, c: DIv) -> DIv {
    let ma = iv_mag(a.d);
    let mb = iv_mag(b.d);
    let mc = iv_mag(c.d);
    let s = iv_up4(iv_up4(sqrt(ma * ma + mb * mb + mc * mc)));
    var lo = -s;
    var hi = s;
    if (!r.d.nan) {
        lo = max(r.d.lo, -s);
        hi = min(r.d.hi, s);
    }
    if (lo <= hi) {
        return DIv(r.v, iv(lo, hi, false));
    }
    return DIv(r.v, iv(-s, s, false));
}
