//! The lowering without a GPU: every opcode is lowered (or refused by name),
//! and every generated shader validates with naga (WGSL, and GLSL through
//! naga's GLSL front end).

use sdfray_gpu::lower::{self, Lang, LowerError};
use sdfray_gpu::validate_wgsl;
use sdfray_tape::{Op, Tape};
use sdfray_trace::Method;
use std::path::Path;

fn validate_glsl(src: &str) -> Result<(), String> {
    let mut frontend = naga::front::glsl::Frontend::default();
    let module = frontend
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Compute),
            src,
        )
        .map_err(|e| e.emit_to_string(src))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(src))?;
    Ok(())
}

/// Parameters for any opcode: plausible values in every slot.
const PARAMS: [f32; 8] = [0.8, 0.6, 0.5, 0.1, 0.3, 0.2, 1.5, 0.25];

#[test]
fn every_opcode_is_lowered_or_refused_by_name() {
    let mut lowered = 0;
    for op in Op::ALL {
        let params = if op == Op::Repeat {
            vec![2.0, 0.5, f32::INFINITY]
        } else {
            PARAMS.to_vec()
        };
        match lower::lower_op(op, &params, Lang::Wgsl) {
            Ok(body) => {
                assert!(lower::supported(op));
                let src = format!(
                    "{}fn op(a: f32, b: f32, c: f32) -> f32 {{\n{body}}}\n",
                    lower::prelude(Lang::Wgsl)
                );
                validate_wgsl(&src).unwrap_or_else(|e| panic!("{}: {e}\n{src}", op.name()));
                let glsl = lower::lower_op(op, &params, Lang::Glsl).unwrap();
                let src = format!(
                    "#version 450\nlayout(local_size_x = 1) in;\n{}float op(float a, float b, float c) {{\n{glsl}}}\nvoid main() {{ op(1.0, 2.0, 3.0); }}\n",
                    lower::prelude(Lang::Glsl)
                );
                validate_glsl(&src).unwrap_or_else(|e| panic!("{}: {e}\n{src}", op.name()));
                lowered += 1;
            }
            Err(LowerError::Unsupported { op: name, .. }) => {
                assert_eq!(name, op.name());
                assert!(!lower::supported(op), "{name} refused but marked supported");
            }
            Err(e) => panic!("{}: {e}", op.name()),
        }
    }
    // Only the two ops over side tables are refused alone: blob sets lower
    // inside a tape (`blob_sets_lower_with_their_buffers`), grids not yet.
    assert_eq!(lowered, Op::ALL.len() - 2);
    assert!(!lower::supported(Op::Blobs) && !lower::supported(Op::Grid));
}

#[test]
fn blob_sets_lower_with_their_buffers() {
    use sdfray_shape::{Falloff, Shape, Skeleton};
    let skeleton = |x: f32| Skeleton {
        a: glam::Vec3::new(x, 0.0, 0.0),
        b: glam::Vec3::new(x, 0.5, 0.0),
        radius: 1.0,
        energy: 1.0,
    };
    let a = Shape::blobs(
        (0..9).map(|i| skeleton(i as f32 * 0.3)).collect(),
        Falloff::Cubic,
        0.5,
    )
    .unwrap();
    let b = Shape::blobs(vec![skeleton(-1.0)], Falloff::Cauchy, 0.3).unwrap();
    let tape = Tape::new(&a.union(&b.translate(glam::Vec3::Y).unwrap())).unwrap();
    assert!(lower::has_blobs(&tape));
    let buffers = lower::blob_buffers(&tape);
    // Two vec4 a node and a skeleton; three words a node and one a skeleton.
    let (nodes, skeletons): (usize, usize) = tape
        .tables()
        .blobs
        .iter()
        .map(|s| (s.nodes.len(), s.skeletons.len()))
        .fold((0, 0), |(n, k), (a, b)| (n + a, k + b));
    assert_eq!(buffers.floats.len(), 2 * (nodes + skeletons));
    assert_eq!(buffers.ints.len(), 3 * nodes + skeletons);
    let src = format!(
        "{}{}{}",
        lower::prelude(Lang::Wgsl),
        lower::blobs_prelude(),
        lower::field_functions(&tape, Lang::Wgsl).unwrap()
    );
    assert_eq!(src.matches("sdf_blobs(vec3").count(), 4, "{src}");
    validate_wgsl(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
    let src = sdfray_gpu::tracer_shader(&tape, Method::MarchBisect).unwrap();
    validate_wgsl(&src).unwrap_or_else(|e| panic!("{e}"));
    // The segment bound has them (`di_blobs`; the set of the world point,
    // `a`, also `di_blobs_world`); GLSL does not.
    let seg = lower::segment_function(&tape).unwrap();
    assert_eq!(seg.matches("di_blobs(").count(), 2, "{seg}");
    assert_eq!(seg.matches("di_blobs_world(").count(), 1, "{seg}");
    let src = sdfray_gpu::tracer_shader(&tape, Method::Segment).unwrap();
    validate_wgsl(&src).unwrap_or_else(|e| panic!("{e}"));
    let e = lower::field_functions(&tape, Lang::Glsl).unwrap_err();
    assert!(e.to_string().contains("`blobs`"), "{e}");
}

#[test]
fn a_finite_repeat_count_clamps_and_an_infinite_one_does_not() {
    let finite = lower::lower_op(Op::Repeat, &[2.0, 0.5, 3.0], Lang::Wgsl).unwrap();
    let infinite = lower::lower_op(Op::Repeat, &[2.0, 0.5, f32::INFINITY], Lang::Wgsl).unwrap();
    assert!(
        finite.contains("3.0f") && finite.contains("(-3.0f)"),
        "{finite}"
    );
    assert!(!infinite.contains("sdf_inf"), "{infinite}");
}

#[test]
fn literals_read_back_exactly() {
    for v in [
        0.1f32,
        1.0,
        -2.5,
        1e-7,
        3.4028235e38,
        1.1754944e-38,
        0.9999,
        -0.0,
    ] {
        let s = lower::float_literal(Lang::Wgsl, v);
        let digits = s
            .trim_start_matches('(')
            .trim_end_matches(')')
            .trim_end_matches('f');
        assert_eq!(digits.parse::<f32>().unwrap().to_bits(), v.to_bits(), "{s}");
    }
    assert_eq!(lower::float_literal(Lang::Wgsl, f32::INFINITY), "sdf_inf()");
    assert_eq!(lower::float_literal(Lang::Glsl, 2.0), "2.0");
}

fn suite() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/suite");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn the_tracer_and_field_shaders_of_every_suite_scene_validate_or_are_refused_by_name() {
    let mut validated = 0;
    for path in suite() {
        let scene = sdfray_scene::load(&path).unwrap();
        let tape = Tape::new(&scene.shape).unwrap();
        match lower::field_functions(&tape, Lang::Wgsl) {
            Ok(field) => {
                for method in [Method::AutoRelaxed, Method::Segment] {
                    let src = sdfray_gpu::tracer_shader(&tape, method).unwrap();
                    validate_wgsl(&src).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                }
                let glsl = lower::field_functions(&tape, Lang::Glsl).unwrap();
                let src = format!(
                    "#version 450\nlayout(local_size_x = 1) in;\n{}{glsl}\nvoid main() {{ sdf_gradient(vec3(0.1, 0.2, 0.3)); }}\n",
                    lower::prelude(Lang::Glsl)
                );
                validate_glsl(&src).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert!(field.contains("fn sdf_field") && field.contains("fn sdf_gradient"));
                validated += 1;
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("`blobs`") || msg.contains("`grid`"),
                    "{}: {msg}",
                    path.display()
                );
            }
        }
    }
    assert!(validated >= 4, "{validated} suite scenes lowered");
}
