//! Times `mesh_shape` on the shapes of `bench/mesh/run.py` (fogleman/sdf's
//! README example over [−1, 1]³ and the gyroid shell over [−1.2, 1.2]³),
//! and on Fidget's colonnade model over [−1, 1]³ (`bench/fidget/src/bin/mesh.rs`),
//! without Python, for profiling the mesher: the median and min–max wall
//! time of N runs after one warm-up, the median CPU time of the process
//! (all threads; on Linux, from `/proc/self/stat`, which a loaded machine
//! disturbs less than the wall time), and the mesh's size.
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

/// CPU seconds of this process so far (user and system, all threads), on
/// Linux; `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    // utime and stime are fields 14 and 15 of the line, 11 and 12 here;
    // clock ticks of 1/100 s on Linux.
    Some((ticks(11)? + ticks(12)?) / 100.0)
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
        let mut cpu = Vec::new();
        let mut last = None;
        for run in 0..=runs {
            let t = Instant::now();
            let c = cpu_seconds();
            let out =
                mesh_shape_watched(&shape, &region, resolution, &options, &|_| {}).expect("meshes");
            if run > 0 {
                times.push(t.elapsed().as_secs_f64());
                if let (Some(c0), Some(c1)) = (c, cpu_seconds()) {
                    cpu.push(c1 - c0);
                }
            }
            last = Some(out);
        }
        times.sort_by(f64::total_cmp);
        cpu.sort_by(f64::total_cmp);
        let cpu = cpu
            .get(cpu.len() / 2)
            .map_or("unknown".to_string(), |c| format!("{c:.3} s"));
        let (mesh, report) = last.expect("one run");
        println!(
            "{name} {algorithm} step {step} ({resolution}³ cells): median {:.3} s ({:.3}–{:.3}), CPU {cpu}; \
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
