//! `sdfray bench`: every scene of a suite traced by every tracer; the cost
//! per ray as a table or JSON. Only tracing is timed (no shading). With
//! `--device gpu` the GPU's tracers run instead (no spatial pruning; each
//! tracer compiled once, its compilation timed apart), and what the GPU
//! does not run is listed as refused, with the reason.

use crate::args::{BenchArgs, Device};
use crate::job;
use crate::progress::Bar;
use crate::report::{self, markdown_table};
use anyhow::{bail, Context, Result};
use sdfray_gpu::Gpu;
use sdfray_tape::Tape;
use sdfray_trace::{
    hit_agreement, reference_image, trace_image, CameraFrame, Method, RayResult, Refiner, Settings,
    Summary,
};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One scene traced by one method.
#[derive(Debug, Serialize)]
pub struct Record {
    pub scene: String,
    pub method: &'static str,
    /// `cpu`, or `gpu: <adapter>`.
    pub device: String,
    pub heuristic: bool,
    pub width: u32,
    pub height: u32,
    pub rays: u64,
    pub hits: u64,
    pub misses: u64,
    pub exhausted: u64,
    pub invalid: u64,
    /// Fraction of rays whose hit or no-hit agrees with the brute-force
    /// reference (`sdfray_trace::reference_image`).
    pub agreement: f64,
    pub mean_evals: f64,
    pub max_evals: u32,
    pub mean_iterations: f64,
    pub mean_bound_evals: f64,
    /// Median wall time of the timed traces (on the GPU: rays made on the
    /// host, uploaded, traced, read back).
    pub trace_ms: f64,
    /// Timed traces; `trace_ms` and `dispatch_ms` are their medians.
    pub repeats: u32,
    pub rays_per_second: f64,
    /// GPU: shader compilation and pipeline creation, once per tracer.
    pub compile_ms: Option<f64>,
    /// GPU: the dispatches alone, by the GPU's timestamps (where it has them).
    pub dispatch_ms: Option<f64>,
}

/// A scene and tracer the GPU does not run, and why.
#[derive(Debug, Serialize)]
pub struct Refused {
    pub scene: String,
    pub method: &'static str,
    pub reason: String,
}

/// The folder of a suite: a path as given, or for `standard` the
/// `scenes/suite` folder found from the current folder upwards (then the
/// source checkout this binary was built from).
pub fn suite_dir(suite: &str) -> Result<PathBuf> {
    if suite != "standard" {
        let p = PathBuf::from(suite);
        if p.is_dir() {
            return Ok(p);
        }
        bail!("unknown suite `{suite}`: expected `standard` or a folder of scene files");
    }
    let cwd = std::env::current_dir().context("cannot read the current folder")?;
    for dir in cwd.ancestors() {
        let candidate = dir.join("scenes").join("suite");
        if candidate.is_dir() {
            return Ok(candidate);
        }
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/suite");
    if built.is_dir() {
        return Ok(built);
    }
    bail!("cannot find the standard suite: no scenes/suite folder here or above; give --suite DIR")
}

/// The scene files of a folder, sorted by name.
pub fn scene_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list the folder", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("toml") | Some("json")
                )
        })
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("{}: no .toml or .json scene files", dir.display());
    }
    Ok(files)
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let dir = suite_dir(&args.suite)?;
    let mut files = scene_files(&dir)?;
    let stem = |f: &Path| {
        f.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    if !args.scenes.is_empty() {
        let known: Vec<String> = files.iter().map(|f| stem(f)).collect();
        if let Some(bad) = args.scenes.iter().find(|n| !known.contains(n)) {
            bail!(
                "--scenes: no scene `{bad}` in {} (it has {})",
                dir.display(),
                known.join(", ")
            );
        }
        files.retain(|f| args.scenes.contains(&stem(f)));
    }
    let methods: Vec<Method> = if args.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        args.methods
            .iter()
            .map(|m| Method::from_name(m))
            .collect::<Result<_, _>>()?
    };
    let (width, height) = args.size;

    // Load and compile everything first, so a bad file fails before timing.
    let mut scenes = Vec::new();
    for f in &files {
        let scene = job::load_scene(f, &args.allow_path)?;
        let tape = Tape::new(&scene.shape).with_context(|| format!("{}", f.display()))?;
        let camera = scene
            .camera
            .to_trace()
            .map_err(|e| anyhow::anyhow!("{}: camera: {e}", f.display()))?;
        let frame = camera
            .frame(width, height)
            .with_context(|| f.display().to_string())?;
        let warm_up = camera.frame(8, 8)?;
        scenes.push((stem(f), scene, tape, frame, warm_up));
    }
    let gpu = match args.device {
        Device::Cpu => None,
        Device::Gpu => Some(Gpu::new().context("--device gpu")?),
    };
    let device = gpu.as_ref().map_or_else(
        || "cpu".to_string(),
        |g| format!("gpu: {}", g.adapter().name),
    );

    let (records, refused) =
        job::with_threads(args.threads, || -> Result<(Vec<Record>, Vec<Refused>)> {
            let bar = Bar::new((scenes.len() * methods.len()) as u64, "bench");
            let mut records = Vec::new();
            let mut refused = Vec::new();
            for (name, scene, tape, frame, warm_up) in &scenes {
                let settings_of = |m: Method| -> Result<Settings> {
                    let mut settings = scene
                        .render
                        .with_method(m)
                        .trace_settings()
                        .map_err(anyhow::Error::msg)
                        .with_context(|| format!("{}: render settings", scene.file))?;
                    if gpu.is_some() || args.no_prune {
                        // The GPU traces every ray with the full tape.
                        settings.prune.clear();
                    }
                    if let Some(name) = &args.refine {
                        settings.refine = Some(Refiner::from_name(name)?);
                    }
                    Ok(settings)
                };
                let cone_tile = args.cone_tile.or(scene.render.cone_tile);
                if gpu.is_none() {
                    // An untimed small trace first, so that the first method
                    // timed does not pay for cold caches and thread start-up.
                    trace_image(tape, warm_up, &settings_of(methods[0])?, cone_tile)?;
                }
                bar.set_message(format!("{name} reference"));
                let reference = reference_image(tape, frame, &settings_of(methods[0])?)?;
                for &m in &methods {
                    bar.set_message(format!("{name} {}", m.name()));
                    let settings = settings_of(m)?;
                    let timed = match &gpu {
                        None => time_cpu(tape, frame, &settings, cone_tile, args.repeats)?,
                        Some(gpu) => {
                            let why = gpu
                                .check_trace(tape, &settings)
                                .and_then(|()| match cone_tile {
                                    Some(tile) => gpu.check_cone(tape, &settings, tile),
                                    None => Ok(()),
                                })
                                .err()
                                .map(|e| e.to_string());
                            if let Some(reason) = why {
                                refused.push(Refused {
                                    scene: name.clone(),
                                    method: m.name(),
                                    reason,
                                });
                                bar.inc(1);
                                continue;
                            }
                            time_gpu(
                                gpu,
                                tape,
                                frame,
                                warm_up,
                                &settings,
                                cone_tile,
                                args.repeats,
                            )
                            .with_context(|| format!("{name} {} on the GPU", m.name()))?
                        }
                    };
                    let s = Summary::of(&timed.rays);
                    records.push(Record {
                        scene: name.clone(),
                        method: m.name(),
                        device: device.clone(),
                        heuristic: !m.is_conservative(),
                        width,
                        height,
                        rays: s.rays,
                        hits: s.hits,
                        misses: s.misses,
                        exhausted: s.exhausted,
                        invalid: s.invalid,
                        agreement: hit_agreement(&timed.rays, &reference),
                        mean_evals: s.mean_evals(),
                        max_evals: s.max_evals,
                        mean_iterations: s.mean_iterations(),
                        mean_bound_evals: s.mean_bound_evals(),
                        trace_ms: timed.trace_ms,
                        repeats: args.repeats,
                        rays_per_second: s.rays as f64 / (timed.trace_ms * 1e-3).max(1e-12),
                        compile_ms: timed.compile_ms,
                        dispatch_ms: timed.dispatch_ms,
                    });
                    bar.inc(1);
                }
            }
            Ok((records, refused))
        })??;
    if records.is_empty() {
        let why: Vec<String> = refused
            .iter()
            .map(|r| format!("{} {}: {}", r.scene, r.method, r.reason))
            .collect();
        bail!("nothing to bench on the GPU:\n{}", why.join("\n"));
    }

    if args.json {
        for r in &refused {
            eprintln!("not on the GPU: {} {}: {}", r.scene, r.method, r.reason);
        }
        let text = serde_json::to_string_pretty(&records)?;
        return report::print(&format!("{text}\n"));
    }
    let on_gpu = gpu.is_some();
    let ms = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"));
    let rows: Vec<Vec<String>> = records
        .iter()
        .map(|r| {
            let mut row = vec![
                r.scene.clone(),
                if r.heuristic {
                    format!("{} (heuristic)", r.method)
                } else {
                    r.method.to_string()
                },
                format!("{:.2}", r.mean_evals),
                r.max_evals.to_string(),
                format!("{:.2}", r.trace_ms),
                format!("{:.0}", r.rays_per_second),
                r.hits.to_string(),
                format!("{:.2}", r.agreement * 100.0),
                r.exhausted.to_string(),
                r.invalid.to_string(),
            ];
            if on_gpu {
                row.push(ms(r.dispatch_ms));
                row.push(ms(r.compile_ms));
            }
            row
        })
        .collect();
    let mut header = vec![
        "scene",
        "method",
        "mean evals/ray",
        "max evals",
        "trace ms",
        "rays/s",
        "hits",
        "hit mask = reference %",
        "exhausted",
        "invalid",
    ];
    if on_gpu {
        header.extend(["GPU dispatch ms", "compile ms"]);
    }
    let table = markdown_table(&header, &rows, 2);
    let mut text = format!(
        "suite {} ({} scenes, {}x{}, {device}, {}, median of {} traces)\n\n{table}",
        dir.display(),
        scenes.len(),
        width,
        height,
        if on_gpu {
            "no pruning".to_string()
        } else {
            format!(
                "{} threads{}",
                args.threads
                    .map_or_else(rayon::current_num_threads, |n| n as usize),
                if args.no_prune { ", no pruning" } else { "" }
            )
        },
        args.repeats,
    );
    if !refused.is_empty() {
        text.push_str("\nNot on the GPU:\n");
        for r in &refused {
            text.push_str(&format!("- {} {}: {}\n", r.scene, r.method, r.reason));
        }
    }
    report::print(&text)
}

/// The rays of the last timed trace and the median times.
struct Timed {
    rays: Vec<RayResult>,
    trace_ms: f64,
    compile_ms: Option<f64>,
    dispatch_ms: Option<f64>,
}

/// The median of `v` (the mean of the middle two for an even count).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn time_cpu(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    cone_tile: Option<u32>,
    repeats: u32,
) -> Result<Timed> {
    let mut times = Vec::new();
    let mut rays = Vec::new();
    for _ in 0..repeats {
        let start = Instant::now();
        rays = trace_image(tape, frame, settings, cone_tile)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    Ok(Timed {
        rays,
        trace_ms: median(&mut times),
        compile_ms: None,
        dispatch_ms: None,
    })
}

/// Compiles the tracer once, traces `warm_up` untimed (first-use costs of
/// the driver), then the frame `repeats` times.
fn time_gpu(
    gpu: &Gpu,
    tape: &Tape,
    frame: &CameraFrame,
    warm_up: &CameraFrame,
    settings: &Settings,
    cone_tile: Option<u32>,
    repeats: u32,
) -> Result<Timed> {
    let tracer = gpu.prepare(tape, settings.method)?;
    tracer.trace_image_with_cone(warm_up, settings, cone_tile, false)?;
    let (mut times, mut dispatch) = (Vec::new(), Vec::new());
    let mut rays = Vec::new();
    for _ in 0..repeats {
        let traced = tracer.trace_image_with_cone(frame, settings, cone_tile, false)?;
        times.push(traced.trace_ms);
        dispatch.extend(traced.dispatch_ms);
        rays = traced.rays;
    }
    Ok(Timed {
        rays,
        trace_ms: median(&mut times),
        compile_ms: Some(tracer.compile_ms()),
        dispatch_ms: (!dispatch.is_empty()).then(|| median(&mut dispatch)),
    })
}
