//! Traces a baked torus grid and prints time and reads per ray:
//! `cargo run --release -p sdfray-grid --example trace_grid -- [RESOLUTION] [REPEATS]`.
use glam::Vec3;
use sdfray_grid::{bake_shape, trace_grid_with, BakeOptions, GridTraceOptions};
use sdfray_shape::{Aabb, Shape};
use sdfray_trace::Settings;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let resolution: u32 = args.get(1).map_or(Ok(256), |s| s.parse())?;
    let repeats: usize = args.get(2).map_or(Ok(5), |s| s.parse())?;
    let shape = Shape::torus(0.5, 0.2)?;
    let region = Aabb::new(Vec3::new(-0.8, -0.3, -0.8), Vec3::new(0.8, 0.3, 0.8));
    let grid = bake_shape(&shape, &region, resolution, &BakeOptions::default())?;
    let n = 256;
    let eye = Vec3::new(0.0, 1.2, 2.0);
    let forward = (-eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half = (45f32.to_radians() * 0.5).tan();
    let mut o = Vec::new();
    let mut d = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let x = ((i as f32 + 0.5) / n as f32 * 2.0 - 1.0) * half;
            let y = (1.0 - (j as f32 + 0.5) / n as f32 * 2.0) * half;
            o.push(eye);
            d.push((forward + right * x + up * y).normalize());
        }
    }
    for use_mips in [true, false] {
        let options = GridTraceOptions {
            use_mips,
            normals: None,
        };
        let start = Instant::now();
        let mut evals = 0.0;
        for _ in 0..repeats {
            evals = trace_grid_with(&grid, &o, &d, &Settings::default(), &options)?.evals_per_ray();
        }
        let s = start.elapsed().as_secs_f64() / repeats as f64;
        println!(
            "mips={use_mips}: {:.1} ms per {} rays, {evals:.2} reads/ray, {:.0} ns/read",
            s * 1e3,
            o.len(),
            s * 1e9 / (evals * o.len() as f64)
        );
    }
    Ok(())
}
