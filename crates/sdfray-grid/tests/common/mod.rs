//! Shared fixtures of the integration tests: analytic distances, rays, meshes.
#![allow(dead_code)]

use glam::Vec3;
use std::path::PathBuf;

/// The exact distance to a sphere of radius `r` at the origin.
pub fn sphere(p: Vec3, r: f32) -> f32 {
    p.length() - r
}

/// The exact distance to the torus (ring in xz around y), f64 inside.
pub fn torus(p: Vec3, major: f32, minor: f32) -> f32 {
    let (x, y, z) = (f64::from(p.x), f64::from(p.y), f64::from(p.z));
    let q = (x * x + z * z).sqrt() - f64::from(major);
    ((q * q + y * y).sqrt() - f64::from(minor)) as f32
}

/// A small deterministic generator (xorshift).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f32(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn in_box(&mut self, min: Vec3, max: Vec3) -> Vec3 {
        min + (max - min) * Vec3::new(self.next_f32(), self.next_f32(), self.next_f32())
    }
}

/// Pinhole rays from `eye` looking at the origin, `n × n`, vertical FOV `fov` degrees.
pub fn camera_rays(eye: Vec3, n: usize, fov: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    let forward = (-eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half = (fov.to_radians() * 0.5).tan();
    let mut o = Vec::with_capacity(n * n);
    let mut d = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let x = ((i as f32 + 0.5) / n as f32 * 2.0 - 1.0) * half;
            let y = (1.0 - (j as f32 + 0.5) / n as f32 * 2.0) * half;
            o.push(eye);
            d.push((forward + right * x + up * y).normalize());
        }
    }
    (o, d)
}

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// An axis-aligned unit cube centred on the origin, outward-facing, as 12
/// triangles over 8 vertices; `skip_top` drops the two triangles of y = +0.5.
pub fn cube_triangles(skip_top: bool) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) - 0.5)
        .collect();
    let quads: [([u32; 4], bool); 6] = [
        ([0, 2, 3, 1], false),
        ([4, 5, 7, 6], false),
        ([0, 1, 5, 4], false),
        ([2, 6, 7, 3], true),
        ([0, 4, 6, 2], false),
        ([1, 3, 7, 5], false),
    ];
    let mut t = Vec::new();
    for (q, top) in quads {
        if skip_top && top {
            continue;
        }
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    (p, t)
}

/// The cube as OBJ text (1-based faces).
pub fn cube_obj(skip_top: bool) -> String {
    let (p, t) = cube_triangles(skip_top);
    let mut s = String::new();
    for v in p {
        s += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for f in t {
        s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    s
}
