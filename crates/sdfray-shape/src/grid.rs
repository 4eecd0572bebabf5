//! The interface between the shape graph and sampled distance grids.
//!
//! Grids (dense voxel SDFs, their mip pyramids, mesh bakes) live in their own
//! crate, which implements [`GridField`]; the graph only holds them behind an
//! `Arc<dyn GridField>` so that grids combine with every other node.

use crate::{Aabb, Exactness};
use glam::Vec3;

/// A sampled field usable as a leaf of the shape graph.
pub trait GridField: Send + Sync + std::fmt::Debug {
    /// The field at `p` (world coordinates); outside the grid's box it must
    /// stay a valid lower bound of the distance when [`GridField::exactness`]
    /// is `Exact` or `Bound`.
    fn value(&self, p: Vec3) -> f32;
    /// The field and its gradient at `p` (the exact gradient of the interpolant).
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3);
    /// A range holding every value over the box `region`.
    fn range(&self, region: &Aabb) -> (f32, f32);
    /// A bound of `|∇f|` over the box `region` (local Lipschitz bound).
    fn slope(&self, region: &Aabb) -> f32;
    /// Box holding the surface and the inside.
    fn bounds(&self) -> Aabb;
    /// Global Lipschitz bound.
    fn lipschitz(&self) -> f32;
    fn exactness(&self) -> Exactness;
    /// A short description for `info` (`"grid 128³ u8"`).
    fn describe(&self) -> String;
    /// The grid as bytes that the reader given to
    /// [`wire::decode_all_with`](crate::wire::decode_all_with) turns back
    /// into the same grid, bit for bit (for `sdfray-grid`'s grids: their
    /// `.sdfgrid` file); `None` where the grid cannot be written, which
    /// makes [`wire::encode`](crate::wire::encode) refuse a shape holding it.
    fn to_bytes(&self) -> Option<Vec<u8>> {
        None
    }
}
