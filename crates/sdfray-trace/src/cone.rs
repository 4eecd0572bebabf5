//! The per-tile cone pre-pass (Aaltonen, "GPU-based clay simulation and
//! ray-tracing tech in Claybook", GDC 2018), with the conservative step of
//! erratum E2: `t ← (t + D)/(1 + sin θ)`.
//!
//! A tile's cone has the tile's centre ray as axis. Its half-angle θ is chosen
//! so that every pixel ray of the tile, widened by half a pixel, lies in the
//! union of the inscribed balls (centre `t` on the axis, radius `t sin θ`):
//! with φ the largest angle from the axis to a pixel ray, `sin θ = tan φ`.
//! A pixel ray then starts at the far root of its intersection with the last
//! inscribed ball (centre `t_tile` on the axis, radius `t_tile sin θ`): every
//! point before it lies in an inscribed ball the cone proved empty.

use crate::{CameraFrame, Settings, TraceError};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::ScalarEvaluator;
use sdfray_tape::Tape;

/// Result of the cone march of one tile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeTile {
    /// Distance along the axis proved empty (`+inf`: the whole tile misses).
    pub t: f32,
    pub axis: Vec3,
    pub sin_theta: f32,
    pub evals: u32,
}

impl ConeTile {
    /// The start of a pixel ray with unit direction `dir` of this tile.
    #[must_use]
    pub fn start(&self, dir: Vec3) -> f32 {
        if self.t.is_infinite() {
            return f32::INFINITY;
        }
        let cos_phi = dir.dot(self.axis).clamp(-1.0, 1.0);
        let sin2_phi = 1.0 - cos_phi * cos_phi;
        let s = self.sin_theta * self.sin_theta - sin2_phi;
        // Back off by a relative 1e-4: the start may lie just before a surface,
        // and the first sample there must not round to the inside (it decides
        // whether the ray starts inside or outside).
        (self.t * (cos_phi + s.max(0.0).sqrt()) * (1.0 - 1e-4)).max(0.0)
    }
}

fn tile_axis(frame: &CameraFrame, tile: u32, tx: u32, ty: u32) -> (Vec3, f32) {
    let x0 = tx * tile;
    let y0 = ty * tile;
    let x1 = (x0 + tile).min(frame.width);
    let y1 = (y0 + tile).min(frame.height);
    let axis = frame.direction_at((x0 + x1) as f32 * 0.5, (y0 + y1) as f32 * 0.5);
    // Widest angle to a corner, widened by half a pixel's cone.
    let mut cos_min = 1.0f32;
    for (cx, cy) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        cos_min = cos_min.min(axis.dot(frame.direction_at(cx as f32, cy as f32)));
    }
    let phi = cos_min.clamp(-1.0, 1.0).acos() + frame.pixel_radius();
    (axis, phi)
}

/// The cone of one tile before its march ([`tile_cones`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileCone {
    /// The tile's centre ray.
    pub axis: Vec3,
    /// The cone's half-angle θ (0 for a tile too wide to march).
    pub sin_theta: f32,
    pub cos_theta: f32,
    /// Whether the tile is marched: false where its cone would be too wide
    /// to be useful (φ ≥ π/4, and tan φ would exceed sin θ's range); then
    /// it proves nothing (`t` 0, no evaluations).
    pub marched: bool,
}

/// The cones of the tiles of `tile × tile` pixels, row-major: checked
/// (tile size, perspective camera, settings) as the pre-pass checks them.
/// Every cone pre-pass (this crate's, the GPU's) starts from them.
pub fn tile_cones(
    frame: &CameraFrame,
    settings: &Settings,
    tile: u32,
) -> Result<Vec<TileCone>, TraceError> {
    if tile == 0 || tile > 256 {
        return Err(TraceError::InvalidParameter(
            "cone tile must be in 1..=256 pixels".into(),
        ));
    }
    if frame.orthographic {
        return Err(TraceError::InvalidParameter(
            "the cone pre-pass needs a perspective camera (spatial pruning serves orthographic ones)"
                .into(),
        ));
    }
    settings.validate()?;
    let tiles_x = frame.width.div_ceil(tile);
    let tiles_y = frame.height.div_ceil(tile);
    Ok((0..tiles_y)
        .flat_map(|y| (0..tiles_x).map(move |x| (x, y)))
        .map(|(tx, ty)| {
            let (axis, phi) = tile_axis(frame, tile, tx, ty);
            if phi >= std::f32::consts::FRAC_PI_4 {
                return TileCone {
                    axis,
                    sin_theta: 0.0,
                    cos_theta: 1.0,
                    marched: false,
                };
            }
            let sin_t = phi.tan();
            TileCone {
                axis,
                sin_theta: sin_t,
                cos_theta: (1.0 - sin_t * sin_t).sqrt(),
                marched: true,
            }
        })
        .collect())
}

/// Marches one cone per tile of `tile × tile` pixels.
pub fn cone_pass(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    tile: u32,
) -> Result<Vec<ConeTile>, TraceError> {
    let cones = tile_cones(frame, settings, tile)?;
    let (lipschitz, _) = settings.effective_lipschitz(tape);
    let inv_l = 1.0 / lipschitz;
    Ok(cones
        .par_iter()
        .map_init(
            || ScalarEvaluator::new(tape),
            |eval, c| {
                let tile_of = |t: f32, evals: u32| ConeTile {
                    t,
                    axis: c.axis,
                    sin_theta: c.sin_theta,
                    evals,
                };
                if !c.marched {
                    return tile_of(0.0, 0);
                }
                let (axis, sin_t, cos_t) = (c.axis, c.sin_theta, c.cos_theta);
                let o = frame.position;
                let mut t = settings.t_min;
                let mut evals = 0;
                while evals < settings.max_steps {
                    let q = o + axis * t;
                    let d = eval.eval(q.x, q.y, q.z) * inv_l;
                    evals += 1;
                    if !(d > t * sin_t) {
                        break;
                    }
                    let next = (t + d) / (1.0 + sin_t);
                    if next <= t {
                        break;
                    }
                    t = next;
                    if t * cos_t > settings.t_max {
                        return tile_of(f32::INFINITY, evals);
                    }
                }
                tile_of(t, evals)
            },
        )
        .collect())
}

/// Per-pixel start distances from the tiles, and the tiles' evaluations spread
/// over their pixels (so sums stay exact).
#[must_use]
pub fn pixel_starts(frame: &CameraFrame, tiles: &[ConeTile], tile: u32) -> (Vec<f32>, Vec<u32>) {
    let (w, h) = (frame.width, frame.height);
    let tiles_x = w.div_ceil(tile);
    let mut starts = vec![0.0f32; (w * h) as usize];
    let mut extra = vec![0u32; (w * h) as usize];
    for ty in 0..h.div_ceil(tile) {
        for tx in 0..tiles_x {
            let c = tiles[(ty * tiles_x + tx) as usize];
            let x0 = tx * tile;
            let y0 = ty * tile;
            let x1 = (x0 + tile).min(w);
            let y1 = (y0 + tile).min(h);
            let n = (x1 - x0) * (y1 - y0);
            let mut k = 0;
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = (y * w + x) as usize;
                    starts[i] = c.start(frame.pixel_direction(x, y));
                    extra[i] = c.evals / n + u32::from(k < c.evals % n);
                    k += 1;
                }
            }
        }
    }
    (starts, extra)
}
