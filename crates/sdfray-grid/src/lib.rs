//! Voxel distance grids for sdfray: dense grids of distances in f32, f16, u16
//! or u8, mip pyramids of conservative bounds built by eikonal propagation, a
//! grid tracer with exact ray–trilinear hits, and bakes from triangle meshes
//! and from any sdfray shape.
//!
//! | module | owns |
//! |---|---|
//! | [`storage`] | the number types and the toward-zero quantization (`|stored| ≤ |distance|`) |
//! | [`grid`] | one grid: trilinear sampling, the `(√3/2)·h` margin, per-cell slope bounds, [`GridField`](sdfray_shape::GridField) |
//! | [`eikonal`] | fast sweeping (Zhao 2005) with its excess bound, and the exact distance transform (Felzenszwalb–Huttenlocher) |
//! | [`mips`] | pyramids whose every level is a lower bound of the distance |
//! | [`cell_hit`] | the first root of the trilinear interpolant along a ray in a cell (Söderlund et al. 2022) |
//! | [`trace`] | [`trace_grid`]: coarse-to-fine sphere tracing and the exact hit |
//! | [`mesh`], [`bvh`] | OBJ/STL/PLY/OFF meshes, closest triangles, (fast) generalized winding numbers |
//! | [`bake`] | [`bake_mesh`] and [`bake_shape`] |
//! | [`io`] | `.sdfgrid` and `.npy` files, atomic writes |
//!
//! ```no_run
//! use sdfray_grid::{BakeOptions, GridMips, Mesh, bake_mesh, trace_grid};
//! use sdfray_trace::Settings;
//! use glam::Vec3;
//!
//! let (mesh, report) = Mesh::load("bunny.obj")?;
//! println!("{report}");
//! let (grid, _) = bake_mesh(&mesh, 128, &BakeOptions::default(), &|f| eprint!("\r{:3.0}%", f * 100.0))?;
//! grid.write("bunny.sdfgrid")?;
//! let grid = GridMips::read("bunny.sdfgrid")?;
//! let hits = trace_grid(&grid, &[Vec3::new(0.0, 0.1, 5.0)], &[Vec3::NEG_Z], &Settings::default())?;
//! println!("t = {}, {} reads per level", hits.rays[0].t, hits.level_evals.len());
//! # Ok::<(), sdfray_grid::GridError>(())
//! ```
//!
//! To use a grid in a shape graph, wrap it: `Shape::grid(Arc::new(grid))`; its
//! field is the fine level's trilinear interpolant (see [`grid`] for the bound
//! that `exactness() = Bound` refers to and for which queries subtract the margin).

pub mod bake;
pub mod bvh;
pub mod cell_hit;
pub mod eikonal;
mod error;
pub mod grid;
pub mod io;
pub mod memory;
pub mod mesh;
pub mod mips;
pub mod storage;
pub mod trace;

pub use bake::{
    bake_mesh, bake_mesh_file, bake_shape, bake_shape_watched, BakeOptions, BakeReport, BakeWatch,
    DEFAULT_MEMORY_LIMIT,
};
pub use bvh::{Bvh, WindingApprox};
pub use eikonal::{
    exact_distance_transform, fast_sweeping, fast_sweeping_excess, seed_distance, Eikonal,
    SeedDistance,
};
pub use error::{GridError, Result};
pub use grid::{check_grid_size, Grid};
pub use mesh::{Mesh, MeshReport};
pub use mips::{coarser_dims, GridMips, MipOptions};
pub use storage::{Quantizer, Storage};
pub use trace::{trace_grid, trace_grid_with, GridNormals, GridTrace, GridTraceOptions};
