//! `BlobSet::subset` against the whole set: inside its region the cut set
//! gives the same bits (value and gradient) at random points, keeps every
//! skeleton whose support reaches the region (brute force over all of
//! them), and walks a hierarchy no deeper than the set's.

use glam::Vec3;
use sdfray_shape::{Aabb, BlobSet, Falloff, Skeleton};

/// A small deterministic generator (xorshift), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn point(&mut self, extent: f32) -> Vec3 {
        Vec3::new(self.unit(), self.unit(), self.unit()) * (2.0 * extent) - Vec3::splat(extent)
    }
}

fn depth(set: &BlobSet, i: usize) -> usize {
    let n = &set.nodes[i];
    if n.count > 0 {
        1
    } else {
        1 + depth(set, n.start as usize).max(depth(set, n.right as usize))
    }
}

#[test]
fn cut_sets_give_the_whole_sets_bits_in_their_region() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for falloff in [Falloff::Cubic, Falloff::Quartic] {
        let skeletons: Vec<Skeleton> = (0..3000)
            .map(|k| {
                let a = rng.point(30.0);
                // Every fourth skeleton a segment.
                let b = if k % 4 == 0 { a + rng.point(2.0) } else { a };
                Skeleton {
                    a,
                    b,
                    radius: 1.5 + rng.unit(),
                    energy: 0.5 + rng.unit(),
                }
            })
            .collect();
        let set = BlobSet::new(skeletons, falloff, 0.5);
        let mut sizes = Vec::new();
        for size in [0.01f32, 0.5, 2.0, 8.0, 16.0] {
            for _ in 0..40 {
                let c = rng.point(30.0);
                let half = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * size;
                let region = Aabb::new(c - half, c + half);
                let sub = set.subset(&region).expect("a small region drops skeletons");
                let reach = (0..set.skeletons.len())
                    .filter(|&i| set.support(i).overlaps(&region))
                    .count();
                assert_eq!(sub.skeletons.len(), reach, "{region:?}");
                assert_eq!(sub.order.len(), reach);
                sizes.push(reach);
                if !sub.nodes.is_empty() {
                    assert!(depth(&sub, 0) <= depth(&set, 0));
                }
                for _ in 0..30 {
                    let u = Vec3::new(rng.unit(), rng.unit(), rng.unit());
                    let p = region.min + (region.max - region.min) * u;
                    let (v, w) = (set.value(p), sub.value(p));
                    assert_eq!(v.to_bits(), w.to_bits(), "f({p}) = {v}, cut set {w}");
                    let ((v, g), (w, h)) = (set.value_gradient(p), sub.value_gradient(p));
                    assert_eq!(v.to_bits(), w.to_bits());
                    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                    assert_eq!(bits(g), bits(h), "∇f({p}) = {g}, cut set {h}");
                }
            }
        }
        // Regions large enough to hold many more than a flat list's worth.
        assert!(sizes.iter().any(|&k| k > 64), "{sizes:?}");
    }
}

#[test]
fn a_region_that_reaches_every_skeleton_is_not_cut() {
    let skeletons: Vec<Skeleton> = (0..10)
        .map(|k| Skeleton {
            a: Vec3::new(k as f32, 0.0, 0.0),
            b: Vec3::new(k as f32, 0.0, 0.0),
            radius: 1.0,
            energy: 1.0,
        })
        .collect();
    let set = BlobSet::new(skeletons, Falloff::Cubic, 0.5);
    assert!(set
        .subset(&Aabb::new(Vec3::splat(-1.0), Vec3::splat(10.0)))
        .is_none());
    let far = set
        .subset(&Aabb::new(Vec3::splat(50.0), Vec3::splat(51.0)))
        .expect("cut to nothing");
    assert!(far.skeletons.is_empty() && far.nodes.is_empty());
    assert_eq!(far.value(Vec3::splat(50.5)), 0.5);
    let cauchy = BlobSet::new(set.skeletons.clone(), Falloff::Cauchy, 0.5);
    assert!(cauchy.subset(&Aabb::new(Vec3::ZERO, Vec3::ONE)).is_none());
}
