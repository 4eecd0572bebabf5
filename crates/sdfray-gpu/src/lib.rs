//! sdfray's tracers on the GPU, through wgpu (Vulkan, Metal, DX12; Mesa's
//! lavapipe in tests), and shaders to take into other engines.
//!
//! The pipeline is the CPU's with two steps replaced:
//!
//! 1. [`lower`]: the [`Tape`] becomes straight-line shader code (WGSL or
//!    GLSL), values in `f32` and gradients by dual numbers, written by the
//!    tape's own generic kernels ([`sdfray_tape::kernels::apply`]) run over
//!    symbolic number types: one definition per opcode for every backend.
//! 2. [`Gpu::trace_image`] / [`Gpu::trace_rays`]: one compute invocation per
//!    ray runs the per-ray state machine of `sdfray-trace` (`trace.wgsl`)
//!    and reads back what the CPU tracers report ([`RayResult`]: depth,
//!    iterations, evaluations, outcome) and the gradient at each hit.
//!
//! Shading stays on the CPU (`sdfray-render` shades from the depths and
//! gradients read back). [`shader`] writes a self-contained shader (field,
//! gradient, tracer, shading) for WGSL, GLSL and Shadertoy.
//!
//! ```no_run
//! use sdfray_gpu::Gpu;
//! use sdfray_shape::Shape;
//! use sdfray_tape::Tape;
//! use sdfray_trace::{Camera, Method, Settings};
//!
//! let gpu = Gpu::new()?;
//! println!("{}", gpu.adapter().name);
//! let tape = Tape::new(&Shape::sphere(1.0)?)?;
//! let frame = Camera::default().frame(128, 128)?;
//! let settings = Settings { method: Method::Sphere, ..Settings::default() };
//! let traced = gpu.trace_image(&tape, &frame, &settings, true)?;
//! assert_eq!(traced.rays.len(), 128 * 128);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The refiners run after every tracer (`refine.wgsl`), and
//! [`Gpu::trace_image_with_cone`] runs the per-tile cone pre-pass first
//! (`cone.wgsl`: one workgroup per tile).
//!
//! [`Gpu::prepare`] compiles a tracer once for many images
//! ([`PreparedTracer`]: animation frames, repeated measurements).
//!
//! What is not on the GPU yet (each refused with an error naming it, never
//! run wrongly): spatial pruning (the GPU
//! traces every ray with the full tape), grids, fields without a finite
//! global Lipschitz bound with the tracers other than `segment` and
//! `march-bisect` (their steps need one), and on a driver that caps shader
//! loops ([`Gpu::loop_cap`]) a trace one round of which could pass the cap
//! (longer traces are split into dispatches, [`rounds_per_dispatch`]).

mod device;
pub mod lower;
mod render;
pub mod shader;
mod tracer;

pub use device::{AdapterInfo, Gpu, GpuError, LLVMPIPE_LOOP_CAP};
pub use lower::{Lang, LowerError};
pub use render::check_render;
pub use tracer::{
    check_settings, loop_bound, round_bound, rounds_per_dispatch, tracer_shader, validate_wgsl,
    GpuTrace, PreparedTracer, SegmentBound, GPU_METHODS,
};

pub use sdfray_tape::Tape;
pub use sdfray_trace::RayResult;
