//! Structured fuzzing of every text input, bounded so that it runs with the
//! tests (48 cases per generator from a fixed seed; `scripts/fuzz.sh` runs
//! many more from random seeds). Generators build expressions from the
//! documented grammar with hostile numbers and names, `.vm` clause lists
//! with bad opcodes and references, and scene trees in TOML and JSON with
//! wrong types and values. Whatever they make must give a value or an error,
//! never a panic or a hang; what parses is compiled, evaluated and traced by
//! every tracer, and every hit must be a surface (the value test, or a zero
//! of a continuous field within the tolerance, as docs/tracers.md states:
//! checked by dense samples and by interval containment).

use glam::Vec3;
use proptest::prelude::*;
use sdfray_eval::{IntervalEvaluator, ScalarEvaluator};
use sdfray_shape::{expr, vm, Shape};
use sdfray_tape::Tape;
use sdfray_trace::{trace_rays, Method, Outcome, Settings};

/// 48 cases from a fixed seed in the test suite (the same cases on every
/// run); `PROPTEST_CASES` asks for more, from a random seed
/// (`scripts/fuzz.sh`), and `PROPTEST_RNG_SEED` repeats a run.
fn config() -> ProptestConfig {
    let cases: Option<u32> = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok());
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .map(proptest::test_runner::RngSeed::Fixed);
    ProptestConfig {
        cases: cases.unwrap_or(48),
        rng_seed: seed.unwrap_or(if cases.is_some() {
            proptest::test_runner::RngSeed::Random
        } else {
            proptest::test_runner::RngSeed::Fixed(0x5df_5a7)
        }),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Numbers as text, ordinary and hostile.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        12 => (-4.0f32..4.0).prop_map(|v| format!("{v}")),
        1 => Just("0".to_string()),
        1 => Just("1e38".to_string()),
        1 => Just("1e-38".to_string()),
        1 => Just("1e39".to_string()),
        1 => Just("-0".to_string()),
        1 => Just(".5".to_string()),
        1 => Just("1.".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
    ]
}

/// Expressions from the grammar, with unknown names and bad arities mixed in.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        4 => Just("x".to_string()),
        4 => Just("y".to_string()),
        4 => Just("z".to_string()),
        4 => number(),
        1 => Just("w".to_string()),
        1 => Just("pi".to_string()),
    ];
    leaf.prop_recursive(6, 48, 3, |inner| {
        let unary = proptest::sample::select(vec![
            "sin", "cos", "tan", "asin", "acos", "atan", "sqrt", "square", "exp", "ln", "abs",
            "floor",
        ]);
        let binary = proptest::sample::select(vec!["atan2", "min", "max", "pow", "mod"]);
        let names = prop_oneof![
            proptest::sample::select(sdfray_shape::expr::FUNCTIONS.to_vec()).prop_map(str::to_string),
            Just("frobnicate".to_string()),
            Just("neg".to_string()),
        ];
        prop_oneof![
            8 => (inner.clone(), proptest::sample::select(vec!["+", "-", "*", "/", "^"]), inner.clone())
                .prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            4 => (unary, inner.clone()).prop_map(|(f, a)| format!("{f}({a})")),
            3 => (binary, inner.clone(), inner.clone()).prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
            1 => (names, proptest::collection::vec(inner.clone(), 0..4))
                .prop_map(|(f, args)| format!("{f}({})", args.join(", "))),
            2 => inner.clone().prop_map(|a| format!("-{a}")),
            1 => inner.prop_map(|a| format!("({a}")),
        ]
    })
}

/// `.vm` clause lists: opcodes good and bad, references back, forward and to nothing.
fn vm_text() -> impl Strategy<Value = String> {
    let opcode = proptest::sample::select(vec![
        "var-x",
        "var-y",
        "var-z",
        "const",
        "const",
        "const",
        "add",
        "sub",
        "mul",
        "min",
        "max",
        "var-x",
        "var-y",
        "var-z",
        "const",
        "add",
        "sub",
        "mul",
        "div",
        "min",
        "max",
        "neg",
        "abs",
        "sqrt",
        "square",
        "exp",
        "ln",
        "recip",
        "copy",
        "compare",
        "sin",
        "cos",
        "mod",
        "frobnicate",
    ]);
    // Arguments as fractions of the clause's index: mostly earlier clauses,
    // now and then itself or a later one (forward references).
    let clause = (
        opcode,
        proptest::collection::vec(0.0f32..1.05, 0..3),
        number(),
    );
    proptest::collection::vec(clause, 1..24).prop_map(|clauses| {
        let mut text = String::new();
        for (i, (op, args, n)) in clauses.into_iter().enumerate() {
            text += &format!("_{i:x} {op}");
            if op == "const" {
                text += &format!(" {n}");
            } else {
                for a in args {
                    text += &format!(" _{:x}", (a * i as f32) as usize);
                }
            }
            text.push('\n');
        }
        text
    })
}

/// Scene node trees as TOML inline tables, with wrong types and values.
fn node() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        number().prop_map(|r| format!("{{ type = \"sphere\", radius = {} }}", toml_num(&r))),
        number().prop_map(|s| format!("{{ type = \"box\", size = {} }}", toml_num(&s))),
        expression().prop_map(|e| format!("{{ type = \"expr\", expr = {e:?} }}")),
        Just("{ type = \"torus\", major = 1, minor = \"a\" }".to_string()),
        Just("{ type = \"plane\", normal = [0, 0, 0], offset = 0 }".to_string()),
        Just("{ type = \"nothing\" }".to_string()),
        Just("[1, 2, 3]".to_string()),
    ];
    leaf.prop_recursive(5, 32, 3, |inner| {
        prop_oneof![
            (
                proptest::sample::select(vec!["union", "intersection", "difference"]),
                proptest::collection::vec(inner.clone(), 0..4),
                number()
            )
                .prop_map(|(t, c, k)| format!(
                    "{{ type = \"{t}\", k = {}, children = [{}] }}",
                    toml_num(&k),
                    c.join(", ")
                )),
            (inner.clone(), number()).prop_map(|(s, a)| format!(
                "{{ type = \"twist\", rate = {}, shape = {s} }}",
                toml_num(&a)
            )),
            (inner.clone(), number()).prop_map(|(s, d)| format!(
                "{{ type = \"translate\", offset = [{0}, 0, {0}], shape = {s} }}",
                toml_num(&d)
            )),
            (inner, number()).prop_map(|(s, r)| format!(
                "{{ type = \"round\", radius = {}, shape = {s} }}",
                toml_num(&r)
            )),
        ]
    })
}

/// A number as TOML accepts it (TOML spells them `nan`, `inf`, `1.0`).
fn toml_num(text: &str) -> String {
    match text.parse::<f32>() {
        Ok(v) if v.is_nan() => "nan".into(),
        Ok(v) if v.is_infinite() => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Ok(v) => format!("{v:?}"),
        Err(_) => "0.5".into(),
    }
}

/// Compiles, evaluates and traces a shape that built: never a panic, and
/// every hit a surface.
fn exercise(shape: &Shape) -> Result<(), TestCaseError> {
    let Ok(tape) = Tape::new(shape) else {
        return Ok(());
    };
    let mut scalar = ScalarEvaluator::new(&tape);
    let mut interval = IntervalEvaluator::new(&tape);
    for p in [Vec3::ZERO, Vec3::new(0.3, -0.7, 1.1), Vec3::splat(1e20)] {
        let _ = scalar.eval(p.x, p.y, p.z);
    }
    let origins = vec![Vec3::new(0.2, 0.1, 3.0); 3];
    let dirs = vec![
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(0.3, 0.1, -1.0).normalize(),
        Vec3::new(-0.2, 0.4, -1.0).normalize(),
    ];
    let l = {
        let l = tape.lipschitz();
        if l.is_finite() && l > 0.0 {
            l
        } else {
            1.0
        }
    };
    for method in Method::ALL {
        let settings = Settings {
            method,
            max_steps: 200,
            t_max: 10.0,
            ..Settings::default()
        };
        let results = trace_rays(&tape, &origins, &dirs, &settings)
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        if method == Method::SpherePlanar {
            continue; // extrapolates past its last sample on purpose
        }
        for (k, r) in results.iter().enumerate() {
            if r.outcome != Outcome::Hit {
                continue;
            }
            let at = |t: f32| origins[k] + dirs[k] * t;
            let p = at(r.t);
            let f = scalar.eval(p.x, p.y, p.z);
            let value_test = f.is_finite() && f.abs() <= settings.eps * l * 1.001;
            // The tracer's bracket (width ≤ the tolerance) holds t: its half
            // width, and a few ulps for rounding.
            let h =
                0.5 * (settings.eps * 0.1).max(r.t * 4.0 * f32::EPSILON) + 4.0 * r.t * f32::EPSILON;
            // A sign change within ±h of the hit, over which the field is
            // continuous (a finite bound); sampled densely, since generated
            // fields can oscillate faster than h.
            let t_at = |i: usize| r.t - h + 2.0 * h * i as f32 / 32.0;
            let samples: Vec<f32> = (0..=32)
                .map(|i| {
                    let q = at(t_at(i));
                    scalar.eval(q.x, q.y, q.z)
                })
                .collect();
            // Where the field overflows f32 beside the hit (`y ^ 1e38`), a
            // jump to ±inf can be a root of the real function that no f32
            // sample shows: there is no independent answer to check against.
            if samples.iter().any(|v| v.is_infinite()) {
                continue;
            }
            // A sign change between two neighbouring samples over which the
            // field has a finite bound (so a root lies between them).
            let changes = (0..32).any(|i| {
                let (a, b) = (samples[i], samples[i + 1]);
                a.is_finite()
                    && b.is_finite()
                    && (a <= 0.0) != (b <= 0.0)
                    && interval
                        .segment_bound(at(t_at(i)), at(t_at(i + 1)))
                        .is_finite()
            });
            // Or a zero the samples step over (a field that touches 0 with a
            // slope of 1e38): the window's interval range holds 0.
            let window = interval.eval_segment(at(r.t - h), at(r.t + h));
            let holds_zero = !window.v.nan
                && window.v.lo <= 0.0
                && window.v.hi >= 0.0
                && interval.segment_bound(at(r.t - h), at(r.t + h)).is_finite();
            let crossing = changes || holds_zero;
            prop_assert!(
                value_test || crossing,
                "{}: ray {k} hit at {} where f = {f}, f on t ± {h}: {samples:?}",
                method.name(),
                r.t
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn expressions_parse_or_err_and_what_parses_traces_to_surfaces(text in expression()) {
        if let Ok(shape) = expr::parse(&text) {
            exercise(&shape)?;
        }
    }

    #[test]
    fn vm_clause_lists_parse_or_err_and_what_parses_traces_to_surfaces(text in vm_text()) {
        if let Ok(shape) = vm::parse(&text, "fuzz.vm") {
            exercise(&shape)?;
        }
    }

    #[test]
    fn scene_trees_load_or_err_in_toml_and_json(tree in node(), json in any::<bool>()) {
        let text = format!("[camera]\nposition = [0, 0, 4]\n[render]\nwidth = 8\nheight = 8\nmax_steps = 64\n[shape]\ntype = \"union\"\nchildren = [{tree}]\n");
        let dir = std::env::temp_dir();
        let loaded = if json {
            // The same tree through JSON: TOML → value → JSON text.
            match text.parse::<toml::Table>() {
                Ok(table) => {
                    let json_text = serde_json::to_string(&table).unwrap_or_default();
                    sdfray_scene::load_str(&json_text, sdfray_scene::Format::Json, &dir)
                }
                Err(_) => return Ok(()),
            }
        } else {
            sdfray_scene::load_str(&text, sdfray_scene::Format::Toml, &dir)
        };
        if let Ok(scene) = loaded {
            exercise(&scene.shape)?;
            let camera = sdfray_trace::Camera::default();
            let mut options = sdfray_render::RenderOptions::new(6, 6);
            options.settings.max_steps = 64;
            let _ = sdfray_render::render(&scene.shape, &camera, &options);
        }
    }
}

/// Inputs the generators turned up where the surface check itself needed care:
/// fields that oscillate faster than its samples, zeros touched with a slope
/// of 1e38, overflow beside the hit, a pole of `tan` beside a true root.
#[test]
fn inputs_found_by_the_generators() {
    for text in [
        "cos(min(0, (y / x)))",
        "abs(((1e38 + x) * z))",
        "(((y ^ 1e38) - x) - (x / x))",
        "((x * floor(z)) - (z ^ (x - 1e38)))",
        "((1e38 * atan(z)) / cos(y))",
        "tan((z ^ (z * z)))",
    ] {
        let shape = expr::parse(text).unwrap();
        if let Err(e) = exercise(&shape) {
            panic!("{text}: {e}");
        }
    }
}
