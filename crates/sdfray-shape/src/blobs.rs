//! Soft objects (Wyvill, McPheeters & Wyvill 1986): skeletons with compact or
//! decaying fall-offs, summed into a density and converted to our sign rule as
//! `f = T − Σ g_i(d_i)` (negative inside).
//!
//! This module owns the skeleton data, the fall-off functions with their
//! derivative peaks (needed for the local Lipschitz bounds of segment tracing,
//! Galin et al. 2020, §4) and a bounding volume hierarchy over the skeletons'
//! supports so that evaluation touches only nearby skeletons. It does not
//! evaluate intervals of transformed inputs: that is the evaluators' job.

use crate::aabb::Aabb;
use glam::Vec3;

/// The fall-off `g(x)` of one skeleton at distance `x`, with energy `e` and radius `R`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Falloff {
    /// `e (1 − x²/R²)³` for `x < R`, else 0 (the cubic-in-`x²` kernel of Galin et al.).
    Cubic,
    /// `e (1 − x²/R²)²` for `x < R`, else 0.
    Quartic,
    /// `e / (1 + x²/R²)²`: a Cauchy kernel with infinite support (McCormack & Sherstyuk 1998).
    Cauchy,
}

impl Falloff {
    pub const ALL: [Falloff; 3] = [Falloff::Cubic, Falloff::Quartic, Falloff::Cauchy];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Falloff::Cubic => "cubic",
            Falloff::Quartic => "quartic",
            Falloff::Cauchy => "cauchy",
        }
    }

    #[must_use]
    pub fn from_name(name: &str) -> Option<Falloff> {
        Falloff::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether `g(x) = 0` for `x ≥ R`.
    #[must_use]
    pub fn compact(self) -> bool {
        !matches!(self, Falloff::Cauchy)
    }

    /// `g(x)` for energy `e`, radius `r`.
    #[inline]
    #[must_use]
    pub fn value(self, x: f32, e: f32, r: f32) -> f32 {
        let a2 = (x * x) / (r * r);
        match self {
            Falloff::Cubic => {
                if a2 >= 1.0 {
                    0.0
                } else {
                    let s = 1.0 - a2;
                    e * s * s * s
                }
            }
            Falloff::Quartic => {
                if a2 >= 1.0 {
                    0.0
                } else {
                    let s = 1.0 - a2;
                    e * s * s
                }
            }
            Falloff::Cauchy => {
                let s = 1.0 + a2;
                e / (s * s)
            }
        }
    }

    /// `g'(x)` (≤ 0 for `x ≥ 0`).
    #[inline]
    #[must_use]
    pub fn derivative(self, x: f32, e: f32, r: f32) -> f32 {
        let r2 = r * r;
        let a2 = (x * x) / r2;
        match self {
            Falloff::Cubic => {
                if a2 >= 1.0 {
                    0.0
                } else {
                    let s = 1.0 - a2;
                    -6.0 * e * x / r2 * s * s
                }
            }
            Falloff::Quartic => {
                if a2 >= 1.0 {
                    0.0
                } else {
                    -4.0 * e * x / r2 * (1.0 - a2)
                }
            }
            Falloff::Cauchy => {
                let s = 1.0 + a2;
                -4.0 * e * x / (r2 * s * s * s)
            }
        }
    }

    /// Distance at which `|g'|` peaks; `|g'|` rises before it and falls after it.
    #[must_use]
    pub fn slope_peak(self, r: f32) -> f32 {
        match self {
            Falloff::Cubic => r / 5f32.sqrt(),
            Falloff::Quartic => r / 3f32.sqrt(),
            Falloff::Cauchy => r / 5f32.sqrt(),
        }
    }

    /// The largest `|g'(x)|` over all `x ≥ 0` (a global Lipschitz bound of one skeleton).
    #[must_use]
    pub fn max_slope(self, e: f32, r: f32) -> f32 {
        self.derivative(self.slope_peak(r), e, r).abs()
    }

    /// The largest `|g'(x)|` over `x ∈ [lo, hi]` (unimodality of `|g'|`).
    #[inline]
    #[must_use]
    pub fn max_slope_on(self, lo: f32, hi: f32, e: f32, r: f32) -> f32 {
        let x = self.slope_peak(r).clamp(lo, hi.max(lo));
        self.derivative(x, e, r).abs()
    }
}

/// One skeleton: a point (`a == b`) or a segment from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skeleton {
    pub a: Vec3,
    pub b: Vec3,
    pub radius: f32,
    pub energy: f32,
}

impl Skeleton {
    /// Distance from `p` to the skeleton.
    #[inline]
    #[must_use]
    pub fn distance(&self, p: Vec3) -> f32 {
        (p - self.closest(p)).length()
    }

    /// Closest point of the skeleton to `p`.
    #[inline]
    #[must_use]
    pub fn closest(&self, p: Vec3) -> Vec3 {
        let ba = self.b - self.a;
        let len2 = ba.length_squared();
        if len2 == 0.0 {
            return self.a;
        }
        let h = ((p - self.a).dot(ba) / len2).clamp(0.0, 1.0);
        self.a + ba * h
    }

    /// The box of the skeleton itself.
    #[must_use]
    pub fn core_box(&self) -> Aabb {
        Aabb::new(self.a.min(self.b), self.a.max(self.b))
    }

    /// `[dmin, dmax]`: a range containing the distance from every point of `bx` to the skeleton.
    #[inline]
    #[must_use]
    pub fn distance_range(&self, bx: &Aabb) -> (f32, f32) {
        if self.a == self.b {
            (bx.distance(self.a), bx.max_distance(self.a))
        } else {
            let core = self.core_box();
            let gap = (core.min - bx.max)
                .max(bx.min - core.max)
                .max(Vec3::ZERO)
                .length();
            let c = bx.center();
            let half = (bx.max - bx.min).length() * 0.5;
            (gap, self.distance(c) + half)
        }
    }
}

/// A node of the skeleton hierarchy. Leaves hold a range of `BlobSet::order`.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhNode {
    pub bounds: Aabb,
    /// For a leaf: first index into `order`; for an inner node: index of the left child
    /// (the right child follows the left subtree at `right`).
    pub start: u32,
    pub count: u32,
    pub right: u32,
}

/// Maximum skeletons per leaf of the hierarchy.
const LEAF_SIZE: usize = 4;

/// What [`BlobSet::subset`] keeps of a hierarchy, children before parents.
struct Cut {
    nodes: Vec<CutNode>,
    skeletons: Vec<Skeleton>,
}

struct CutNode {
    bounds: Aabb,
    /// An inner node's children (indices into `Cut::nodes`), or a leaf's
    /// range `first..first + count` of `Cut::skeletons`.
    kids: Option<(u32, u32)>,
    first: u32,
    count: u32,
}

/// A sum of soft objects with its hierarchy. Immutable once built.
#[derive(Debug, Clone, PartialEq)]
pub struct BlobSet {
    pub skeletons: Vec<Skeleton>,
    pub falloff: Falloff,
    pub threshold: f32,
    /// Skeleton indices in leaf order.
    pub order: Vec<u32>,
    pub nodes: Vec<BvhNode>,
}

impl BlobSet {
    /// Builds the set and its hierarchy (median split on the longest axis).
    #[must_use]
    pub fn new(skeletons: Vec<Skeleton>, falloff: Falloff, threshold: f32) -> Self {
        let mut set = BlobSet {
            order: (0..skeletons.len() as u32).collect(),
            skeletons,
            falloff,
            threshold,
            nodes: Vec::new(),
        };
        if !set.skeletons.is_empty() {
            let n = set.skeletons.len();
            set.build(0, n);
        }
        set
    }

    /// The region where skeleton `i` contributes (infinite for Cauchy).
    #[must_use]
    pub fn support(&self, i: usize) -> Aabb {
        let s = &self.skeletons[i];
        if self.falloff.compact() {
            s.core_box().grown(s.radius)
        } else {
            Aabb::INFINITE
        }
    }

    fn build(&mut self, start: usize, end: usize) -> u32 {
        let mut bounds = Aabb::EMPTY;
        let mut centers = Aabb::EMPTY;
        for &i in &self.order[start..end] {
            bounds = bounds.union(&self.support(i as usize));
            let c = self.skeletons[i as usize].core_box().center();
            centers = centers.union(&Aabb::new(c, c));
        }
        let index = self.nodes.len() as u32;
        self.nodes.push(BvhNode {
            bounds,
            start: start as u32,
            count: (end - start) as u32,
            right: 0,
        });
        if end - start <= LEAF_SIZE {
            return index;
        }
        let extent = centers.max - centers.min;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = (start + end) / 2;
        let skeletons = &self.skeletons;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            let ca = skeletons[a as usize].core_box().center()[axis];
            let cb = skeletons[b as usize].core_box().center()[axis];
            ca.total_cmp(&cb)
        });
        self.nodes[index as usize].count = 0;
        let left = self.build(start, mid);
        let right = self.build(mid, end);
        self.nodes[index as usize].start = left;
        self.nodes[index as usize].right = right;
        index
    }

    /// The set restricted to `region`: the skeletons whose support may
    /// overlap it, under a copy of this set's hierarchy cut down to the nodes
    /// that reach the region (a node left with one child is replaced by it,
    /// and bounds shrink to what is kept). At every point of the region the
    /// sum then visits the same non-zero terms in the same order as this
    /// set's (the others are exactly 0 there), so it is the same bits, and a
    /// point costs a walk of the small hierarchy: `O(log k + k)` to build and
    /// `O(log k)` per point for `k` skeletons kept, however large this set.
    /// `None` when nothing would be dropped, or for falloffs without compact
    /// support.
    #[must_use]
    pub fn subset(&self, region: &Aabb) -> Option<BlobSet> {
        if !self.falloff.compact() || self.nodes.is_empty() {
            return None;
        }
        // The kept part, children before parents; then laid out parents first
        // (the layout `build` makes, which `for_each_near` walks).
        let mut cut = Cut {
            nodes: Vec::new(),
            skeletons: Vec::new(),
        };
        let root = self.cut(0, region, &mut cut);
        if cut.skeletons.len() >= self.skeletons.len() {
            return None;
        }
        let mut set = BlobSet {
            skeletons: Vec::with_capacity(cut.skeletons.len()),
            falloff: self.falloff,
            threshold: self.threshold,
            order: Vec::with_capacity(cut.skeletons.len()),
            nodes: Vec::with_capacity(cut.nodes.len()),
        };
        if let Some(root) = root {
            set.lay_out(&cut, root);
        }
        Some(set)
    }

    /// Appends to `cut` what of node `i` reaches `region`; its index there.
    fn cut(&self, i: usize, region: &Aabb, cut: &mut Cut) -> Option<u32> {
        let node = &self.nodes[i];
        if !node.bounds.overlaps(region) {
            return None;
        }
        if node.count > 0 {
            let first = cut.skeletons.len();
            let mut bounds = Aabb::EMPTY;
            let s = node.start as usize;
            for &k in &self.order[s..s + node.count as usize] {
                let support = self.support(k as usize);
                if support.overlaps(region) {
                    bounds = bounds.union(&support);
                    cut.skeletons.push(self.skeletons[k as usize]);
                }
            }
            if cut.skeletons.len() == first {
                return None;
            }
            cut.nodes.push(CutNode {
                bounds,
                kids: None,
                first: first as u32,
                count: (cut.skeletons.len() - first) as u32,
            });
        } else {
            let left = self.cut(node.start as usize, region, cut);
            let right = self.cut(node.right as usize, region, cut);
            let (l, r) = match (left, right) {
                (Some(l), Some(r)) => (l, r),
                (one, None) | (None, one) => return one,
            };
            let bounds = cut.nodes[l as usize]
                .bounds
                .union(&cut.nodes[r as usize].bounds);
            cut.nodes.push(CutNode {
                bounds,
                kids: Some((l, r)),
                first: 0,
                count: 0,
            });
        }
        Some(cut.nodes.len() as u32 - 1)
    }

    /// Appends node `i` of `cut` and its subtree in `build`'s layout (parents
    /// first, the left subtree before the right); its index.
    fn lay_out(&mut self, cut: &Cut, i: u32) -> u32 {
        let n = &cut.nodes[i as usize];
        let index = self.nodes.len() as u32;
        self.nodes.push(BvhNode {
            bounds: n.bounds,
            start: 0,
            count: 0,
            right: 0,
        });
        match n.kids {
            None => {
                let start = self.skeletons.len() as u32;
                let (a, b) = (n.first as usize, (n.first + n.count) as usize);
                for s in &cut.skeletons[a..b] {
                    self.order.push(self.skeletons.len() as u32);
                    self.skeletons.push(*s);
                }
                let node = &mut self.nodes[index as usize];
                node.start = start;
                node.count = n.count;
            }
            Some((l, r)) => {
                let left = self.lay_out(cut, l);
                let right = self.lay_out(cut, r);
                let node = &mut self.nodes[index as usize];
                node.start = left;
                node.right = right;
            }
        }
        index
    }

    /// Calls `visit` with every skeleton whose support may overlap `region`.
    #[inline]
    pub fn for_each_near(&self, region: &Aabb, mut visit: impl FnMut(&Skeleton)) {
        if self.nodes.is_empty() {
            return;
        }
        if !self.falloff.compact() {
            self.skeletons.iter().for_each(visit);
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !node.bounds.overlaps(region) {
                continue;
            }
            if node.count > 0 {
                let s = node.start as usize;
                for &i in &self.order[s..s + node.count as usize] {
                    visit(&self.skeletons[i as usize]);
                }
            } else {
                stack[top] = node.right;
                stack[top + 1] = node.start;
                top += 2;
            }
        }
    }

    /// The field `T − Σ g_i` at `p` (f32, the reference for every evaluator).
    #[must_use]
    pub fn value(&self, p: Vec3) -> f32 {
        let mut sum = 0.0f32;
        let f = self.falloff;
        self.for_each_near(&Aabb::new(p, p), |s| {
            sum += f.value(s.distance(p), s.energy, s.radius);
        });
        self.threshold - sum
    }

    /// The field and its gradient at `p`.
    #[must_use]
    pub fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let mut sum = 0.0f32;
        let mut grad = Vec3::ZERO;
        let f = self.falloff;
        self.for_each_near(&Aabb::new(p, p), |s| {
            let q = p - s.closest(p);
            let d = q.length();
            sum += f.value(d, s.energy, s.radius);
            if d > 0.0 {
                grad -= q * (f.derivative(d, s.energy, s.radius) / d);
            }
        });
        (self.threshold - sum, grad)
    }

    /// A global Lipschitz bound: the sum of every skeleton's largest slope (each point
    /// can be near all of them at once in the worst case).
    #[must_use]
    pub fn lipschitz(&self) -> f32 {
        self.skeletons
            .iter()
            .map(|s| self.falloff.max_slope(s.energy, s.radius))
            .sum()
    }

    /// Box of the surface: the union of supports when `T > 0` (outside them `f = T > 0`).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        if self.threshold <= 0.0 || !self.falloff.compact() {
            return Aabb::INFINITE;
        }
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }
}
