//! The compute pass of the tracers: settings checked, the shader put
//! together (constants, lowered field, `trace.wgsl`), rays made and clipped
//! on the host exactly as the CPU tracers make them, traced in chunks that
//! fit the device's buffers, and the results read back.

use crate::device::{Gpu, GpuError};
use crate::lower::{self, Lang};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use sdfray_tape::Tape;
use sdfray_trace::{CameraFrame, Method, Outcome, RayResult, Refiner, Settings};
use std::num::NonZeroU32;
use std::sync::Mutex;
use std::time::Instant;

/// The tracers the GPU runs: all of them.
pub const GPU_METHODS: [Method; 7] = [
    Method::Sphere,
    Method::SpherePlanar,
    Method::Relaxed,
    Method::Accelerated,
    Method::AutoRelaxed,
    Method::Segment,
    Method::MarchBisect,
];

/// The method's number in `trace.wgsl`.
pub(crate) fn method_code(m: Method) -> Option<u32> {
    match m {
        Method::Sphere => Some(0),
        Method::SpherePlanar => Some(1),
        Method::Relaxed => Some(2),
        Method::Accelerated => Some(3),
        Method::AutoRelaxed => Some(4),
        Method::Segment => Some(5),
        Method::MarchBisect => Some(6),
    }
}

/// The refiner's number in `refine.wgsl` (0: none).
pub(crate) fn refine_code(r: Option<Refiner>) -> u32 {
    match r {
        None => 0,
        Some(Refiner::Bisection) => 1,
        Some(Refiner::Illinois) => 2,
        Some(Refiner::Itp) => 3,
        Some(Refiner::Newton) => 4,
        Some(Refiner::FixedPoint) => 5,
    }
}

/// Checks that the GPU tracers implement `settings` for `tape`, naming the
/// first thing they do not.
pub fn check_settings(tape: &Tape, settings: &Settings) -> Result<(), GpuError> {
    settings.validate()?;
    lower::check(tape)?;
    if method_code(settings.method).is_none() {
        return Err(GpuError::Unsupported(format!(
            "the GPU does not run the `{}` tracer yet (it runs {}): use --device cpu",
            settings.method.name(),
            GPU_METHODS.map(Method::name).join(", ")
        )));
    }
    if !matches!(settings.method, Method::Segment | Method::MarchBisect)
        && sdfray_trace::usable_bound(tape.lipschitz()).is_none()
    {
        return Err(GpuError::Unsupported(format!(
            "the field has no finite global Lipschitz bound: on the GPU only the `segment` \
             tracer (local interval bounds) and `march-bisect` trace it, not `{}`: use \
             --method segment or --device cpu",
            settings.method.name()
        )));
    }
    Ok(())
}

/// A traced image or set of rays.
#[derive(Debug, Clone)]
pub struct GpuTrace {
    /// One result per ray, in ray order, as the CPU tracers report them.
    pub rays: Vec<RayResult>,
    /// The field's exact gradient (dual numbers, on the GPU) at each hit,
    /// zero elsewhere, when asked for.
    pub gradients: Option<Vec<Vec3>>,
    /// Wall time of shader compilation and pipeline creation, ms (of the
    /// [`PreparedTracer`], which compiles once for all its traces).
    pub compile_ms: f64,
    /// Wall time of the trace: rays made and clipped on the host, uploaded,
    /// traced and read back, ms.
    pub trace_ms: f64,
    /// The GPU's own time between the start and the end of the tracing
    /// dispatches (timestamp queries), the cone pre-pass's included, ms;
    /// `None` where the adapter has no timestamps.
    pub dispatch_ms: Option<f64>,
    /// Tracing dispatches run, over all chunks of rays (one a chunk where
    /// every ray is traced to its end at once).
    pub dispatches: u32,
    /// Rounds (samples; rounds of up to 8 samples for `march-bisect`) a
    /// ray ran at most per dispatch, where the trace was split into several
    /// dispatches to stay under the driver's loop cap ([`Gpu::loop_cap`]);
    /// `None` where each ray ran to its end in one dispatch.
    pub rounds_per_dispatch: Option<u32>,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    count: u32,
    row_stride: u32,
    method: u32,
    max_steps: u32,
    flags: u32,
    eps: f32,
    eps_rel: f32,
    lipschitz: f32,
    inv_lipschitz: f32,
    omega: f32,
    beta_accelerated: f32,
    beta_auto: f32,
    kappa: f32,
    min_step: f32,
    global_lipschitz: f32,
    march_step: f32,
    rounds: u32,
    canary: u32,
    refine: u32,
    pad: u32,
}

/// `ConeParams` of `cone.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ConeParams {
    origin: [f32; 4],
    width: u32,
    height: u32,
    tile: u32,
    tiles_x: u32,
    first: u32,
    count: u32,
    first_tile: u32,
    groups_x: u32,
    max_steps: u32,
    t_min: f32,
    t_max: f32,
    inv_lipschitz: f32,
}

/// `TileCone` of `cone.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuCone {
    axis_sin: [f32; 4],
    cos_marched: [f32; 4],
}

/// The cone pre-pass's pipeline and bindings for one trace.
struct ConePass {
    pipeline: wgpu::ComputePipeline,
    params: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    _cones: wgpu::Buffer,
}

/// A trace's cone pre-pass: the image and its tiles' cones.
struct Cone {
    params: ConeParams,
    cones: Vec<GpuCone>,
}

/// A bound of the loop iterations of a workgroup of the cone pre-pass:
/// the march of its tile's cone (`max_steps` samples, each walking the
/// blob sets) and its share of the tile's pixels.
fn cone_loop_bound(tape: &Tape, settings: &Settings, tile: u32) -> u64 {
    u64::from(settings.max_steps) * (3 + blob_walk(tape))
        + u64::from(tile * tile).div_ceil(u64::from(WORKGROUP))
        + 2
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct RayIn {
    origin_t0: [f32; 4],
    dir_t1: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct RayOut {
    t: f32,
    iterations: u32,
    evals: u32,
    refine_evals: u32,
    outcome: u32,
    certified: u32,
    bound_evals: u32,
    pad: u32,
    gradient: [f32; 4],
}

/// Words of a ray's kept state between dispatches (`STATE_WORDS` vec4 of
/// `u32` in `trace_main.wgsl`).
const STATE_BYTES: usize = 8 * 16;
/// The samples of one round of `march-bisect` at most (`MARCH_AHEAD` in
/// `march_bisect.wgsl`).
const MARCH_AHEAD: u64 = 8;
/// Syncs with the host (reading back how many rays have ended) per chunk
/// of a trace split into dispatches, at most: the dispatches between two
/// go in one compute pass.
const SYNCS: u64 = 16;

const WORKGROUP: u32 = 64;
/// Rays per dispatch at most: a few hundred milliseconds of work on a
/// current GPU, so no dispatch nears a driver's watchdog.
const MAX_CHUNK: usize = 1 << 20;

/// The constants `trace.wgsl` takes from the CPU's tracers (WGSL), each
/// defined once in `sdfray_trace`.
pub(crate) fn constants() -> String {
    let l = |v: f32| lower::float_literal(Lang::Wgsl, v);
    format!(
        "const FLT_EPSILON: f32 = {};\nconst FLT_MIN_POSITIVE: f32 = {};\n\
         const BETA_UP: f32 = {};\nconst BETA_TOP: f32 = {};\n\
         const BETA_DOWN: f32 = {};\nconst ACCELERATED_MAX_FACTOR: f32 = {};\n\n",
        l(f32::EPSILON),
        l(f32::MIN_POSITIVE),
        l(sdfray_trace::BETA_UP),
        l(sdfray_trace::BETA_TOP),
        l(sdfray_trace::BETA_DOWN),
        l(sdfray_trace::ACCELERATED_MAX_FACTOR),
    )
}

/// The whole tracing shader for `tape` and `method` (WGSL): constants,
/// [`lower::prelude`], the blob sets' code where the tape has any, the
/// lowered field, the tracer ([`tracer_code`]) and `trace_main.wgsl`.
pub fn tracer_shader(tape: &Tape, method: Method) -> Result<String, GpuError> {
    let mut src = constants();
    src.push_str(lower::prelude(Lang::Wgsl));
    if lower::has_blobs(tape) {
        src.push_str(lower::blobs_prelude());
    }
    src.push_str(&lower::field_functions(tape, Lang::Wgsl)?);
    src.push_str(&tracer_code(tape, method)?);
    src.push_str(include_str!("trace_main.wgsl"));
    src.push_str(include_str!("cone.wgsl"));
    Ok(src)
}

/// `trace.wgsl` and, for `method`, what its `trace_any(origin, dir, t0, t1)`
/// needs after the lowered field: for `segment` the interval arithmetic, the
/// lowered segment bound and `segment.wgsl`, for `march-bisect`
/// `march_bisect.wgsl` (and the segment bound where the shape has no finite
/// global bound). The compute pass and exported shaders both use it.
pub(crate) fn tracer_code(tape: &Tape, method: Method) -> Result<String, GpuError> {
    let mut src = String::new();
    src.push_str(include_str!("trace.wgsl"));
    src.push_str(include_str!("refine.wgsl"));
    let intervals = |src: &mut String| {
        src.push_str(lower::interval_prelude());
        if lower::has_blobs(tape) {
            src.push_str(lower::blobs_interval_prelude());
        }
    };
    if method == Method::Segment {
        intervals(&mut src);
        src.push_str(&lower::segment_function(tape)?);
        src.push_str(include_str!("segment.wgsl"));
    } else if method == Method::MarchBisect {
        if sdfray_trace::usable_bound(tape.lipschitz()).is_some() {
            src.push_str("fn march_continuous(a: f32, b: f32) -> bool {\n    return true;\n}\n");
        } else {
            intervals(&mut src);
            src.push_str(&lower::segment_function(tape)?);
            src.push_str(
                "// A finite local bound over the bracket proves the field continuous there.\n\
                 fn march_continuous(a: f32, b: f32) -> bool {\n    \
                 ray.bound_evals += 1u;\n    \
                 let r = sdf_segment(ray.origin + ray.dir * a, ray.origin + ray.dir * b);\n    \
                 return !r.d.nan && iv_finite(iv_mag(r.d));\n}\n",
            );
        }
        src.push_str(include_str!("march_bisect.wgsl"));
    } else {
        src.push_str(
            "fn trace_round() -> bool {\n    if (sphere_round()) {\n        settle();\n        \
             return true;\n    }\n    return false;\n}\n\n\
             // The sphere family's shapes have a global bound: a crossing is a root.\n\
             fn land_refined(t: f32, a: f32, b: f32) {\n    hit(t);\n}\n",
        );
    }
    Ok(src)
}

/// Loop iterations of one walk of every blob set of the tape by a point
/// (`sdf_blobs`: each iteration enters or passes a node or adds a
/// skeleton's term).
fn blob_walk(tape: &Tape) -> u64 {
    tape.instrs()
        .iter()
        .filter(|i| i.op == sdfray_tape::Op::Blobs)
        .map(|i| {
            let set = &tape.tables().blobs[i.imm as usize];
            (set.nodes.len() + set.skeletons.len()) as u64
        })
        .sum()
}

/// A bound of the loop iterations of one round of the tracer (one sample;
/// up to [`MARCH_AHEAD`] for `march-bisect`), for the invocation group of
/// rays that run it together: three iterations of the tracer's own loops
/// a sample, and a walk of every blob set per field sample and two (their
/// interval walks) per call of the segment bound, counting every place of
/// the round that may call it (the rays of a group may take different
/// paths): for `segment`, the step's bound and the bound of a bracket's
/// near half at the two places a bracket is refined, and with no finite
/// global bound, the continuity checks at both and a retry of the step's
/// bound; for `march-bisect` without one, its continuity check. Without a
/// refiner: [`loop_bound`] and [`rounds_per_dispatch`] add the chosen
/// refiner's loops to each round.
#[must_use]
pub fn round_bound(tape: &Tape, method: Method) -> u64 {
    let walk = blob_walk(tape);
    let global = sdfray_trace::usable_bound(tape.lipschitz()).is_some();
    match method {
        Method::Segment => {
            let bounds = if global { 3 } else { 6 };
            3 + walk + bounds * 2 * walk
        }
        Method::MarchBisect => {
            let checks = if global { 0 } else { 2 * walk };
            MARCH_AHEAD * (3 + walk) + checks
        }
        _ => 3 + walk,
    }
}

/// Loop iterations the refiner (`refine.wgsl`) may add to one round, for
/// the group of rays that run it together: the refinement ends a ray, but
/// the rays of a group may end in different rounds, so every round counts
/// it. A hit's refinement takes up to 2 + 8 probing samples and a
/// bracket's 64 (Newton's each a gradient: the blob sets walked twice),
/// fixed-point refinement 3; a crossing refined without a global bound is
/// proven continuous by a segment bound (two walks).
fn refine_bound(tape: &Tape, settings: &Settings) -> u64 {
    let walk = blob_walk(tape);
    let sample = 3 + walk;
    let Some(refiner) = settings.refine else {
        return 0;
    };
    let bracket = match refiner {
        Refiner::FixedPoint => return 3 * sample,
        Refiner::Newton => 64 * (3 + 2 * walk),
        _ => 64 * sample,
    };
    let global = sdfray_trace::usable_bound(tape.lipschitz()).is_some();
    let land = if !global && matches!(settings.method, Method::Segment | Method::MarchBisect) {
        2 * walk
    } else {
        0
    };
    10 * sample + bracket + land
}

/// [`round_bound`] with the refiner of `settings`.
fn settings_round_bound(tape: &Tape, settings: &Settings) -> u64 {
    round_bound(tape, settings.method) + refine_bound(tape, settings)
}

/// Rounds a ray runs at most: the tracers end a ray once it has taken
/// `max_steps + 256` samples (plus a round of look-ahead samples for
/// `march-bisect`), and a round takes at least one.
fn max_rounds(settings: &Settings) -> u64 {
    u64::from(settings.max_steps) + 256 + MARCH_AHEAD + 1
}

/// The loop iterations after a ray's last round: the gradient at a hit
/// (a walk of the blob sets, counted twice) and the check of the loop cap.
fn end_bound(tape: &Tape) -> u64 {
    2 * blob_walk(tape) + 2
}

/// A bound of the loop iterations a ray of a trace runs when it is traced
/// to its end in one dispatch (what a driver with a loop cap,
/// [`Gpu::loop_cap`], must allow for that): [`round_bound`] for each of
/// the rounds a ray may take (with the refiner's loops), and the gradient
/// at a hit.
#[must_use]
pub fn loop_bound(tape: &Tape, settings: &Settings) -> u64 {
    max_rounds(settings) * settings_round_bound(tape, settings) + end_bound(tape)
}

/// How a trace is split under a loop cap of `cap` iterations: `None`
/// where a ray fits in one dispatch ([`loop_bound`]), else the rounds a
/// ray may run per dispatch so that one dispatch stays under the cap; a
/// [`GpuError::Limits`] where not even one round does.
pub fn rounds_per_dispatch(
    tape: &Tape,
    settings: &Settings,
    cap: u64,
) -> Result<Option<u32>, GpuError> {
    split(tape, settings, cap, "this driver")
}

fn split(
    tape: &Tape,
    settings: &Settings,
    cap: u64,
    driver: &str,
) -> Result<Option<u32>, GpuError> {
    if loop_bound(tape, settings) <= cap {
        return Ok(None);
    }
    let round = settings_round_bound(tape, settings);
    let k = cap.saturating_sub(end_bound(tape)) / round;
    if k == 0 {
        return Err(GpuError::Limits(format!(
            "{driver} ends shader loops after {cap} iterations, and one round of `{}` on \
             this model may need up to {} (every sample walking its blob sets), so its trace \
             cannot be split into dispatches under the cap: use another tracer or --device cpu",
            settings.method.name(),
            round + end_bound(tape),
        )));
    }
    Ok(Some(u32::try_from(k).unwrap_or(u32::MAX)))
}

/// Parses and validates WGSL with naga, as the device will.
pub fn validate_wgsl(src: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(src).map_err(|e| e.emit_to_string(src))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(src))?;
    Ok(module)
}

/// A tracer compiled for one tape and one method ([`Gpu::prepare`]): it
/// traces any number of images or ray sets without compiling again (the
/// frames of an animation, repeated measurements), reusing its buffers.
pub struct PreparedTracer<'g> {
    gpu: &'g Gpu,
    tape: Tape,
    method: Method,
    pipeline: wgpu::ComputePipeline,
    /// The shader, and the cone pre-pass's pipeline once a trace asked
    /// for it (`cone.wgsl`; compiled then, from the same shader).
    module: wgpu::ShaderModule,
    cone_pipeline: Mutex<Option<wgpu::ComputePipeline>>,
    compile_ms: f64,
    buffers: Mutex<Option<Buffers>>,
    /// The tape's blob sets (`blobs.wgsl`), where it has any.
    blobs: Option<(wgpu::Buffer, wgpu::Buffer)>,
    /// Rounds per dispatch asked for ([`PreparedTracer::with_rounds_per_dispatch`]).
    rounds: Option<NonZeroU32>,
}

impl std::fmt::Debug for PreparedTracer<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedTracer")
            .field("method", &self.method)
            .field("compile_ms", &self.compile_ms)
            .finish()
    }
}

/// The buffers of one chunk size, bound to the pipeline.
struct Buffers {
    chunk: usize,
    /// Whether `states` holds a state for each ray of a chunk (else it is
    /// a placeholder of one).
    kept: bool,
    /// Whether `starts` holds a start for each ray (the cone pre-pass),
    /// else it is a placeholder.
    cone: bool,
    params: wgpu::Buffer,
    states: wgpu::Buffer,
    starts: wgpu::Buffer,
    /// `finished` and `capped` (`trace_main.wgsl`), and their readback.
    counters: wgpu::Buffer,
    counters_read: wgpu::Buffer,
    input: wgpu::Buffer,
    output: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Query set, resolve buffer and its readback, where timestamps exist.
    timestamps: Option<(wgpu::QuerySet, wgpu::Buffer, wgpu::Buffer)>,
}

impl Gpu {
    /// [`check_settings`], and on a driver with a loop cap
    /// ([`Gpu::loop_cap`]) that the trace can be split into dispatches that
    /// stay under it ([`rounds_per_dispatch`]): a [`GpuError::Limits`]
    /// naming the driver and the cap where not even one round fits.
    pub fn check_trace(&self, tape: &Tape, settings: &Settings) -> Result<(), GpuError> {
        check_settings(tape, settings)?;
        self.check_loops(tape, settings).map(|_| ())
    }

    /// The rounds per dispatch of a trace on this driver: `None` for one
    /// dispatch a chunk of rays.
    fn check_loops(&self, tape: &Tape, settings: &Settings) -> Result<Option<u32>, GpuError> {
        match self.loop_cap() {
            None => Ok(None),
            Some(cap) => split(
                tape,
                settings,
                cap,
                &format!("this driver ({})", self.adapter().name),
            ),
        }
    }

    /// Compiles the tracer `method` for `tape`: the shader is put together,
    /// validated and compiled once; [`PreparedTracer::trace_image`] then
    /// traces with it. Refuses what [`check_settings`] refuses for the
    /// method and the tape.
    pub fn prepare(&self, tape: &Tape, method: Method) -> Result<PreparedTracer<'_>, GpuError> {
        check_settings(
            tape,
            &Settings {
                method,
                ..Settings::default()
            },
        )?;
        let compile_start = Instant::now();
        let src = tracer_shader(tape, method)?;
        validate_wgsl(&src).map_err(|e| {
            GpuError::Device(format!("the generated shader does not validate:\n{e}"))
        })?;
        let (module, pipeline) = self.scoped("compiling the tracer", || {
            let module = self
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("sdfray tracer"),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                });
            let pipeline = self
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("sdfray tracer"),
                    layout: None,
                    module: &module,
                    entry_point: Some("trace_main"),
                    compilation_options: Default::default(),
                    cache: None,
                });
            (module, pipeline)
        })?;
        let blobs = if lower::has_blobs(tape) {
            let data = lower::blob_buffers(tape);
            Some(self.scoped("uploading the blob sets", || self.blob_buffers(&data))?)
        } else {
            None
        };
        Ok(PreparedTracer {
            gpu: self,
            tape: tape.clone(),
            method,
            pipeline,
            module,
            cone_pipeline: Mutex::new(None),
            compile_ms: compile_start.elapsed().as_secs_f64() * 1e3,
            buffers: Mutex::new(None),
            blobs,
            rounds: None,
        })
    }

    /// Traces a camera image (row-major results, pixel (0, 0) top-left),
    /// with the same rays, ranges and settings as `sdfray_trace::trace_image`
    /// without pruning and without the cone pre-pass; with `gradients`, also
    /// the gradient at each hit. Compiles the tracer first
    /// ([`Gpu::prepare`]); to trace many images, prepare once.
    pub fn trace_image(
        &self,
        tape: &Tape,
        frame: &CameraFrame,
        settings: &Settings,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        self.trace_image_with_cone(tape, frame, settings, None, gradients)
    }

    /// [`Gpu::trace_image`] with the per-tile cone pre-pass where
    /// `cone_tile` is given (tiles of that many pixels a side, one
    /// workgroup each: `cone.wgsl`), as `sdfray_trace::trace_image` with
    /// a cone tile: the same start for each ray, and each tile's
    /// evaluations shared out over its pixels.
    pub fn trace_image_with_cone(
        &self,
        tape: &Tape,
        frame: &CameraFrame,
        settings: &Settings,
        cone_tile: Option<u32>,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        check_settings(tape, settings)?;
        if let Some(tile) = cone_tile {
            let s = sdfray_trace::image_settings(settings, frame)?;
            sdfray_trace::tile_cones(frame, &s, tile)?;
            self.check_cone(tape, &s, tile)?;
        }
        self.prepare(tape, settings.method)?
            .trace_image_with_cone(frame, settings, cone_tile, gradients)
    }

    /// On a driver with a loop cap ([`Gpu::loop_cap`]), that a workgroup
    /// of the cone pre-pass with tiles of `tile` pixels stays under it: a
    /// [`GpuError::Limits`] naming the driver and the cap where it may not.
    pub fn check_cone(&self, tape: &Tape, settings: &Settings, tile: u32) -> Result<(), GpuError> {
        let Some(cap) = self.loop_cap() else {
            return Ok(());
        };
        let bound = cone_loop_bound(tape, settings, tile);
        if bound > cap {
            return Err(GpuError::Limits(format!(
                "this driver ({}) ends shader loops after {cap} iterations, and the cone \
                 pre-pass of one tile on this model may need up to {bound} (a march of up to \
                 {} steps): lower max_steps, render without the cone pre-pass or use \
                 --device cpu",
                self.adapter().name,
                settings.max_steps
            )));
        }
        Ok(())
    }

    /// Traces arbitrary rays (unit directions), as `sdfray_trace::trace_rays`.
    pub fn trace_rays(
        &self,
        tape: &Tape,
        origins: &[Vec3],
        dirs: &[Vec3],
        settings: &Settings,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        settings.validate()?;
        sdfray_trace::validate_rays(origins, dirs)?;
        check_settings(tape, settings)?;
        self.prepare(tape, settings.method)?
            .trace_rays(origins, dirs, settings, gradients)
    }
}

impl PreparedTracer<'_> {
    /// The bind-group entries of the blob set's buffers (bindings 3 and 4),
    /// none where the tape has no blob set.
    fn blob_entries(&self) -> impl Iterator<Item = wgpu::BindGroupEntry<'_>> + '_ {
        self.blobs.iter().flat_map(|(f, u)| {
            [
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: f.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: u.as_entire_binding(),
                },
            ]
        })
    }

    /// The tracer compiled.
    #[must_use]
    pub fn method(&self) -> Method {
        self.method
    }

    /// Wall time of shader compilation and pipeline creation, ms.
    #[must_use]
    pub fn compile_ms(&self) -> f64 {
        self.compile_ms
    }

    /// Splits every trace into dispatches of at most `rounds` rounds a ray
    /// (samples; rounds of up to 8 samples for `march-bisect`), the rays'
    /// state kept on the GPU between them, as a trace is split on a driver
    /// with a loop cap ([`Gpu::loop_cap`]); there, where a group of rays
    /// meets the cap all the same, the trace runs again with half as many
    /// rounds a dispatch, down to one. `None` (the default): one dispatch
    /// where [`loop_bound`] fits the driver's cap, else as many rounds as
    /// [`rounds_per_dispatch`] allows. The results are those of one
    /// dispatch, bit for bit.
    #[must_use]
    pub fn with_rounds_per_dispatch(mut self, rounds: Option<NonZeroU32>) -> Self {
        self.rounds = rounds;
        self
    }

    /// [`Gpu::trace_image`] with the compiled tracer; `settings.method`
    /// must be the one it was compiled for.
    pub fn trace_image(
        &self,
        frame: &CameraFrame,
        settings: &Settings,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        self.trace_image_with_cone(frame, settings, None, gradients)
    }

    /// [`Gpu::trace_image_with_cone`] with the compiled tracer.
    pub fn trace_image_with_cone(
        &self,
        frame: &CameraFrame,
        settings: &Settings,
        cone_tile: Option<u32>,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        let s = sdfray_trace::image_settings(settings, frame)?;
        let width = frame.width as usize;
        let n = width * frame.height as usize;
        let cone = match cone_tile {
            None => None,
            Some(tile) => {
                let cones = sdfray_trace::tile_cones(frame, &s, tile)?;
                self.gpu.check_cone(&self.tape, &s, tile)?;
                let (lipschitz, _) = s.effective_lipschitz(&self.tape);
                let p = frame.position;
                Some(Cone {
                    params: ConeParams {
                        origin: [p.x, p.y, p.z, 0.0],
                        width: frame.width,
                        height: frame.height,
                        tile,
                        tiles_x: frame.width.div_ceil(tile),
                        first: 0,
                        count: 0,
                        first_tile: 0,
                        groups_x: 0,
                        max_steps: s.max_steps,
                        t_min: s.t_min,
                        t_max: s.t_max,
                        inv_lipschitz: 1.0 / lipschitz,
                    },
                    cones: cones
                        .iter()
                        .map(|c| GpuCone {
                            axis_sin: [c.axis.x, c.axis.y, c.axis.z, c.sin_theta],
                            cos_marched: [c.cos_theta, f32::from(u8::from(c.marched)), 0.0, 0.0],
                        })
                        .collect(),
                })
            }
        };
        self.run(
            &s,
            n,
            |i| frame.pixel_ray((i % width) as u32, (i / width) as u32),
            gradients,
            cone.as_ref(),
        )
    }

    /// [`Gpu::trace_rays`] with the compiled tracer.
    pub fn trace_rays(
        &self,
        origins: &[Vec3],
        dirs: &[Vec3],
        settings: &Settings,
        gradients: bool,
    ) -> Result<GpuTrace, GpuError> {
        settings.validate()?;
        sdfray_trace::validate_rays(origins, dirs)?;
        self.run(
            settings,
            origins.len(),
            |i| (origins[i], dirs[i]),
            gradients,
            None,
        )
    }

    /// The buffers for `chunk` rays: those kept from the last trace when
    /// they have that size, else new ones.
    fn buffers(
        &self,
        chunk: usize,
        kept: bool,
        cone: bool,
    ) -> Result<std::sync::MutexGuard<'_, Option<Buffers>>, GpuError> {
        let gpu = self.gpu;
        let mut held = self
            .buffers
            .lock()
            .map_err(|_| GpuError::Device("the tracer's buffers were poisoned".into()))?;
        if held
            .as_ref()
            .is_some_and(|b| b.chunk == chunk && b.kept == kept && b.cone == cone)
        {
            return Ok(held);
        }
        *held = None;
        let made = gpu.scoped("allocating buffers", || {
            let usage_in = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
            let size_in = (chunk * std::mem::size_of::<RayIn>()) as u64;
            let size_out = (chunk * std::mem::size_of::<RayOut>()) as u64;
            let mk = |label, size, usage| gpu.buffer(label, size, usage);
            let params = mk(
                "params",
                std::mem::size_of::<Params>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let input = mk("rays in", size_in, usage_in);
            let output = mk(
                "rays out",
                size_out,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            let readback = mk(
                "readback",
                size_out,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            let states = mk(
                "ray states",
                if kept {
                    (chunk * STATE_BYTES) as u64
                } else {
                    16
                },
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let starts = mk(
                "ray starts",
                if cone { (chunk * 8) as u64 } else { 16 },
                wgpu::BufferUsages::STORAGE,
            );
            let counters = mk(
                "counters",
                8,
                wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
            );
            let counters_read = mk(
                "counters readback",
                8,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: input.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: output.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: states.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: counters.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: starts.as_entire_binding(),
                },
            ];
            entries.extend(self.blob_entries());
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sdfray tracer"),
                layout: &self.pipeline.get_bind_group_layout(0),
                entries: &entries,
            });
            let timestamps = gpu.timestamps.then(|| {
                let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("sdfray trace time"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                });
                let resolve = mk(
                    "trace time",
                    16,
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                );
                let read = mk(
                    "trace time readback",
                    16,
                    wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                );
                (set, resolve, read)
            });
            Buffers {
                chunk,
                kept,
                cone,
                params,
                states,
                starts,
                counters,
                counters_read,
                input,
                output,
                readback,
                bind_group,
                timestamps,
            }
        })?;
        *held = Some(made);
        Ok(held)
    }

    /// The cone pre-pass's pipeline (compiled from the tracer's shader on
    /// first use), its uniform, its tiles' cones and its bind group.
    fn cone_resources(&self, c: &Cone, buffers: &Buffers) -> Result<ConePass, GpuError> {
        let gpu = self.gpu;
        let pipeline = {
            let mut held = self
                .cone_pipeline
                .lock()
                .map_err(|_| GpuError::Device("the cone pipeline was poisoned".into()))?;
            match held.as_ref() {
                Some(p) => p.clone(),
                None => {
                    let p = gpu.scoped("compiling the cone pre-pass", || {
                        gpu.device
                            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                                label: Some("sdfray cone pre-pass"),
                                layout: None,
                                module: &self.module,
                                entry_point: Some("cone_main"),
                                compilation_options: Default::default(),
                                cache: None,
                            })
                    })?;
                    *held = Some(p.clone());
                    p
                }
            }
        };
        gpu.scoped("uploading the cones", || {
            let params = gpu.buffer(
                "cone params",
                std::mem::size_of::<ConeParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let bytes: &[u8] = bytemuck::cast_slice(&c.cones);
            let cones = gpu.buffer(
                "cones",
                (bytes.len() as u64).max(std::mem::size_of::<GpuCone>() as u64),
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            gpu.queue.write_buffer(&cones, 0, bytes);
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: buffers.input.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: cones.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: buffers.starts.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 9,
                    resource: params.as_entire_binding(),
                },
            ];
            entries.extend(self.blob_entries());
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sdfray cone pre-pass"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            });
            ConePass {
                pipeline,
                params,
                bind_group,
                _cones: cones,
            }
        })
    }

    /// The cone pre-pass for the rays `first .. first + count` of the image
    /// (already uploaded): one workgroup per tile that holds any of them;
    /// its GPU time is added to `dispatch_ms` where there are timestamps.
    fn cone_pass(
        &self,
        c: &Cone,
        pass: &ConePass,
        (first, count): (usize, usize),
        buffers: &Buffers,
        dispatch_ms: Option<&mut f64>,
    ) -> Result<(), GpuError> {
        let gpu = self.gpu;
        let (w, tile) = (c.params.width as usize, c.params.tile as usize);
        let tiles_x = c.params.tiles_x as usize;
        let (ty0, ty1) = (first / w / tile, (first + count - 1) / w / tile);
        let tiles = (ty1 - ty0 + 1) * tiles_x;
        let max_groups = gpu.limits.max_compute_workgroups_per_dimension as usize;
        let gx = tiles.min(max_groups).max(1);
        let gy = tiles.div_ceil(gx);
        let params = ConeParams {
            first: first as u32,
            count: count as u32,
            first_tile: (ty0 * tiles_x) as u32,
            groups_x: gx as u32,
            ..c.params
        };
        gpu.scoped("the cone pre-pass", || {
            gpu.queue
                .write_buffer(&pass.params, 0, bytemuck::bytes_of(&params));
            let mut encoder = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("sdfray cone pre-pass"),
                });
            {
                let timestamp_writes = buffers.timestamps.as_ref().map(|(set, _, _)| {
                    wgpu::ComputePassTimestampWrites {
                        query_set: set,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    }
                });
                let mut cpass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("sdfray cone pre-pass"),
                    timestamp_writes,
                });
                cpass.set_pipeline(&pass.pipeline);
                cpass.set_bind_group(0, &pass.bind_group, &[]);
                cpass.dispatch_workgroups(gx as u32, gy as u32, 1);
            }
            if let Some((set, resolve, read)) = &buffers.timestamps {
                encoder.resolve_query_set(set, 0..2, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
            }
            gpu.queue.submit([encoder.finish()]);
        })?;
        if let (Some((_, _, read)), Some(ms)) = (&buffers.timestamps, dispatch_ms) {
            let stamps: Vec<u64> = bytemuck::pod_collect_to_vec(&gpu.read_back(read, 16)?);
            let ticks = stamps[1].saturating_sub(stamps[0]);
            *ms += ticks as f64 * f64::from(gpu.queue.get_timestamp_period()) * 1e-6;
        }
        Ok(())
    }

    fn run(
        &self,
        settings: &Settings,
        n: usize,
        ray: impl Fn(usize) -> (Vec3, Vec3),
        gradients: bool,
        cone: Option<&Cone>,
    ) -> Result<GpuTrace, GpuError> {
        let (gpu, tape) = (self.gpu, &self.tape);
        check_settings(tape, settings)?;
        if settings.method != self.method {
            return Err(GpuError::Trace(sdfray_trace::TraceError::InvalidParameter(
                format!(
                    "the tracer was compiled for `{}`, not `{}`",
                    self.method.name(),
                    settings.method.name()
                ),
            )));
        }
        let split = gpu.check_loops(tape, settings)?;
        // Rounds per dispatch: those asked for, else what the cap allows
        // by the bound of their loops; halved below while a group of rays
        // still meets the cap.
        let mut rounds = self.rounds.map(NonZeroU32::get).or(split);
        let capped_driver = gpu.loop_cap().is_some();
        let (lipschitz, _) = settings.effective_lipschitz(tape);
        let mut flags = 0u32;
        if settings.keep_omega {
            flags |= 1;
        }
        if settings.force_hit {
            flags |= 2;
        }
        if gradients {
            flags |= 4;
        }
        if cone.is_some() {
            flags |= 8;
        }
        let base = Params {
            count: 0,
            row_stride: 0,
            method: method_code(settings.method).unwrap_or(0),
            max_steps: settings.max_steps,
            flags,
            eps: settings.eps,
            eps_rel: settings.eps_rel,
            lipschitz,
            inv_lipschitz: 1.0 / lipschitz,
            omega: settings.omega,
            beta_accelerated: settings.beta_accelerated,
            beta_auto: settings.beta_auto,
            kappa: settings.kappa,
            min_step: settings.min_step,
            global_lipschitz: sdfray_trace::usable_bound(tape.lipschitz()).unwrap_or(f32::INFINITY),
            march_step: settings.march_step,
            rounds: 0,
            canary: if capped_driver { 2 } else { 0 },
            refine: refine_code(settings.refine),
            pad: 0,
        };

        // Chunks that fit the device's buffers and dispatch limits; the
        // states of a split trace too, where it may be split (under a cap,
        // a trace found to meet it after all is split and run again).
        let kept = rounds.is_some() || capped_driver;
        let out_size = std::mem::size_of::<RayOut>();
        let per_ray = if kept {
            out_size.max(STATE_BYTES)
        } else {
            out_size
        };
        let cones_size = cone.map_or(0, |c| {
            (c.cones.len() * std::mem::size_of::<GpuCone>()) as u64
        });
        if cones_size
            > gpu
                .limits
                .max_storage_buffer_binding_size
                .min(gpu.limits.max_buffer_size)
        {
            return Err(GpuError::Limits(format!(
                "the cone pre-pass's {} tiles do not fit the device's storage buffers: use \
                 larger tiles",
                cone.map_or(0, |c| c.cones.len())
            )));
        }
        let per_buffer = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size)
            / per_ray as u64;
        if per_buffer == 0 {
            return Err(GpuError::Limits(
                "storage buffers are too small for one ray".into(),
            ));
        }
        let max_groups = gpu.limits.max_compute_workgroups_per_dimension as usize;
        let chunk = n
            .min(MAX_CHUNK)
            .min(per_buffer as usize)
            .min(max_groups * max_groups * WORKGROUP as usize)
            .max(1);

        let trace_start = Instant::now();
        let clipper = sdfray_trace::ray_clipper(tape, settings);
        let mut rays = Vec::with_capacity(n);
        let mut grads = gradients.then(|| Vec::with_capacity(n));
        let mut input = Vec::with_capacity(chunk);
        let held = self.buffers(chunk, kept, cone.is_some())?;
        let buffers = held
            .as_ref()
            .ok_or_else(|| GpuError::Device("the tracer's buffers are missing".into()))?;
        let cone_pass = match cone {
            Some(c) => Some(self.cone_resources(c, buffers)?),
            None => None,
        };
        let mut dispatch_ms = gpu.timestamps.then_some(0.0);
        let mut dispatches = 0u32;
        let all_rounds = max_rounds(settings);

        let mut first = 0;
        while first < n {
            let count = chunk.min(n - first);
            // Rays as the CPU makes them; those missing the bounds get an
            // empty range (start +∞ above the end).
            input.clear();
            for i in first..first + count {
                let (o, d) = ray(i);
                let (t0, t1) = clipper(o, d, settings.t_min).unwrap_or((f32::INFINITY, 0.0));
                input.push(RayIn {
                    origin_t0: [o.x, o.y, o.z, t0],
                    dir_t1: [d.x, d.y, d.z, t1],
                });
            }
            let groups = (count as u32).div_ceil(WORKGROUP);
            let gx = groups.min(max_groups as u32);
            let gy = groups.div_ceil(gx);
            gpu.scoped("uploading the rays", || {
                gpu.queue
                    .write_buffer(&buffers.input, 0, bytemuck::cast_slice(&input));
            })?;
            if let (Some(c), Some(pass)) = (cone, &cone_pass) {
                self.cone_pass(c, pass, (first, count), buffers, dispatch_ms.as_mut())?;
            }
            // The chunk traced, again in shorter dispatches where a group
            // of rays met the driver's loop cap.
            loop {
                let params = Params {
                    count: count as u32,
                    row_stride: gx * WORKGROUP,
                    rounds: rounds.unwrap_or(0),
                    ..base
                };
                let most = rounds.map_or(1, |k| all_rounds.div_ceil(u64::from(k)) + 1);
                let batch = most.div_ceil(SYNCS).max(1);
                let mut run = 0u64;
                let capped = loop {
                    let this = batch.min(most - run);
                    gpu.scoped("tracing", || {
                        if run == 0 {
                            gpu.queue
                                .write_buffer(&buffers.params, 0, bytemuck::bytes_of(&params));
                        }
                        let mut encoder =
                            gpu.device
                                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                                    label: Some("sdfray trace"),
                                });
                        if run == 0 {
                            encoder.clear_buffer(&buffers.counters, 0, None);
                            if rounds.is_some() {
                                encoder.clear_buffer(&buffers.states, 0, None);
                            }
                        }
                        {
                            let timestamp_writes =
                                buffers.timestamps.as_ref().map(|(set, _, _)| {
                                    wgpu::ComputePassTimestampWrites {
                                        query_set: set,
                                        beginning_of_pass_write_index: Some(0),
                                        end_of_pass_write_index: Some(1),
                                    }
                                });
                            let mut pass =
                                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                                    label: Some("sdfray trace"),
                                    timestamp_writes,
                                });
                            pass.set_pipeline(&self.pipeline);
                            pass.set_bind_group(0, &buffers.bind_group, &[]);
                            // Each dispatch sees the states the one before wrote.
                            for _ in 0..this {
                                pass.dispatch_workgroups(gx, gy, 1);
                            }
                        }
                        encoder.copy_buffer_to_buffer(
                            &buffers.counters,
                            0,
                            &buffers.counters_read,
                            0,
                            8,
                        );
                        if let Some((set, resolve, read)) = &buffers.timestamps {
                            encoder.resolve_query_set(set, 0..2, resolve, 0);
                            encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
                        }
                        gpu.queue.submit([encoder.finish()]);
                    })?;
                    run += this;
                    let counters: Vec<u32> =
                        bytemuck::pod_collect_to_vec(&gpu.read_back(&buffers.counters_read, 8)?);
                    if let (Some((_, _, read)), Some(ms)) =
                        (&buffers.timestamps, dispatch_ms.as_mut())
                    {
                        let stamps: Vec<u64> =
                            bytemuck::pod_collect_to_vec(&gpu.read_back(read, 16)?);
                        let ticks = stamps[1].saturating_sub(stamps[0]);
                        *ms += ticks as f64 * f64::from(gpu.queue.get_timestamp_period()) * 1e-6;
                    }
                    if counters[1] != 0 {
                        break true;
                    }
                    if rounds.is_none() || counters[0] as usize >= count {
                        break false;
                    }
                    if run >= most {
                        return Err(GpuError::Device(format!(
                            "{} of {count} rays still ran after {run} dispatches of {} rounds",
                            count - counters[0] as usize,
                            rounds.unwrap_or(0)
                        )));
                    }
                };
                dispatches = dispatches.saturating_add(u32::try_from(run).unwrap_or(u32::MAX));
                if !capped {
                    break;
                }
                rounds = match rounds {
                    None => Some(u32::try_from((all_rounds / 2).max(1)).unwrap_or(u32::MAX)),
                    Some(k) if k > 1 => Some(k / 2),
                    Some(_) => {
                        return Err(GpuError::Limits(format!(
                            "this driver ({}) ends shader loops after {} iterations, and rays of \
                             `{}` met that cap with one round a dispatch: use another tracer \
                             or --device cpu",
                            gpu.adapter().name,
                            gpu.loop_cap().unwrap_or(0),
                            settings.method.name()
                        )))
                    }
                };
            }
            let bytes_out = (count * out_size) as u64;
            gpu.scoped("reading the rays", || {
                let mut encoder =
                    gpu.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("sdfray readback"),
                        });
                encoder.copy_buffer_to_buffer(&buffers.output, 0, &buffers.readback, 0, bytes_out);
                gpu.queue.submit([encoder.finish()]);
            })?;
            let bytes = gpu.read_back(&buffers.readback, bytes_out)?;
            let out: Vec<RayOut> = bytemuck::pod_collect_to_vec(&bytes);
            for o in &out {
                rays.push(ray_result(o)?);
                if let Some(g) = grads.as_mut() {
                    g.push(Vec3::new(o.gradient[0], o.gradient[1], o.gradient[2]));
                }
            }
            first += count;
        }
        Ok(GpuTrace {
            rays,
            gradients: grads,
            compile_ms: self.compile_ms,
            trace_ms: trace_start.elapsed().as_secs_f64() * 1e3,
            dispatch_ms,
            dispatches,
            rounds_per_dispatch: rounds,
        })
    }
}

fn ray_result(o: &RayOut) -> Result<RayResult, GpuError> {
    let outcome = match o.outcome {
        0 => Outcome::Hit,
        1 => Outcome::Miss,
        2 => Outcome::Exhausted,
        3 => Outcome::Invalid,
        k => return Err(GpuError::Device(format!("the tracer wrote outcome {k}"))),
    };
    Ok(RayResult {
        t: o.t,
        iterations: o.iterations,
        evals: o.evals,
        refine_evals: o.refine_evals,
        bound_evals: o.bound_evals,
        outcome,
        certified: o.certified != 0,
    })
}

/// A segment's bounds from [`Gpu::segment_bounds`]: a local Lipschitz bound
/// `lambda ≥ |∇f·u|` along the segment (`+∞` where none is proven) and the
/// range `[lo, hi]` of the field over it (`nan`: it may also be NaN there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentBound {
    pub lambda: f32,
    pub lo: f32,
    pub hi: f32,
    pub nan: bool,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct EvalParams {
    count: u32,
    row_stride: u32,
    pad: [u32; 2],
}

impl Gpu {
    /// The field's value and exact gradient (dual numbers) at each point,
    /// computed on the GPU: the counterpart of
    /// `sdfray_eval::GradientEvaluator`, for checking the lowering and for
    /// bulk evaluation. At most 2²⁰ points a call.
    pub fn eval_points(
        &self,
        tape: &Tape,
        points: &[Vec3],
    ) -> Result<(Vec<f32>, Vec<Vec3>), GpuError> {
        lower::check(tape)?;
        if points.len() > MAX_CHUNK {
            return Err(GpuError::Limits(format!(
                "{} points in one call, more than {MAX_CHUNK}",
                points.len()
            )));
        }
        if points.is_empty() {
            return Ok((Vec::new(), Vec::new()));
        }
        let mut src = String::from(lower::prelude(Lang::Wgsl));
        let blobs = lower::has_blobs(tape).then(|| lower::blob_buffers(tape));
        if blobs.is_some() {
            src.push_str(lower::blobs_prelude());
        }
        src.push_str(&lower::field_functions(tape, Lang::Wgsl)?);
        src.push_str(include_str!("eval.wgsl"));
        let input: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        let floats = self.compute(
            "eval",
            &src,
            "eval_main",
            points.len(),
            &input,
            blobs.as_ref(),
        )?;
        Ok((
            floats.iter().map(|v| v[3]).collect(),
            floats.iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect(),
        ))
    }

    /// The segment bounds of segment tracing, computed on the GPU for each
    /// segment `a[i] → b[i]`: the counterpart of
    /// `sdfray_eval::SegmentBatchEvaluator::bounds_and_ranges`. At most 2²⁰
    /// segments a call.
    pub fn segment_bounds(
        &self,
        tape: &Tape,
        a: &[Vec3],
        b: &[Vec3],
    ) -> Result<Vec<SegmentBound>, GpuError> {
        lower::check(tape)?;
        if a.len() != b.len() {
            return Err(GpuError::Trace(sdfray_trace::TraceError::InvalidParameter(
                format!("{} segment starts but {} ends", a.len(), b.len()),
            )));
        }
        if a.len() > MAX_CHUNK {
            return Err(GpuError::Limits(format!(
                "{} segments in one call, more than {MAX_CHUNK}",
                a.len()
            )));
        }
        if a.is_empty() {
            return Ok(Vec::new());
        }
        let blobs = lower::has_blobs(tape).then(|| lower::blob_buffers(tape));
        let mut src = constants();
        src.push_str(lower::prelude(Lang::Wgsl));
        if blobs.is_some() {
            src.push_str(lower::blobs_prelude());
        }
        src.push_str(lower::interval_prelude());
        if blobs.is_some() {
            src.push_str(lower::blobs_interval_prelude());
        }
        src.push_str(&lower::segment_function(tape)?);
        src.push_str(include_str!("segment_eval.wgsl"));
        let input: Vec<[f32; 4]> = a
            .iter()
            .zip(b)
            .flat_map(|(a, b)| [[a.x, a.y, a.z, 0.0], [b.x, b.y, b.z, 0.0]])
            .collect();
        let out = self.compute(
            "segment bounds",
            &src,
            "segment_main",
            a.len(),
            &input,
            blobs.as_ref(),
        )?;
        Ok(out
            .iter()
            .map(|v| SegmentBound {
                lambda: v[0],
                lo: v[1],
                hi: v[2],
                nan: v[3] != 0.0,
            })
            .collect())
    }

    /// Runs the compute shader `src` (entry `entry`, bindings as in
    /// `eval.wgsl`, and `blobs.wgsl`'s with `blobs`) over `n` items with
    /// `input`; one `vec4` out per item.
    fn compute(
        &self,
        label: &str,
        src: &str,
        entry: &str,
        n: usize,
        input: &[[f32; 4]],
        blobs: Option<&lower::BlobBuffers>,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        validate_wgsl(src).map_err(|e| {
            GpuError::Device(format!("the generated shader does not validate:\n{e}"))
        })?;
        let groups = (n as u32).div_ceil(WORKGROUP);
        let gx = groups.min(self.limits.max_compute_workgroups_per_dimension);
        let gy = groups.div_ceil(gx);
        let params = EvalParams {
            count: n as u32,
            row_stride: gx * WORKGROUP,
            pad: [0; 2],
        };
        let size = (n * 16) as u64;
        let size_in = std::mem::size_of_val(input) as u64;
        let (read_buf,) = self.scoped(label, || {
            let module = self
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(label),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                });
            let pipeline = self
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: None,
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    cache: None,
                });
            let mk = |what, size, usage| self.buffer(what, size, usage);
            let params_buf = mk(
                "eval params",
                std::mem::size_of::<EvalParams>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let in_buf = mk(
                "eval input",
                size_in,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let out_buf = mk(
                "eval output",
                size,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            let read_buf = mk(
                "eval readback",
                size,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            self.queue
                .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
            self.queue
                .write_buffer(&in_buf, 0, bytemuck::cast_slice(input));
            let blob_bufs = blobs.map(|b| self.blob_buffers(b));
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: in_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: out_buf.as_entire_binding(),
                },
            ];
            if let Some((f, u)) = &blob_bufs {
                entries.push(wgpu::BindGroupEntry {
                    binding: 3,
                    resource: f.as_entire_binding(),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: 4,
                    resource: u.as_entire_binding(),
                });
            }
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            });
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            encoder.copy_buffer_to_buffer(&out_buf, 0, &read_buf, 0, size);
            self.queue.submit([encoder.finish()]);
            (read_buf,)
        })?;
        let out = self.read_back(&read_buf, size)?;
        Ok(bytemuck::pod_collect_to_vec(&out))
    }

    /// An unmapped buffer of `size` bytes.
    fn buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        })
    }

    /// The two storage buffers of a tape's blob sets, filled.
    fn blob_buffers(&self, b: &lower::BlobBuffers) -> (wgpu::Buffer, wgpu::Buffer) {
        let mk = |label, bytes: &[u8]| {
            let buf = self.buffer(
                label,
                bytes.len() as u64,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            self.queue.write_buffer(&buf, 0, bytes);
            buf
        };
        (
            mk("blob floats", bytemuck::cast_slice(&b.floats)),
            mk("blob ints", bytemuck::cast_slice(&b.ints)),
        )
    }

    /// Waits for the queue and copies `size` bytes out of a mappable buffer.
    fn read_back(&self, buf: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, GpuError> {
        let slice = buf.slice(..size);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Device(format!("waiting for the GPU: {e}")))?;
        rx.recv()
            .map_err(|_| GpuError::Device("the readback was dropped".into()))?
            .map_err(|e| GpuError::Device(format!("reading the results back: {e}")))?;
        let bytes = slice
            .get_mapped_range()
            .map_err(|e| GpuError::Device(format!("reading the results back: {e}")))?
            .to_vec();
        buf.unmap();
        self.check_uncaptured("reading back")?;
        Ok(bytes)
    }
}
