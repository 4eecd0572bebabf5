//! Bake times: the bunny at 64³, 128³, 256³; ~60k- and 75k-triangle meshes at
//! 128³; the two eikonal solvers building the pyramid. Memory of each grid is
//! printed to stderr. Run: `cargo bench -p sdfray-grid --bench bake`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sdfray_grid::{bake_mesh, BakeOptions, Eikonal, GridMips, Mesh, MipOptions, Storage};
use std::hint::black_box;
use std::path::PathBuf;

fn bunny() -> Mesh {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/bunny.obj");
    Mesh::load(path).expect("the bunny loads").0
}

fn bake_bunny(c: &mut Criterion) {
    let mesh = bunny();
    let mut group = c.benchmark_group("bake_bunny_u8_mips");
    group.sample_size(10);
    for resolution in [64u32, 128, 256] {
        let (grid, report) =
            bake_mesh(&mesh, resolution, &BakeOptions::default(), &|_| {}).unwrap();
        eprintln!(
            "bunny {resolution}: {} — {} bytes with {} levels ({} exact nodes, {} winding numbers)",
            grid.fine().describe(),
            grid.memory_bytes(),
            grid.level_count(),
            report.exact_nodes,
            report.winding_evals
        );
        group.bench_with_input(
            BenchmarkId::from_parameter(resolution),
            &resolution,
            |b, &r| {
                b.iter(|| black_box(bake_mesh(&mesh, r, &BakeOptions::default(), &|_| {}).unwrap()))
            },
        );
    }
    group.finish();
}

fn bake_large(c: &mut Criterion) {
    let subdivided = bunny().subdivided().subdivided();
    let torus = Mesh::torus(1.0, 0.35, 250, 150);
    let mut group = c.benchmark_group("bake_large_128_u8_mips");
    group.sample_size(10);
    for (name, mesh) in [("bunny_x16_58784", &subdivided), ("torus_75000", &torus)] {
        eprintln!("{name}: {} triangles", mesh.triangles().len());
        group.bench_function(name, |b| {
            b.iter(|| black_box(bake_mesh(mesh, 128, &BakeOptions::default(), &|_| {}).unwrap()))
        });
    }
    group.finish();
}

fn storages(_: &mut Criterion) {
    let mesh = bunny();
    for storage in Storage::ALL {
        let options = BakeOptions {
            storage,
            ..BakeOptions::default()
        };
        let (grid, _) = bake_mesh(&mesh, 128, &options, &|_| {}).unwrap();
        eprintln!(
            "bunny 128 {storage}: fine level {} bytes, with {} levels {} bytes",
            grid.fine().memory_bytes(),
            grid.level_count(),
            grid.memory_bytes()
        );
    }
}

fn mip_solvers(c: &mut Criterion) {
    let options = BakeOptions {
        mips: None,
        ..BakeOptions::default()
    };
    let (grid, _) = bake_mesh(&bunny(), 128, &options, &|_| {}).unwrap();
    let fine = grid.into_fine();
    let mut group = c.benchmark_group("mips_bunny_128");
    group.sample_size(10);
    for solver in [Eikonal::ExactTransform, Eikonal::FastSweeping] {
        let m = MipOptions {
            levels: None,
            solver,
        };
        group.bench_function(solver.name(), |b| {
            b.iter(|| black_box(GridMips::build(fine.clone(), &m).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, storages, bake_bunny, bake_large, mip_solvers);
criterion_main!(benches);
