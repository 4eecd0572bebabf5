//! The exact first intersection of a ray segment with the zero set of the
//! trilinear interpolant inside one cell.
//!
//! Along a ray `x(s) = a + s·b` (cell coordinates), the interpolant
//! `k₀ + k₁x + k₂y + k₃z + k₄xy + k₅yz + k₆xz + k₇xyz` is a cubic in `s`.
//! Following Söderlund, Evans & Akenine-Möller, "Ray Tracing of Signed Distance
//! Function Grids", JCGT 11(3), 2022 (and Mitsuba 3's `sdfgrid` shape), the
//! segment is split at the roots of the cubic's derivative into monotone
//! pieces; the first piece whose ends bracket a sign change holds the first
//! root, found by safeguarded Newton iteration (bisection whenever Newton leaves
//! the bracket). Arithmetic is in f64.

use glam::Vec3;

/// Coefficients `[c₀, c₁, c₂, c₃]` of the interpolant of corners `c`
/// (index `x + 2y + 4z`) along `a + s·b`.
#[must_use]
pub fn ray_cubic(c: &[f32; 8], a: Vec3, b: Vec3) -> [f64; 4] {
    let c = c.map(f64::from);
    let k0 = c[0];
    let k1 = c[1] - c[0];
    let k2 = c[2] - c[0];
    let k3 = c[4] - c[0];
    let k4 = c[3] - c[2] - c[1] + c[0];
    let k5 = c[6] - c[4] - c[2] + c[0];
    let k6 = c[5] - c[4] - c[1] + c[0];
    let k7 = c[7] - c[6] - c[5] - c[3] + c[1] + c[2] + c[4] - c[0];
    let (ax, ay, az) = (f64::from(a.x), f64::from(a.y), f64::from(a.z));
    let (bx, by, bz) = (f64::from(b.x), f64::from(b.y), f64::from(b.z));
    // Products of the linear factors as polynomials in s.
    let mul = |p: [f64; 2], q: [f64; 2]| [p[0] * q[0], p[0] * q[1] + p[1] * q[0], p[1] * q[1]];
    let x = [ax, bx];
    let y = [ay, by];
    let z = [az, bz];
    let xy = mul(x, y);
    let yz = mul(y, z);
    let xz = mul(x, z);
    let xyz = [
        xy[0] * az,
        xy[0] * bz + xy[1] * az,
        xy[1] * bz + xy[2] * az,
        xy[2] * bz,
    ];
    [
        k0 + k1 * x[0] + k2 * y[0] + k3 * z[0] + k4 * xy[0] + k5 * yz[0] + k6 * xz[0] + k7 * xyz[0],
        k1 * x[1] + k2 * y[1] + k3 * z[1] + k4 * xy[1] + k5 * yz[1] + k6 * xz[1] + k7 * xyz[1],
        k4 * xy[2] + k5 * yz[2] + k6 * xz[2] + k7 * xyz[2],
        k7 * xyz[3],
    ]
}

#[inline]
fn eval(p: &[f64; 4], s: f64) -> f64 {
    ((p[3] * s + p[2]) * s + p[1]) * s + p[0]
}

#[inline]
fn eval_derivative(p: &[f64; 4], s: f64) -> f64 {
    (3.0 * p[3] * s + 2.0 * p[2]) * s + p[1]
}

/// Real roots of `A s² + B s + C` (numerically stable form), unsorted.
fn quadratic_roots(a: f64, b: f64, c: f64) -> ([f64; 2], usize) {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return ([0.0; 2], 0);
    }
    if a.abs() <= 1e-12 * scale {
        if b == 0.0 {
            return ([0.0; 2], 0);
        }
        return ([-c / b, 0.0], 1);
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return ([0.0; 2], 0);
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return ([0.0, 0.0], 1);
    }
    ([q / a, c / q], 2)
}

/// The root of a monotone piece `[lo, hi]` whose ends have opposite signs (or
/// one end zero), by safeguarded Newton.
fn refine(p: &[f64; 4], mut lo: f64, mut hi: f64, mut flo: f64) -> f64 {
    if flo == 0.0 {
        return lo;
    }
    let fhi = eval(p, hi);
    if fhi == 0.0 {
        return hi;
    }
    // Start from the secant point.
    let mut x = lo - flo * (hi - lo) / (fhi - flo);
    if !(x > lo && x < hi) {
        x = 0.5 * (lo + hi);
    }
    let tol = 1e-13 * (1.0 + hi.abs());
    for _ in 0..100 {
        let fx = eval(p, x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (flo < 0.0) {
            lo = x;
            flo = fx;
        } else {
            hi = x;
        }
        if hi - lo <= tol {
            break;
        }
        let d = eval_derivative(p, x);
        let newton = x - fx / d;
        x = if d != 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    x
}

/// The first `s ∈ [0, len]` where the cubic `p` changes sign or vanishes,
/// when `p(0) > 0` (callers flip signs for rays that start inside).
#[must_use]
pub fn first_root_of_cubic(p: &[f64; 4], len: f64) -> Option<f64> {
    if len.is_nan() || len < 0.0 {
        return None;
    }
    // Monotone pieces between the derivative's roots.
    let (roots, count) = quadratic_roots(3.0 * p[3], 2.0 * p[2], p[1]);
    let mut cuts = [0.0, len, len, len];
    let mut n = 1;
    for &r in &roots[..count] {
        if r > 0.0 && r < len {
            cuts[n] = r;
            n += 1;
        }
    }
    if n == 3 && cuts[1] > cuts[2] {
        cuts.swap(1, 2);
    }
    cuts[n] = len;
    let mut lo = 0.0;
    let mut flo = eval(p, 0.0);
    if flo <= 0.0 {
        return Some(0.0);
    }
    for &hi in &cuts[1..=n] {
        if hi <= lo {
            continue;
        }
        let fhi = eval(p, hi);
        if fhi <= 0.0 {
            return Some(refine(p, lo, hi, flo));
        }
        lo = hi;
        flo = fhi;
    }
    None
}

/// The first `s ∈ [0, len]` where the trilinear interpolant of `corners` along
/// `a + s·b` (cell coordinates) reaches zero, given it is positive at `s = 0`.
#[must_use]
pub fn first_root(corners: &[f32; 8], a: Vec3, b: Vec3, len: f32) -> Option<f32> {
    let p = ray_cubic(corners, a, b);
    first_root_of_cubic(&p, f64::from(len)).map(|s| s as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::trilerp;

    #[test]
    fn cubic_matches_trilinear() {
        let c = [0.3, -0.2, 0.5, 0.1, -0.4, 0.7, 0.2, -0.6];
        let a = Vec3::new(0.1, 0.2, 0.3);
        let b = Vec3::new(0.5, 0.3, -0.2);
        let p = ray_cubic(&c, a, b);
        for i in 0..=10 {
            let s = i as f32 * 0.1;
            let direct = trilerp(&c, a + b * s);
            assert!((eval(&p, f64::from(s)) as f32 - direct).abs() < 1e-6);
        }
    }

    #[test]
    fn finds_the_first_of_three_roots() {
        // (s − 0.2)(s − 0.5)(s − 0.8), negated so that it starts positive.
        let p = [0.08, -0.66, 1.5, -1.0];
        let r = first_root_of_cubic(&p, 1.0).unwrap();
        assert!((r - 0.2).abs() < 1e-12);
        assert!(first_root_of_cubic(&p, 0.1).is_none());
    }

    #[test]
    fn double_root_touch_counts_when_exact() {
        // (s − 0.5)², touching zero.
        let p = [0.25, -1.0, 1.0, 0.0];
        let r = first_root_of_cubic(&p, 1.0).unwrap();
        assert!((r - 0.5).abs() < 1e-9);
    }
}
