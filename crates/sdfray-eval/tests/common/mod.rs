//! Shapes and random points shared by the conformance tests.
#![allow(dead_code)]

use glam::Vec3;
use sdfray_shape::{BinaryOp, Falloff, Shape, Skeleton, UnaryOp};

/// A small deterministic generator (xorshift64*), so failures reproduce.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn point(&mut self, extent: f32) -> Vec3 {
        Vec3::new(
            self.range(-extent, extent),
            self.range(-extent, extent),
            self.range(-extent, extent),
        )
    }
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let p = self.point(1.0);
            if p.length_squared() > 1e-4 && p.length_squared() <= 1.0 {
                return p.normalize();
            }
        }
    }
}

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

/// The exact primitives, by name.
pub fn primitives() -> Vec<(&'static str, Shape)> {
    vec![
        ("sphere", Shape::sphere(1.0).unwrap()),
        ("box", Shape::cube(v(1.6, 1.0, 0.6)).unwrap()),
        (
            "round_box",
            Shape::round_box(v(1.6, 1.0, 1.2), 0.2).unwrap(),
        ),
        ("torus", Shape::torus(1.0, 0.3).unwrap()),
        (
            "capped_torus",
            Shape::capped_torus(1.0, 0.25, 240.0).unwrap(),
        ),
        (
            "capsule",
            Shape::capsule(v(-0.5, -0.3, 0.1), v(0.6, 0.4, -0.2), 0.3).unwrap(),
        ),
        ("cylinder", Shape::cylinder(0.6, 1.4).unwrap()),
        ("cone", Shape::cone(1.2, 0.7, 0.2).unwrap()),
        ("plane", Shape::plane(v(0.3, 1.0, -0.2), 0.25).unwrap()),
        ("octahedron", Shape::octahedron(1.0).unwrap()),
        ("hex_prism", Shape::hex_prism(0.6, 1.0).unwrap()),
        ("tri_prism", Shape::tri_prism(0.5, 1.2).unwrap()),
    ]
}

/// Shapes covering every node kind and every opcode.
pub fn all_shapes() -> Vec<(&'static str, Shape)> {
    let s = Shape::sphere(0.8).unwrap();
    let b = Shape::cube(v(1.0, 1.4, 0.8)).unwrap();
    let t = Shape::torus(0.7, 0.2).unwrap();
    let mut out = primitives();
    out.push(("ellipsoid", Shape::ellipsoid(v(1.0, 0.5, 0.7)).unwrap()));
    out.push(("union", s.union(&b.translate(v(0.9, 0.0, 0.0)).unwrap())));
    out.push((
        "union3",
        Shape::union_all(vec![s.clone(), b.clone(), t.clone()], 0.0).unwrap(),
    ));
    out.push((
        "smooth_union",
        s.smooth_union(&b.translate(v(0.7, 0.2, 0.0)).unwrap(), 0.3)
            .unwrap(),
    ));
    out.push(("intersection", s.intersection(&b, 0.0).unwrap()));
    out.push(("smooth_intersection", s.intersection(&b, 0.2).unwrap()));
    out.push(("difference", b.difference(&s, 0.0).unwrap()));
    out.push(("smooth_difference", b.difference(&s, 0.15).unwrap()));
    out.push(("round", b.round(0.1).unwrap()));
    out.push(("onion", s.onion(0.05).unwrap()));
    out.push(("elongate", t.elongate(v(0.6, 0.0, 0.3)).unwrap()));
    out.push(("translate", t.translate(v(0.2, -0.3, 0.4)).unwrap()));
    out.push(("rotate", b.rotate(v(1.0, 1.0, 0.0), 30.0).unwrap()));
    out.push(("rotate_euler", b.rotate_euler(v(10.0, 20.0, 30.0)).unwrap()));
    out.push(("scale", t.scale(1.7).unwrap()));
    out.push(("scale_xyz", s.scale_xyz(v(1.0, 0.5, 2.0)).unwrap()));
    out.push((
        "mirror",
        b.translate(v(0.8, 0.2, 0.0))
            .unwrap()
            .mirror(true, false, true),
    ));
    out.push((
        "repeat",
        Shape::sphere(0.3)
            .unwrap()
            .repeat(v(1.0, 0.0, 1.0), None)
            .unwrap(),
    ));
    out.push((
        "repeat_limited",
        Shape::cube(v(0.4, 0.4, 0.4))
            .unwrap()
            .repeat(v(1.0, 1.0, 0.0), Some([2, 1, 0]))
            .unwrap(),
    ));
    out.push(("twist", b.twist(45.0).unwrap()));
    out.push(("bend", b.bend(20.0).unwrap()));
    out.push(("taper", b.taper(0.4).unwrap()));
    let wave = sdfray_shape::expr::parse("sin(3*x)*sin(3*y)*sin(3*z)").unwrap();
    out.push(("displace", s.displace(&wave, 0.1, Some(3.0)).unwrap()));
    out.push(("color", s.color(v(1.0, 0.2, 0.1)).unwrap()));
    let pts = [
        v(0.0, 0.0, 0.0),
        v(0.8, 0.1, 0.0),
        v(-0.3, 0.7, 0.2),
        v(0.2, -0.6, 0.5),
    ];
    for falloff in Falloff::ALL {
        let skeletons: Vec<Skeleton> = pts
            .iter()
            .map(|&p| Skeleton {
                a: p,
                b: p,
                radius: 0.9,
                energy: 1.0,
            })
            .chain(std::iter::once(Skeleton {
                a: v(-0.5, -0.5, 0.0),
                b: v(0.5, -0.2, 0.3),
                radius: 0.6,
                energy: 0.8,
            }))
            .collect();
        let name = match falloff {
            Falloff::Cubic => "blobs_cubic",
            Falloff::Quartic => "blobs_quartic",
            Falloff::Cauchy => "blobs_cauchy",
        };
        out.push((name, Shape::blobs(skeletons, falloff, 0.4).unwrap()));
    }
    // Every unary and binary operator.
    let x = Shape::x();
    let y = Shape::y();
    let z = Shape::z();
    let half = Shape::constant(0.5).unwrap();
    for op in UnaryOp::ALL {
        let arg = Shape::binary(BinaryOp::Mul, &Shape::binary(BinaryOp::Add, &x, &y), &half);
        let name: &'static str = Box::leak(format!("unary_{}", op.name()).into_boxed_str());
        out.push((
            name,
            Shape::binary(BinaryOp::Sub, &Shape::unary(op, &arg), &z),
        ));
    }
    for op in BinaryOp::ALL {
        let a = Shape::binary(BinaryOp::Add, &x, &half);
        let name: &'static str = Box::leak(format!("binary_{}", op.name()).into_boxed_str());
        out.push((
            name,
            Shape::binary(BinaryOp::Add, &Shape::binary(op, &a, &y), &z),
        ));
    }
    out.push((
        "expr_sphere",
        sdfray_shape::expr::parse("sqrt(x*x + y*y + z*z) - 1").unwrap(),
    ));
    let grid = Shape::grid(std::sync::Arc::new(TinyGrid::sphere(9, 0.9)));
    out.push(("grid", grid.clone()));
    out.push(("grid_rotated", grid.rotate(v(0.0, 1.0, 1.0), 25.0).unwrap()));
    out
}

pub fn data(name: &str) -> String {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

pub fn vm_models() -> Vec<(&'static str, Shape)> {
    [
        "colonnade.vm",
        "tanglecube.vm",
        "hi.vm",
        "quarter.vm",
        "prospero.vm",
    ]
    .into_iter()
    .map(|n| (n, sdfray_shape::vm::parse(&data(n), n).unwrap()))
    .collect()
}

/// A small trilinear grid of sphere distances: a test double for the
/// `GridField` interface (the real grids live in their own crate).
#[derive(Debug)]
pub struct TinyGrid {
    pub n: usize,
    pub lo: Vec3,
    pub h: f32,
    pub values: Vec<f32>,
}

impl TinyGrid {
    pub fn sphere(n: usize, radius: f32) -> TinyGrid {
        let lo = Vec3::splat(-1.5);
        let h = 3.0 / (n - 1) as f32;
        let mut values = Vec::with_capacity(n * n * n);
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = lo + Vec3::new(i as f32, j as f32, k as f32) * h;
                    values.push(p.length() - radius);
                }
            }
        }
        TinyGrid { n, lo, h, values }
    }
    fn at(&self, i: usize, j: usize, k: usize) -> f32 {
        self.values[(k * self.n + j) * self.n + i]
    }
    fn hi(&self) -> Vec3 {
        self.lo + Vec3::splat(self.h * (self.n - 1) as f32)
    }
    /// Cell index and local coordinates of a point inside the box.
    fn cell(&self, p: Vec3) -> ([usize; 3], Vec3) {
        let u = (p - self.lo) / self.h;
        let mut c = [0usize; 3];
        let mut f = Vec3::ZERO;
        for a in 0..3 {
            let i = (u[a].floor().max(0.0) as usize).min(self.n - 2);
            c[a] = i;
            f[a] = (u[a] - i as f32).clamp(0.0, 1.0);
        }
        (c, f)
    }
    fn trilinear(&self, p: Vec3) -> (f32, Vec3) {
        let ([i, j, k], f) = self.cell(p);
        let v = |di: usize, dj: usize, dk: usize| self.at(i + di, j + dj, k + dk);
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(v(0, 0, 0), v(1, 0, 0), f.x);
        let c10 = lerp(v(0, 1, 0), v(1, 1, 0), f.x);
        let c01 = lerp(v(0, 0, 1), v(1, 0, 1), f.x);
        let c11 = lerp(v(0, 1, 1), v(1, 1, 1), f.x);
        let c0 = lerp(c00, c10, f.y);
        let c1 = lerp(c01, c11, f.y);
        let value = lerp(c0, c1, f.z);
        let dx = {
            let d0 = lerp(v(1, 0, 0) - v(0, 0, 0), v(1, 1, 0) - v(0, 1, 0), f.y);
            let d1 = lerp(v(1, 0, 1) - v(0, 0, 1), v(1, 1, 1) - v(0, 1, 1), f.y);
            lerp(d0, d1, f.z)
        };
        let dy = lerp(c10 - c00, c11 - c01, f.z);
        let dz = c1 - c0;
        (value, Vec3::new(dx, dy, dz) / self.h)
    }
    /// Cells overlapped by a region (clamped to the grid).
    fn cells(&self, region: &Aabb) -> ([usize; 3], [usize; 3]) {
        let (a, _) = self.cell(region.min.clamp(self.lo, self.hi()));
        let (b, _) = self.cell(region.max.clamp(self.lo, self.hi()));
        (a, b)
    }
}

use sdfray_shape::{Aabb, Exactness, GridField};

impl GridField for TinyGrid {
    fn value(&self, p: Vec3) -> f32 {
        let q = p.clamp(self.lo, self.hi());
        self.trilinear(q).0 + (p - q).length()
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let q = p.clamp(self.lo, self.hi());
        let (v, mut g) = self.trilinear(q);
        for a in 0..3 {
            if p[a] != q[a] {
                g[a] = 0.0;
            }
        }
        let d = p - q;
        let len = d.length();
        if len > 0.0 {
            g += d / len;
        }
        (v + len, g)
    }
    fn range(&self, region: &Aabb) -> (f32, f32) {
        let (a, b) = self.cells(region);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for k in a[2]..=b[2] + 1 {
            for j in a[1]..=b[1] + 1 {
                for i in a[0]..=b[0] + 1 {
                    lo = lo.min(self.at(i, j, k));
                    hi = hi.max(self.at(i, j, k));
                }
            }
        }
        let inner = Aabb::new(self.lo, self.hi());
        let far = region.max_distance(inner.center()).max(0.0);
        let out = (region.min.cmplt(self.lo) | region.max.cmpgt(self.hi())).any();
        (lo, if out { hi + far } else { hi })
    }
    fn slope(&self, region: &Aabb) -> f32 {
        let (a, b) = self.cells(region);
        let mut m = Vec3::ZERO;
        for k in a[2]..=b[2] {
            for j in a[1]..=b[1] {
                for i in a[0]..=b[0] {
                    for (dj, dk) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        m.x = m.x.max(
                            (self.at(i + 1, j + dj, k + dk) - self.at(i, j + dj, k + dk)).abs(),
                        );
                    }
                    for (di, dk) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        m.y = m.y.max(
                            (self.at(i + di, j + 1, k + dk) - self.at(i + di, j, k + dk)).abs(),
                        );
                    }
                    for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        m.z = m.z.max(
                            (self.at(i + di, j + dj, k + 1) - self.at(i + di, j + dj, k)).abs(),
                        );
                    }
                }
            }
        }
        (m / self.h).length() * (1.0 + 1e-5) + 1.0
    }
    fn bounds(&self) -> Aabb {
        Aabb::new(self.lo, self.hi())
    }
    fn lipschitz(&self) -> f32 {
        self.slope(&Aabb::new(self.lo, self.hi()))
    }
    fn exactness(&self) -> Exactness {
        Exactness::Field
    }
    fn describe(&self) -> String {
        format!("test grid {}³", self.n)
    }
}

/// Points of the box biased toward its corners, edges and faces.
pub fn box_samples(rng: &mut Rng, b: &Aabb, n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            let mut p = Vec3::ZERO;
            for axis in 0..3 {
                let u = match rng.next_u64() % 4 {
                    0 => 0.0,
                    1 => 1.0,
                    _ => rng.unit(),
                };
                p[axis] = b.min[axis] + (b.max[axis] - b.min[axis]) * u;
            }
            // Rounding of the lerp can step outside the box.
            p.clamp(b.min, b.max)
        })
        .collect()
}
