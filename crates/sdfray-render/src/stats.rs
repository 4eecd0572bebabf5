//! Per-image statistics: what the tracer and the shading cost, and the
//! settings that produced the image, serializable to JSON.

use sdfray_tape::Tape;
use sdfray_trace::{Method, NormalMethod, PruneStats, RayResult, Settings, Summary};
use serde::Serialize;

/// Sum, mean and maximum of a per-ray count.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Counter {
    pub sum: u64,
    pub mean: f64,
    pub max: u32,
}

impl Counter {
    fn new(sum: u64, max: u32, rays: u64) -> Counter {
        Counter {
            sum,
            mean: sum as f64 / rays.max(1) as f64,
            max,
        }
    }
}

/// The tracer settings an image was made with, resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingsUsed {
    pub method: &'static str,
    /// Whether the method never skips the first surface (given true bounds).
    pub conservative: bool,
    pub eps: f32,
    pub pixel_eps: bool,
    /// The relative tolerance (`tan(fov/2)/H` with `pixel_eps`).
    pub eps_rel: f32,
    pub max_steps: u32,
    pub t_min: f32,
    pub t_max: f32,
    pub omega: f32,
    pub keep_omega: bool,
    pub force_hit: bool,
    /// β of the method: `accelerated`'s for it, `auto-relaxed`'s for every
    /// other method (the one parameter `beta` of a scene file sets either).
    pub beta: f32,
    pub kappa: f32,
    pub min_step: f32,
    pub march_step: f32,
    pub refine: Option<&'static str>,
    /// The Lipschitz bound the tracer divides by.
    pub lipschitz: f32,
    /// Whether that bound is the shape's own (`false`: given or assumed).
    pub lipschitz_is_shapes: bool,
    pub packet: usize,
    pub cone_tile: Option<u32>,
    /// Tile sizes of the spatial pruning, coarsest first; empty when off
    /// (also with the cone pre-pass, which replaces it).
    pub prune_tiles: Vec<u32>,
    pub normals: &'static str,
    pub shadows: bool,
    /// Ambient occlusion; written `ao`, the name of the scene file's key, the
    /// command line's flag and the Python keyword.
    #[serde(rename = "ao")]
    pub ambient_occlusion: bool,
    /// Samples per pixel (an `n × n` grid; 1 without anti-aliasing).
    pub spp: u32,
}

impl SettingsUsed {
    /// The record of `settings` as used on `tape` for an image of pixel radius
    /// `pixel_radius`.
    #[must_use]
    pub fn new(
        settings: &Settings,
        tape: &Tape,
        pixel_radius: f32,
        cone_tile: Option<u32>,
        normals: NormalMethod,
        shadows: bool,
        ambient_occlusion: bool,
    ) -> SettingsUsed {
        let (lipschitz, lipschitz_is_shapes) = settings.effective_lipschitz(tape);
        SettingsUsed {
            method: settings.method.name(),
            conservative: settings.method.is_conservative()
                && settings.conservative_warning(tape.lipschitz()).is_none(),
            eps: settings.eps,
            pixel_eps: settings.pixel_eps,
            eps_rel: if settings.pixel_eps {
                pixel_radius
            } else {
                settings.eps_rel
            },
            max_steps: settings.max_steps,
            t_min: settings.t_min,
            t_max: settings.t_max,
            omega: settings.omega,
            keep_omega: settings.keep_omega,
            force_hit: settings.force_hit,
            beta: if settings.method == Method::Accelerated {
                settings.beta_accelerated
            } else {
                settings.beta_auto
            },
            kappa: settings.kappa,
            min_step: settings.min_step,
            march_step: settings.march_step,
            refine: settings.refine.map(|r| r.name()),
            lipschitz,
            lipschitz_is_shapes,
            packet: settings.packet,
            cone_tile,
            prune_tiles: if cone_tile.is_some() {
                Vec::new()
            } else {
                settings.prune.clone()
            },
            normals: normals.name(),
            shadows,
            ambient_occlusion,
            spp: 1,
        }
    }
}

/// What spatial pruning did over an image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PruneReport {
    /// Tiles examined at each level (coarsest first), and those proved empty.
    pub tiles: Vec<u64>,
    pub tiles_empty: Vec<u64>,
    /// The fraction of all tiles proved empty.
    pub tiles_empty_fraction: f64,
    /// Depth slabs bounded, those proved empty, and their fraction.
    pub slabs: u64,
    pub slabs_empty: u64,
    pub slabs_empty_fraction: f64,
    /// Interval evaluations of a tape over a box.
    pub interval_evals: u64,
    /// Interval gradients of a depth chunk's tape over its box: segment
    /// tracing's bound for every ray of the chunk.
    pub gradient_evals: u64,
    /// Depth chunks of the finest tiles bounded, and those proved empty.
    pub chunks: u64,
    pub chunks_empty: u64,
    /// Chunks that traced rays, and the instructions of their tapes (the
    /// full tape has `tape_len`).
    pub traced_tiles: u64,
    pub tile_tape_len_mean: f64,
    pub tile_tape_len_min: u32,
    pub tile_tape_len_max: u32,
}

impl From<&PruneStats> for PruneReport {
    fn from(p: &PruneStats) -> PruneReport {
        PruneReport {
            tiles: p.tiles.clone(),
            tiles_empty: p.tiles_empty.clone(),
            tiles_empty_fraction: p.empty_tile_fraction(),
            slabs: p.slabs,
            slabs_empty: p.slabs_empty,
            slabs_empty_fraction: p.empty_slab_fraction(),
            interval_evals: p.interval_evals,
            gradient_evals: p.gradient_evals,
            chunks: p.chunks,
            chunks_empty: p.chunks_empty,
            traced_tiles: p.traced_tiles,
            tile_tape_len_mean: p.mean_tape_len(),
            tile_tape_len_min: p.tape_len_min,
            tile_tape_len_max: p.tape_len_max,
        }
    }
}

/// What an image cost and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    pub width: u32,
    pub height: u32,
    pub pixels: u64,
    /// Rays traced: `pixels × spp`. The counts below are per ray (sample).
    pub samples: u64,
    pub hits: u64,
    pub misses: u64,
    pub exhausted: u64,
    /// Rays ended on a NaN or a pole of the field (no surface certified).
    pub invalid: u64,
    /// Rays that crossed part of their range by uncertified fixed steps
    /// (segment tracing where no finite bound exists).
    pub uncertified: u64,
    pub iterations: Counter,
    /// Field evaluations of the tracer, wasted ones included.
    pub evals: Counter,
    /// The part of `evals` spent refining hits (crossing brackets, refiners).
    pub refine_evals: u64,
    pub bound_evals: Counter,
    /// Field evaluations of the normals (per hit: 1 for `dual`, 3 to 6 for
    /// finite differences).
    pub normal_evals: u64,
    pub shadow_evals: u64,
    pub ao_evals: u64,
    /// Evaluations of coloured parts' fields.
    pub color_evals: u64,
    /// Gradient evaluations that scale shadows and occlusion of general
    /// fields (one per hit; none for SDFs and bounds).
    pub gradient_evals: u64,
    pub color_parts: usize,
    /// `Color` nodes beyond the cap, ignored.
    pub color_parts_dropped: usize,
    pub tape_len: usize,
    pub tape_registers: usize,
    /// What spatial pruning did; `None` when it was off.
    pub prune: Option<PruneReport>,
    pub threads: usize,
    /// Where the rays were traced: `"cpu"`, or `"gpu: <adapter name>"`.
    pub device: String,
    /// Wall time of the whole render (compiling, tracing, shading), in ms.
    pub time_ms: f64,
    pub trace_ms: f64,
    pub shade_ms: f64,
    pub settings: SettingsUsed,
}

impl Stats {
    /// Summarizes traced rays; shading counts and times start at zero.
    #[must_use]
    pub fn from_rays(
        width: u32,
        height: u32,
        rays: &[RayResult],
        tape: &Tape,
        settings: SettingsUsed,
    ) -> Stats {
        let s = Summary::of(rays);
        Stats {
            width,
            height,
            pixels: u64::from(width) * u64::from(height),
            samples: s.rays,
            hits: s.hits,
            misses: s.misses,
            exhausted: s.exhausted,
            invalid: s.invalid,
            uncertified: s.uncertified,
            iterations: Counter::new(s.iterations, s.max_iterations, s.rays),
            evals: Counter::new(s.evals, s.max_evals, s.rays),
            refine_evals: s.refine_evals,
            bound_evals: Counter::new(s.bound_evals, s.max_bound_evals, s.rays),
            normal_evals: 0,
            shadow_evals: 0,
            ao_evals: 0,
            color_evals: 0,
            gradient_evals: 0,
            color_parts: 0,
            color_parts_dropped: 0,
            tape_len: tape.len(),
            tape_registers: tape.reg_count(),
            prune: None,
            threads: rayon::current_num_threads(),
            device: "cpu".into(),
            time_ms: 0.0,
            trace_ms: 0.0,
            shade_ms: 0.0,
            settings,
        }
    }
}
