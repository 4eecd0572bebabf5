//! sdfray: signed distance fields and implicit surfaces, rendered by ray sampling.
//!
//! The pipeline is the crate list, re-exported here:
//!
//! | step | crate | module here |
//! |---|---|---|
//! | shapes (graph, exactness, Lipschitz bounds, boxes) | `sdfray-shape` | [`shape`] |
//! | tape (flat program compiled from a shape) | `sdfray-tape` | [`tape`] |
//! | evaluators (scalar, SIMD batch, gradient, interval) | `sdfray-eval` | [`eval`] |
//! | tracers (every sampling technique, on packets of rays) | `sdfray-trace` | [`trace`] |
//! | scene files (JSON / TOML) | `sdfray-scene` | [`scene`] |
//! | images and files | `sdfray-render` | [`render`] |
//!
//! ```
//! use sdfray::{Shape, Tape, Vec3};
//! use sdfray::trace::{trace_rays, Method, Outcome, Settings};
//!
//! let shape = Shape::sphere(1.0)?.smooth_union(&Shape::cube(Vec3::splat(0.8))?.translate(Vec3::X)?, 0.2)?;
//! let tape = Tape::new(&shape)?;
//! let hits = trace_rays(&tape, &[Vec3::new(0.0, 0.0, 4.0)], &[Vec3::NEG_Z], &Settings {
//!     method: Method::Segment,
//!     ..Settings::default()
//! })?;
//! assert_eq!(hits[0].outcome, Outcome::Hit);
//! assert!((hits[0].t - 3.0).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use glam::Vec3;
pub use sdfray_eval as eval;
pub use sdfray_render as render;
pub use sdfray_scene as scene;
pub use sdfray_shape as shape;
pub use sdfray_shape::{Aabb, Exactness, Shape};
pub use sdfray_tape as tape;
pub use sdfray_tape::Tape;
pub use sdfray_trace as trace;
