//! The meaning of every opcode, written once over [`Real`], after Quilez's
//! catalogue of distance functions (iquilezles.org, "distance functions").
//! Parameter layouts are those written by the compiler (`compile.rs`).

use crate::{Op, Real, Tables};

#[inline(always)]
fn k<T: Real>(v: f32) -> T {
    T::konst(v)
}

#[inline(always)]
fn length2<T: Real>(x: T, y: T) -> T {
    (x.square() + y.square()).sqrt()
}

#[inline(always)]
fn length3<T: Real>(x: T, y: T, z: T) -> T {
    (x.square() + y.square() + z.square()).sqrt()
}

/// `sign(v)` as ±1 (1 at zero).
#[inline(always)]
fn sign<T: Real>(v: T) -> T {
    T::select_lt(v, k(0.0), k(-1.0), k(1.0))
}

/// Extrudes a 2-D distance `d` along y with half-height `h`.
#[inline(always)]
fn extrude<T: Real>(d: T, y: T, h: f32) -> T {
    let wy = y.abs() - k(h);
    let zero = k(0.0);
    d.max(wy).min(zero) + length2(d.max(zero), wy.max(zero))
}

#[inline(always)]
pub fn sphere<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    length3(x, y, z) - k(p[0])
}

#[inline(always)]
pub fn cuboid<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let qx = x.abs() - k(p[0]);
    let qy = y.abs() - k(p[1]);
    let qz = z.abs() - k(p[2]);
    let zero = k(0.0);
    length3(qx.max(zero), qy.max(zero), qz.max(zero)) + qx.max(qy.max(qz)).min(zero)
}

#[inline(always)]
pub fn round_box<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let r = p[3];
    cuboid(x, y, z, &[p[0] - r, p[1] - r, p[2] - r]) - k(r)
}

#[inline(always)]
pub fn torus<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    length2(length2(x, z) - k(p[0]), y) - k(p[1])
}

/// Quilez's capped torus with his (x, y) taken as our (x, z): arc centred on +z.
#[inline(always)]
pub fn capped_torus<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let (s, c, ra, rb) = (p[0], p[1], p[2], p[3]);
    let px = x.abs();
    let kk = T::select_lt(
        k::<T>(s) * z,
        k::<T>(c) * px,
        px * k(s) + z * k(c),
        length2(px, z),
    );
    (x.square() + y.square() + z.square() + k(ra * ra) - k::<T>(2.0 * ra) * kk)
        .max(k(0.0))
        .sqrt()
        - k(rb)
}

#[inline(always)]
pub fn capsule<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let (pax, pay, paz) = (x - k(p[0]), y - k(p[1]), z - k(p[2]));
    let (bx, by, bz) = (p[3], p[4], p[5]);
    let h = ((pax * k(bx) + pay * k(by) + paz * k(bz)) * k(p[6])).clamp(k(0.0), k(1.0));
    length3(
        pax - k::<T>(bx) * h,
        pay - k::<T>(by) * h,
        paz - k::<T>(bz) * h,
    ) - k(p[7])
}

#[inline(always)]
pub fn cylinder<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    extrude(length2(x, z) - k(p[0]), y, p[1])
}

/// Quilez's capped cone: half-height `p0`, radius `p1` at the bottom, `p2` at the top.
#[inline(always)]
pub fn cone<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let (h, r1, r2) = (p[0], p[1], p[2]);
    let qx = length2(x, z);
    let qy = y;
    let (k2x, k2y) = (r2 - r1, 2.0 * h);
    let zero = k(0.0);
    let r_side = T::select_lt(qy, zero, k(r1), k(r2));
    let cax = qx - qx.min(r_side);
    let cay = qy.abs() - k(h);
    let inv = 1.0 / (k2x * k2x + k2y * k2y);
    let t = ((k::<T>(r2) - qx) * k(k2x) + (k::<T>(h) - qy) * k(k2y)) * k(inv);
    let t = t.clamp(zero, k(1.0));
    let cbx = qx - k(r2) + k::<T>(k2x) * t;
    let cby = qy - k(h) + k::<T>(k2y) * t;
    let inside = T::select_lt(cbx, zero, T::select_lt(cay, zero, k(-1.0), k(1.0)), k(1.0));
    inside
        * (cax.square() + cay.square())
            .min(cbx.square() + cby.square())
            .sqrt()
}

/// Ellipsoid bound `(|p / r| − 1) · min(r)`: 1-Lipschitz, so a true distance
/// lower bound everywhere (Quilez's sharper `k0 (k0 − 1) / k1` is not Lipschitz
/// near the centre). `p3` holds `min(r)`.
#[inline(always)]
pub fn ellipsoid<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let k0 = length3(x * k(1.0 / p[0]), y * k(1.0 / p[1]), z * k(1.0 / p[2]));
    (k0 - k(1.0)) * k(p[3])
}

/// Quilez's exact octahedron.
#[inline(always)]
pub fn octahedron<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let s = p[0];
    let (px, py, pz) = (x.abs(), y.abs(), z.abs());
    let m = px + py + pz - k(s);
    // Pick the permutation q by the first face test that holds.
    let three = k::<T>(3.0);
    let sel = |a: T, b: T, c: T, d: T| -> (T, T, T) {
        (
            T::select_lt(
                three * px,
                m,
                a,
                T::select_lt(three * py, m, b, T::select_lt(three * pz, m, c, d)),
            ),
            T::select_lt(
                three * px,
                m,
                py,
                T::select_lt(three * py, m, pz, T::select_lt(three * pz, m, px, d)),
            ),
            T::select_lt(
                three * px,
                m,
                pz,
                T::select_lt(three * py, m, px, T::select_lt(three * pz, m, py, d)),
            ),
        )
    };
    let (qx, qy, qz) = sel(px, py, pz, k(0.0));
    let kk = ((qz - qy + k(s)) * k(0.5)).clamp(k(0.0), k(s));
    let exact = length3(qx, qy - k(s) + kk, qz - kk);
    // No face test holds near a face centre: there the plane distance is exact.
    let flat = m * k(0.577_350_27);
    T::select_lt(
        three * px,
        m,
        exact,
        T::select_lt(
            three * py,
            m,
            exact,
            T::select_lt(three * pz, m, exact, flat),
        ),
    )
}

/// Exact hexagonal prism: hexagon in xz (inradius `p0`) extruded along y (half-height `p1`).
#[inline(always)]
pub fn hex_prism<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    let r = p[0];
    let (kx, ky, kz) = (-0.866_025_4f32, 0.5f32, 0.577_350_27f32);
    let (mut px, mut pz) = (x.abs(), z.abs());
    let d = (px * k(kx) + pz * k(ky)).min(k(0.0)) * k(2.0);
    px = px - d * k(kx);
    pz = pz - d * k(ky);
    let cx = px.clamp(k(-kz * r), k(kz * r));
    let (dx, dz) = (px - cx, pz - k(r));
    extrude(length2(dx, dz) * sign(dz), y, p[1])
}

/// Exact triangular prism: equilateral triangle in xz (inradius `p0`, a vertex on −z)
/// extruded along y (half-height `p1`).
#[inline(always)]
pub fn tri_prism<T: Real>(x: T, y: T, z: T, p: &[f32]) -> T {
    // Quilez's sdEquilateralTriangle takes the side half-length; inradius r gives
    // side half-length r·√3.
    let r = p[0] * 3f32.sqrt();
    let kk = 3f32.sqrt();
    let px = x.abs() - k(r);
    let py = z + k(r / kk);
    let fold = px + k::<T>(kk) * py;
    let nx = (px - k::<T>(kk) * py) * k(0.5);
    let ny = (-(k::<T>(kk) * px) - py) * k(0.5);
    let zero = k(0.0);
    let qx = T::select_lt(zero, fold, nx, px);
    let qy = T::select_lt(zero, fold, ny, py);
    let qx = qx - qx.clamp(k(-2.0 * r), zero);
    let d = -length2(qx, qy) * sign(qy);
    extrude(d, y, p[1])
}

/// Polynomial smooth minimum (Quilez): `min(a, b) − h²k/4`, `h = max(k − |a − b|, 0)/k`.
#[inline(always)]
pub fn smooth_min<T: Real>(a: T, b: T, kk: f32) -> T {
    let h = (k::<T>(kk) - (a - b).abs()).max(k(0.0)) * k(1.0 / kk);
    a.min(b) - h.square() * k(kk * 0.25)
}

/// Evaluates one instruction over any [`Real`]; `args` are the argument values.
#[inline(always)]
pub fn apply<T: Real>(op: Op, a: T, b: T, c: T, params: &[f32], tables: &Tables, imm: u32) -> T {
    let p: &[f32] = if op.uses_table() {
        &[]
    } else {
        &params[imm as usize..]
    };
    match op {
        // Inputs are filled by the evaluator; `a` carries the value.
        Op::VarX | Op::VarY | Op::VarZ => a,
        Op::Const => T::konst(p[0]),
        Op::Neg => -a,
        Op::Abs => a.abs(),
        Op::Sqrt => a.sqrt(),
        Op::Square => a.square(),
        Op::Exp => a.exp(),
        Op::Ln => a.ln(),
        Op::Sin => a.sin(),
        Op::Cos => a.cos(),
        Op::Tan => a.tan(),
        Op::Asin => a.asin(),
        Op::Acos => a.acos(),
        Op::Atan => a.atan(),
        Op::Floor => a.floor(),
        Op::Not => a.not(),
        Op::Add => a + b,
        Op::Sub => a - b,
        Op::Mul => a * b,
        Op::Div => a / b,
        Op::Min => a.min(b),
        Op::Max => a.max(b),
        Op::Pow => a.pow(b),
        Op::Atan2 => a.atan2(b),
        Op::Mod => a.modulo(b),
        Op::Lt => a.lt(b),
        Op::Gt => b.lt(a),
        Op::Le => a.le(b),
        Op::Ge => b.le(a),
        Op::Eq => a.eq_(b),
        Op::AddC => a + T::konst(p[0]),
        Op::MulC => a * T::konst(p[0]),
        Op::Affine => a * T::konst(p[0]) + b * T::konst(p[1]) + c * T::konst(p[2]) + T::konst(p[3]),
        Op::Repeat => a.repeat(p[0], p[1], p[2]),
        Op::SmoothMin => smooth_min(a, b, p[0]),
        Op::SmoothMax => -smooth_min(-a, -b, p[0]),
        Op::Sphere => sphere(a, b, c, p),
        Op::Box => cuboid(a, b, c, p),
        Op::RoundBox => round_box(a, b, c, p),
        Op::Torus => torus(a, b, c, p),
        Op::CappedTorus => capped_torus(a, b, c, p),
        Op::Capsule => capsule(a, b, c, p),
        Op::Cylinder => cylinder(a, b, c, p),
        Op::Cone => cone(a, b, c, p),
        Op::Ellipsoid => ellipsoid(a, b, c, p),
        Op::Octahedron => octahedron(a, b, c, p),
        Op::HexPrism => hex_prism(a, b, c, p),
        Op::TriPrism => tri_prism(a, b, c, p),
        Op::Blobs => T::blobs(&tables.blobs[imm as usize], a, b, c),
        Op::Grid => T::grid(&*tables.grids[imm as usize], a, b, c),
    }
}
