//! Axis-aligned bounding boxes, possibly infinite or empty.

use glam::{Quat, Vec3};

/// An axis-aligned box `[min, max]`. Components may be infinite; a box with
/// `min > max` on any axis is empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The whole space.
    pub const INFINITE: Aabb = Aabb {
        min: Vec3::splat(f32::NEG_INFINITY),
        max: Vec3::splat(f32::INFINITY),
    };
    /// The empty box.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    #[must_use]
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// A box centred on the origin with half extents `half`.
    #[must_use]
    pub fn centered(half: Vec3) -> Self {
        Self {
            min: -half,
            max: half,
        }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    #[must_use]
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    #[must_use]
    pub fn intersection(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.max(other.min),
            max: self.max.min(other.max),
        }
    }

    /// Grows the box by `amount` on every side (no change to an empty box).
    #[must_use]
    pub fn grown(&self, amount: f32) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        Aabb {
            min: self.min - Vec3::splat(amount),
            max: self.max + Vec3::splat(amount),
        }
    }

    #[must_use]
    pub fn grown_by(&self, amount: Vec3) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        Aabb {
            min: self.min - amount,
            max: self.max + amount,
        }
    }

    #[must_use]
    pub fn translated(&self, offset: Vec3) -> Aabb {
        Aabb {
            min: self.min + offset,
            max: self.max + offset,
        }
    }

    #[must_use]
    pub fn scaled(&self, factor: Vec3) -> Aabb {
        let a = self.min * factor;
        let b = self.max * factor;
        Aabb {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The box of the rotated box (rotating the eight corners).
    #[must_use]
    pub fn rotated(&self, rotation: Quat) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        if !self.is_finite() {
            return Aabb::INFINITE;
        }
        let mut out = Aabb::EMPTY;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            let p = rotation * corner;
            out.min = out.min.min(p);
            out.max = out.max.max(p);
        }
        out
    }

    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Euclidean distance from `p` to the box (0 inside).
    #[must_use]
    pub fn distance(&self, p: Vec3) -> f32 {
        let d = (self.min - p).max(p - self.max).max(Vec3::ZERO);
        d.length()
    }

    /// Largest distance from `p` to any point of the box.
    #[must_use]
    pub fn max_distance(&self, p: Vec3) -> f32 {
        let d = (p - self.min).abs().max((p - self.max).abs());
        d.length()
    }

    /// Largest distance from the y axis (radius in the xz plane) over the box.
    #[must_use]
    pub fn max_radius_xz(&self) -> f32 {
        let x = self.min.x.abs().max(self.max.x.abs());
        let z = self.min.z.abs().max(self.max.z.abs());
        (x * x + z * z).sqrt()
    }

    #[must_use]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        !self.intersection(other).is_empty()
    }
}
