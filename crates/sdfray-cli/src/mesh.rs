//! `sdfray mesh`: a scene's shape to a triangle mesh file, with a progress bar.

use crate::args::MeshArgs;
use crate::job;
use crate::progress::Bar;
use anyhow::{bail, Context};
use glam::Vec3;
use sdfray_mesh::{default_region, mesh_shape_watched, MeshError, MeshFormat, MeshOptions};
use sdfray_shape::Aabb;

pub fn run(args: &MeshArgs) -> anyhow::Result<()> {
    // The output first: a bad path costs no work.
    job::check_output(&args.output, "mesh", &["stl", "obj", "ply", "glb", "3mf"])?;
    let mut format = MeshFormat::from_path(&args.output)?;
    if args.ascii {
        if format != MeshFormat::StlBinary {
            bail!(
                "{}: --ascii applies to .stl files only",
                args.output.display()
            );
        }
        format = MeshFormat::StlAscii;
    }
    let scene = job::load_scene(&args.scene, &args.allow_path)?;
    let region = match args.region {
        Some([x0, y0, z0, x1, y1, z1]) => Aabb::new(Vec3::new(x0, y0, z0), Vec3::new(x1, y1, z1)),
        None => match default_region(&scene.shape, args.resolution) {
            Ok(region) => region,
            Err(MeshError::Unbounded { bounds }) => bail!(
                "{}: the shape is unbounded (its bounds are {bounds}); give the box to mesh \
                 with --region X0,Y0,Z0,X1,Y1,Z1",
                scene.file
            ),
            Err(e) => return Err(e).with_context(|| scene.file.clone()),
        },
    };
    let options = MeshOptions {
        algorithm: args.algorithm.parse()?,
        refine_steps: args.refine,
        ..MeshOptions::default()
    };
    let bar = Bar::new(1000, "meshing");
    let progress = |f: f32| bar.set_position((f.clamp(0.0, 1.0) * 1000.0) as u64);
    let (mesh, report) = job::with_threads(args.threads, || {
        mesh_shape_watched(&scene.shape, &region, args.resolution, &options, &progress)
    })?
    .with_context(|| format!("meshing {}", scene.file))?;
    drop(bar);
    mesh.save_as(&args.output, format)?;
    let [nx, ny, nz] = report.dims;
    println!(
        "{}: {} vertices, {} triangles, watertight {}, {:.2} s ({}x{}x{} nodes, cell {:.4})",
        args.output.display(),
        mesh.vertices.len(),
        mesh.triangles.len(),
        if mesh.is_watertight() { "yes" } else { "no" },
        report.seconds,
        nx,
        ny,
        nz,
        report.cell
    );
    Ok(())
}
