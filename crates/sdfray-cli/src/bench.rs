//! `sdfray bench`: every scene of a suite traced by every tracer; the cost
//! per ray as a table or JSON. Only tracing is timed (no shading).

use crate::args::BenchArgs;
use crate::job;
use crate::progress::Bar;
use crate::report::{self, markdown_table};
use anyhow::{bail, Context, Result};
use sdfray_tape::Tape;
use sdfray_trace::{hit_agreement, reference_image, trace_image, Method, Summary};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One scene traced by one method.
#[derive(Debug, Serialize)]
pub struct Record {
    pub scene: String,
    pub method: &'static str,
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
    pub trace_ms: f64,
    pub rays_per_second: f64,
    /// With `--device gpu`: the same trace on the GPU.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu: Option<GpuRecord>,
}

/// One scene traced by one method on the GPU (no spatial pruning, no cone
/// pre-pass), with the CPU's trace without pruning for comparison.
#[derive(Debug, Serialize)]
pub struct GpuRecord {
    pub adapter: String,
    /// Shader compilation and pipeline creation.
    pub compile_ms: f64,
    /// Dispatches and readback (rays made and clipped on the host included).
    pub trace_ms: f64,
    pub rays_per_second: f64,
    pub mean_evals: f64,
    /// Fraction of rays whose hit or no-hit agrees with the CPU's trace.
    pub agreement_with_cpu: f64,
    /// The CPU's trace with the same settings (no pruning), in the same run.
    pub cpu_unpruned_ms: f64,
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
    let files = scene_files(&dir)?;
    let methods: Vec<Method> = if args.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        args.methods
            .iter()
            .map(|m| Method::from_name(m))
            .collect::<Result<_, _>>()?
    };
    let (width, height) = args.size;
    let gpu = match args.device {
        crate::args::Device::Gpu => Some(sdfray_gpu::Gpu::new().context("--device gpu")?),
        crate::args::Device::Cpu => None,
    };
    let mut not_on_gpu: Vec<String> = Vec::new();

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
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let warm_up = camera.frame(8, 8)?;
        scenes.push((name, scene, tape, frame, warm_up));
    }

    let records = job::with_threads(args.threads, || -> Result<Vec<Record>> {
        let bar = Bar::new((scenes.len() * methods.len()) as u64, "bench");
        let mut records = Vec::new();
        for (name, scene, tape, frame, warm_up) in &scenes {
            // An untimed small trace first, so that the first method timed
            // does not pay for cold caches and thread start-up.
            let render = scene.render.with_method(methods[0]);
            let settings = render
                .trace_settings()
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("{}: render settings", scene.file))?;
            trace_image(tape, warm_up, &settings, render.cone_tile)?;
            bar.set_message(format!("{name} reference"));
            let reference = reference_image(tape, frame, &settings)?;
            for &m in &methods {
                bar.set_message(format!("{name} {}", m.name()));
                let render = scene.render.with_method(m);
                let settings = render
                    .trace_settings()
                    .map_err(anyhow::Error::msg)
                    .with_context(|| format!("{}: render settings", scene.file))?;
                let start = Instant::now();
                let rays = trace_image(tape, frame, &settings, render.cone_tile)?;
                let secs = start.elapsed().as_secs_f64();
                let s = Summary::of(&rays);
                let on_gpu = match &gpu {
                    Some(gpu) => match gpu_record(gpu, tape, frame, &settings, render.cone_tile)? {
                        Ok(r) => Some(r),
                        Err(why) => {
                            not_on_gpu.push(format!("{name} {}: {why}", m.name()));
                            None
                        }
                    },
                    None => None,
                };
                records.push(Record {
                    scene: name.clone(),
                    method: m.name(),
                    heuristic: !m.is_conservative(),
                    width,
                    height,
                    rays: s.rays,
                    hits: s.hits,
                    misses: s.misses,
                    exhausted: s.exhausted,
                    invalid: s.invalid,
                    agreement: hit_agreement(&rays, &reference),
                    mean_evals: s.mean_evals(),
                    max_evals: s.max_evals,
                    mean_iterations: s.mean_iterations(),
                    mean_bound_evals: s.mean_bound_evals(),
                    trace_ms: secs * 1e3,
                    rays_per_second: s.rays as f64 / secs.max(1e-9),
                    gpu: on_gpu,
                });
                bar.inc(1);
            }
        }
        Ok(records)
    })??;

    if args.json {
        let text = serde_json::to_string_pretty(&records)?;
        return report::print(&format!("{text}\n"));
    }
    if let Some(gpu) = &gpu {
        return print_gpu(&dir, &records, gpu, &not_on_gpu, args, scenes.len());
    }
    let rows: Vec<Vec<String>> = records
        .iter()
        .map(|r| {
            vec![
                r.scene.clone(),
                if r.heuristic {
                    format!("{} (heuristic)", r.method)
                } else {
                    r.method.to_string()
                },
                format!("{:.2}", r.mean_evals),
                r.max_evals.to_string(),
                format!("{:.0}", r.rays_per_second),
                r.hits.to_string(),
                format!("{:.2}", r.agreement * 100.0),
                r.exhausted.to_string(),
                r.invalid.to_string(),
            ]
        })
        .collect();
    let table = markdown_table(
        &[
            "scene",
            "method",
            "mean evals/ray",
            "max evals",
            "rays/s",
            "hits",
            "hit mask = reference %",
            "exhausted",
            "invalid",
        ],
        &rows,
        2,
    );
    report::print(&format!(
        "suite {} ({} scenes, {}x{}, {} threads)\n\n{table}",
        dir.display(),
        scenes.len(),
        width,
        height,
        args.threads
            .map_or_else(rayon::current_num_threads, |n| n as usize)
    ))
}

/// The GPU's trace of `frame` with `settings` (pruning dropped), timed,
/// against a CPU trace without pruning made now (the same algorithm);
/// `Ok(Err(why))` when the GPU does not run it.
fn gpu_record(
    gpu: &sdfray_gpu::Gpu,
    tape: &Tape,
    frame: &sdfray_trace::CameraFrame,
    settings: &sdfray_trace::Settings,
    cone_tile: Option<u32>,
) -> Result<std::result::Result<GpuRecord, String>> {
    if cone_tile.is_some() {
        return Ok(Err("the cone pre-pass is not on the GPU".into()));
    }
    let mut unpruned = settings.clone();
    unpruned.prune.clear();
    if let Err(e) = sdfray_gpu::check_settings(tape, &unpruned) {
        return Ok(Err(e.to_string()));
    }
    let start = Instant::now();
    let flat = trace_image(tape, frame, &unpruned, None)?;
    let cpu_unpruned_ms = start.elapsed().as_secs_f64() * 1e3;
    let traced = gpu.trace_image(tape, frame, &unpruned, false)?;
    let s = Summary::of(&traced.rays);
    Ok(Ok(GpuRecord {
        adapter: gpu.adapter().name.clone(),
        compile_ms: traced.compile_ms,
        trace_ms: traced.trace_ms,
        rays_per_second: s.rays as f64 / (traced.trace_ms / 1e3).max(1e-9),
        mean_evals: s.mean_evals(),
        agreement_with_cpu: hit_agreement(&traced.rays, &flat),
        cpu_unpruned_ms,
    }))
}

fn print_gpu(
    dir: &Path,
    records: &[Record],
    gpu: &sdfray_gpu::Gpu,
    not_on_gpu: &[String],
    args: &BenchArgs,
    scenes: usize,
) -> Result<()> {
    let rows: Vec<Vec<String>> = records
        .iter()
        .filter_map(|r| {
            let g = r.gpu.as_ref()?;
            Some(vec![
                r.scene.clone(),
                r.method.to_string(),
                format!("{:.0}", r.trace_ms),
                format!("{:.0}", g.cpu_unpruned_ms),
                format!("{:.0}", g.trace_ms),
                format!("{:.0}", g.compile_ms),
                format!("{:.2}", g.trace_ms / g.cpu_unpruned_ms.max(1e-9)),
                format!("{:.2}", r.mean_evals),
                format!("{:.2}", g.mean_evals),
                format!("{:.2}", g.agreement_with_cpu * 100.0),
            ])
        })
        .collect();
    let table = markdown_table(
        &[
            "scene",
            "method",
            "CPU pruned ms",
            "CPU unpruned ms",
            "GPU ms",
            "GPU compile ms",
            "GPU / CPU unpruned",
            "CPU evals/ray (pruned)",
            "GPU evals/ray",
            "GPU mask = CPU %",
        ],
        &rows,
        2,
    );
    let mut text = format!(
        "suite {} ({} scenes, {}x{}, {} CPU threads; GPU: {}, {})\n\n{table}",
        dir.display(),
        scenes,
        args.size.0,
        args.size.1,
        args.threads
            .map_or_else(rayon::current_num_threads, |n| n as usize),
        gpu.adapter().name,
        gpu.adapter().device_type,
    );
    if !not_on_gpu.is_empty() {
        text.push_str("\nnot on the GPU:\n");
        for line in not_on_gpu {
            text.push_str(&format!("- {line}\n"));
        }
    }
    report::print(&text)
}
