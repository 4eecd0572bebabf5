//! Bakes a mesh and prints what it took:
//! `cargo run --release -p sdfray-grid --example bake -- MESH [RESOLUTION] [STORAGE] [OUT.sdfgrid] [subdivide N]`.
use sdfray_grid::{bake_mesh, BakeOptions, Mesh, Storage};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: bake MESH [RESOLUTION] [STORAGE] [OUT] [SUBDIVISIONS]")?;
    let resolution: u32 = args.get(2).map_or(Ok(128), |s| s.parse())?;
    let storage = Storage::from_name(args.get(3).map_or("u8", String::as_str))?;
    let subdivisions: u32 = args.get(5).map_or(Ok(0), |s| s.parse())?;
    let (mut mesh, report) = if path == "torus" {
        let m = Mesh::torus(1.0, 0.35, 250, 150);
        let r = Mesh::new(m.positions().to_vec(), m.triangles().to_vec())?.1;
        (m, r)
    } else {
        Mesh::load(path)?
    };
    for _ in 0..subdivisions {
        mesh = mesh.subdivided();
    }
    println!("{report}; baking {} triangles", mesh.triangles().len());
    let options = BakeOptions {
        storage,
        ..BakeOptions::default()
    };
    let start = Instant::now();
    let (grid, bake) = bake_mesh(&mesh, resolution, &options, &|_| {})?;
    println!(
        "{}: {:.3} s ({} exact nodes, {} far boxes, {} winding numbers), {} bytes",
        grid.fine().describe(),
        start.elapsed().as_secs_f64(),
        bake.exact_nodes,
        bake.far_boxes,
        bake.winding_evals,
        grid.memory_bytes()
    );
    if let Some(out) = args.get(4).filter(|s| s.as_str() != "-") {
        grid.write(out)?;
    }
    Ok(())
}
