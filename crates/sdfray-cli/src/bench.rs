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
