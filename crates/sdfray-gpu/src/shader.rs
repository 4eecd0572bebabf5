//! Self-contained shaders to take into other engines: the lowered field and
//! its gradient, the chosen tracer (the same `trace.wgsl` the compute pass
//! runs, its settings baked in as constants), a camera and a small shading
//! model (Lambert key light, hemispherical ambient, sky gradient on misses).
//!
//! - [`Flavour::Wgsl`]: a WGSL module with a full-screen-triangle vertex
//!   entry `vs_main` and a fragment entry `fs_main` reading one uniform
//!   buffer, `View` at group 0, binding 0 (documented in the file).
//! - [`Flavour::Glsl`]: the same module translated by naga to GLSL 4.50
//!   (the fragment stage; the `View` uniform block at binding 0).
//! - [`Flavour::Shadertoy`]: GLSL ES with a `mainImage(out vec4, in vec2)`
//!   over `iResolution`, the scene's camera baked in: paste it into a new
//!   Shadertoy as it is.
//!
//! Shading here is deliberately smaller than `sdfray-render`'s (no shadows,
//! ambient occlusion or per-shape colours): one colour, the scene's first
//! light.

use crate::device::GpuError;
use crate::lower::{self, float_literal, Lang};
use crate::tracer::{check_settings, method_code, validate_wgsl};
use glam::Vec3;
use sdfray_tape::Tape;
use sdfray_trace::{Camera, Projection, Settings};
use std::fmt::Write as _;

/// The shading languages of [`export`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavour {
    Wgsl,
    Glsl,
    Shadertoy,
}

impl Flavour {
    pub const ALL: [Flavour; 3] = [Flavour::Wgsl, Flavour::Glsl, Flavour::Shadertoy];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Flavour::Wgsl => "wgsl",
            Flavour::Glsl => "glsl",
            Flavour::Shadertoy => "shadertoy",
        }
    }
}

/// What goes into an exported shader besides the tape and the settings.
#[derive(Debug, Clone)]
pub struct Look {
    pub camera: Camera,
    /// Direction the key light travels (towards the scene).
    pub light_direction: Vec3,
    pub color: Vec3,
    /// A line naming where the shader came from, written at its top.
    pub source: String,
}

fn v3(lang: Lang, v: Vec3) -> String {
    let ty = match lang {
        Lang::Wgsl => "vec3<f32>",
        Lang::Glsl => "vec3",
    };
    format!(
        "{ty}({}, {}, {})",
        float_literal(lang, v.x),
        float_literal(lang, v.y),
        float_literal(lang, v.z)
    )
}

/// The WGSL module of an export: everything but the entry points when
/// `entries` is false (the Shadertoy flavour writes its own).
fn wgsl_module(
    tape: &Tape,
    settings: &Settings,
    look: &Look,
    entries: bool,
) -> Result<String, GpuError> {
    lower::check_without_blobs(tape, "exported shaders")?;
    check_settings(tape, settings)?;
    if let Projection::Orthographic { .. } = look.camera.projection {
        return Err(GpuError::Unsupported(
            "exported shaders have perspective cameras only".into(),
        ));
    }
    // The camera is checked as a render would check it.
    look.camera
        .frame(1, 1)
        .map_err(sdfray_trace::TraceError::from)?;
    let l = |v: f32| float_literal(Lang::Wgsl, v);
    let (lipschitz, _) = settings.effective_lipschitz(tape);
    let global_lipschitz = sdfray_trace::usable_bound(tape.lipschitz()).unwrap_or(f32::INFINITY);
    let bounds = tape.bounds();
    // Rays are clipped to the shape's bounds as the tracers clip them.
    let margin = if bounds.is_finite() {
        1e-4 * (bounds.max - bounds.min).length() + 10.0 * settings.eps
    } else {
        0.0
    };
    let b = bounds.grown(margin);
    let finite = |v: f32| if v.is_finite() { v } else { v.signum() * 1e30 };
    let lo = Vec3::new(finite(b.min.x), finite(b.min.y), finite(b.min.z));
    let hi = Vec3::new(finite(b.max.x), finite(b.max.y), finite(b.max.z));
    let flags = u32::from(settings.keep_omega) | (u32::from(settings.force_hit) << 1);

    let mut s = String::new();
    let _ = writeln!(
        s,
        "// sdfray shader: {}\n{}\n",
        look.source,
        tracer_line(tape, settings)
    );
    s.push_str(&crate::tracer::constants());
    s.push_str(lower::prelude(Lang::Wgsl));
    s.push_str(&lower::field_functions(tape, Lang::Wgsl)?);
    s.push_str(&crate::tracer::tracer_code(tape, settings.method)?);
    let _ = write!(
        s,
        r#"
// The tracer's settings, baked in.
var<private> params: Params;

fn sdfray_setup() {{
    params.count = 1u;
    params.row_stride = 0u;
    params.method = {method}u;
    params.max_steps = {max_steps}u;
    params.flags = {flags}u;
    params.eps = {eps};
    params.eps_rel = {eps_rel};
    params.lipschitz = {lipschitz};
    params.inv_lipschitz = {inv_lipschitz};
    params.omega = {omega};
    params.beta_accelerated = {beta_acc};
    params.beta_auto = {beta_auto};
    params.kappa = {kappa};
    params.min_step = {min_step};
    params.global_lipschitz = {global_lipschitz};
    params.march_step = {march_step};
    params.refine = {refine}u;
}}

const T_MIN: f32 = {t_min};
const T_MAX: f32 = {t_max};
const BOUNDS_MIN: vec3<f32> = {lo};
const BOUNDS_MAX: vec3<f32> = {hi};
const LIGHT_DIRECTION: vec3<f32> = {light};
const SURFACE_COLOR: vec3<f32> = {color};

// The ray's range inside the bounds (slab test); x > y when it misses.
fn sdfray_clip(o: vec3<f32>, d: vec3<f32>) -> vec2<f32> {{
    let inv = 1.0 / d;
    let a = (BOUNDS_MIN - o) * inv;
    let b = (BOUNDS_MAX - o) * inv;
    let lo = min(a, b);
    let hi = max(a, b);
    let t0 = max(max(lo.x, lo.y), max(lo.z, T_MIN));
    let t1 = min(min(hi.x, hi.y), min(hi.z, T_MAX));
    return vec2<f32>(t0, t1);
}}

fn sdfray_sky(d: vec3<f32>) -> vec3<f32> {{
    let u = clamp(d.y * 0.5 + 0.5, 0.0, 1.0);
    return mix(vec3<f32>(0.85, 0.87, 0.9), vec3<f32>(0.45, 0.6, 0.85), u);
}}

// Colour of the pixel at `pixel` (pixels from the top-left corner, centres
// at +0.5) of a `resolution`-sized image seen by the camera at `position`
// looking at `look_at` (vertical field of view `fov_degrees`).
fn sdfray_pixel(pixel: vec2<f32>, resolution: vec2<f32>, position: vec3<f32>,
                look_at: vec3<f32>, up: vec3<f32>, fov_degrees: f32) -> vec4<f32> {{
    sdfray_setup();
    let forward = normalize(look_at - position);
    let right = normalize(cross(forward, normalize(up)));
    let cam_up = cross(right, forward);
    let scale = 2.0 * tan(radians(fov_degrees) * 0.5) / resolution.y;
    let sx = (pixel.x - 0.5 * resolution.x) * scale;
    let sy = (0.5 * resolution.y - pixel.y) * scale;
    let d = normalize(forward + right * sx + cam_up * sy);
    let range = sdfray_clip(position, d);
    if (range.x > range.y) {{
        return vec4<f32>(sdfray_sky(d), 1.0);
    }}
    trace_any(position, d, range.x, range.y);
    if (ray.outcome != HIT) {{
        return vec4<f32>(sdfray_sky(d), 1.0);
    }}
    let p = position + d * ray.t_hit;
    var n = normalize(sdf_gradient(p).xyz);
    if (dot(n, d) > 0.0) {{
        n = -n;
    }}
    let to_light = -normalize(LIGHT_DIRECTION);
    let diffuse = max(dot(n, to_light), 0.0);
    let ambient = 0.25 + 0.15 * n.y;
    let h = normalize(to_light - d);
    let highlight = 0.25 * pow(max(dot(n, h), 0.0), 48.0);
    let c = SURFACE_COLOR * (diffuse + ambient) + vec3<f32>(highlight);
    // Gamma 2.2 for display.
    return vec4<f32>(pow(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2)), 1.0);
}}
"#,
        method = method_code(settings.method).unwrap_or(0),
        max_steps = settings.max_steps,
        eps = l(settings.eps),
        eps_rel = l(settings.eps_rel),
        lipschitz = l(lipschitz),
        inv_lipschitz = l(1.0 / lipschitz),
        omega = l(settings.omega),
        beta_acc = l(settings.beta_accelerated),
        beta_auto = l(settings.beta_auto),
        kappa = l(settings.kappa),
        min_step = l(settings.min_step),
        global_lipschitz = l(global_lipschitz),
        march_step = l(settings.march_step),
        refine = crate::tracer::refine_code(settings.refine),
        t_min = l(settings.t_min),
        t_max = l(settings.t_max),
        lo = v3(Lang::Wgsl, lo),
        hi = v3(Lang::Wgsl, hi),
        light = v3(Lang::Wgsl, look.light_direction),
        color = v3(Lang::Wgsl, look.color),
    );
    if entries {
        let c = &look.camera;
        let _ = write!(
            s,
            r#"
// Uniforms (group 0, binding 0). The scene's camera: position {pos},
// look_at {at}, up {up}, fov {fov}°.
struct View {{
    // Image size in pixels.
    resolution: vec2<f32>,
    // Vertical field of view, degrees.
    fov_degrees: f32,
    pad: f32,
    // Camera position, the point it looks at, its up direction (w unused).
    position: vec4<f32>,
    look_at: vec4<f32>,
    up: vec4<f32>,
}}

@group(0) @binding(0) var<uniform> view: View;

// A full-screen triangle: draw 3 vertices, no vertex buffers.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {{
    return sdfray_pixel(frag.xy, view.resolution, view.position.xyz, view.look_at.xyz,
                        view.up.xyz, view.fov_degrees);
}}
"#,
            pos = c.position,
            at = c.look_at,
            up = c.up,
            fov = c.fov,
        );
    } else {
        // Only so naga keeps `sdfray_pixel`: the Shadertoy flavour replaces it.
        s.push_str(
            "\n@fragment\nfn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {\n    \
             return sdfray_pixel(frag.xy, vec2<f32>(1.0), vec3<f32>(0.0, 0.0, 4.0), vec3<f32>(0.0), \
             vec3<f32>(0.0, 1.0, 0.0), 45.0);\n}\n",
        );
    }
    Ok(s)
}

/// GLSL from a validated WGSL module, by naga, for the fragment entry.
fn to_glsl(module: &naga::Module, version: naga::back::glsl::Version) -> Result<String, GpuError> {
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(module)
    .map_err(|e| GpuError::Device(format!("the exported shader does not validate: {e}")))?;
    // The `View` uniform at binding 0, written as `layout(binding = 0)`.
    let mut binding_map = naga::back::glsl::BindingMap::default();
    binding_map.insert(
        naga::ResourceBinding {
            group: 0,
            binding: 0,
        },
        0,
    );
    let options = naga::back::glsl::Options {
        version,
        writer_flags: naga::back::glsl::WriterFlags::empty(),
        binding_map,
        ..Default::default()
    };
    let pipeline = naga::back::glsl::PipelineOptions {
        shader_stage: naga::ShaderStage::Fragment,
        entry_point: "fs_main".into(),
        multiview: None,
    };
    let mut out = String::new();
    let mut writer = naga::back::glsl::Writer::new(
        &mut out,
        module,
        &info,
        &options,
        &pipeline,
        naga::proc::BoundsCheckPolicies::default(),
    )
    .map_err(|e| GpuError::Device(format!("translating to GLSL: {e}")))?;
    writer
        .write()
        .map_err(|e| GpuError::Device(format!("translating to GLSL: {e}")))?;
    Ok(out)
}

/// A self-contained shader for `tape` traced with `settings` (a method the
/// GPU runs), seen as `look` says, in `flavour`.
pub fn export(
    tape: &Tape,
    settings: &Settings,
    look: &Look,
    flavour: Flavour,
) -> Result<String, GpuError> {
    match flavour {
        Flavour::Wgsl => {
            let src = wgsl_module(tape, settings, look, true)?;
            validate_wgsl(&src).map_err(|e| {
                GpuError::Device(format!("the exported shader does not validate:\n{e}"))
            })?;
            Ok(src)
        }
        Flavour::Glsl => {
            let src = wgsl_module(tape, settings, look, true)?;
            let module = validate_wgsl(&src).map_err(|e| {
                GpuError::Device(format!("the exported shader does not validate:\n{e}"))
            })?;
            let glsl = to_glsl(&module, naga::back::glsl::Version::Desktop(450))?;
            Ok(format!(
                "// sdfray shader: {} (GLSL 4.50 fragment stage, translated from WGSL by naga).\n\
                 {}\n\
                 // Uniform block `View` at binding 0: resolution (vec2), fov_degrees (float),\n\
                 // pad, position, look_at, up (vec4, w unused); draw a full-screen triangle.\n{glsl}",
                look.source,
                tracer_line(tape, settings)
            ))
        }
        Flavour::Shadertoy => {
            let src = wgsl_module(tape, settings, look, false)?;
            let module = validate_wgsl(&src).map_err(|e| {
                GpuError::Device(format!("the exported shader does not validate:\n{e}"))
            })?;
            let glsl = to_glsl(
                &module,
                naga::back::glsl::Version::Embedded {
                    version: 300,
                    is_webgl: true,
                },
            )?;
            shadertoy(&glsl, look, &tracer_line(tape, settings))
        }
    }
}

/// The header line naming the tracer and its settings, in every flavour.
fn tracer_line(tape: &Tape, settings: &Settings) -> String {
    format!(
        "// tracer `{}`{}, eps {}, max_steps {}, t_max {}; {} tape instructions.",
        settings.method.name(),
        settings
            .refine
            .map_or(String::new(), |r| format!(", refiner `{}`", r.name())),
        settings.eps,
        settings.max_steps,
        settings.t_max,
        tape.len()
    )
}

/// Turns naga's GLSL ES fragment shader into a Shadertoy image pass: its
/// header, output declaration and `main` give way to a `mainImage` that
/// calls `sdfray_pixel` with the scene's camera (Shadertoy's `fragCoord`
/// starts at the bottom-left corner; sdfray's pixels at the top-left).
fn shadertoy(glsl: &str, look: &Look, tracer: &str) -> Result<String, GpuError> {
    let main_at = glsl
        .find("void main()")
        .ok_or_else(|| GpuError::Device("naga wrote no main function".into()))?;
    let mut body = String::new();
    for line in glsl[..main_at].lines() {
        let t = line.trim_start();
        // Shadertoy provides the version, precisions and its own output.
        if t.starts_with("#version")
            || t.starts_with("precision ")
            || t.starts_with("layout(location = 0) out")
        {
            continue;
        }
        body.push_str(line);
        body.push('\n');
    }
    if !body.contains("sdfray_pixel(") {
        return Err(GpuError::Device(
            "naga renamed sdfray_pixel: cannot write the Shadertoy entry".into(),
        ));
    }
    let c = &look.camera;
    let g = |v: Vec3| v3(Lang::Glsl, v);
    Ok(format!(
        "// sdfray shader for Shadertoy: {}\n{tracer}\n// Paste into a new shader's Image tab. The camera is the scene's; change the\n\
         // arguments of sdfray_pixel in mainImage to move it.\n\n{body}\n\
         void mainImage(out vec4 fragColor, in vec2 fragCoord) {{\n    \
         vec2 pixel = vec2(fragCoord.x, iResolution.y - fragCoord.y);\n    \
         fragColor = sdfray_pixel(pixel, iResolution.xy, {}, {}, {}, {});\n}}\n",
        look.source,
        g(c.position),
        g(c.look_at),
        g(c.up),
        float_literal(Lang::Glsl, c.fov),
    ))
}
