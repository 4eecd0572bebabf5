//! Times `mesh_shape` on the shapes of `bench/mesh/run.py` (fogleman/sdf's
//! README example over [−1, 1]³ and the gyroid shell over [−1.2, 1.2]³),
//! and on Fidget's colonnade model over [−1, 1]³ (`bench/fidget/src/bin/mesh.rs`),
//! without Python, for profiling the mesher: the median and min–max wall
//! time of N runs after one warm-up, and the mesh's size.
//!
//! Usage: `cargo run --release -p sdfray-mesh --example mesh_time --
//! [dc|mc|mt] [STEP] [RUNS] [readme|gyroid|colonnade|both]` (default mc,
//! 0.01, 5, both: readme and gyroid); threads from `RAYON_NUM_THREADS`.

use glam::Vec3;
use sdfray_mesh::{mesh_shape_watched, MeshOptions};
use sdfray_shape::{Aabb, Shape};
use std::time::Instant;

const GYROID: &str = "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03";

fn readme() -> Shape {
    let f = Shape::sphere(1.0)
        .unwrap()
        .intersection(&Shape::cube(Vec3::splat(1.5)).unwrap(), 0.0)
        .unwrap();
    let c = Shape::infinite_cylinder(0.5).unwrap();
    let cx = c.orient(Vec3::X).unwrap();
    let cy = c.orient(Vec3::Y).unwrap();
    let cz = c.orient(Vec3::Z).unwrap();
    f.difference(&cx.union(&cy).union(&cz), 0.0).unwrap()
}

fn gyroid() -> Shape {
    sdfray_shape::expr::parse(GYROID)
        .unwrap()
        .intersection(&Shape::sphere(1.0).unwrap(), 0.0)
        .unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let algorithm = args.first().map_or("mc", String::as_str);
    let step: f32 = args.get(1).map_or(0.01, |s| s.parse().expect("a step"));
    let runs: usize = args.get(2).map_or(5, |s| s.parse().expect("a count"));
    let which = args.get(3).map_or("both", String::as_str);
    let options = MeshOptions {
        algorithm: algorithm.parse().expect("dc, mc or mt"),
        ..MeshOptions::default()
    };
    let colonnade = || {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/suite/colonnade.vm"
        );
        let text = std::fs::read_to_string(file).expect("reads colonnade.vm");
        sdfray_shape::vm::parse(&text, "colonnade.vm").expect("parses")
    };
    let cases: Vec<(&str, Shape, f32)> = match which {
        "both" => vec![("readme", readme(), 1.0), ("gyroid", gyroid(), 1.2)],
        "readme" => vec![("readme", readme(), 1.0)],
        "gyroid" => vec![("gyroid", gyroid(), 1.2)],
        "colonnade" => vec![("colonnade", colonnade(), 1.0)],
        _ => panic!("readme, gyroid, colonnade or both"),
    };
    for (name, shape, side) in cases {
        let region = Aabb::new(Vec3::splat(-side), Vec3::splat(side));
        let resolution = (2.0 * side / step).round() as u32;
        let mut times = Vec::new();
        let mut last = None;
        for run in 0..=runs {
            let t = Instant::now();
            let out =
                mesh_shape_watched(&shape, &region, resolution, &options, &|_| {}).expect("meshes");
            if run > 0 {
                times.push(t.elapsed().as_secs_f64());
            }
            last = Some(out);
        }
        times.sort_by(f64::total_cmp);
        let (mesh, report) = last.expect("one run");
        println!(
            "{name} {algorithm} step {step} ({resolution}³ cells): median {:.3} s ({:.3}–{:.3}); \
             {} vertices, {} triangles; bricks {} of which skipped {}; watertight {}",
            times[times.len() / 2],
            times[0],
            times[times.len() - 1],
            mesh.vertices.len(),
            mesh.triangles.len(),
            report.bricks,
            report.bricks_skipped,
            mesh.is_watertight()
        );
    }
}
