//! Triangle meshes of sdfray shapes, and the files they go to.
//!
//! [`mesh_shape`] samples a shape's field on a grid of cubic cells over a
//! region and extracts its zero set by **dual contouring** (the default,
//! [`Algorithm::DualContouring`], see [`dual`]: one vertex per piece of
//! surface in a cell, placed by a QEF of the exact gradients at the cell's
//! crossed edges, so that a box's edges and corners stay sharp; closed,
//! oriented and manifold, edges and vertices) or by **marching tetrahedra**
//! ([`Algorithm::MarchingTetrahedra`], described here and in [`march`],
//! always watertight and manifold, smooth) or by **marching cubes**
//! ([`Algorithm::MarchingCubes`], see [`cubes`]: vertices on grid edges,
//! ambiguous faces settled by the asymptotic decider, always watertight and
//! manifold, smooth, about the triangles of dual contouring). For marching
//! tetrahedra, each cell is
//! split into the six tetrahedra of the Freudenthal triangulation (sharing
//! the cell's main diagonal, the same split in every cell), and each
//! tetrahedron whose corners disagree in sign holds one triangle or one quad.
//! Bricks of nodes whose sign an interval bound proves are never evaluated
//! point by point; the others run the SIMD batch evaluator over a tape
//! simplified for the brick. Vertices sit on grid edges, shared by the
//! cells around them, and are refined along their edge by regula falsi.
//!
//! Guarantees of marching tetrahedra, for any shape and region:
//!
//! - **watertight**: every edge is shared by exactly two triangles, which
//!   traverse it in opposite directions ([`TriMesh::is_watertight`]);
//!   where the region cuts the shape, the cut is closed by caps half a cell
//!   inside the region; a node where the field is exactly 0 counts as
//!   outside, so it cannot open a hole (it may make zero-area triangles);
//! - **oriented**: triangle normals `(b − a) × (c − a)` point towards
//!   positive field (out of the solid), so [`TriMesh::signed_volume`] is
//!   the enclosed volume;
//! - **accurate**: each vertex lies on a grid edge where the field changes
//!   sign, so within one cell diagonal of the surface whatever the field.
//!   For distance fields, linear interpolation alone (`refine_steps = 0`)
//!   puts them within a tenth of a cell (measured: 0.013 cell on a sphere,
//!   0.064 on a box, at 64 cells), and the default four steps of regula
//!   falsi within 10⁻⁴ cell (measured: 1.0·10⁻⁵ and 8.6·10⁻⁶), about the
//!   rounding of f32 coordinates.
//!
//! Features thinner than a cell can vanish or break into pieces; the
//! result stays watertight. Tetrahedra give about twice the triangles of
//! marching cubes at the same resolution (a sphere at 128 cells: 419 340;
//! dual contouring: 140 092). [`TriMesh::save`] writes binary STL, OBJ,
//! binary PLY, glTF binary (`.glb`) or 3MF by extension, and ASCII STL
//! through [`TriMesh::save_as`], atomically.
//!
//! ```
//! use sdfray_mesh::{default_region, mesh_shape, MeshOptions};
//! use sdfray_shape::Shape;
//!
//! let sphere = Shape::sphere(1.0)?;
//! let region = default_region(&sphere, 32)?;
//! let mesh = mesh_shape(&sphere, &region, 32, &MeshOptions::default())?;
//! assert!(mesh.is_watertight());
//! let volume = 4.0 / 3.0 * std::f64::consts::PI;
//! assert!((mesh.signed_volume() - volume).abs() < 0.05 * volume);
//! # let dir = tempfile::tempdir()?;
//! mesh.save(dir.path().join("sphere.stl"))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! | module | owns |
//! |---|---|
//! | [`march`] | the grid, brick evaluation, marching tetrahedra, welding, vertex refinement |
//! | [`dual`] | manifold dual contouring: a vertex per polygon of a cell, QEFs, quads |
//! | [`cubes`] | marching cubes: the derived case table, the face decider, polygons |
//! | `bricks` | the sparse node grid of dual contouring and marching cubes: values per brick the bound did not prove |
//! | [`trimesh`] | [`TriMesh`]: topology, Euler characteristic, volume, bounds |
//! | [`write`] | STL, OBJ, PLY, glTF binary and 3MF files, atomic writes |

mod bricks;
pub mod cubes;
pub mod dual;
mod edges;
pub mod error;
pub mod march;
pub mod trimesh;
pub mod write;

pub use error::{MeshError, Result};
pub use march::{
    default_region, mesh_shape, mesh_shape_watched, Algorithm, MeshOptions, MeshReport,
    DEFAULT_MEMORY_LIMIT,
};
pub use trimesh::{Fans, Topology, TriMesh};
pub use write::MeshFormat;
