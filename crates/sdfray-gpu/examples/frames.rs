//! Frame times of the GPU tracers: renders frames of the showcase and the
//! suite scenes (1920×1080 by default) with every GPU tracer and prints the
//! median milliseconds per frame of each scene × tracer, after untimed
//! warm-up frames, and the adapter that ran them.
//!
//! ```sh
//! cargo run --release -p sdfray-gpu --example frames                  # 1920x1080, 20 frames
//! cargo run --release -p sdfray-gpu --example frames -- --size 64x36 --frames 3 \
//!     --scenes primitives,twisted-bent --methods sphere,relaxed
//! ```
//!
//! Options: `--size WxH`, `--frames N` (timed, default 20), `--warm-up N`
//! (default 2), `--scenes NAMES` (file names without extension, from
//! `scenes/` and `scenes/suite/`; default: the showcase and every suite
//! scene), `--methods NAMES` (default: every GPU tracer).
//!
//! Two times per frame: `frame ms` is the wall time of one
//! [`PreparedTracer::trace_image`](sdfray_gpu::PreparedTracer::trace_image)
//! (rays made and clipped on the host, uploaded, traced, read back), `GPU
//! ms` the GPU's own time of the tracing dispatches (timestamp queries;
//! `-` where the adapter has none). Frames per second are from the GPU time
//! where there is one. Shading is not timed: `sdfray render --device gpu`
//! shades on the CPU. Shader compilation is printed apart (`compile ms`).
//! The goal: the showcase and the colonnade at ≥ 60 frames per second at
//! 1920×1080 on a current data-centre GPU.

use sdfray_gpu::{Gpu, GPU_METHODS};
use sdfray_tape::Tape;
use sdfray_trace::Method;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

struct Options {
    width: u32,
    height: u32,
    frames: u32,
    warm_up: u32,
    scenes: Vec<String>,
    methods: Vec<Method>,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        width: 1920,
        height: 1080,
        frames: 20,
        warm_up: 2,
        scenes: Vec::new(),
        methods: GPU_METHODS.to_vec(),
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        let count = |v: String| {
            v.parse::<u32>()
                .map_err(|_| format!("{flag}: expected a whole number, got `{v}`"))
        };
        match flag.as_str() {
            "--size" => {
                let v = value()?;
                let (w, h) = v
                    .split_once('x')
                    .ok_or_else(|| format!("--size: expected WIDTHxHEIGHT, got `{v}`"))?;
                o.width = count(w.to_string())?;
                o.height = count(h.to_string())?;
                sdfray_render::check_size(o.width, o.height).map_err(|e| e.to_string())?;
            }
            "--frames" => o.frames = count(value()?)?.max(1),
            "--warm-up" => o.warm_up = count(value()?)?,
            "--scenes" => o.scenes = value()?.split(',').map(str::to_string).collect(),
            "--methods" => {
                o.methods = value()?
                    .split(',')
                    .map(|m| Method::from_name(m).map_err(|e| e.to_string()))
                    .collect::<Result<_, _>>()?;
            }
            other => return Err(format!("unknown option `{other}`")),
        }
    }
    Ok(o)
}

/// The showcase and the suite scenes, or those named.
fn scene_files(names: &[String]) -> Result<Vec<(String, PathBuf)>, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut all = vec![("showcase".to_string(), root.join("showcase.toml"))];
    let mut suite: Vec<PathBuf> = std::fs::read_dir(root.join("suite"))
        .map_err(|e| format!("{}: {e}", root.join("suite").display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("toml" | "json")
            )
        })
        .collect();
    suite.sort();
    for p in suite {
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        all.push((stem, p));
    }
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|n| {
            all.iter().find(|(s, _)| s == n).cloned().ok_or_else(|| {
                let known: Vec<&str> = all.iter().map(|(s, _)| s.as_str()).collect();
                format!("no scene `{n}` (there are {})", known.join(", "))
            })
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn run(o: &Options) -> Result<(), String> {
    let files = scene_files(&o.scenes)?;
    let gpu = Gpu::new().map_err(|e| e.to_string())?;
    let a = gpu.adapter();
    println!(
        "adapter: {} ({}, {}, driver {}); GPU timestamps: {}",
        a.name,
        a.backend,
        a.device_type,
        a.driver,
        if gpu.has_timestamps() { "yes" } else { "no" }
    );
    println!(
        "{}x{}, {} timed frames after {} warm-up frames; tracing only (no shading), no pruning",
        o.width, o.height, o.frames, o.warm_up
    );
    println!();
    println!("| scene | tracer | compile ms | frame ms | GPU ms | frames/s | hits |");
    println!("|---|---|---:|---:|---:|---:|---:|");
    for (name, path) in &files {
        let scene = sdfray_scene::load(path).map_err(|e| e.to_string())?;
        let tape = Tape::new(&scene.shape).map_err(|e| format!("{name}: {e}"))?;
        let camera = scene
            .camera
            .to_trace()
            .map_err(|e| format!("{name}: {e}"))?;
        let frame = camera
            .frame(o.width, o.height)
            .map_err(|e| format!("{name}: {e}"))?;
        for &m in &o.methods {
            let mut settings = scene
                .render
                .with_method(m)
                .trace_settings()
                .map_err(|e| format!("{name}: {e}"))?;
            settings.prune.clear();
            if let Err(e) = sdfray_gpu::check_settings(&tape, &settings) {
                println!("| {name} | {} | refused: {e} | | | | |", m.name());
                continue;
            }
            let tracer = gpu
                .prepare(&tape, m)
                .map_err(|e| format!("{name} {}: {e}", m.name()))?;
            let (mut wall, mut dispatch) = (Vec::new(), Vec::new());
            let mut hits = 0;
            for k in 0..o.warm_up + o.frames {
                let traced = tracer
                    .trace_image(&frame, &settings, false)
                    .map_err(|e| format!("{name} {}: {e}", m.name()))?;
                if k >= o.warm_up {
                    wall.push(traced.trace_ms);
                    dispatch.extend(traced.dispatch_ms);
                    hits = traced
                        .rays
                        .iter()
                        .filter(|r| r.outcome == sdfray_trace::Outcome::Hit)
                        .count();
                }
            }
            let frame_ms = median(&mut wall);
            let gpu_ms = (!dispatch.is_empty()).then(|| median(&mut dispatch));
            let fps = 1e3 / gpu_ms.unwrap_or(frame_ms);
            println!(
                "| {name} | {} | {:.0} | {frame_ms:.2} | {} | {fps:.1} | {hits} |",
                m.name(),
                tracer.compile_ms(),
                gpu_ms.map_or_else(|| "-".to_string(), |v| format!("{v:.2}")),
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args).and_then(|o| run(&o)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("frames: {e}");
            ExitCode::FAILURE
        }
    }
}
