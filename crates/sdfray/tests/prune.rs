//! Spatial pruning against tracing without it, and against brute force, on
//! every scene of `scenes/suite`, the CLI's golden scene (unbounded) and the
//! colonnade and tanglecube models.
//!
//! - Soundness: no pixel whose first hit a dense march of the full tape
//!   finds starts past that hit, and no pixel pruning proved empty has one.
//! - Agreement: every tracer gives the same outcome with and without
//!   pruning on at least 99.99 % of pixels, and depths within its tolerance.

use glam::Vec3;
use sdfray_eval::ScalarEvaluator;
use sdfray_scene::LoadedScene;
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{
    prune_starts, reference_image, trace_image, Camera, CameraFrame, Method, Outcome, Projection,
    RayResult, Settings,
};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Case {
    name: String,
    tape: Tape,
    camera: Camera,
    settings: Settings,
}

fn camera_of(scene: &LoadedScene) -> Camera {
    scene
        .camera
        .to_trace()
        .expect("the suite's cameras are valid")
}

/// The suite's scenes with their cameras and limits, and two `.vm` models
/// clipped to [-1, 1]³ seen from +z as Fidget sees them.
fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("scenes/suite"))
        .expect("scenes/suite")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    // An unbounded scene (a ground plane): rays start where they enter the
    // bounds, in any depth chunk.
    files.push(root().join("crates/sdfray-cli/tests/golden/scene.toml"));
    for f in files {
        let scene = sdfray_scene::load(&f).expect("suite scene loads");
        let settings = Settings {
            eps: scene.render.eps,
            max_steps: scene.render.max_steps,
            t_min: scene.render.t_min,
            t_max: scene.render.t_max,
            ..Settings::default()
        };
        out.push(Case {
            name: f
                .to_string_lossy()
                .rsplit('/')
                .take(2)
                .collect::<Vec<_>>()
                .join(" in "),
            tape: Tape::new(&scene.shape).expect("compiles"),
            camera: camera_of(&scene),
            settings,
        });
    }
    for model in ["colonnade.vm", "tanglecube.vm"] {
        let text =
            std::fs::read_to_string(root().join("crates/sdfray-eval/tests/data").join(model))
                .expect("model");
        let shape = sdfray_shape::vm::parse(&text, model)
            .expect("parses")
            .intersection(&Shape::cube(Vec3::splat(2.0)).unwrap(), 0.0)
            .unwrap();
        // Fidget's view exactly: orthographic, from +z, over [-1, 1]².
        out.push(Case {
            name: format!("{model} (orthographic)"),
            tape: Tape::new(&shape).expect("compiles"),
            camera: Camera {
                position: Vec3::new(0.0, 0.0, 3.0),
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                fov: 45.0,
                projection: Projection::Orthographic { height: 2.0 },
            },
            settings: Settings {
                t_max: 8.0,
                ..Settings::default()
            },
        });
        out.push(Case {
            name: model.into(),
            tape: Tape::new(&shape).expect("compiles"),
            camera: Camera {
                position: Vec3::new(0.0, 0.0, 4.0),
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                fov: 30.0,
                projection: Projection::Perspective,
            },
            settings: Settings {
                t_max: 8.0,
                ..Settings::default()
            },
        });
    }
    out
}

#[test]
fn no_first_hit_lies_before_a_pixels_start() {
    for case in cases() {
        let frame = case.camera.frame(96, 80).unwrap();
        let reference = reference_image(&case.tape, &frame, &case.settings).unwrap();
        for tiles in [vec![64, 16, 8], vec![16, 4], vec![5]] {
            let starts = prune_starts(&case.tape, &frame, &case.settings, &tiles).unwrap();
            let (mut checked, mut skipped) = (0, 0);
            for (i, (r, &s)) in reference.iter().zip(&starts).enumerate() {
                if r.outcome != Outcome::Hit {
                    continue;
                }
                assert!(
                    s <= r.t,
                    "{} {tiles:?}: pixel {i} starts at {s}, past its first hit at {}",
                    case.name,
                    r.t
                );
                checked += 1;
                skipped += usize::from(s > case.settings.t_min);
            }
            assert!(checked > 0, "{}: the reference hits nothing", case.name);
            // Pruning did skip something (else this test shows nothing).
            assert!(
                skipped * 2 > checked,
                "{} {tiles:?}: only {skipped} of {checked} hit pixels start late",
                case.name
            );
        }
    }
}

/// Pixels whose outcome changes with pruning are acceptable where the pruned
/// one agrees with brute force (a dense march that needs a sign change), or
/// where it is a hit by the value test of a ray that grazes the surface
/// within ε without crossing it (whether such a ray is reported depends on
/// where its samples fall). At most 1 pixel in 10⁴ may change otherwise.
/// Heuristic configurations must agree with brute force at least as often
/// with pruning as without.
fn agree(
    case: &Case,
    frame: &CameraFrame,
    reference: &[RayResult],
    method: Method,
    (a, b): (&[RayResult], &[RayResult]),
) {
    let mut scalar = ScalarEvaluator::new(&case.tape);
    let (lipschitz, _) = case.settings.effective_lipschitz(&case.tape);
    let width = frame.width as usize;
    let (mut changed, mut grazing, mut wrong) = (0, 0, 0);
    for i in 0..a.len() {
        if a[i].outcome == b[i].outcome {
            continue;
        }
        changed += 1;
        let hit = a[i].outcome == Outcome::Hit;
        if hit == (reference[i].outcome == Outcome::Hit) {
            continue;
        }
        let d = frame.pixel_direction((i % width) as u32, (i / width) as u32);
        let p = frame.position + d * a[i].t;
        if hit && scalar.eval(p.x, p.y, p.z).abs() <= case.settings.eps * lipschitz {
            grazing += 1;
            continue;
        }
        wrong += 1;
    }
    let settings = Settings {
        method,
        ..case.settings.clone()
    };
    let conservative = method.is_conservative()
        && settings
            .conservative_warning(case.tape.lipschitz())
            .is_none();
    if !conservative {
        // A heuristic (by method, or dividing by an assumed bound) may skip
        // surfaces from any start: pruning must not make it worse overall.
        let right = |r: &[RayResult]| {
            r.iter()
                .zip(reference)
                .filter(|(x, y)| (x.outcome == Outcome::Hit) == (y.outcome == Outcome::Hit))
                .count()
        };
        assert!(
            right(a) as f64 >= right(b) as f64 - 1e-4 * a.len() as f64,
            "{} {}: pruned agrees with brute force on {} pixels, unpruned on {}",
            case.name,
            method.name(),
            right(a),
            right(b)
        );
        return;
    }
    assert!(
        wrong as f64 <= 1e-4 * a.len() as f64,
        "{} {}: {wrong} of {} pixels change outcome with pruning against brute force \
         ({changed} change, {grazing} of them grazing hits)",
        case.name,
        method.name(),
        a.len()
    );
    assert!(
        (grazing as f64) < 0.01 * a.len() as f64,
        "{} {}: {grazing} grazing hits change",
        case.name,
        method.name()
    );
    let eps = case.settings.eps;
    let mut grazing_depths = 0;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x.outcome == Outcome::Hit && y.outcome == Outcome::Hit {
            // Both are within the tolerance of the surface; along the ray
            // that is a few ε at all but grazing angles.
            let tol = 50.0 * eps + 1e-5 * x.t;
            if (x.t - y.t).abs() <= tol {
                continue;
            }
            // Else the earlier one must be a ray grazing the surface within
            // ε (a value-test hit) and the later one the first crossing.
            let (early, late) = if x.t < y.t { (x.t, y.t) } else { (y.t, x.t) };
            let d = frame.pixel_direction((i % width) as u32, (i / width) as u32);
            let p = frame.position + d * early;
            let f = scalar.eval(p.x, p.y, p.z);
            assert!(
                f.abs() <= eps * lipschitz && late <= reference[i].t + tol,
                "{} {}: pixel {i} hits at {} pruned, {} not (f = {f} at the earlier; \
                 first crossing at {})",
                case.name,
                method.name(),
                x.t,
                y.t,
                reference[i].t
            );
            grazing_depths += 1;
        }
    }
    assert!(
        (grazing_depths as f64) < 0.01 * a.len() as f64,
        "{} {}: {grazing_depths} grazing hits move",
        case.name,
        method.name()
    );
}

#[test]
fn every_tracer_gives_the_same_image_with_and_without_pruning() {
    for case in cases() {
        let frame = case.camera.frame(128, 128).unwrap();
        let reference = reference_image(&case.tape, &frame, &case.settings).unwrap();
        for method in Method::ALL {
            let pruned = Settings {
                method,
                ..case.settings.clone()
            };
            let plain = Settings {
                prune: Vec::new(),
                ..pruned.clone()
            };
            let a = trace_image(&case.tape, &frame, &pruned, None).unwrap();
            let b = trace_image(&case.tape, &frame, &plain, None).unwrap();
            agree(&case, &frame, &reference, method, (&a, &b));
        }
    }
}
