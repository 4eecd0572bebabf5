//! Normals at hit points (Quilez, "normals for an SDF"): finite differences
//! (central: 6 evaluations, forward: 3 extra, tetrahedron: 4) with a step that
//! scales with the pixel footprint, or the exact gradient by dual numbers.

use crate::TraceError;
use glam::Vec3;
use sdfray_eval::{GradientBatchEvaluator, ScalarEvaluator};
use sdfray_tape::Tape;

/// How normals are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NormalMethod {
    Central,
    Forward,
    Tetra,
    /// Forward-mode automatic differentiation (the default).
    Dual,
}

impl NormalMethod {
    pub const ALL: [NormalMethod; 4] = [
        NormalMethod::Central,
        NormalMethod::Forward,
        NormalMethod::Tetra,
        NormalMethod::Dual,
    ];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            NormalMethod::Central => "central",
            NormalMethod::Forward => "forward",
            NormalMethod::Tetra => "tetra",
            NormalMethod::Dual => "dual",
        }
    }

    pub fn from_name(name: &str) -> Result<NormalMethod, TraceError> {
        NormalMethod::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                TraceError::InvalidParameter(format!(
                    "unknown normals method `{name}`: expected one of {}",
                    NormalMethod::ALL.map(NormalMethod::name).join(", ")
                ))
            })
    }

    /// Field evaluations per normal.
    #[must_use]
    pub fn evals(self) -> u32 {
        match self {
            NormalMethod::Central => 6,
            NormalMethod::Forward => 3,
            NormalMethod::Tetra => 4,
            NormalMethod::Dual => 1,
        }
    }
}

/// Unit normals at `points`; `steps[i]` is the finite-difference step there
/// (ignored by `Dual`). Degenerate gradients give the zero vector.
#[must_use]
pub fn normals(tape: &Tape, method: NormalMethod, points: &[Vec3], steps: &[f32]) -> Vec<Vec3> {
    if method == NormalMethod::Dual {
        // All points in one batch: the same gradients as `GradientEvaluator`.
        let mut values = vec![0.0; points.len()];
        let mut grads = vec![Vec3::ZERO; points.len()];
        GradientBatchEvaluator::new(tape).eval(points, &mut values, &mut grads);
        return grads.into_iter().map(Vec3::normalize_or_zero).collect();
    }
    let mut scalar = ScalarEvaluator::new(tape);
    points
        .iter()
        .zip(steps.iter().chain(std::iter::repeat(&1e-4)))
        .map(|(&p, &h)| {
            let mut f = |q: Vec3| scalar.eval(q.x, q.y, q.z);
            let g = match method {
                NormalMethod::Dual => unreachable!("batched above"),
                NormalMethod::Central => Vec3::new(
                    f(p + Vec3::X * h) - f(p - Vec3::X * h),
                    f(p + Vec3::Y * h) - f(p - Vec3::Y * h),
                    f(p + Vec3::Z * h) - f(p - Vec3::Z * h),
                ),
                NormalMethod::Forward => {
                    let f0 = f(p);
                    Vec3::new(
                        f(p + Vec3::X * h) - f0,
                        f(p + Vec3::Y * h) - f0,
                        f(p + Vec3::Z * h) - f0,
                    )
                }
                NormalMethod::Tetra => {
                    let k = [
                        Vec3::new(1.0, -1.0, -1.0),
                        Vec3::new(-1.0, -1.0, 1.0),
                        Vec3::new(-1.0, 1.0, -1.0),
                        Vec3::ONE,
                    ];
                    k.iter().map(|&k| k * f(p + k * h)).sum()
                }
            };
            g.normalize_or_zero()
        })
        .collect()
}
