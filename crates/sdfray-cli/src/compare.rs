//! `sdfray compare`: the same rays traced by several methods; a mosaic of
//! shaded images and heatmaps on one colour scale, and a Markdown table.

use crate::args::CompareArgs;
use crate::job::{self, check_output};
use crate::progress::Bar;
use crate::report::{self, markdown_table};
use anyhow::{bail, Context, Result};
use sdfray_render::canvas::{self, Panel};
use sdfray_render::Rendered;
use sdfray_trace::Method;

/// The label of a method: its name, flagged when it is a heuristic.
pub fn method_label(m: Method) -> String {
    if m.is_conservative() {
        m.name().to_string()
    } else {
        format!("{} (heuristic)", m.name())
    }
}

pub fn run(args: &CompareArgs) -> Result<()> {
    if args.methods.is_empty() {
        bail!("--methods needs at least one tracer");
    }
    if args.trace.device == crate::args::Device::Gpu {
        bail!("compare runs on the CPU only for now: --device gpu is for render (and info)");
    }
    let scene = job::load_scene(&args.scene, &args.allow_path)?;
    let base = job::resolve(&scene, &args.trace, None)?;
    let methods = args
        .methods
        .iter()
        .map(|m| Method::from_name(m))
        .collect::<Result<Vec<_>, _>>()?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| job::default_output(&args.scene, "-compare.png"));
    check_output(&output, "mosaic", &["png"])?;
    let own = scene.shape.lipschitz();
    if let Some(w) = methods.iter().find_map(|&m| {
        let settings = sdfray_trace::Settings {
            method: m,
            ..base.options.settings.clone()
        };
        settings.conservative_warning(own)
    }) {
        eprintln!("warning: {w}");
    }

    let images: Vec<Rendered> = job::with_threads(args.trace.threads, || {
        let bar = Bar::new(methods.len() as u64, "comparing");
        let mut out = Vec::with_capacity(methods.len());
        for &m in &methods {
            bar.set_message(m.name());
            let mut options = base.options.clone();
            options.settings.method = m;
            out.push(sdfray_render::render(&scene.shape, &base.camera, &options)?);
            bar.inc(1);
        }
        Ok::<_, sdfray_render::RenderError>(out)
    })?
    .with_context(|| scene.file.clone())?;

    // One colour scale for all heatmaps: 0 to the largest count of any method.
    let quantity = args.steps_quantity.quantity();
    let map = args.colormap.map();
    let max = images
        .iter()
        .flat_map(|i| i.counts(quantity).iter().copied())
        .max()
        .unwrap_or(0)
        .max(1) as f64;
    let scale = canvas::label_scale(base.options.width);
    let panels: Vec<Panel> = methods
        .iter()
        .zip(&images)
        .map(|(&m, img)| Panel {
            label: method_label(m),
            images: vec![img.shaded(), img.heatmap(quantity, 0.0, max, map)],
        })
        .collect();
    let columns = if methods.len() <= 4 { methods.len() } else { 4 };
    let bar_width = (base.options.width * columns.min(2) as u32).max(200);
    let footer = canvas::color_bar(bar_width, quantity.name(), 0.0, max, map, scale);
    let mosaic = canvas::mosaic(&panels, Some(&footer), columns, scale);
    sdfray_render::output::write_png(&output, &mosaic)?;

    // Hit masks against the brute-force reference.
    let tape = sdfray_tape::Tape::new(&scene.shape)?;
    let frame = base.camera.frame(base.options.width, base.options.height)?;
    let reference = sdfray_trace::reference_image(&tape, &frame, &base.options.settings)?;
    let reference_hit: Vec<bool> = reference
        .iter()
        .map(|r| r.outcome == sdfray_trace::Outcome::Hit)
        .collect();
    let agreement = |img: &Rendered| {
        let hit: Vec<bool> = img
            .outcome
            .iter()
            .map(|&o| o == sdfray_trace::Outcome::Hit as u8)
            .collect();
        100.0 * sdfray_trace::mask_agreement(&hit, &reference_hit)
    };
    let first = images[0].stats.evals.mean.max(f64::MIN_POSITIVE);
    let rows: Vec<Vec<String>> = methods
        .iter()
        .zip(&images)
        .map(|(&m, img)| {
            let s = &img.stats;
            vec![
                method_label(m),
                format!("{:.2}", s.evals.mean),
                s.evals.max.to_string(),
                s.hits.to_string(),
                format!("{:.2}", agreement(img)),
                s.misses.to_string(),
                s.exhausted.to_string(),
                s.invalid.to_string(),
                format!("{:.1}", s.trace_ms),
                format!("{:.3}", s.evals.mean / first),
            ]
        })
        .collect();
    let table = markdown_table(
        &[
            "method",
            "mean evals/ray",
            "max evals",
            "hits",
            "hit mask = reference %",
            "misses",
            "exhausted",
            "invalid",
            "time ms",
            "evals vs first",
        ],
        &rows,
        1,
    );
    report::print(&format!(
        "{}: {}x{}, {} methods, mosaic {}\n\n{table}",
        scene.file,
        base.options.width,
        base.options.height,
        methods.len(),
        output.display()
    ))
}
