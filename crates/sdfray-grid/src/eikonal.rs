//! Distances from a set of seed nodes over a regular grid: the eikonal
//! equation `|∇u| = 1` with `u = 0` at the seeds.
//!
//! Two solvers:
//!
//! - [`fast_sweeping`] — Zhao, "A fast sweeping method for eikonal equations",
//!   Math. Comp. 74 (2005): Gauss–Seidel iterations with the first-order Godunov
//!   upwind update, alternating the 2³ sweep orders, O(N) per round, a few
//!   rounds. First order: it **overestimates** the Euclidean distance (by
//!   `O(h log(1/h))` near point-like seeds). [`fast_sweeping_excess`] bounds
//!   the overestimate rigorously, so that `u − excess` is a lower bound.
//! - [`exact_distance_transform`] — Felzenszwalb & Huttenlocher, "Distance
//!   Transforms of Sampled Functions", Theory of Computing 8 (2012): the exact
//!   Euclidean distance to the nearest seed node, by three separable passes of
//!   the 1-D lower envelope of parabolas, O(N), parallel over lines.
//!
//! Why the excess bound holds: the Godunov scheme is monotone, so the minimum
//! of supersolutions is a supersolution and the scheme's solution lies below
//! each of them. For each seed `s`, `ψ(x − s)` (the scheme's solution for a
//! single seed on an unbounded grid, whose upwind neighbours always lie between
//! `x` and `s`, hence in the grid) is a supersolution, so
//! `u(x) ≤ minₛ ψ(x − s) ≤ minₛ |x − s| + E` with `E = max (ψ(z) − |z|)` over
//! the offsets `z` the grid holds. ψ is causal from its seed: one sweep over an
//! octant computes it exactly.
//!
//! This module knows nothing of grids' storage or of mip levels.

use rayon::prelude::*;

/// Which solver propagates distances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Eikonal {
    /// Zhao's fast sweeping (Godunov upwind, 2³ orders), corrected by its excess bound.
    #[default]
    FastSweeping,
    /// Felzenszwalb–Huttenlocher exact Euclidean distance transform.
    ExactTransform,
}

impl Eikonal {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Eikonal::FastSweeping => "fast-sweeping",
            Eikonal::ExactTransform => "exact-transform",
        }
    }
}

/// The most sweep rounds fast sweeping runs before giving the job to the exact transform.
const MAX_ROUNDS: usize = 64;

/// Distances from seeds, and how much they may exceed the exact Euclidean distance.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedDistance {
    /// Per node (x fastest): the distance to the nearest seed node as the solver
    /// computed it; `+inf` where no seed exists.
    pub distance: Vec<f32>,
    /// `distance − excess` is at most the exact Euclidean distance to the nearest seed.
    pub excess: f32,
    /// Sweep rounds run (0 for the exact transform).
    pub rounds: usize,
}

/// Distances from the `seeds` (one flag per node, x fastest) on a grid of
/// `dims` nodes spaced `spacing` apart, by `solver`.
#[must_use]
pub fn seed_distance(
    dims: [usize; 3],
    spacing: f32,
    seeds: &[bool],
    solver: Eikonal,
) -> SeedDistance {
    match solver {
        Eikonal::FastSweeping => match fast_sweeping(dims, spacing, seeds) {
            Some((distance, rounds)) => {
                let excess = fast_sweeping_excess(dims) * spacing;
                // Rounding of the updates, relative to the values.
                let slack = 1e-5 * spacing * (dims[0] + dims[1] + dims[2]) as f32;
                SeedDistance {
                    distance,
                    excess: excess + slack,
                    rounds,
                }
            }
            None => exact(dims, spacing, seeds),
        },
        Eikonal::ExactTransform => exact(dims, spacing, seeds),
    }
}

fn exact(dims: [usize; 3], spacing: f32, seeds: &[bool]) -> SeedDistance {
    let distance = exact_distance_transform(dims, spacing, seeds);
    SeedDistance {
        distance,
        // The square root and the products are rounded; the squared index
        // distances themselves are exact integers.
        excess: 1e-6 * spacing * (dims[0] + dims[1] + dims[2]) as f32,
        rounds: 0,
    }
}

/// The Godunov upwind update of `|∇u| = 1` from the smallest neighbour value
/// along each axis (`+inf` for none), grid spacing `h`.
#[inline]
fn godunov(mut a: f32, mut b: f32, mut c: f32, h: f32) -> f32 {
    // Sort a ≤ b ≤ c.
    if a > b {
        std::mem::swap(&mut a, &mut b);
    }
    if b > c {
        std::mem::swap(&mut b, &mut c);
    }
    if a > b {
        std::mem::swap(&mut a, &mut b);
    }
    if a == f32::INFINITY {
        return f32::INFINITY;
    }
    let u = a + h;
    if u <= b {
        return u;
    }
    let u = 0.5 * (a + b + (2.0 * h * h - (a - b) * (a - b)).max(0.0).sqrt());
    if u <= c {
        return u;
    }
    let s = a + b + c;
    let q = a * a + b * b + c * c - h * h;
    (s + (s * s - 3.0 * q).max(0.0).sqrt()) / 3.0
}

/// Zhao's fast sweeping from `u = 0` at the seeds. Returns the converged
/// values and the rounds (of 8 sweeps) it took, or `None` if it did not settle
/// in [`MAX_ROUNDS`] rounds (the iterates approach from above, so an unsettled
/// one would not be safe to use).
#[must_use]
pub fn fast_sweeping(dims: [usize; 3], spacing: f32, seeds: &[bool]) -> Option<(Vec<f32>, usize)> {
    let [nx, ny, nz] = dims;
    let n = nx * ny * nz;
    assert_eq!(seeds.len(), n, "fast_sweeping: one seed flag per node");
    let mut u: Vec<f32> = seeds
        .iter()
        .map(|&s| if s { 0.0 } else { f32::INFINITY })
        .collect();
    if !seeds.iter().any(|&s| s) {
        return Some((u, 0));
    }
    let (sy, sz) = (nx, nx * ny);
    let h = spacing;
    let order = |count: usize, forward: bool| -> Box<dyn Iterator<Item = usize>> {
        if forward {
            Box::new(0..count)
        } else {
            Box::new((0..count).rev())
        }
    };
    for round in 1..=MAX_ROUNDS {
        let mut changed = false;
        for sweep in 0..8 {
            for k in order(nz, sweep & 4 == 0) {
                for j in order(ny, sweep & 2 == 0) {
                    let row = j * sy + k * sz;
                    for i in order(nx, sweep & 1 == 0) {
                        let idx = row + i;
                        if seeds[idx] {
                            continue;
                        }
                        let ax = match (i > 0, i + 1 < nx) {
                            (true, true) => u[idx - 1].min(u[idx + 1]),
                            (true, false) => u[idx - 1],
                            (false, true) => u[idx + 1],
                            (false, false) => f32::INFINITY,
                        };
                        let ay = match (j > 0, j + 1 < ny) {
                            (true, true) => u[idx - sy].min(u[idx + sy]),
                            (true, false) => u[idx - sy],
                            (false, true) => u[idx + sy],
                            (false, false) => f32::INFINITY,
                        };
                        let az = match (k > 0, k + 1 < nz) {
                            (true, true) => u[idx - sz].min(u[idx + sz]),
                            (true, false) => u[idx - sz],
                            (false, true) => u[idx + sz],
                            (false, false) => f32::INFINITY,
                        };
                        let new = godunov(ax, ay, az, h);
                        if new < u[idx] {
                            u[idx] = new;
                            changed = true;
                        }
                    }
                }
            }
        }
        if !changed {
            return Some((u, round));
        }
    }
    None
}

/// The largest excess of fast sweeping over the Euclidean distance on a grid
/// of `dims` nodes, in units of the spacing: `max (ψ(z) − |z|)` over offsets
/// `z ∈ [0, dims)` of the single-seed solution ψ (see the module documentation).
#[must_use]
pub fn fast_sweeping_excess(dims: [usize; 3]) -> f32 {
    let [nx, ny, nz] = dims;
    let (sy, sz) = (nx, nx * ny);
    let mut psi = vec![f32::INFINITY; nx * ny * nz];
    psi[0] = 0.0;
    let mut excess = 0f32;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let idx = i + j * sy + k * sz;
                if idx == 0 {
                    continue;
                }
                // Upwind neighbours only: ψ grows away from the seed, and on
                // the octant's faces the mirror neighbour equals the inner one.
                let ax = if i > 0 { psi[idx - 1] } else { f32::INFINITY };
                let ay = if j > 0 { psi[idx - sy] } else { f32::INFINITY };
                let az = if k > 0 { psi[idx - sz] } else { f32::INFINITY };
                let v = godunov(ax, ay, az, 1.0);
                psi[idx] = v;
                let euclid = ((i * i + j * j + k * k) as f32).sqrt();
                excess = excess.max(v - euclid);
            }
        }
    }
    excess
}

/// The exact Euclidean distance from every node to the nearest seed node
/// (Felzenszwalb–Huttenlocher); `+inf` where there is no seed.
#[must_use]
pub fn exact_distance_transform(dims: [usize; 3], spacing: f32, seeds: &[bool]) -> Vec<f32> {
    let [nx, ny, nz] = dims;
    let n = nx * ny * nz;
    assert_eq!(
        seeds.len(),
        n,
        "exact_distance_transform: one seed flag per node"
    );
    // Squared distances in index units; integers, exact in f32 below 2^24.
    let mut d: Vec<f32> = seeds
        .iter()
        .map(|&s| if s { 0.0 } else { f32::INFINITY })
        .collect();
    // Pass along x: rows are contiguous.
    d.par_chunks_mut(nx).for_each_init(
        || Scratch::new(nx),
        |s, row| {
            s.transform(row.len(), |i| row[i]);
            row.copy_from_slice(&s.out[..row.len()]);
        },
    );
    // Pass along y: within each z slab.
    d.par_chunks_mut(nx * ny).for_each_init(
        || Scratch::new(ny),
        |s, slab| {
            for i in 0..nx {
                s.transform(ny, |j| slab[i + j * nx]);
                for j in 0..ny {
                    slab[i + j * nx] = s.out[j];
                }
            }
        },
    );
    // Pass along z: columns cross slabs; transform per y row, then scatter.
    let columns: Vec<Vec<f32>> = (0..ny)
        .into_par_iter()
        .map_init(
            || Scratch::new(nz),
            |s, j| {
                let mut out = vec![0f32; nx * nz];
                for i in 0..nx {
                    s.transform(nz, |k| d[i + nx * (j + ny * k)]);
                    out[i * nz..(i + 1) * nz].copy_from_slice(&s.out[..nz]);
                }
                out
            },
        )
        .collect();
    for (j, col) in columns.iter().enumerate() {
        for i in 0..nx {
            for k in 0..nz {
                d[i + nx * (j + ny * k)] = col[i * nz + k];
            }
        }
    }
    d.par_iter_mut().for_each(|v| *v = v.sqrt() * spacing);
    d
}

/// Buffers of the 1-D transform.
struct Scratch {
    f: Vec<f32>,
    out: Vec<f32>,
    v: Vec<usize>,
    z: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Scratch {
        Scratch {
            f: vec![0.0; n],
            out: vec![0.0; n],
            v: vec![0; n],
            z: vec![0.0; n + 1],
        }
    }

    /// `out[q] = min_p (q − p)² + f(p)` over the `p` with finite `f(p)`: the
    /// lower envelope of parabolas rooted at the finite samples.
    fn transform(&mut self, n: usize, f: impl Fn(usize) -> f32) {
        for q in 0..n {
            self.f[q] = f(q);
        }
        let fv = &self.f;
        let mut k: usize = 0;
        let mut any = false;
        for q in 0..n {
            if fv[q] == f32::INFINITY {
                continue;
            }
            if !any {
                any = true;
                self.v[0] = q;
                self.z[0] = f64::NEG_INFINITY;
                self.z[1] = f64::INFINITY;
                continue;
            }
            loop {
                let p = self.v[k];
                let s = ((f64::from(fv[q]) + (q * q) as f64) - (f64::from(fv[p]) + (p * p) as f64))
                    / (2.0 * (q as f64 - p as f64));
                if s <= self.z[k] && k > 0 {
                    k -= 1;
                    continue;
                }
                if s <= self.z[k] {
                    // k == 0 and the new parabola is lower everywhere left of it.
                    self.v[0] = q;
                    self.z[0] = f64::NEG_INFINITY;
                    self.z[1] = f64::INFINITY;
                    break;
                }
                k += 1;
                self.v[k] = q;
                self.z[k] = s;
                self.z[k + 1] = f64::INFINITY;
                break;
            }
        }
        if !any {
            self.out[..n].fill(f32::INFINITY);
            return;
        }
        let mut k = 0;
        for q in 0..n {
            while self.z[k + 1] < q as f64 {
                k += 1;
            }
            let p = self.v[k];
            let dq = q as f32 - p as f32;
            self.out[q] = dq * dq + fv[p];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(dims: [usize; 3], seeds: &[bool]) -> Vec<f32> {
        let [nx, ny, _] = dims;
        let pts: Vec<[f32; 3]> = seeds
            .iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(i, _)| {
                [
                    (i % nx) as f32,
                    ((i / nx) % ny) as f32,
                    (i / (nx * ny)) as f32,
                ]
            })
            .collect();
        (0..seeds.len())
            .map(|i| {
                let p = [
                    (i % nx) as f32,
                    ((i / nx) % ny) as f32,
                    (i / (nx * ny)) as f32,
                ];
                pts.iter()
                    .map(|q| {
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                            .sqrt()
                    })
                    .fold(f32::INFINITY, f32::min)
            })
            .collect()
    }

    fn some_seeds(dims: [usize; 3]) -> Vec<bool> {
        let n = dims[0] * dims[1] * dims[2];
        (0..n).map(|i| (i * 7919 + 13) % 211 == 0).collect()
    }

    #[test]
    fn exact_transform_matches_brute_force() {
        let dims = [13, 9, 11];
        let seeds = some_seeds(dims);
        let e = exact_distance_transform(dims, 1.0, &seeds);
        let b = brute(dims, &seeds);
        for (x, y) in e.iter().zip(&b) {
            assert!((x - y).abs() < 1e-4, "{x} vs {y}");
        }
    }

    #[test]
    fn fast_sweeping_is_within_its_excess_of_the_exact_transform() {
        let dims = [24, 17, 20];
        let seeds = some_seeds(dims);
        let h = 0.25;
        let fsm = seed_distance(dims, h, &seeds, Eikonal::FastSweeping);
        let exact = seed_distance(dims, h, &seeds, Eikonal::ExactTransform);
        assert!(fsm.rounds >= 1 && fsm.rounds < MAX_ROUNDS);
        let mut worst = 0f32;
        for (u, e) in fsm.distance.iter().zip(&exact.distance) {
            // The first-order scheme never undercuts the Euclidean distance here…
            assert!(*u >= e - 1e-4, "{u} < {e}");
            // …and exceeds it by at most its bound.
            assert!(u - fsm.excess <= *e, "{u} − {} > {e}", fsm.excess);
            worst = worst.max(u - e);
        }
        assert!(worst > 0.0 && worst <= fsm.excess);
    }

    #[test]
    fn godunov_is_exact_for_axis_and_diagonal_planes() {
        assert_eq!(godunov(1.0, f32::INFINITY, f32::INFINITY, 0.5), 1.5);
        let h = 1.0;
        let d = h / 2f32.sqrt();
        let u = godunov(1.0 - d, 1.0 - d, f32::INFINITY, h);
        assert!((u - 1.0).abs() < 1e-6);
    }

    #[test]
    fn excess_grows_slowly() {
        let e8 = fast_sweeping_excess([8, 8, 8]);
        let e32 = fast_sweeping_excess([32, 32, 32]);
        assert!(e8 > 0.0 && e32 >= e8 && e32 < 4.0, "{e8} {e32}");
    }
}
