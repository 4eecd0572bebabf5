//! Per-shape colours: which [`Node::Color`] a hit point belongs to.
//!
//! The traced field is one number per point and says nothing of which part
//! of the graph made the surface there. So, once per render, the graph is
//! walked and every `Color` node becomes a *part*: its subtree re-wrapped in
//! the transforms and deformations of its ancestors (translate, rotate,
//! scale, non-uniform scale, mirror, repeat, twist, bend, taper, and the
//! surface-moving round / onion / elongate / displace), rebuilt with the same
//! parameters and compiled to its own tape. Combining nodes (unions,
//! intersections, differences, expressions) are not rebuilt: a part is its
//! coloured subtree placed where it sits in the scene. The uncoloured rest
//! of the scene is a part too (every coloured subtree removed from the
//! graph), which paints the default colour.
//!
//! At a hit point the colour is that of the part whose field is nearest to
//! zero (`|f| / λ`, λ the part's Lipschitz bound); ties go to the more deeply
//! nested part (an inner colour beats the one around it). Parts whose
//! bounding box is farther than the *reach* are skipped, and when no part is
//! within the reach the default colour is used.
//!
//! At most [`MAX_COLOR_PARTS`] coloured parts are kept (the first ones in
//! depth-first order): each costs one evaluation of its tape per hit pixel.
//! Further `Color` nodes are ignored and counted in
//! [`ColorParts::dropped`].

use glam::Vec3;
use sdfray_eval::BatchEvaluator;
use sdfray_shape::{Aabb, Node, Shape, ShapeError};
use sdfray_tape::Tape;
use std::collections::HashMap;

/// Most coloured parts looked up per hit point.
pub const MAX_COLOR_PARTS: usize = 256;

/// One coloured (or the uncoloured) part of the scene.
#[derive(Debug, Clone)]
pub(crate) struct Part {
    pub tape: Tape,
    pub rgb: Vec3,
    pub bounds: Aabb,
    pub inv_lipschitz: f32,
    /// Number of `Color` nodes on the path to it (0 for the uncoloured rest).
    pub depth: u32,
}

/// The colour lookup of a scene.
#[derive(Debug, Clone, Default)]
pub struct ColorParts {
    parts: Vec<Part>,
    dropped: usize,
}

/// Scratch space of [`ColorParts::lookup`], one per thread.
pub(crate) struct LookupScratch {
    evaluators: Vec<Option<BatchEvaluator>>,
    index: Vec<usize>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    out: Vec<f32>,
    best: Vec<(f32, u32)>,
}

impl LookupScratch {
    pub fn new(parts: &ColorParts) -> Self {
        LookupScratch {
            evaluators: (0..parts.parts.len()).map(|_| None).collect(),
            index: Vec::new(),
            xs: Vec::new(),
            ys: Vec::new(),
            zs: Vec::new(),
            out: Vec::new(),
            best: Vec::new(),
        }
    }
}

impl ColorParts {
    /// Collects and compiles the parts of `shape`.
    pub fn new(shape: &Shape) -> Result<ColorParts, ShapeError> {
        Self::with_limit(shape, MAX_COLOR_PARTS)
    }

    /// As [`ColorParts::new`] with another cap on the coloured parts.
    pub fn with_limit(shape: &Shape, limit: usize) -> Result<ColorParts, ShapeError> {
        let has_color = color_reach(shape);
        if !has_color.get(&shape.id()).copied().unwrap_or(false) {
            return Ok(ColorParts::default());
        }
        let (found, dropped) = collect(shape, &has_color, limit);

        let mut parts = Vec::with_capacity(found.len() + 1);
        if let Some(rest) = strip_colors(shape, &has_color) {
            parts.push(Part::new(&rest, Vec3::NAN, 0)?);
        }
        for (part, rgb, depth) in found {
            parts.push(Part::new(&part, rgb, depth)?);
        }
        Ok(ColorParts { parts, dropped })
    }

    /// Number of coloured parts kept.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parts.iter().filter(|p| p.depth > 0).count()
    }

    /// Whether the scene has no coloured parts (everything gets the default colour).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `Color` nodes beyond [`MAX_COLOR_PARTS`], ignored.
    #[must_use]
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// Writes the colour of each point to `colors` (`default` where the
    /// uncoloured rest wins or no part is within `reach`) and returns the
    /// number of field evaluations spent.
    pub(crate) fn lookup(
        &self,
        scratch: &mut LookupScratch,
        points: &[Vec3],
        reach: f32,
        default: Vec3,
        colors: &mut [Vec3],
    ) -> u64 {
        colors.fill(default);
        if self.is_empty() || points.is_empty() {
            return 0;
        }
        let s = scratch;
        s.best.clear();
        s.best.resize(points.len(), (f32::INFINITY, 0));
        let tie = reach * 1e-4;
        let mut evals = 0u64;
        for (k, part) in self.parts.iter().enumerate() {
            s.index.clear();
            s.xs.clear();
            s.ys.clear();
            s.zs.clear();
            for (i, p) in points.iter().enumerate() {
                if part.bounds.distance(*p) <= reach {
                    s.index.push(i);
                    s.xs.push(p.x);
                    s.ys.push(p.y);
                    s.zs.push(p.z);
                }
            }
            if s.index.is_empty() {
                continue;
            }
            s.out.clear();
            s.out.resize(s.index.len(), 0.0);
            let eval = s.evaluators[k].get_or_insert_with(|| BatchEvaluator::new(&part.tape));
            eval.eval(&s.xs, &s.ys, &s.zs, &mut s.out);
            evals += s.index.len() as u64;
            for (&i, &f) in s.index.iter().zip(&s.out) {
                let d = f.abs() * part.inv_lipschitz;
                // NaN fields never win.
                if d.is_nan() || d > reach {
                    continue;
                }
                let (best_d, best_depth) = s.best[i];
                if d < best_d - tie || (d <= best_d + tie && part.depth > best_depth) {
                    s.best[i] = (d, part.depth);
                    colors[i] = if part.depth == 0 { default } else { part.rgb };
                }
            }
        }
        evals
    }
}

impl Part {
    fn new(shape: &Shape, rgb: Vec3, depth: u32) -> Result<Part, ShapeError> {
        let tape = Tape::new(shape)?;
        let l = tape.lipschitz();
        let inv_lipschitz = if l.is_finite() && l > 0.0 {
            1.0 / l
        } else {
            1.0
        };
        Ok(Part {
            bounds: tape.bounds(),
            tape,
            rgb,
            inv_lipschitz,
            depth,
        })
    }
}

/// Whether a `Color` node is reachable from each node of `shape`, by node id.
/// The walk is iterative ([`Shape::fold`]), so graph depth costs no stack.
fn color_reach(shape: &Shape) -> HashMap<usize, bool> {
    let mut memo = HashMap::new();
    shape.fold(|s, children: &[bool]| {
        let v = matches!(s.node(), Node::Color { .. }) || children.iter().any(|&c| c);
        memo.insert(s.id(), v);
        v
    });
    memo
}

/// Whether a node is rebuilt around the parts below it.
fn is_wrapper(node: &Node) -> bool {
    matches!(
        node,
        Node::Translate { .. }
            | Node::Rotate { .. }
            | Node::Scale { .. }
            | Node::ScaleXyz { .. }
            | Node::Mirror { .. }
            | Node::Repeat { .. }
            | Node::Twist { .. }
            | Node::Bend { .. }
            | Node::Taper { .. }
            | Node::Round { .. }
            | Node::Onion { .. }
            | Node::Elongate { .. }
            | Node::Extrude { .. }
            | Node::Revolve { .. }
            | Node::BendLinear { .. }
            | Node::BendRadial { .. }
            | Node::WrapAround { .. }
            | Node::Displace { .. }
    )
}

/// The wrapper `node` with its shape replaced by `inner`, same parameters.
fn rewrap(node: &Node, inner: Shape) -> Shape {
    let node = match node {
        Node::Translate { offset, .. } => Node::Translate {
            shape: inner,
            offset: *offset,
        },
        Node::Rotate { rotation, .. } => Node::Rotate {
            shape: inner,
            rotation: *rotation,
        },
        Node::Scale { factor, .. } => Node::Scale {
            shape: inner,
            factor: *factor,
        },
        Node::ScaleXyz { factor, .. } => Node::ScaleXyz {
            shape: inner,
            factor: *factor,
        },
        Node::Mirror { x, y, z, .. } => Node::Mirror {
            shape: inner,
            x: *x,
            y: *y,
            z: *z,
        },
        Node::Repeat {
            period,
            count,
            padding,
            ..
        } => Node::Repeat {
            shape: inner,
            period: *period,
            count: *count,
            padding: *padding,
        },
        Node::Twist { rate, .. } => Node::Twist {
            shape: inner,
            rate: *rate,
        },
        Node::Bend { rate, .. } => Node::Bend {
            shape: inner,
            rate: *rate,
        },
        Node::Taper { rate, .. } => Node::Taper {
            shape: inner,
            rate: *rate,
        },
        Node::Round { radius, .. } => Node::Round {
            shape: inner,
            radius: *radius,
        },
        Node::Onion { thickness, .. } => Node::Onion {
            shape: inner,
            thickness: *thickness,
        },
        Node::Elongate { half, .. } => Node::Elongate {
            shape: inner,
            half: *half,
        },
        Node::Extrude { height, .. } => Node::Extrude {
            shape: inner,
            height: *height,
        },
        Node::Revolve { offset, .. } => Node::Revolve {
            shape: inner,
            offset: *offset,
        },
        Node::BendLinear {
            p0, p1, v, ease, ..
        } => Node::BendLinear {
            shape: inner,
            p0: *p0,
            p1: *p1,
            v: *v,
            ease: *ease,
        },
        Node::BendRadial {
            r0, r1, dz, ease, ..
        } => Node::BendRadial {
            shape: inner,
            r0: *r0,
            r1: *r1,
            dz: *dz,
            ease: *ease,
        },
        Node::WrapAround {
            x0,
            x1,
            radius,
            ease,
            ..
        } => Node::WrapAround {
            shape: inner,
            x0: *x0,
            x1: *x1,
            radius: *radius,
            ease: *ease,
        },
        Node::Displace {
            by,
            amplitude,
            lipschitz,
            ..
        } => Node::Displace {
            shape: inner,
            by: by.clone(),
            amplitude: *amplitude,
            lipschitz: *lipschitz,
        },
        _ => return inner,
    };
    Shape::from_node(node)
}

/// The child through which a wrapper's shape runs (not `Displace::by`).
fn wrapped(node: &Node) -> Option<&Shape> {
    match node {
        Node::Translate { shape, .. }
        | Node::Rotate { shape, .. }
        | Node::Scale { shape, .. }
        | Node::ScaleXyz { shape, .. }
        | Node::Mirror { shape, .. }
        | Node::Repeat { shape, .. }
        | Node::Twist { shape, .. }
        | Node::Bend { shape, .. }
        | Node::Taper { shape, .. }
        | Node::Round { shape, .. }
        | Node::Onion { shape, .. }
        | Node::Elongate { shape, .. }
        | Node::Extrude { shape, .. }
        | Node::Revolve { shape, .. }
        | Node::BendLinear { shape, .. }
        | Node::BendRadial { shape, .. }
        | Node::WrapAround { shape, .. }
        | Node::Displace { shape, .. }
        | Node::Color { shape, .. } => Some(shape),
        _ => None,
    }
}

/// Depth-first walk collecting `(part, colour, nesting depth)` for the
/// first `limit` coloured parts, and the number of further ones (dropped).
/// The walk keeps its own stack (no recursion); the wrappers on the path,
/// outermost first, are rebuilt around each part.
fn collect(
    shape: &Shape,
    has_color: &HashMap<usize, bool>,
    limit: usize,
) -> (Vec<(Shape, Vec3, u32)>, usize) {
    enum Step<'a> {
        Visit(&'a Shape, u32),
        /// Leaves the innermost wrapper on the path.
        Leave,
    }
    let mut found = Vec::new();
    let mut dropped = 0;
    let mut ancestors: Vec<&Node> = Vec::new();
    let mut stack = vec![Step::Visit(shape, 1)];
    while let Some(step) = stack.pop() {
        let (shape, depth) = match step {
            Step::Leave => {
                ancestors.pop();
                continue;
            }
            Step::Visit(shape, depth) => (shape, depth),
        };
        if !has_color.get(&shape.id()).copied().unwrap_or(false) {
            continue;
        }
        let node = shape.node();
        match node {
            Node::Color { shape: inner, rgb } => {
                if found.len() < limit {
                    let part = ancestors
                        .iter()
                        .rev()
                        .fold(inner.clone(), |acc, anc| rewrap(anc, acc));
                    found.push((part, *rgb, depth));
                } else {
                    dropped += 1;
                }
                stack.push(Step::Visit(inner, depth + 1));
            }
            n if is_wrapper(n) => {
                if let Some(inner) = wrapped(n) {
                    ancestors.push(n);
                    stack.push(Step::Leave);
                    stack.push(Step::Visit(inner, depth));
                }
            }
            Node::Union { children, .. } => {
                stack.extend(children.iter().rev().map(|c| Step::Visit(c, depth)));
            }
            Node::Intersection { a, b, .. } | Node::Difference { a, b, .. } => {
                stack.push(Step::Visit(b, depth));
                stack.push(Step::Visit(a, depth));
            }
            // Colours inside expressions (and displacement functions) do not make parts.
            _ => {}
        }
    }
    (found, dropped)
}

/// The scene with every coloured subtree taken out (`None`: nothing is left).
/// A union drops absent children; an intersection with an absent side, a
/// difference of an absent shape, and a wrapper of one are absent; a
/// difference minus an absent shape is its first shape. Built bottom-up
/// without recursion ([`Shape::fold`]).
fn strip_colors(shape: &Shape, has_color: &HashMap<usize, bool>) -> Option<Shape> {
    shape.fold(|shape, children: &[Option<Shape>]| {
        if !has_color.get(&shape.id()).copied().unwrap_or(false) {
            return Some(shape.clone());
        }
        let node = shape.node();
        match node {
            Node::Color { .. } => None,
            Node::Union { k, .. } => {
                let kept: Vec<Shape> = children.iter().flatten().cloned().collect();
                match kept.len() {
                    0 => None,
                    1 => kept.into_iter().next(),
                    _ => Some(Shape::from_node(Node::Union {
                        children: kept,
                        k: *k,
                    })),
                }
            }
            Node::Intersection { k, .. } => match children {
                [Some(a), Some(b)] => Some(Shape::from_node(Node::Intersection {
                    a: a.clone(),
                    b: b.clone(),
                    k: *k,
                })),
                _ => None,
            },
            Node::Difference { k, .. } => match children {
                [Some(a), Some(b)] => Some(Shape::from_node(Node::Difference {
                    a: a.clone(),
                    b: b.clone(),
                    k: *k,
                })),
                [Some(a), None] => Some(a.clone()),
                _ => None,
            },
            // The wrapped shape is the first child of every wrapper.
            n if is_wrapper(n) => children
                .first()
                .cloned()
                .flatten()
                .map(|inner| rewrap(n, inner)),
            // Expressions keep their colours, which compile to nothing.
            _ => Some(shape.clone()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    const BLUE: Vec3 = Vec3::new(0.0, 0.0, 1.0);
    const GREY: Vec3 = Vec3::splat(0.5);

    fn look(parts: &ColorParts, p: Vec3) -> Vec3 {
        let mut s = LookupScratch::new(parts);
        let mut c = [Vec3::ZERO];
        parts.lookup(&mut s, &[p], 0.5, GREY, &mut c);
        c[0]
    }

    #[test]
    fn colours_follow_their_transforms() {
        let red = Shape::sphere(1.0).unwrap().color(RED).unwrap();
        let blue = Shape::cube(Vec3::ONE).unwrap().color(BLUE).unwrap();
        let scene = red
            .translate(Vec3::new(-2.0, 0.0, 0.0))
            .unwrap()
            .union(&blue.translate(Vec3::new(2.0, 0.0, 0.0)).unwrap())
            .scale(2.0)
            .unwrap();
        let parts = ColorParts::new(&scene).unwrap();
        assert_eq!(parts.len(), 2);
        // The red sphere's surface, after translate and scale: x = 2·(−2 − 1).
        assert_eq!(look(&parts, Vec3::new(-6.0, 0.0, 0.0)), RED);
        // The blue box's face: x = 2·(2 + 0.5).
        assert_eq!(look(&parts, Vec3::new(5.0, 0.0, 0.0)), BLUE);
        // Far from both: the default.
        assert_eq!(look(&parts, Vec3::new(0.0, 30.0, 0.0)), GREY);
    }

    #[test]
    fn uncoloured_parts_get_the_default_colour() {
        let red = Shape::sphere(1.0).unwrap().color(RED).unwrap();
        let floor = Shape::plane(Vec3::Y, -1.0).unwrap();
        let scene = red.union(&floor);
        let parts = ColorParts::new(&scene).unwrap();
        // On the floor right under the sphere (touching it), the floor wins.
        assert_eq!(look(&parts, Vec3::new(0.3, -1.0, 0.0)), GREY);
        assert_eq!(look(&parts, Vec3::new(0.0, 1.0, 0.0)), RED);
    }

    #[test]
    fn inner_colours_win_over_outer_ones() {
        let blue = Shape::sphere(0.5).unwrap().color(BLUE).unwrap();
        let body = Shape::cube(Vec3::ONE).unwrap();
        let scene = body
            .union(&blue.translate(Vec3::new(0.0, 1.0, 0.0)).unwrap())
            .color(RED)
            .unwrap();
        let parts = ColorParts::new(&scene).unwrap();
        assert_eq!(look(&parts, Vec3::new(0.0, 1.5, 0.0)), BLUE);
        assert_eq!(look(&parts, Vec3::new(0.5, -0.2, 0.0)), RED);
    }

    #[test]
    fn cut_faces_take_the_cutter_colour() {
        let red = Shape::cube(Vec3::splat(2.0)).unwrap().color(RED).unwrap();
        let blue = Shape::sphere(1.2).unwrap().color(BLUE).unwrap();
        let scene = red.difference(&blue, 0.0).unwrap();
        let parts = ColorParts::new(&scene).unwrap();
        // The middle of a face is carved by the sphere: its surface is the sphere's.
        let p = Vec3::new(0.0, 0.0, 1.2 * 0.999);
        assert_eq!(look(&parts, p), BLUE);
        // A corner edge is the box's own face.
        assert_eq!(look(&parts, Vec3::new(1.0, 0.9, 0.9)), RED);
    }

    #[test]
    fn parts_are_capped() {
        let children: Vec<Shape> = (0..10)
            .map(|i| {
                Shape::sphere(0.2)
                    .unwrap()
                    .color(Vec3::splat(i as f32 / 10.0))
                    .unwrap()
                    .translate(Vec3::new(i as f32, 0.0, 0.0))
                    .unwrap()
            })
            .collect();
        let scene = Shape::union_all(children, 0.0).unwrap();
        let parts = ColorParts::with_limit(&scene, 4).unwrap();
        assert_eq!((parts.len(), parts.dropped()), (4, 6));
        assert_eq!(ColorParts::new(&scene).unwrap().len(), 10);
    }

    #[test]
    fn twisted_parts_keep_their_deformation() {
        let bar = Shape::cube(Vec3::new(2.0, 4.0, 0.4))
            .unwrap()
            .color(RED)
            .unwrap();
        let scene = bar.twist(45.0).unwrap().union(
            &Shape::sphere(0.3)
                .unwrap()
                .translate(Vec3::new(5.0, 0.0, 0.0))
                .unwrap(),
        );
        let parts = ColorParts::new(&scene).unwrap();
        // At y = 2 the bar is rotated by 90°: its long side now runs along z.
        let tape = Tape::new(&scene).unwrap();
        let mut s = sdfray_eval::ScalarEvaluator::new(&tape);
        assert!(s.eval(0.0, 1.9, 0.9).abs() < 0.2);
        assert_eq!(look(&parts, Vec3::new(0.0, 1.9, 0.9)), RED);
    }

    #[test]
    fn scenes_without_colour_have_no_parts() {
        let scene = Shape::sphere(1.0).unwrap();
        let parts = ColorParts::new(&scene).unwrap();
        assert!(parts.is_empty());
        assert_eq!(look(&parts, Vec3::X), GREY);
    }
}
