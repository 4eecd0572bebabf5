//! `sdfray bake`: a mesh to a distance grid, with a progress bar.

use crate::args::BakeArgs;
use crate::progress::Bar;
use anyhow::{bail, Context};
use sdfray_grid::{bake_mesh_file, BakeOptions, MipOptions, Storage};

pub fn run(args: &BakeArgs) -> anyhow::Result<()> {
    let extension = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if extension != "sdfgrid" && extension != "npy" {
        bail!(
            "{}: the grid file must end in .sdfgrid or .npy",
            args.output.display()
        );
    }
    if let Some(dir) = args.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!(
                "{}: the folder {} does not exist",
                args.output.display(),
                dir.display()
            );
        }
    }
    let options = BakeOptions {
        storage: Storage::from_name(&args.storage)?,
        band: args.band,
        mips: args.mips.then(MipOptions::default),
        ..BakeOptions::default()
    };
    let bar = Bar::new(1000, "baking");
    let progress = |f: f32| {
        let done = (f.clamp(0.0, 1.0) * 1000.0) as u64;
        bar.set_position(done);
    };
    let (grid, mesh_report, report) =
        bake_mesh_file(&args.mesh, args.resolution, &options, &progress)
            .with_context(|| format!("baking {}", args.mesh.display()))?;
    drop(bar);
    if extension == "npy" {
        grid.fine().write_npy(&args.output)?;
    } else {
        grid.write(&args.output)?;
    }
    let [nx, ny, nz] = report.dims;
    println!(
        "{}: {nx}x{ny}x{nz} {} grid ({} levels, {:.1} MB), voxel {:.4}, from {} triangles in {:.2} s",
        args.output.display(),
        args.storage,
        grid.level_count(),
        grid.memory_bytes() as f64 / 1e6,
        report.voxel,
        mesh_report.triangles,
        report.seconds
    );
    // What cleaning and orienting found, inconsistent winding included.
    println!("mesh: {mesh_report}");
    Ok(())
}
