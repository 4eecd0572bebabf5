//! Segment tracing on the 1,001-blob reference scene of Galin et al. 2020
//! (techniques.md §8): same camera, image size, parameters as the authors' code.

use glam::Vec3;
use sdfray_shape::{Falloff, Shape, Skeleton};
use sdfray_tape::Tape;
use sdfray_trace::{trace_rays, Method, Outcome, Settings, Summary};

fn scene() -> Tape {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/particles.txt"
    ))
    .unwrap();
    let skeletons: Vec<Skeleton> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f32> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let p = Vec3::new(v[0], v[1], v[2]);
            Skeleton {
                a: p,
                b: p,
                radius: 2.25,
                energy: 1.0,
            }
        })
        .collect();
    assert_eq!(skeletons.len(), 1001);
    Tape::new(&Shape::blobs(skeletons, Falloff::Cubic, 0.5).unwrap()).unwrap()
}

/// The authors' pinhole: no half-pixel offset, horizontal FOV from a 35 mm lens.
fn rays() -> (Vec<Vec3>, Vec<Vec3>) {
    let (w, h) = (500usize, 500usize);
    let camera = Vec3::new(0.0, -80.0, 0.0);
    let view = (-camera).normalize();
    let fov_h = 2.0 * (1.995f64 * 25.4 * 0.5 / 35.0).atan();
    let fov_v = 2.0 * ((fov_h / 2.0).tan() * h as f64 / w as f64).atan();
    let v_len = (fov_v / 2.0).tan() as f32;
    let h_len = v_len * (w as f32 / h as f32);
    let horizontal = view.cross(Vec3::Z).normalize() * h_len;
    let vertical = horizontal.normalize().cross(view).normalize() * v_len;
    let mut dirs = Vec::with_capacity(w * h);
    for px in 0..w {
        for py in 0..h {
            let x = (px as f32 - w as f32 / 2.0) / (w as f32 / 2.0);
            let y = (h as f32 / 2.0 - py as f32) / (h as f32 / 2.0);
            dirs.push((view + horizontal * x + vertical * y).normalize());
        }
    }
    (vec![camera; w * h], dirs)
}

#[test]
fn segment_tracing_matches_the_reference_hits_and_cost() {
    let tape = scene();
    let (o, d) = rays();
    let settings = Settings {
        method: Method::Segment,
        kappa: 1.5,
        min_step: 1e-3,
        eps: 1e-9,
        t_max: 1e4,
        max_steps: 100_000,
        ..Settings::default()
    };
    let results = trace_rays(&tape, &o, &d, &settings).unwrap();
    let s = Summary::of(&results);
    println!(
        "hits {} ({} uncertified) mean evals {:.3} (refining hits {:.3}) max {} mean bound evals {:.3}",
        s.hits,
        s.uncertified,
        s.mean_evals(),
        s.mean_refine_evals(),
        s.max_evals,
        s.mean_bound_evals()
    );
    assert_eq!(s.hits, 34_380, "reference: 34,380 hits");
    // The authors' loop reports a hit at the first sample past the surface
    // (up to the minimum step inside); ours refines that crossing to the
    // tolerance, at a cost counted apart. The stepping itself is compared.
    let stepping = s.mean_evals() - s.mean_refine_evals();
    assert!(
        stepping <= 5.431,
        "mean field evaluations per pixel before refinement {stepping} > reference 5.431",
    );
}

/// The authors' loop in f64 over the same skeletons, with their local bound.
fn reference_evals(centers: &[[f64; 3]], o: [f64; 3], d: [f64; 3], a: f64, b: f64) -> (u32, bool) {
    let r = 2.25f64;
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let at = |t: f64| [o[0] + d[0] * t, o[1] + d[1] * t, o[2] + d[2] * t];
    let field = |p: [f64; 3]| {
        let mut s = 0.0;
        for c in centers {
            let q = sub(p, *c);
            let x = dot(q, q);
            if x < r * r {
                let u = 1.0 - x / (r * r);
                s += u * u * u;
            }
        }
        s - 0.5
    };
    let kf = |a2: f64, b2: f64| {
        if a2 > r * r {
            0.0
        } else if b2 < r * r / 5.0 {
            let t = 1.0 - b2 / (r * r);
            6.0 * b2.sqrt() / (r * r) * t * t
        } else if a2 > r * r / 5.0 {
            let t = 1.0 - a2 / (r * r);
            6.0 * a2.sqrt() / (r * r) * t * t
        } else {
            1.72 / r
        }
    };
    let k_seg = |pa: [f64; 3], pb: [f64; 3]| {
        let ab = sub(pb, pa);
        let len = dot(ab, ab).sqrt();
        let axis = [ab[0] / len, ab[1] / len, ab[2] / len];
        let mut k = 0.0;
        for c in centers {
            let (ca, cb) = (sub(*c, pa), sub(*c, pb));
            let l = dot(ca, axis);
            let kk = if l < 0.0 {
                kf(dot(ca, ca), dot(cb, cb))
            } else if len < l {
                kf(dot(cb, cb), dot(ca, ca))
            } else {
                kf(dot(ca, ca) - l * l, dot(cb, cb).max(dot(ca, ca)))
            };
            if kk > 0.0 {
                let g = (dot(axis, ca) / dot(ca, ca).sqrt())
                    .abs()
                    .max((dot(axis, cb) / dot(cb, cb).sqrt()).abs());
                k += kk * g;
            }
        }
        k
    };
    let (mut t, mut ts, mut s) = (a, b - a, 0u32);
    while t < b {
        s += 1;
        // The authors' intensity: positive inside.
        let i = field(at(t));
        if i > 0.0 {
            return (s, true);
        }
        let k = k_seg(at(t), at(t + ts));
        let tk = (i.abs() / k).min(ts);
        t += tk.max(1e-3);
        ts = tk * 1.5;
    }
    (s, false)
}

#[test]
fn segment_tracing_follows_the_reference_loop_ray_by_ray() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/particles.txt"
    ))
    .unwrap();
    let centers: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let tape = scene();
    let (o, d) = rays();
    let settings = Settings {
        method: Method::Segment,
        eps: 1e-9,
        t_max: 1e4,
        max_steps: 100_000,
        ..Settings::default()
    };
    let bounds = tape.bounds();
    let pick: Vec<usize> = (0..o.len()).step_by(997).collect();
    let (po, pd): (Vec<Vec3>, Vec<Vec3>) = pick.iter().map(|&i| (o[i], d[i])).unzip();
    let ours = trace_rays(&tape, &po, &pd, &settings).unwrap();
    let (mut sum_ours, mut sum_ref, mut worst, mut far) = (0u64, 0u64, 0u32, 0usize);
    for (k, &i) in pick.iter().enumerate() {
        let (oo, dd) = (o[i], d[i]);
        let inv = Vec3::ONE / dd;
        let t0 = ((bounds.min - oo) * inv)
            .min((bounds.max - oo) * inv)
            .max_element()
            .max(0.0);
        let t1 = ((bounds.min - oo) * inv)
            .max((bounds.max - oo) * inv)
            .min_element();
        let (evals, hit) = if t0 <= t1 {
            reference_evals(
                &centers,
                oo.as_dvec3().to_array(),
                dd.as_dvec3().to_array(),
                t0 as f64,
                t1 as f64,
            )
        } else {
            (0, false)
        };
        assert_eq!(
            ours[k].outcome == Outcome::Hit,
            hit,
            "ray {i}: hit or miss differs from the reference loop"
        );
        // Samples taken to step, not to refine the crossing (which the
        // authors' loop does not do).
        let stepping = ours[k].evals - ours[k].refine_evals;
        sum_ours += stepping as u64;
        sum_ref += evals as u64;
        worst = worst.max(stepping.saturating_sub(evals));
        if stepping > evals + 5 {
            println!("ray {i}: {stepping} samples, the reference loop {evals}");
            far += 1;
        }
    }
    println!("ours {sum_ours} reference {sum_ref}, most extra samples on one ray {worst}");
    // Ours differs from the authors' loop in two certificates: a segment
    // whose value range excludes 0 is crossed in one step (fewer samples),
    // and a minimum step longer than the certified one is verified by the
    // overlap test and retaken on failure (a sample more).
    assert!(
        sum_ours <= sum_ref + sum_ref / 100,
        "{sum_ours} samples against the reference loop's {sum_ref}"
    );
    // Grazing rays near a surface are where the overlap test fails.
    assert!(
        far * 100 <= pick.len(),
        "{far} of {} rays take more than 5 samples more than the reference loop (most: {worst})",
        pick.len()
    );
}
