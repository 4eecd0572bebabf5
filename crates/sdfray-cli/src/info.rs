//! `sdfray info`: what a scene's shape is made of and what the tracers will
//! know about it.

use crate::args::{Device, InfoArgs};
use crate::job;
use crate::report::{self, markdown_table};
use anyhow::{Context, Result};
use sdfray_render::ColorParts;
use sdfray_shape::{Aabb, Shape};
use sdfray_tape::Tape;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write;

/// Counts of each node kind over the distinct nodes.
pub fn kind_counts(shape: &Shape) -> BTreeMap<&'static str, usize> {
    let mut seen = HashSet::new();
    let mut counts = BTreeMap::new();
    let mut stack = vec![shape];
    while let Some(s) = stack.pop() {
        if seen.insert(s.id()) {
            *counts.entry(s.kind()).or_insert(0) += 1;
            stack.extend(s.children());
        }
    }
    counts
}

fn vec3(v: glam::Vec3) -> String {
    let c = |x: f32| {
        if x.is_infinite() {
            if x > 0.0 {
                "inf".to_string()
            } else {
                "-inf".to_string()
            }
        } else {
            format!("{x:.4}")
        }
    };
    format!("({}, {}, {})", c(v.x), c(v.y), c(v.z))
}

fn bounds(b: &Aabb) -> String {
    if b.is_empty() {
        "empty".into()
    } else {
        format!("{} .. {}", vec3(b.min), vec3(b.max))
    }
}

pub fn run(args: &InfoArgs) -> Result<()> {
    let scene = job::load_scene(&args.scene, &args.allow_path)?;
    let shape = &scene.shape;
    let tape = Tape::new(shape).with_context(|| scene.file.clone())?;
    let parts = ColorParts::new(shape).with_context(|| scene.file.clone())?;
    let r = &scene.render;
    let cam = &scene.camera;

    let mut s = String::new();
    if let Some(path) = &args.vm {
        job::check_output(path, ".vm model", &["vm"])?;
        let text = sdfray_tape::vm::write(&tape, &format!("the shape of {}", scene.file))
            .with_context(|| scene.file.clone())?;
        std::fs::write(path, text)
            .with_context(|| format!("{}: cannot write the .vm model", path.display()))?;
    }
    let _ = writeln!(s, "scene:      {}", scene.file);
    let _ = writeln!(s, "nodes:      {} distinct", shape.node_count());
    let _ = writeln!(s, "exactness:  {}", shape.exactness().name());
    let _ = writeln!(s, "lipschitz:  {}", shape.lipschitz());
    let _ = writeln!(s, "bounds:     {}", bounds(&shape.bounds()));
    let _ = writeln!(
        s,
        "tape:       {} instructions, {} registers",
        tape.len(),
        tape.reg_count()
    );
    let _ = writeln!(
        s,
        "colours:    {} coloured parts{}",
        parts.len(),
        if parts.dropped() > 0 {
            format!(" ({} more ignored)", parts.dropped())
        } else {
            String::new()
        }
    );
    let lens = match cam.height {
        Some(h) if cam.projection == sdfray_scene::ProjectionKind::Orthographic => {
            format!("orthographic, {h} units tall")
        }
        _ => format!("fov {}°", cam.fov),
    };
    let _ = writeln!(
        s,
        "camera:     position {:?}, look_at {:?}, up {:?}, {lens}",
        cam.position,
        cam.look_at,
        cam.up_vector()
    );
    let _ = writeln!(s, "lights:     {}", scene.lights.len());
    let _ = writeln!(
        s,
        "render:     {}x{}, {}, eps {}{}, max_steps {}, normals {}{}{}",
        r.width,
        r.height,
        r.method,
        r.eps,
        if r.pixel_eps { " (pixel cone)" } else { "" },
        r.max_steps,
        r.normals,
        r.cone_tile
            .map(|t| format!(", cone tile {t}"))
            .unwrap_or_default(),
        if r.prune && r.cone_tile.is_none() {
            format!(", pruning tiles {:?}", r.prune_tiles)
        } else {
            String::new()
        }
    );
    if args.device == Device::Gpu {
        let gpu = sdfray_gpu::Gpu::new().context("--device gpu")?;
        let a = gpu.adapter();
        let _ = writeln!(
            s,
            "gpu:        {} ({}, {}{})",
            a.name,
            a.backend,
            a.device_type,
            if a.driver.is_empty() {
                String::new()
            } else {
                format!(", {}", a.driver)
            }
        );
        let _ = writeln!(
            s,
            "on the gpu: {}",
            match sdfray_gpu::lower::check(&tape) {
                Ok(()) => "the model lowers to WGSL".to_string(),
                Err(e) => e.to_string(),
            }
        );
    }
    let _ = writeln!(s);
    let mut kinds: Vec<(&str, usize)> = kind_counts(shape).into_iter().collect();
    kinds.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    let rows: Vec<Vec<String>> = kinds
        .iter()
        .map(|(k, n)| vec![k.to_string(), n.to_string()])
        .collect();
    s.push_str(&markdown_table(&["kind", "nodes"], &rows, 1));
    report::print(&s)
}
