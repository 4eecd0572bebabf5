//! Shape graph → tape: common subexpressions shared, constants folded, dead
//! instructions dropped, registers reused (linear scan over last uses).

use crate::kernels::apply;
use crate::{Instr, Op, Tables, Tape};
use glam::{Mat3, Vec3};
use sdfray_shape::ease::{Family, Mode};
use sdfray_shape::props_deform as deform;
use sdfray_shape::{Aabb, Axis, BinaryOp, Ease, Node, Shape, ShapeError, UnaryOp};
use std::collections::HashMap;
use std::sync::Arc;

/// Most instructions a tape may have.
pub const MAX_INSTRUCTIONS: usize = 1 << 22;
/// Deepest graph accepted (nodes on one root-to-leaf path).
pub const MAX_DEPTH: usize = 100_000;

type Id = u32;

#[derive(Hash, PartialEq, Eq)]
struct Key {
    op: Op,
    args: [Id; 3],
    params: Vec<u32>,
    imm: u32,
}

struct Builder {
    instrs: Vec<Instr>,
    params: Vec<f32>,
    tables: Tables,
    cse: HashMap<Key, Id>,
    memo: HashMap<(usize, [Id; 3]), Id>,
    depth: usize,
}

const NONE: Id = u32::MAX;

/// Halvings of a bracket in [`Builder::bisect`]: 24 bring one of width 1
/// down to an `f32`'s spacing just below 1.
const BISECTIONS: u32 = 24;

impl Builder {
    fn const_value(&self, id: Id) -> Option<f32> {
        let i = &self.instrs[id as usize];
        (i.op == Op::Const).then(|| self.params[i.imm as usize])
    }

    fn konst(&mut self, v: f32) -> Result<Id, ShapeError> {
        self.raw(Op::Const, [NONE; 3], &[v], None)
    }

    fn raw(
        &mut self,
        op: Op,
        args: [Id; 3],
        params: &[f32],
        blob: Option<u32>,
    ) -> Result<Id, ShapeError> {
        let key = Key {
            op,
            args,
            params: params.iter().map(|p| p.to_bits()).collect(),
            imm: blob.unwrap_or(0),
        };
        if let Some(&id) = self.cse.get(&key) {
            return Ok(id);
        }
        if self.instrs.len() >= MAX_INSTRUCTIONS {
            return Err(ShapeError::TooLarge {
                what: "tape",
                count: self.instrs.len() + 1,
                limit: MAX_INSTRUCTIONS,
            });
        }
        let imm = match blob {
            Some(b) => b,
            None => {
                let at = self.params.len() as u32;
                self.params.extend_from_slice(params);
                at
            }
        };
        let id = self.instrs.len() as Id;
        self.instrs.push(Instr {
            op,
            out: id,
            args,
            imm,
        });
        self.cse.insert(key, id);
        Ok(id)
    }

    /// Emits `op`, folding constants and fusing constant operands.
    fn emit(&mut self, op: Op, args: &[Id], params: &[f32]) -> Result<Id, ShapeError> {
        let mut a = [NONE; 3];
        a[..args.len()].copy_from_slice(args);
        let consts: Vec<Option<f32>> = args.iter().map(|&x| self.const_value(x)).collect();
        if !op.uses_table() && !args.is_empty() && consts.iter().all(Option::is_some) {
            let v: Vec<f32> = consts.iter().map(|c| c.expect("const")).collect();
            let get = |i: usize| v.get(i).copied().unwrap_or(0.0);
            let value = apply::<f32>(op, get(0), get(1), get(2), params, &Tables::default(), 0);
            return self.konst(value);
        }
        if matches!(op, Op::Min | Op::Max) && args[0] == args[1] {
            return Ok(args[0]);
        }
        // Fuse a constant operand.
        match (
            op,
            consts.first().copied().flatten(),
            consts.get(1).copied().flatten(),
        ) {
            (Op::Add, Some(c), None) => return self.add_c(args[1], c),
            (Op::Add, None, Some(c)) => return self.add_c(args[0], c),
            (Op::Sub, None, Some(c)) => return self.add_c(args[0], -c),
            (Op::Mul, Some(c), None) => return self.mul_c(args[1], c),
            (Op::Mul, None, Some(c)) => return self.mul_c(args[0], c),
            _ => {}
        }
        self.raw(op, a, params, None)
    }

    fn add_c(&mut self, a: Id, c: f32) -> Result<Id, ShapeError> {
        if c == 0.0 {
            return Ok(a);
        }
        if let Some(v) = self.const_value(a) {
            return self.konst(v + c);
        }
        self.raw(Op::AddC, [a, NONE, NONE], &[c], None)
    }

    fn mul_c(&mut self, a: Id, c: f32) -> Result<Id, ShapeError> {
        if c == 1.0 {
            return Ok(a);
        }
        if let Some(v) = self.const_value(a) {
            return self.konst(v * c);
        }
        self.raw(Op::MulC, [a, NONE, NONE], &[c], None)
    }

    fn un(&mut self, op: Op, a: Id) -> Result<Id, ShapeError> {
        self.emit(op, &[a], &[])
    }

    fn bin(&mut self, op: Op, a: Id, b: Id) -> Result<Id, ShapeError> {
        self.emit(op, &[a, b], &[])
    }

    fn clamp(&mut self, a: Id, lo: f32, hi: f32) -> Result<Id, ShapeError> {
        let lo = self.konst(lo)?;
        let hi = self.konst(hi)?;
        let m = self.bin(Op::Max, a, lo)?;
        self.bin(Op::Min, m, hi)
    }

    fn affine(&mut self, p: [Id; 3], row: Vec3, d: f32) -> Result<Id, ShapeError> {
        // Pure axis rows become cheaper fused forms.
        for axis in 0..3 {
            let mut unit = Vec3::ZERO;
            unit[axis] = row[axis];
            if row == unit {
                let scaled = self.mul_c(p[axis], row[axis])?;
                return self.add_c(scaled, d);
            }
        }
        self.emit(Op::Affine, &p, &[row.x, row.y, row.z, d])
    }

    /// Projects `p` onto the box `b` and returns the projected point with the
    /// distance from `p` to it (see the deformations in `sdfray-shape`).
    fn clamp_to_box(&mut self, p: [Id; 3], b: &Aabb) -> Result<([Id; 3], Id), ShapeError> {
        let mut q = p;
        let mut sq = Vec::new();
        for axis in 0..3 {
            q[axis] = self.clamp(p[axis], b.min[axis], b.max[axis])?;
            let d = self.bin(Op::Sub, p[axis], q[axis])?;
            sq.push(self.un(Op::Square, d)?);
        }
        let s = self.bin(Op::Add, sq[0], sq[1])?;
        let s = self.bin(Op::Add, s, sq[2])?;
        let dist = self.un(Op::Sqrt, s)?;
        Ok((q, dist))
    }

    fn compile(&mut self, shape: &Shape, p: [Id; 3]) -> Result<Id, ShapeError> {
        if let Some(&id) = self.memo.get(&(shape.id(), p)) {
            return Ok(id);
        }
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ShapeError::TooLarge {
                what: "graph depth",
                count: self.depth,
                limit: MAX_DEPTH,
            });
        }
        let id = self.compile_node(shape, p)?;
        self.depth -= 1;
        self.memo.insert((shape.id(), p), id);
        Ok(id)
    }

    /// Runs one arm of [`Builder::compile_node`] in a stack frame of its own.
    /// Unoptimized builds give a function a stack slot for every local of
    /// every arm (about 30 KiB for `compile_node`), and the compiler recurses
    /// through `compile_node` once per level of the graph: with the arms
    /// that recurse outlined, a level costs a few hundred bytes, so
    /// [`MAX_DEPTH`] levels fit the compiler thread's stack in every build.
    #[inline(never)]
    fn outlined(
        &mut self,
        arm: impl FnOnce(&mut Self) -> Result<Id, ShapeError>,
    ) -> Result<Id, ShapeError> {
        arm(self)
    }

    fn compile_node(&mut self, shape: &Shape, p: [Id; 3]) -> Result<Id, ShapeError> {
        match shape.node() {
            Node::Union { children, k } => self.outlined(|this| {
                let mut acc = this.compile(&children[0], p)?;
                for c in &children[1..] {
                    let v = this.compile(c, p)?;
                    acc = if *k > 0.0 {
                        this.emit(Op::SmoothMin, &[acc, v], &[*k])?
                    } else {
                        this.bin(Op::Min, acc, v)?
                    };
                }
                Ok(acc)
            }),
            Node::Intersection { a, b, k } | Node::Difference { a, b, k } => {
                self.outlined(|this| {
                    let va = this.compile(a, p)?;
                    let mut vb = this.compile(b, p)?;
                    if matches!(shape.node(), Node::Difference { .. }) {
                        vb = this.un(Op::Neg, vb)?;
                    }
                    Ok(if *k > 0.0 {
                        this.emit(Op::SmoothMax, &[va, vb], &[*k])?
                    } else {
                        this.bin(Op::Max, va, vb)?
                    })
                })
            }
            Node::Round { shape, radius } => self.outlined(|this| {
                let v = this.compile(shape, p)?;
                this.add_c(v, -radius)
            }),
            Node::Onion { shape, thickness } => self.outlined(|this| {
                let v = this.compile(shape, p)?;
                let a = this.un(Op::Abs, v)?;
                this.add_c(a, -thickness)
            }),
            Node::Elongate { shape, half } => self.outlined(|this| {
                let mut q = p;
                for axis in 0..3 {
                    if half[axis] > 0.0 {
                        let c = this.clamp(p[axis], -half[axis], half[axis])?;
                        q[axis] = this.bin(Op::Sub, p[axis], c)?;
                    }
                }
                this.compile(shape, q)
            }),
            Node::Translate { shape, offset } => self.outlined(|this| {
                let mut q = p;
                for axis in 0..3 {
                    q[axis] = this.add_c(p[axis], -offset[axis])?;
                }
                this.compile(shape, q)
            }),
            Node::Rotate { shape, rotation } => self.outlined(|this| {
                let m = Mat3::from_quat(rotation.inverse());
                let q = [
                    this.affine(p, m.row(0), 0.0)?,
                    this.affine(p, m.row(1), 0.0)?,
                    this.affine(p, m.row(2), 0.0)?,
                ];
                this.compile(shape, q)
            }),
            Node::Scale { shape, factor } => self.outlined(|this| {
                let q = [
                    this.mul_c(p[0], 1.0 / factor)?,
                    this.mul_c(p[1], 1.0 / factor)?,
                    this.mul_c(p[2], 1.0 / factor)?,
                ];
                let v = this.compile(shape, q)?;
                this.mul_c(v, *factor)
            }),
            Node::ScaleXyz { shape, factor } => self.outlined(|this| {
                let q = [
                    this.mul_c(p[0], 1.0 / factor.x)?,
                    this.mul_c(p[1], 1.0 / factor.y)?,
                    this.mul_c(p[2], 1.0 / factor.z)?,
                ];
                let v = this.compile(shape, q)?;
                this.mul_c(v, factor.min_element())
            }),
            Node::Mirror { shape, x, y, z } => self.outlined(|this| {
                let mut q = p;
                for (axis, on) in [*x, *y, *z].into_iter().enumerate() {
                    if on {
                        q[axis] = this.un(Op::Abs, p[axis])?;
                    }
                }
                this.compile(shape, q)
            }),
            Node::Repeat {
                shape,
                period,
                count,
                padding,
            } => self.outlined(|this| this.repeat(shape, p, *period, *count, *padding)),
            Node::Extrude { shape, height } => self.outlined(|this| {
                let zero = this.konst(0.0)?;
                let d = this.compile(shape, [p[0], p[1], zero])?;
                let az = this.un(Op::Abs, p[2])?;
                let w = this.add_c(az, -height * 0.5)?;
                this.corner(d, w)
            }),
            Node::Revolve { shape, offset } => self.outlined(|this| {
                let xx = this.un(Op::Square, p[0])?;
                let yy = this.un(Op::Square, p[1])?;
                let r2 = this.bin(Op::Add, xx, yy)?;
                let r = this.un(Op::Sqrt, r2)?;
                let r = this.add_c(r, -offset)?;
                let zero = this.konst(0.0)?;
                this.compile(shape, [r, p[2], zero])
            }),
            Node::BendLinear {
                shape,
                p0,
                p1,
                v,
                ease,
            } => self.outlined(|this| {
                let e = this.along(p, *p0, *p1, *ease)?;
                let mut q = p;
                for axis in 0..3 {
                    if v[axis] != 0.0 {
                        let m = this.mul_c(e, -v[axis])?;
                        q[axis] = this.bin(Op::Add, p[axis], m)?;
                    }
                }
                this.compile(shape, q)
            }),
            Node::BendRadial {
                shape,
                r0,
                r1,
                dz,
                ease,
            } => self.outlined(|this| {
                let e = this.radial(p, *r0, *r1, *ease)?;
                let m = this.mul_c(e, -dz)?;
                let z = this.bin(Op::Add, p[2], m)?;
                this.compile(shape, [p[0], p[1], z])
            }),
            Node::WrapAround {
                shape,
                x0,
                x1,
                radius,
                ease,
            } => self.outlined(|this| {
                let rho = this.rho(p)?;
                let d = this.add_c(rho, -radius)?;
                let y = this.un(Op::Neg, d)?;
                let a = this.bin(Op::Atan2, p[1], p[0])?;
                let t = this.mul_c(a, 1.0 / std::f32::consts::TAU)?;
                let t = this.add_c(t, 0.5)?;
                let t = this.clamp(t, 0.0, 1.0)?;
                let e = this.ease(*ease, t)?;
                let x = this.mul_c(e, x1 - x0)?;
                let x = this.add_c(x, *x0)?;
                this.compile(shape, [x, y, p[2]])
            }),
            Node::TransitionLinear { a, b, p0, p1, ease } => self.outlined(|this| {
                let e = this.along(p, *p0, *p1, *ease)?;
                this.blend(a, b, p, e)
            }),
            Node::TransitionRadial { a, b, r0, r1, ease } => self.outlined(|this| {
                let e = this.radial(p, *r0, *r1, *ease)?;
                this.blend(a, b, p, e)
            }),
            Node::Twist { shape, rate } => self.outlined(|this| {
                let rho = deform::twist_radius(&shape.bounds()).max(1e-6);
                // Project onto the cylinder of radius ρ, twist, add the radial excess.
                let xx = this.un(Op::Square, p[0])?;
                let zz = this.un(Op::Square, p[2])?;
                let r2 = this.bin(Op::Add, xx, zz)?;
                let r = this.un(Op::Sqrt, r2)?;
                let rho_c = this.konst(rho)?;
                let rm = this.bin(Op::Max, r, rho_c)?;
                let s = this.bin(Op::Div, rho_c, rm)?;
                let xp = this.bin(Op::Mul, p[0], s)?;
                let zp = this.bin(Op::Mul, p[2], s)?;
                let angle = this.mul_c(p[1], rate.to_radians())?;
                let c = this.un(Op::Cos, angle)?;
                let sn = this.un(Op::Sin, angle)?;
                let (t0, t1) = (this.bin(Op::Mul, c, xp)?, this.bin(Op::Mul, sn, zp)?);
                let x2 = this.bin(Op::Sub, t0, t1)?;
                let (t2, t3) = (this.bin(Op::Mul, sn, xp)?, this.bin(Op::Mul, c, zp)?);
                let z2 = this.bin(Op::Add, t2, t3)?;
                let v = this.compile(shape, [x2, p[1], z2])?;
                let excess = this.add_c(r, -rho)?;
                let zero = this.konst(0.0)?;
                let excess = this.bin(Op::Max, excess, zero)?;
                this.bin(Op::Add, v, excess)
            }),
            Node::Bend { shape, rate } => self.outlined(|this| {
                let b = deform::bend_box(&shape.bounds());
                let (q, dist) = this.clamp_to_box(p, &b)?;
                let angle = this.mul_c(q[0], rate.to_radians())?;
                let c = this.un(Op::Cos, angle)?;
                let sn = this.un(Op::Sin, angle)?;
                let (t0, t1) = (this.bin(Op::Mul, c, q[0])?, this.bin(Op::Mul, sn, q[1])?);
                let x2 = this.bin(Op::Sub, t0, t1)?;
                let (t2, t3) = (this.bin(Op::Mul, sn, q[0])?, this.bin(Op::Mul, c, q[1])?);
                let y2 = this.bin(Op::Add, t2, t3)?;
                let v = this.compile(shape, [x2, y2, q[2]])?;
                this.bin(Op::Add, v, dist)
            }),
            Node::Taper { shape, rate } => self.outlined(|this| {
                let (b, _, _) = deform::taper_box(&shape.bounds(), *rate);
                let (q, dist) = this.clamp_to_box(p, &b)?;
                let s = this.mul_c(q[1], *rate)?;
                let s = this.add_c(s, 1.0)?;
                let x2 = this.bin(Op::Div, q[0], s)?;
                let z2 = this.bin(Op::Div, q[2], s)?;
                let v = this.compile(shape, [x2, q[1], z2])?;
                this.bin(Op::Add, v, dist)
            }),
            Node::Displace {
                shape,
                by,
                amplitude,
                ..
            } => self.outlined(|this| {
                let v = this.compile(shape, p)?;
                let g = this.compile(by, p)?;
                let g = this.clamp(g, -amplitude, *amplitude)?;
                this.bin(Op::Add, v, g)
            }),
            Node::Unary(op, a) => self.outlined(|this| {
                let a = this.compile(a, p)?;
                let op = match op {
                    UnaryOp::Neg => Op::Neg,
                    UnaryOp::Abs => Op::Abs,
                    UnaryOp::Sqrt => Op::Sqrt,
                    UnaryOp::Square => Op::Square,
                    UnaryOp::Exp => Op::Exp,
                    UnaryOp::Ln => Op::Ln,
                    UnaryOp::Sin => Op::Sin,
                    UnaryOp::Cos => Op::Cos,
                    UnaryOp::Tan => Op::Tan,
                    UnaryOp::Asin => Op::Asin,
                    UnaryOp::Acos => Op::Acos,
                    UnaryOp::Atan => Op::Atan,
                    UnaryOp::Floor => Op::Floor,
                    UnaryOp::Not => Op::Not,
                };
                this.un(op, a)
            }),
            Node::Binary(op, a, b) => self.outlined(|this| {
                let a = this.compile(a, p)?;
                let b = this.compile(b, p)?;
                let op = match op {
                    BinaryOp::Add => Op::Add,
                    BinaryOp::Sub => Op::Sub,
                    BinaryOp::Mul => Op::Mul,
                    BinaryOp::Div => Op::Div,
                    BinaryOp::Min => Op::Min,
                    BinaryOp::Max => Op::Max,
                    BinaryOp::Pow => Op::Pow,
                    BinaryOp::Atan2 => Op::Atan2,
                    BinaryOp::Mod => Op::Mod,
                    BinaryOp::Lt => Op::Lt,
                    BinaryOp::Gt => Op::Gt,
                    BinaryOp::Le => Op::Le,
                    BinaryOp::Ge => Op::Ge,
                    BinaryOp::Eq => Op::Eq,
                };
                this.bin(op, a, b)
            }),
            Node::Color { shape, .. } => self.compile(shape, p),
            // Leaves: no recursion, so their locals stay off the recursion path.
            _ => self.compile_leaf(shape, p),
        }
    }

    /// A repeat: the child at the point's own cell (and at `padding` cells
    /// around it), and, when the child reaches less than `padding + ½`
    /// periods from its centre ([`sdfray_shape::repeat_reach`]) and is a
    /// distance bound, a lower bound of the distance to the copies not
    /// evaluated (below). That bound is 1-Lipschitz and takes the same value
    /// on both sides of every cell face, where the copies one side
    /// evaluates and the other does not are at least that far: the repeat
    /// is a continuous distance bound.
    fn repeat(
        &mut self,
        shape: &Shape,
        p: [Id; 3],
        period: Vec3,
        count: Option<[u32; 3]>,
        padding: u32,
    ) -> Result<Id, ShapeError> {
        let axes: Vec<usize> = (0..3).filter(|&a| period[a] > 0.0).collect();
        let limit = |a: usize| count.map_or(f32::INFINITY, |n| n[a] as f32);
        let mut q = p;
        for &a in &axes {
            q[a] = self.emit(Op::Repeat, &[p[a]], &[period[a], 1.0 / period[a], limit(a)])?;
        }
        let own = q;
        let n = padding as i32;
        // The own cell's index per repeated axis, when it is needed.
        let mut cells = [None; 3];
        if n > 0 {
            for &a in &axes {
                let d = self.bin(Op::Sub, p[a], own[a])?;
                let t = self.mul_c(d, 1.0 / period[a])?;
                let t = self.add_c(t, 0.5)?;
                cells[a] = Some(self.un(Op::Floor, t)?);
            }
        }
        let mut value = self.compile(shape, own)?;
        if n > 0 {
            // Every offset in [-n, n] on each repeated axis but (0, 0, 0).
            let mut offsets = vec![[0i32; 3]];
            for &a in &axes {
                offsets = offsets
                    .into_iter()
                    .flat_map(|o| {
                        (-n..=n).map(move |k| {
                            let mut o = o;
                            o[a] = k;
                            o
                        })
                    })
                    .collect();
            }
            for o in offsets.into_iter().filter(|o| *o != [0; 3]) {
                let mut q = p;
                for &a in &axes {
                    let cell = cells[a].expect("cells of repeated axes");
                    let mut j = self.add_c(cell, o[a] as f32)?;
                    if count.is_some() {
                        j = self.clamp(j, -limit(a), limit(a))?;
                    }
                    let shift = self.mul_c(j, -period[a])?;
                    q[a] = self.bin(Op::Add, p[a], shift)?;
                }
                let v = self.compile(shape, q)?;
                value = self.bin(Op::Min, value, v)?;
            }
        }
        let child = shape.bounds();
        let reach = match sdfray_shape::repeat_reach(&child, period, padding) {
            Some(r) if shape.exactness() != sdfray_shape::Exactness::Field => r,
            _ => return Ok(value),
        };
        // How far outside, on each axis, the point is from every copy: the
        // child's box on axes not repeated, the whole array's box on limited
        // ones, nothing on endless ones.
        let mut outside = [None; 3];
        for a in 0..3 {
            let (lo, hi) = if axes.contains(&a) {
                let n = limit(a);
                (-n * period[a] - reach[a], n * period[a] + reach[a])
            } else {
                (child.min[a], child.max[a])
            };
            if !(lo.is_finite() && hi.is_finite()) {
                continue;
            }
            let below = self.add_c(p[a], -lo)?;
            let below = self.un(Op::Neg, below)?;
            let above = self.add_c(p[a], -hi)?;
            let o = self.bin(Op::Max, below, above)?;
            let zero = self.konst(0.0)?;
            let o = self.bin(Op::Max, o, zero)?;
            outside[a] = Some(self.un(Op::Square, o)?);
        }
        let mut far: Option<Id> = None;
        for &a in &axes {
            // The copies beyond `padding` cells along `a` lie at least
            // `(padding + ½)·period − reach + |t − period/2|` away along
            // `a`, for `t = |q_a|` (`t > period/2` only past the end of a
            // limited repeat), and within the box of every copy across.
            let half = 0.5 * period[a];
            let base = (padding as f32 + 0.5) * period[a] - reach[a];
            let t = self.un(Op::Abs, own[a])?;
            let t = self.add_c(t, -half)?;
            let t = self.un(Op::Abs, t)?;
            let gap = self.add_c(t, base)?;
            let mut across = None;
            for b in (0..3).filter(|&b| b != a) {
                if let Some(o) = outside[b] {
                    across = Some(match across {
                        None => o,
                        Some(s) => self.bin(Op::Add, s, o)?,
                    });
                }
            }
            let gap = match across {
                Some(o2) => {
                    let g2 = self.un(Op::Square, gap)?;
                    let d2 = self.bin(Op::Add, g2, o2)?;
                    self.un(Op::Sqrt, d2)?
                }
                None => gap,
            };
            far = Some(match far {
                None => gap,
                Some(f) => self.bin(Op::Min, f, gap)?,
            });
        }
        match far {
            Some(f) => self.bin(Op::Min, value, f),
            None => Ok(value),
        }
    }

    /// `length(p.xy)`.
    fn rho(&mut self, p: [Id; 3]) -> Result<Id, ShapeError> {
        let xx = self.un(Op::Square, p[0])?;
        let yy = self.un(Op::Square, p[1])?;
        let r2 = self.bin(Op::Add, xx, yy)?;
        self.un(Op::Sqrt, r2)
    }

    /// `e(t)`, `t` the position of `p` along `p0 → p1` clamped to `[0, 1]`.
    fn along(&mut self, p: [Id; 3], p0: Vec3, p1: Vec3, ease: Ease) -> Result<Id, ShapeError> {
        let ab = p1 - p0;
        let row = ab / ab.length_squared();
        let t = self.affine(p, row, -p0.dot(row))?;
        let t = self.clamp(t, 0.0, 1.0)?;
        self.ease(ease, t)
    }

    /// `e(t)`, `t = clamp((ρ − r0)/(r1 − r0), 0, 1)`.
    fn radial(&mut self, p: [Id; 3], r0: f32, r1: f32, ease: Ease) -> Result<Id, ShapeError> {
        let rho = self.rho(p)?;
        let t = self.add_c(rho, -r0)?;
        let t = self.mul_c(t, 1.0 / (r1 - r0))?;
        let t = self.clamp(t, 0.0, 1.0)?;
        self.ease(ease, t)
    }

    /// `a + e·(b − a)`.
    fn blend(&mut self, a: &Shape, b: &Shape, p: [Id; 3], e: Id) -> Result<Id, ShapeError> {
        let va = self.compile(a, p)?;
        let vb = self.compile(b, p)?;
        let d = self.bin(Op::Sub, vb, va)?;
        let m = self.bin(Op::Mul, e, d)?;
        self.bin(Op::Add, va, m)
    }

    /// `if c then a else b` for `c` in {0, 1}: `b + c·(a − b)`.
    fn select(&mut self, c: Id, a: Id, b: Id) -> Result<Id, ShapeError> {
        let d = self.bin(Op::Sub, a, b)?;
        let m = self.bin(Op::Mul, c, d)?;
        self.bin(Op::Add, b, m)
    }

    /// `1 − x`.
    fn one_minus(&mut self, x: Id) -> Result<Id, ShapeError> {
        let n = self.un(Op::Neg, x)?;
        self.add_c(n, 1.0)
    }

    /// The easing curve at `t` (in `[0, 1]`), as `sdfray_shape::ease` defines it.
    fn ease(&mut self, ease: Ease, t: Id) -> Result<Id, ShapeError> {
        if ease.family == Family::Square {
            let at = match ease.mode {
                Mode::In => 1.0,
                Mode::Out => 0.0,
                Mode::InOut => 0.5,
            };
            let k = self.konst(at)?;
            let op = if ease.mode == Mode::Out {
                Op::Gt
            } else {
                Op::Ge
            };
            return self.bin(op, t, k);
        }
        match ease.mode {
            Mode::In => self.ease_in(ease, t),
            Mode::Out => {
                let u = self.one_minus(t)?;
                let g = self.ease_in(ease, u)?;
                self.one_minus(g)
            }
            Mode::InOut => {
                let t2 = self.mul_c(t, 2.0)?;
                let lo = self.ease_in(ease, t2)?;
                let lo = self.mul_c(lo, 0.5)?;
                let u = self.one_minus(t)?;
                let u2 = self.mul_c(u, 2.0)?;
                let hi = self.ease_in(ease, u2)?;
                let hi = self.mul_c(hi, -0.5)?;
                let hi = self.add_c(hi, 1.0)?;
                let half = self.konst(0.5)?;
                let c = self.bin(Op::Lt, t, half)?;
                self.select(c, lo, hi)
            }
        }
    }

    /// The family's "in" curve `g(t)`.
    fn ease_in(&mut self, ease: Ease, t: Id) -> Result<Id, ShapeError> {
        use std::f32::consts::{LN_2, PI};
        let pow = |this: &mut Self, n: u32| -> Result<Id, ShapeError> {
            let mut acc = t;
            for _ in 1..n {
                acc = this.bin(Op::Mul, acc, t)?;
            }
            Ok(acc)
        };
        // 2^(10(t − 1)) = exp(10·ln 2·t − 10·ln 2).
        let expo = |this: &mut Self| -> Result<Id, ShapeError> {
            let a = this.mul_c(t, 10.0 * LN_2)?;
            let a = this.add_c(a, -10.0 * LN_2)?;
            this.un(Op::Exp, a)
        };
        match ease.family {
            Family::Linear => Ok(t),
            Family::Quad => self.un(Op::Square, t),
            Family::Cubic => pow(self, 3),
            Family::Quart => {
                let s = self.un(Op::Square, t)?;
                self.un(Op::Square, s)
            }
            Family::Quint => pow(self, 5),
            Family::Sine => {
                let a = self.mul_c(t, PI / 2.0)?;
                let c = self.un(Op::Cos, a)?;
                self.one_minus(c)
            }
            Family::Expo => expo(self),
            Family::Circ => {
                let s = self.un(Op::Square, t)?;
                let s = self.one_minus(s)?;
                let zero = self.konst(0.0)?;
                let s = self.bin(Op::Max, s, zero)?;
                let r = self.un(Op::Sqrt, s)?;
                self.one_minus(r)
            }
            Family::Elastic => {
                let x = expo(self)?;
                let a = self.add_c(t, -1.125)?;
                let a = self.mul_c(a, 4.0 * PI)?;
                let sn = self.un(Op::Sin, a)?;
                let m = self.bin(Op::Mul, x, sn)?;
                self.un(Op::Neg, m)
            }
            Family::Back => {
                let k = ease.back_k() as f32;
                let s = self.un(Op::Square, t)?;
                let l = self.mul_c(t, k + 1.0)?;
                let l = self.add_c(l, -k)?;
                self.bin(Op::Mul, s, l)
            }
            Family::Bounce => {
                let u = self.one_minus(t)?;
                let b = self.out_bounce(u)?;
                self.one_minus(b)
            }
            Family::Square => unreachable!("steps are handled by Builder::ease"),
        }
    }

    /// Penner's bounce (see `sdfray_shape::ease::out_bounce`).
    fn out_bounce(&mut self, t: Id) -> Result<Id, ShapeError> {
        let parabola = |this: &mut Self, a: f32, b: f32, c: f32| -> Result<Id, ShapeError> {
            let s = this.un(Op::Square, t)?;
            let s = this.mul_c(s, a)?;
            let l = this.mul_c(t, b)?;
            let v = this.bin(Op::Add, s, l)?;
            this.add_c(v, c)
        };
        let p0 = parabola(self, 121.0 / 16.0, 0.0, 0.0)?;
        let p1 = parabola(self, 363.0 / 40.0, -99.0 / 10.0, 17.0 / 5.0)?;
        let p2 = parabola(self, 4356.0 / 361.0, -35442.0 / 1805.0, 16061.0 / 1805.0)?;
        let p3 = parabola(self, 54.0 / 5.0, -513.0 / 25.0, 268.0 / 25.0)?;
        let k2 = self.konst(9.0 / 10.0)?;
        let c2 = self.bin(Op::Lt, t, k2)?;
        let v = self.select(c2, p2, p3)?;
        let k1 = self.konst(8.0 / 11.0)?;
        let c1 = self.bin(Op::Lt, t, k1)?;
        let v = self.select(c1, p1, v)?;
        let k0 = self.konst(4.0 / 11.0)?;
        let c0 = self.bin(Op::Lt, t, k0)?;
        self.select(c0, p0, v)
    }

    /// The distance from `(a, b)` to the negative quadrant, signed:
    /// `min(max(a, b), 0) + length(max((a, b), 0))` (a box's corner in 2D;
    /// extrusions and rectangles).
    fn corner(&mut self, a: Id, b: Id) -> Result<Id, ShapeError> {
        let zero = self.konst(0.0)?;
        let m = self.bin(Op::Max, a, b)?;
        let inside = self.bin(Op::Min, m, zero)?;
        let a0 = self.bin(Op::Max, a, zero)?;
        let b0 = self.bin(Op::Max, b, zero)?;
        let a2 = self.un(Op::Square, a0)?;
        let b2 = self.un(Op::Square, b0)?;
        let s = self.bin(Op::Add, a2, b2)?;
        let outside = self.un(Op::Sqrt, s)?;
        self.bin(Op::Add, inside, outside)
    }

    /// A rectangle of half-size `h` in the xy plane.
    fn rectangle(&mut self, p: [Id; 3], h: glam::Vec2) -> Result<Id, ShapeError> {
        let ax = self.un(Op::Abs, p[0])?;
        let qx = self.add_c(ax, -h.x)?;
        let ay = self.un(Op::Abs, p[1])?;
        let qy = self.add_c(ay, -h.y)?;
        self.corner(qx, qy)
    }

    /// A polygon in the xy plane: the distance to the nearest edge, negative
    /// where the edges wind an odd number of times (each edge the point's
    /// horizontal ray crosses flips the sign).
    /// The signed distance to closed loops in xy: the distance to the
    /// nearest edge, negative where the edges cross a ray to +x an odd
    /// number of times (one loop is a polygon).
    fn polygon(&mut self, p: [Id; 3], loops: &[Vec<glam::Vec2>]) -> Result<Id, ShapeError> {
        let (x, y) = (p[0], p[1]);
        let mut best: Option<Id> = None;
        let mut sign: Option<Id> = None;
        for points in loops {
            let n = points.len();
            for i in 0..n {
                let (vi, vj) = (points[i], points[(i + n - 1) % n]);
                let e = vj - vi;
                // w = p − vi; the nearest point of the edge: vi + e·clamp(w·e/e·e).
                let wx = self.add_c(x, -vi.x)?;
                let wy = self.add_c(y, -vi.y)?;
                let ee = e.length_squared();
                let d = if ee > 0.0 {
                    let ex = self.mul_c(wx, e.x / ee)?;
                    let ey = self.mul_c(wy, e.y / ee)?;
                    let t = self.bin(Op::Add, ex, ey)?;
                    let t = self.clamp(t, 0.0, 1.0)?;
                    let tx = self.mul_c(t, -e.x)?;
                    let ty = self.mul_c(t, -e.y)?;
                    let bx = self.bin(Op::Add, wx, tx)?;
                    let by = self.bin(Op::Add, wy, ty)?;
                    let bx2 = self.un(Op::Square, bx)?;
                    let by2 = self.un(Op::Square, by)?;
                    self.bin(Op::Add, bx2, by2)?
                } else {
                    let wx2 = self.un(Op::Square, wx)?;
                    let wy2 = self.un(Op::Square, wy)?;
                    self.bin(Op::Add, wx2, wy2)?
                };
                best = Some(match best {
                    None => d,
                    Some(b) => self.bin(Op::Min, b, d)?,
                });
                // The edge flips the sign when y lies in [vi.y, vj.y) or
                // [vj.y, vi.y) and the point is on the side where the crossing
                // is to its right: c1 = y ≥ vi.y, c2 = y < vj.y,
                // c3 = e.x·w.y > e.y·w.x; a flip when all three agree.
                let vy = self.konst(vi.y)?;
                let c1 = self.bin(Op::Ge, y, vy)?;
                let wy_ = self.konst(vj.y)?;
                let c2 = self.bin(Op::Lt, y, wy_)?;
                let l = self.mul_c(wy, e.x)?;
                let r = self.mul_c(wx, e.y)?;
                let c3 = self.bin(Op::Gt, l, r)?;
                let a = self.bin(Op::Eq, c1, c2)?;
                let b = self.bin(Op::Eq, c2, c3)?;
                let flip = self.bin(Op::Mul, a, b)?;
                // 1 − 2·flip: −1 where it flips.
                let f = self.mul_c(flip, -2.0)?;
                let f = self.add_c(f, 1.0)?;
                sign = Some(match sign {
                    None => f,
                    Some(s) => self.bin(Op::Mul, s, f)?,
                });
            }
        }
        let d = self.un(Op::Sqrt, best.expect("three points or more"))?;
        self.bin(Op::Mul, d, sign.expect("three points or more"))
    }

    /// `sqrt(a² + b²)`.
    fn length2(&mut self, a: Id, b: Id) -> Result<Id, ShapeError> {
        let a2 = self.un(Op::Square, a)?;
        let b2 = self.un(Op::Square, b)?;
        let s = self.bin(Op::Add, a2, b2)?;
        self.un(Op::Sqrt, s)
    }

    /// `(a − ca)² + (b − cb)²`.
    fn dist2_to(&mut self, a: Id, b: Id, ca: f32, cb: f32) -> Result<Id, ShapeError> {
        let da = self.add_c(a, -ca)?;
        let db = self.add_c(b, -cb)?;
        let a2 = self.un(Op::Square, da)?;
        let b2 = self.un(Op::Square, db)?;
        self.bin(Op::Add, a2, b2)
    }

    /// ±1 as `v` is negative or not.
    fn sign(&mut self, v: Id) -> Result<Id, ShapeError> {
        let zero = self.konst(0.0)?;
        let neg = self.bin(Op::Lt, v, zero)?;
        let m = self.mul_c(neg, -2.0)?;
        self.add_c(m, 1.0)
    }

    /// Quilez's `sdBezier` less half the stroke: the parameters nearest the
    /// point are the roots of `f′(t)`, `f(t) = |B(t) − p|²`, a cubic that
    /// is depressed to `s³ + 3ps + q = 0` (`t = s − kx`; its coefficients
    /// are affine in the point, so they are written as constants here).
    /// One real root (`q² + 4p³ ≥ 0`): Cardano's `s = w − p/w`, `w` the
    /// cube root of the larger-magnitude root of `z² + qz − p³` (so
    /// nothing cancels). Three: the trigonometric form, whose middle root
    /// is a maximum of `f` and is left out (Quilez). Both branches are
    /// finite everywhere (their guards), so choosing between them
    /// arithmetically is exact.
    fn quadratic_bezier(
        &mut self,
        p: [Id; 3],
        a: glam::Vec2,
        b: glam::Vec2,
        c: glam::Vec2,
        thickness: f32,
    ) -> Result<Id, ShapeError> {
        let (a, b, c) = (a.as_dvec2(), b.as_dvec2(), c.as_dvec2());
        let (lin, quad) = (b - a, a - 2.0 * b + c);
        let half = f64::from(thickness) * 0.5;
        let (x, y) = (p[0], p[1]);
        // The point of B(t) = a + 2t·lin + t²·quad less the point, squared.
        let dist2 = |me: &mut Self, t: Id| -> Result<Id, ShapeError> {
            let t2 = me.un(Op::Square, t)?;
            let mut sq = [NONE; 2];
            for (axis, (coord, slot)) in [x, y].into_iter().zip(&mut sq).enumerate() {
                let l = me.mul_c(t, (2.0 * lin[axis]) as f32)?;
                let q = me.mul_c(t2, quad[axis] as f32)?;
                let e = me.bin(Op::Add, l, q)?;
                let e = me.add_c(e, a[axis] as f32)?;
                let e = me.bin(Op::Sub, e, coord)?;
                *slot = me.un(Op::Square, e)?;
            }
            me.bin(Op::Add, sq[0], sq[1])
        };
        if quad.length_squared() <= 1e-10 * lin.length_squared() {
            // Control points on a line with b (nearly) midway: the segment
            // from a to c (B strays from it by at most |quad|/4).
            let ac = c - a;
            let row = (ac / ac.length_squared()).as_vec2();
            let t = self.affine(
                p,
                Vec3::new(row.x, row.y, 0.0),
                -(a.dot(ac) / ac.length_squared()) as f32,
            )?;
            let t = self.clamp(t, 0.0, 1.0)?;
            let ex = self.mul_c(t, ac.x as f32)?;
            let ex = self.add_c(ex, a.x as f32)?;
            let ex = self.bin(Op::Sub, ex, x)?;
            let ey = self.mul_c(t, ac.y as f32)?;
            let ey = self.add_c(ey, a.y as f32)?;
            let ey = self.bin(Op::Sub, ey, y)?;
            let d = self.length2(ex, ey)?;
            return self.add_c(d, -half as f32);
        }
        let kk = 1.0 / quad.length_squared();
        let kx = kk * lin.dot(quad);
        // ky = ky0 + ky1·pos, kz = kz0 + kz1·pos (with d = a − pos).
        let ky0 = kk * (2.0 * lin.length_squared() + a.dot(quad)) / 3.0;
        let ky1 = -quad * (kk / 3.0);
        let kz0 = kk * a.dot(lin);
        let kz1 = -lin * kk;
        let (p0, prow) = (ky0 - kx * kx, ky1);
        let (q0, qrow) = (
            kx * (2.0 * kx * kx - 3.0 * ky0) + kz0,
            kz1 - ky1 * (3.0 * kx),
        );
        let row = |v: glam::DVec2| Vec3::new(v.x as f32, v.y as f32, 0.0);
        let pp = self.affine(p, row(prow), p0 as f32)?;
        let qq = self.affine(p, row(qrow), q0 as f32)?;
        let zero = self.konst(0.0)?;
        let q2 = self.un(Op::Square, qq)?;
        let pp2 = self.un(Op::Square, pp)?;
        let pp3 = self.bin(Op::Mul, pp2, pp)?;
        let pp3 = self.mul_c(pp3, 4.0)?;
        let h = self.bin(Op::Add, q2, pp3)?;
        // One real root.
        let sh = self.bin(Op::Max, h, zero)?;
        let sh = self.un(Op::Sqrt, sh)?;
        let sq = self.sign(qq)?;
        let big = self.bin(Op::Mul, sq, sh)?;
        let big = self.bin(Op::Add, qq, big)?;
        let big = self.mul_c(big, -0.5)?;
        let mag = self.un(Op::Abs, big)?;
        let third = self.konst(1.0 / 3.0)?;
        let w = self.bin(Op::Pow, mag, third)?;
        let sw = self.sign(big)?;
        let w = self.bin(Op::Mul, w, sw)?;
        // w = 0 only where p = q = 0 (a triple root, s = 0).
        let w0 = self.bin(Op::Eq, w, zero)?;
        let wd = self.bin(Op::Add, w, w0)?;
        let pw = self.bin(Op::Div, pp, wd)?;
        let s1 = self.bin(Op::Sub, w, pw)?;
        let t1 = self.add_c(s1, -kx as f32)?;
        let t1 = self.clamp(t1, 0.0, 1.0)?;
        let one = dist2(self, t1)?;
        // Three real roots (then p < 0): s = 2√−p·cos(θ/3 + 2πj/3),
        // cos θ = −q / (2(−p)^{3/2}), kept inside (−1, 1) so that acos
        // and its derivative stay finite.
        let mp = self.un(Op::Neg, pp)?;
        let tiny = self.konst(1e-20)?;
        let mp = self.bin(Op::Max, mp, tiny)?;
        let z = self.un(Op::Sqrt, mp)?;
        let den = self.bin(Op::Mul, mp, z)?;
        let den = self.mul_c(den, -2.0)?;
        let ratio = self.bin(Op::Div, qq, den)?;
        let ratio = self.clamp(ratio, -0.999_999_94, 0.999_999_94)?;
        let v = self.un(Op::Acos, ratio)?;
        let v = self.mul_c(v, 1.0 / 3.0)?;
        let m = self.un(Op::Cos, v)?;
        let n = self.un(Op::Sin, v)?;
        let n = self.mul_c(n, 3f32.sqrt())?;
        let ta = self.bin(Op::Mul, m, z)?;
        let ta = self.mul_c(ta, 2.0)?;
        let ta = self.add_c(ta, -kx as f32)?;
        let ta = self.clamp(ta, 0.0, 1.0)?;
        let nm = self.bin(Op::Add, n, m)?;
        let tb = self.bin(Op::Mul, nm, z)?;
        let tb = self.un(Op::Neg, tb)?;
        let tb = self.add_c(tb, -kx as f32)?;
        let tb = self.clamp(tb, 0.0, 1.0)?;
        let da = dist2(self, ta)?;
        let db = dist2(self, tb)?;
        let three = self.bin(Op::Min, da, db)?;
        let neg = self.bin(Op::Lt, h, zero)?;
        let best = self.select(neg, three, one)?;
        let d = self.un(Op::Sqrt, best)?;
        self.add_c(d, -half as f32)
    }

    /// `c[0] + c[1]·t + c[2]·t² + …` by Horner's rule.
    fn poly(&mut self, c: &[Id], t: Id) -> Result<Id, ShapeError> {
        let (&top, rest) = c.split_last().expect("a coefficient or more");
        let mut acc = top;
        for &ci in rest.iter().rev() {
            let m = self.bin(Op::Mul, acc, t)?;
            acc = self.bin(Op::Add, m, ci)?;
        }
        Ok(acc)
    }

    /// A root of the polynomial `c` in `[l, r]` (`l ≤ r`) where it changes
    /// sign there at most once, by [`BISECTIONS`] halvings (to the last bit
    /// of an `f32` on `[0, 1]`); a point near `r` where its sign at `r` is
    /// that at `l`. The bracket's low end moves up by the known half-width
    /// or stays, so under interval arithmetic too it stays within `[l, r]`.
    fn bisect(&mut self, c: &[Id], l: Id, r: Id) -> Result<Id, ShapeError> {
        let zero = self.konst(0.0)?;
        let at_l = self.poly(c, l)?;
        let positive_at_l = self.bin(Op::Gt, at_l, zero)?;
        let width = self.bin(Op::Sub, r, l)?;
        let mut lo = l;
        for k in 1..=BISECTIONS {
            let half = self.mul_c(width, 0.5f32.powi(k as i32))?;
            let mid = self.bin(Op::Add, lo, half)?;
            let v = self.poly(c, mid)?;
            let positive = self.bin(Op::Gt, v, zero)?;
            // The sign at l again: the root lies above mid.
            let same = self.bin(Op::Eq, positive, positive_at_l)?;
            let step = self.bin(Op::Mul, same, half)?;
            lo = self.bin(Op::Add, lo, step)?;
        }
        let half = self.mul_c(width, 0.5f32.powi(BISECTIONS as i32 + 1))?;
        self.bin(Op::Add, lo, half)
    }

    /// The ellipse of semi-axes `radii = (a, b)`. Folded into the first
    /// quadrant (`x, y ≥ 0`), the outline there is `P(u) = (a(1 − u²),
    /// 2bu)/(1 + u²)`, `u = tan(θ/2)` in `[0, 1]`, and `(P(u) − p)·P′(u)`
    /// times `(1 + u²)³/2` is the quartic `G(u) = 2(b² − a²)u(1 − u²) +
    /// 2ax·u(1 + u²) − by(1 − u⁴)`, with `G(0) = −by ≤ 0 ≤ 4ax = G(1)`. A
    /// point of the open quadrant has exactly one foot of a normal in it
    /// (Eberly, "Distance from a point to an ellipse": the nearest point is
    /// the one root of a function that decreases over the parameters of
    /// the quadrant), so `G` changes sign once and bisection finds the
    /// nearest point. On an axis it finds it too: where `G < 0` just past
    /// `u = 0` (inside the evolute's cusp) the inner root, else the end.
    /// The sign is that of `(x/a)² + (y/b)² − 1`.
    fn ellipse(&mut self, p: [Id; 3], radii: glam::Vec2) -> Result<Id, ShapeError> {
        let (a, b) = (radii.x, radii.y);
        let x = self.un(Op::Abs, p[0])?;
        let y = self.un(Op::Abs, p[1])?;
        let e = 2.0 * (b * b - a * a);
        let c4 = self.mul_c(y, b)?;
        let c0 = self.un(Op::Neg, c4)?;
        let ax2 = self.mul_c(x, 2.0 * a)?;
        let c1 = self.add_c(ax2, e)?;
        let c2 = self.konst(0.0)?;
        let c3 = self.add_c(ax2, -e)?;
        let (zero, one) = (self.konst(0.0)?, self.konst(1.0)?);
        let u = self.bisect(&[c0, c1, c2, c3, c4], zero, one)?;
        let u2 = self.un(Op::Square, u)?;
        let den = self.add_c(u2, 1.0)?;
        let inv = self.bin(Op::Div, one, den)?;
        let cx = self.one_minus(u2)?;
        let cx = self.bin(Op::Mul, cx, inv)?;
        let cx = self.mul_c(cx, a)?;
        let cy = self.bin(Op::Mul, u, inv)?;
        let cy = self.mul_c(cy, 2.0 * b)?;
        let dx = self.bin(Op::Sub, cx, x)?;
        let dy = self.bin(Op::Sub, cy, y)?;
        let d = self.length2(dx, dy)?;
        let sx = self.mul_c(x, 1.0 / a)?;
        let sy = self.mul_c(y, 1.0 / b)?;
        let level = self.length2(sx, sy)?;
        let level = self.add_c(level, -1.0)?;
        let sg = self.sign(level)?;
        self.bin(Op::Mul, d, sg)
    }

    /// The `x ≥ 0` of the point of `y = k·x²` nearest `(x, y)`, `x ≥ 0`
    /// (Quilez's `sdParabola`): the largest real root of `2k²s³ + (1 −
    /// 2ky)s − x`, that is of `s³ − 3ps − 2q` with `p = (y − 1/2k)/3k` and
    /// `q = x/4k² ≥ 0`. One real root (`q² ≥ p³`): Cardano's `w + p/w`, `w`
    /// the cube root of `q + √(q² − p³)` (a sum of two non-negative terms,
    /// so nothing cancels). Three: the largest of the trigonometric form,
    /// `2√p·cos(acos(q/p^{3/2})/3)`. Both branches are finite everywhere
    /// (their guards), so choosing arithmetically is exact, and finite over
    /// boxes too.
    fn parabola_foot(&mut self, x: Id, y: Id, k: f32) -> Result<Id, ShapeError> {
        let ik = 1.0 / k;
        let pp = self.mul_c(y, ik / 3.0)?;
        let pp = self.add_c(pp, -ik * ik / 6.0)?;
        let qq = self.mul_c(x, ik * ik * 0.25)?;
        let zero = self.konst(0.0)?;
        let q2 = self.un(Op::Square, qq)?;
        let p2 = self.un(Op::Square, pp)?;
        let p3 = self.bin(Op::Mul, p2, pp)?;
        let h = self.bin(Op::Sub, q2, p3)?;
        let sh = self.bin(Op::Max, h, zero)?;
        let sh = self.un(Op::Sqrt, sh)?;
        let base = self.bin(Op::Add, qq, sh)?;
        // Kept above 0 so that the power has a range over boxes too (and a
        // finite derivative); at points it changes w only below 1e-10.
        let tiny_base = self.konst(1e-30)?;
        let base = self.bin(Op::Max, base, tiny_base)?;
        let third = self.konst(1.0 / 3.0)?;
        let w = self.bin(Op::Pow, base, third)?;
        // w ≥ √|p| on this branch (w³ ≥ q + |p|^{3/2} or ≥ q ≥ p^{3/2}), so
        // |p/w| ≤ w: where w is at its floor, p/w is as small.
        let tiny = self.konst(1e-20)?;
        let wd = self.bin(Op::Max, w, tiny)?;
        let pw = self.bin(Op::Div, pp, wd)?;
        let single = self.bin(Op::Add, w, pw)?;
        let mp = self.bin(Op::Max, pp, tiny)?;
        let z = self.un(Op::Sqrt, mp)?;
        let den = self.bin(Op::Mul, mp, z)?;
        let ratio = self.bin(Op::Div, qq, den)?;
        let ratio = self.clamp(ratio, -0.999_999_94, 0.999_999_94)?;
        let v = self.un(Op::Acos, ratio)?;
        let v = self.mul_c(v, 1.0 / 3.0)?;
        let m = self.un(Op::Cos, v)?;
        let three = self.bin(Op::Mul, m, z)?;
        let three = self.mul_c(three, 2.0)?;
        // The foot is no farther from the point than the apex is, so it lies
        // in [0, x + |(x, y)|]: a no-op at points, a tight range over boxes.
        // Each branch is clamped to it before the arithmetic choice: the
        // branch not taken can be huge where its guard floors `w` (on the
        // axis, x = 0), and `b + c·(a − b)` would then cancel `a` away.
        let reach = self.length2(x, y)?;
        let hi = self.bin(Op::Add, x, reach)?;
        let single = self.bin(Op::Max, single, zero)?;
        let single = self.bin(Op::Min, single, hi)?;
        let three = self.bin(Op::Max, three, zero)?;
        let three = self.bin(Op::Min, three, hi)?;
        let neg = self.bin(Op::Lt, h, zero)?;
        let s = self.select(neg, three, single)?;
        let s = self.bin(Op::Max, s, zero)?;
        self.bin(Op::Min, s, hi)
    }

    /// The inside of `y = k·x²`: the distance to the parabola's nearest
    /// point, negative where `k·(y − k·x²) > 0`.
    fn parabola(&mut self, p: [Id; 3], k: f32) -> Result<Id, ShapeError> {
        let x = self.un(Op::Abs, p[0])?;
        let y = p[1];
        let s = self.parabola_foot(x, y, k)?;
        let s2 = self.un(Op::Square, s)?;
        let fy = self.mul_c(s2, k)?;
        let dx = self.bin(Op::Sub, x, s)?;
        let dy = self.bin(Op::Sub, y, fy)?;
        let d = self.length2(dx, dy)?;
        let x2 = self.un(Op::Square, x)?;
        let kx2 = self.mul_c(x2, k)?;
        let side = self.bin(Op::Sub, kx2, y)?;
        let side = self.mul_c(side, k.signum())?;
        let sg = self.sign(side)?;
        self.bin(Op::Mul, d, sg)
    }

    /// The parabola segment under the arc `y = h − c·x²` (`c = h/w²`, `w`
    /// half the width) and over the chord `y = 0`: the nearer of the arc
    /// (the point of the whole parabola nearest, its `x` clamped to `w`:
    /// the squared distance falls as `x` rises to that point, see
    /// [`Builder::parabola_foot`]) and the chord; inside where `0 < y < h −
    /// c·x²`.
    fn parabola_segment(&mut self, p: [Id; 3], width: f32, height: f32) -> Result<Id, ShapeError> {
        let (w, h) = (width * 0.5, height);
        let c = h / (w * w);
        let x = self.un(Op::Abs, p[0])?;
        let y = p[1];
        let down = self.un(Op::Neg, y)?;
        let down = self.add_c(down, h)?;
        let s = self.parabola_foot(x, down, c)?;
        let wk = self.konst(w)?;
        let s = self.bin(Op::Min, s, wk)?;
        let s2 = self.un(Op::Square, s)?;
        let fy = self.mul_c(s2, c)?;
        let dx = self.bin(Op::Sub, x, s)?;
        let dy = self.bin(Op::Sub, down, fy)?;
        let dx2 = self.un(Op::Square, dx)?;
        let dy2 = self.un(Op::Square, dy)?;
        let arc = self.bin(Op::Add, dx2, dy2)?;
        let zero = self.konst(0.0)?;
        let ox = self.add_c(x, -w)?;
        let ox = self.bin(Op::Max, ox, zero)?;
        let ox2 = self.un(Op::Square, ox)?;
        let y2 = self.un(Op::Square, y)?;
        let chord = self.bin(Op::Add, ox2, y2)?;
        let near = self.bin(Op::Min, arc, chord)?;
        let d = self.un(Op::Sqrt, near)?;
        let x2 = self.un(Op::Square, x)?;
        let cx2 = self.mul_c(x2, c)?;
        let over = self.bin(Op::Sub, cx2, down)?;
        let below = self.un(Op::Neg, y)?;
        let side = self.bin(Op::Max, below, over)?;
        let sg = self.sign(side)?;
        self.bin(Op::Mul, d, sg)
    }

    /// The cubic Bézier segment `B(t) = p0 + p1·t + p2·t² + p3·t³` stroked
    /// `thickness` wide. The nearest parameters are among 0, 1 and the
    /// roots in `[0, 1]` of the quintic `q(t) = (B(t) − p)·B′(t)`. Between
    /// consecutive sign changes of `q′` in `[0, 1]`, `q` is monotone, so it
    /// changes sign there at most once, and bisection finds it; the same
    /// holds for `q′` between those of `q″` and for `q″` between those of
    /// `q‴`. The point enters only `q`'s three lowest coefficients (`−(j +
    /// 1)·p·p_{j+1}` for `tʲ`), so `q‴` (a quadratic) does not depend on it:
    /// its roots are found here once, in `f64`. The curve is taken about the
    /// middle of its box, which keeps the coefficients small.
    fn cubic_bezier(
        &mut self,
        p: [Id; 3],
        points: [glam::Vec2; 4],
        thickness: f32,
    ) -> Result<Id, ShapeError> {
        use glam::DVec2;
        let [a, b, c, d] = points;
        let centre = ((a.min(b).min(c).min(d) + a.max(b).max(c).max(d)) * 0.5).as_dvec2();
        let mut basis = sdfray_shape::shapes2d::cubic_power_basis(a, b, c, d);
        basis[0] -= centre;
        let x = self.add_c(p[0], -centre.x as f32)?;
        let y = self.add_c(p[1], -centre.y as f32)?;
        // q's coefficients: Σ over i + j − 1 = m of j·p_i·p_j, less the
        // point's part for m ≤ 2.
        let mut fixed = [0.0f64; 6];
        for i in 0..4 {
            for j in 1..4 {
                fixed[i + j - 1] += j as f64 * basis[i].dot(basis[j]);
            }
        }
        let mut q = [NONE; 6];
        for (m, slot) in q.iter_mut().enumerate() {
            *slot = if m <= 2 {
                let row: DVec2 = basis[m + 1] * -((m + 1) as f64);
                let rx = self.mul_c(x, row.x as f32)?;
                let ry = self.mul_c(y, row.y as f32)?;
                let v = self.bin(Op::Add, rx, ry)?;
                self.add_c(v, fixed[m] as f32)?
            } else {
                self.konst(fixed[m] as f32)?
            };
        }
        // The k-th derivative's coefficients: c_{m+k}·(m + k)!/m!.
        let derivative = |me: &mut Self, k: usize| -> Result<Vec<Id>, ShapeError> {
            (0..6 - k)
                .map(|m| {
                    let f: f64 = ((m + 1)..=(m + k)).map(|v| v as f64).product();
                    me.mul_c(q[m + k], f as f32)
                })
                .collect()
        };
        let third: [f64; 3] = [0, 1, 2].map(|m| {
            let f: f64 = ((m + 1)..=(m + 3)).map(|v| v as f64).product();
            fixed[m + 3] * f
        });
        let mut splits = vec![0.0f64];
        let mut roots: Vec<f64> =
            sdfray_shape::shapes2d::quadratic_roots(third[0], third[1], third[2])
                .into_iter()
                .flatten()
                .filter(|t| *t > 0.0 && *t < 1.0)
                .collect();
        roots.sort_by(f64::total_cmp);
        splits.extend(roots);
        splits.push(1.0);
        let mut splits: Vec<Id> = splits
            .into_iter()
            .map(|t| self.konst(t as f32))
            .collect::<Result<_, _>>()?;
        for k in [2, 1, 0] {
            let c = if k == 0 {
                q.to_vec()
            } else {
                derivative(self, k)?
            };
            let mut next = vec![splits[0]];
            for pair in splits.windows(2) {
                next.push(self.bisect(&c, pair[0], pair[1])?);
            }
            next.push(*splits.last().expect("0 and 1"));
            splits = next;
        }
        // The candidates: 0, 1 and the roots of q.
        let mut best: Option<Id> = None;
        for &t in &splits {
            let mut sq = [NONE; 2];
            for (axis, (coord, slot)) in [x, y].into_iter().zip(&mut sq).enumerate() {
                let coefs: Vec<Id> = basis
                    .iter()
                    .map(|v| self.konst(v[axis] as f32))
                    .collect::<Result<_, _>>()?;
                let e = self.poly(&coefs, t)?;
                let e = self.bin(Op::Sub, e, coord)?;
                *slot = self.un(Op::Square, e)?;
            }
            let d2 = self.bin(Op::Add, sq[0], sq[1])?;
            best = Some(match best {
                None => d2,
                Some(b) => self.bin(Op::Min, b, d2)?,
            });
        }
        let dist = self.un(Op::Sqrt, best.expect("the ends"))?;
        self.add_c(dist, -thickness * 0.5)
    }

    /// Quilez's 2D distance functions of `sdfray_shape::shapes2d`, after
    /// his formulas (iquilezles.org, "2D distance functions").
    #[inline(never)]
    fn shape_2d(&mut self, node: &Node, p: [Id; 3]) -> Result<Id, ShapeError> {
        let zero = self.konst(0.0)?;
        let ax = self.un(Op::Abs, p[0])?;
        Ok(match *node {
            Node::RoundedRectangle { size, radii } => {
                // The radius of the point's quadrant (fogleman/sdf's order:
                // x > 0 and y > 0 the first, clockwise on).
                let r = if radii.iter().all(|&r| r == radii[0]) {
                    self.konst(radii[0])?
                } else {
                    let right = self.bin(Op::Gt, p[0], zero)?;
                    let up = self.bin(Op::Gt, p[1], zero)?;
                    let [r0, r1, r2, r3] = radii.map(|r| self.konst(r));
                    let r_right = self.select(up, r0?, r1?)?;
                    let r_left = self.select(up, r3?, r2?)?;
                    self.select(right, r_right, r_left)?
                };
                let ay = self.un(Op::Abs, p[1])?;
                let qx = self.add_c(ax, -size.x * 0.5)?;
                let qx = self.bin(Op::Add, qx, r)?;
                let qy = self.add_c(ay, -size.y * 0.5)?;
                let qy = self.bin(Op::Add, qy, r)?;
                let c = self.corner(qx, qy)?;
                self.bin(Op::Sub, c, r)?
            }
            Node::Pie { radius, angle } => {
                // max(|p| − r, m·sign(c.y·x − c.x·y)), m the distance to the
                // edge from the origin to r·c, c = (sin, cos) of half the
                // opening.
                let (sx, cy) = half_opening(angle);
                let y = p[1];
                let l = self.length2(ax, y)?;
                let l = self.add_c(l, -radius)?;
                let tx = self.mul_c(ax, sx)?;
                let ty = self.mul_c(y, cy)?;
                let t = self.bin(Op::Add, tx, ty)?;
                let t = self.clamp(t, 0.0, radius)?;
                let ex = self.mul_c(t, -sx)?;
                let ey = self.mul_c(t, -cy)?;
                let mx = self.bin(Op::Add, ax, ex)?;
                let my = self.bin(Op::Add, y, ey)?;
                let m = self.length2(mx, my)?;
                let vx = self.mul_c(ax, cy)?;
                let vy = self.mul_c(y, sx)?;
                let v = self.bin(Op::Sub, vx, vy)?;
                let sg = self.sign(v)?;
                let ms = self.bin(Op::Mul, m, sg)?;
                self.bin(Op::Max, l, ms)?
            }
            Node::Arc {
                radius,
                thickness,
                angle,
            } => {
                // Past the ends' rays: the distance to the nearer end;
                // between them: to the circle.
                let (sx, cy) = half_opening(angle);
                let y = p[1];
                let lhs = self.mul_c(ax, cy)?;
                let rhs = self.mul_c(y, sx)?;
                let past = self.bin(Op::Gt, lhs, rhs)?;
                let end = self.dist2_to(ax, y, sx * radius, cy * radius)?;
                let end = self.un(Op::Sqrt, end)?;
                let l = self.length2(ax, y)?;
                let l = self.add_c(l, -radius)?;
                let ring = self.un(Op::Abs, l)?;
                let d = self.select(past, end, ring)?;
                self.add_c(d, -thickness * 0.5)?
            }
            Node::Moon {
                radius,
                cut,
                distance,
            } => {
                // Folded across the x axis: the tip (a, b) in its wedge, otherwise
                // the disc less the cut disc.
                let (a, b) = sdfray_shape::shapes2d::moon_tips(radius, cut, distance);
                let d = distance;
                let ay = self.un(Op::Abs, p[1])?;
                let x = p[0];
                let lx = self.mul_c(x, d * b)?;
                let ly = self.mul_c(ay, d * a)?;
                let lhs = self.bin(Op::Sub, lx, ly)?;
                let nb = self.un(Op::Neg, ay)?;
                let nb = self.add_c(nb, b)?;
                let nb = self.bin(Op::Max, nb, zero)?;
                let rhs = self.mul_c(nb, d * d)?;
                let in_wedge = self.bin(Op::Gt, lhs, rhs)?;
                let tip = self.dist2_to(x, ay, a, b)?;
                let tip = self.un(Op::Sqrt, tip)?;
                let outer = self.length2(x, ay)?;
                let outer = self.add_c(outer, -radius)?;
                let inner = self.dist2_to(x, ay, d, 0.0)?;
                let inner = self.un(Op::Sqrt, inner)?;
                let inner = self.add_c(inner, -cut)?;
                let inner = self.un(Op::Neg, inner)?;
                let body = self.bin(Op::Max, outer, inner)?;
                self.select(in_wedge, tip, body)?
            }
            Node::Heart { height } => {
                // Quilez's unit heart at u = (|x|, y)/s shifted up by half
                // its height (its tip at the origin), the value times s.
                use sdfray_shape::shapes2d::HEART_UNIT_HEIGHT;
                let s = height / HEART_UNIT_HEIGHT;
                let ux = self.mul_c(ax, 1.0 / s)?;
                let uy = self.mul_c(p[1], 1.0 / s)?;
                let uy = self.add_c(uy, HEART_UNIT_HEIGHT * 0.5)?;
                let sum = self.bin(Op::Add, ux, uy)?;
                let one = self.konst(1.0)?;
                let lobe_side = self.bin(Op::Gt, sum, one)?;
                let lobe = self.dist2_to(ux, uy, 0.25, 0.75)?;
                let lobe = self.un(Op::Sqrt, lobe)?;
                let lobe = self.add_c(lobe, -std::f32::consts::SQRT_2 / 4.0)?;
                let notch = self.dist2_to(ux, uy, 0.0, 1.0)?;
                // The point of the 45° edge from the tip nearest u.
                let h = self.bin(Op::Max, sum, zero)?;
                let h = self.mul_c(h, 0.5)?;
                let ex = self.bin(Op::Sub, ux, h)?;
                let ey = self.bin(Op::Sub, uy, h)?;
                let ex2 = self.un(Op::Square, ex)?;
                let ey2 = self.un(Op::Square, ey)?;
                let edge2 = self.bin(Op::Add, ex2, ey2)?;
                let near = self.bin(Op::Min, notch, edge2)?;
                let near = self.un(Op::Sqrt, near)?;
                let side = self.bin(Op::Sub, ux, uy)?;
                let sg = self.sign(side)?;
                let below = self.bin(Op::Mul, near, sg)?;
                let d = self.select(lobe_side, lobe, below)?;
                self.mul_c(d, s)?
            }
            Node::Egg { bottom, top } => {
                let r = bottom - top;
                let k = 3f32.sqrt();
                let y = p[1];
                let below = self.bin(Op::Lt, y, zero)?;
                let round = self.length2(ax, y)?;
                let round = self.add_c(round, -r)?;
                let kx = self.add_c(ax, r)?;
                let kx = self.mul_c(kx, k)?;
                let capped = self.bin(Op::Lt, kx, y)?;
                let cap = self.dist2_to(ax, y, 0.0, k * r)?;
                let cap = self.un(Op::Sqrt, cap)?;
                let side = self.dist2_to(ax, y, -r, 0.0)?;
                let side = self.un(Op::Sqrt, side)?;
                let side = self.add_c(side, -2.0 * r)?;
                let upper = self.select(capped, cap, side)?;
                let d = self.select(below, round, upper)?;
                self.add_c(d, -top)?
            }
            Node::Horseshoe {
                radius,
                angle,
                length,
                thickness,
            } => {
                // Folded to x ≥ 0 and turned so that the end of the arc at
                // half the opening is on +v: past the end (u > 0) the leg, a
                // box from u = −∞ to `length`; elsewhere the ring.
                let (s, c) = half_opening(angle);
                let y = p[1];
                let l = self.length2(ax, y)?;
                let ux = self.mul_c(ax, -c)?;
                let uy = self.mul_c(y, s)?;
                let u = self.bin(Op::Add, ux, uy)?;
                let vx = self.mul_c(ax, s)?;
                let vy = self.mul_c(y, c)?;
                let v = self.bin(Op::Add, vx, vy)?;
                let past = self.bin(Op::Gt, u, zero)?;
                let ahead = self.bin(Op::Gt, v, zero)?;
                let either = self.bin(Op::Max, past, ahead)?;
                let ring_u = self.mul_c(l, if c < 0.0 { 1.0 } else { -1.0 })?;
                let nu = self.select(either, u, ring_u)?;
                let nv = self.select(past, v, l)?;
                let qx = self.add_c(nu, -length)?;
                let qy = self.add_c(nv, -radius)?;
                let qy = self.un(Op::Abs, qy)?;
                let qy = self.add_c(qy, -thickness * 0.5)?;
                self.corner(qx, qy)?
            }
            Node::RoundedCross { width, height } => {
                // Folded into the first quadrant with the longer side along
                // u: tips (a, 0) and (0, b), the arc between them about the
                // corner (a, k) of radius k = (a² + b²)/2b. Within the wedge
                // of that arc, the distance to its circle; elsewhere to the
                // nearer tip.
                let ay = self.un(Op::Abs, p[1])?;
                let (u, v, a, b) = if width >= height {
                    (ax, ay, width * 0.5, height * 0.5)
                } else {
                    (ay, ax, height * 0.5, width * 0.5)
                };
                let k = (a * a + b * b) / (2.0 * b);
                let a_c = self.konst(a)?;
                let short = self.bin(Op::Lt, u, a_c)?;
                let line = self.mul_c(u, (k - b) / a)?;
                let line = self.add_c(line, b)?;
                let under = self.bin(Op::Lt, v, line)?;
                let wedge = self.bin(Op::Min, short, under)?;
                let arc = self.dist2_to(u, v, a, k)?;
                let arc = self.un(Op::Sqrt, arc)?;
                let arc = self.un(Op::Neg, arc)?;
                let arc = self.add_c(arc, k)?;
                let tip_b = self.dist2_to(u, v, 0.0, b)?;
                let tip_a = self.dist2_to(u, v, a, 0.0)?;
                let tip = self.bin(Op::Min, tip_a, tip_b)?;
                let tip = self.un(Op::Sqrt, tip)?;
                self.select(wedge, arc, tip)?
            }
            Node::QuadraticBezier { a, b, c, thickness } => {
                self.quadratic_bezier(p, a, b, c, thickness)?
            }
            Node::Ellipse { radii } => self.ellipse(p, radii)?,
            Node::Parabola { k } => self.parabola(p, k)?,
            Node::ParabolaSegment { width, height } => self.parabola_segment(p, width, height)?,
            Node::CubicBezier {
                a,
                b,
                c,
                d,
                thickness,
            } => self.cubic_bezier(p, [a, b, c, d], thickness)?,
            _ => unreachable!("shape_2d is called for Quilez's 2D nodes only"),
        })
    }

    /// The nodes without children (see [`Builder::outlined`] for why they
    /// are apart).
    #[inline(never)]
    fn compile_leaf(&mut self, shape: &Shape, p: [Id; 3]) -> Result<Id, ShapeError> {
        let prim = |b: &mut Self, op: Op, params: &[f32]| b.emit(op, &p, params);
        Ok(match shape.node() {
            Node::Sphere { radius } => prim(self, Op::Sphere, &[*radius])?,
            Node::Box { size } => {
                let h = *size * 0.5;
                prim(self, Op::Box, &[h.x, h.y, h.z])?
            }
            Node::RoundBox { size, radius } => {
                let h = *size * 0.5;
                prim(self, Op::RoundBox, &[h.x, h.y, h.z, *radius])?
            }
            Node::Torus { major, minor } => prim(self, Op::Torus, &[*major, *minor])?,
            Node::CappedTorus {
                major,
                minor,
                angle,
            } => {
                let half = (angle * 0.5).to_radians();
                prim(
                    self,
                    Op::CappedTorus,
                    &[half.sin(), half.cos(), *major, *minor],
                )?
            }
            Node::Capsule { a, b, radius } => {
                let ba = *b - *a;
                let l2 = ba.length_squared();
                let inv = if l2 > 0.0 { 1.0 / l2 } else { 0.0 };
                prim(
                    self,
                    Op::Capsule,
                    &[a.x, a.y, a.z, ba.x, ba.y, ba.z, inv, *radius],
                )?
            }
            Node::Cylinder { radius, height } => {
                prim(self, Op::Cylinder, &[*radius, height * 0.5])?
            }
            Node::Cone {
                height,
                bottom,
                top,
            } => prim(self, Op::Cone, &[height * 0.5, *bottom, *top])?,
            Node::Plane { normal, offset } => self.affine(p, *normal, -offset)?,
            Node::Ellipsoid { radii } => prim(
                self,
                Op::Ellipsoid,
                &[radii.x, radii.y, radii.z, radii.min_element()],
            )?,
            Node::Octahedron { size } => prim(self, Op::Octahedron, &[*size])?,
            Node::Rectangle { size } => self.rectangle(p, *size * 0.5)?,
            Node::RoundedX { width, radius } => {
                // Folded into the first quadrant, the distance to the arm
                // from the origin to (w/2, w/2): p − (m, m), m = min(x + y, w)/2.
                let ax = self.un(Op::Abs, p[0])?;
                let ay = self.un(Op::Abs, p[1])?;
                let s = self.bin(Op::Add, ax, ay)?;
                let w = self.konst(*width)?;
                let m = self.bin(Op::Min, s, w)?;
                let m = self.mul_c(m, 0.5)?;
                let dx = self.bin(Op::Sub, ax, m)?;
                let dy = self.bin(Op::Sub, ay, m)?;
                let dx2 = self.un(Op::Square, dx)?;
                let dy2 = self.un(Op::Square, dy)?;
                let l2 = self.bin(Op::Add, dx2, dy2)?;
                let l = self.un(Op::Sqrt, l2)?;
                self.add_c(l, -radius)?
            }
            Node::Vesica { radius, distance } => {
                // Folded into the first quadrant: the tip (0, b) where
                // (y − b)·d > x·b, otherwise the circle about (−d, 0).
                let (r, d) = (*radius, *distance);
                let b = (r * r - d * d).sqrt();
                let ax = self.un(Op::Abs, p[0])?;
                let ay = self.un(Op::Abs, p[1])?;
                let ty = self.add_c(ay, -b)?;
                let lhs = self.mul_c(ty, d)?;
                let rhs = self.mul_c(ax, b)?;
                let in_cone = self.bin(Op::Gt, lhs, rhs)?;
                let ax2 = self.un(Op::Square, ax)?;
                let ty2 = self.un(Op::Square, ty)?;
                let t2 = self.bin(Op::Add, ax2, ty2)?;
                let tip = self.un(Op::Sqrt, t2)?;
                let cx = self.add_c(ax, d)?;
                let cx2 = self.un(Op::Square, cx)?;
                let ay2 = self.un(Op::Square, ay)?;
                let c2 = self.bin(Op::Add, cx2, ay2)?;
                let c = self.un(Op::Sqrt, c2)?;
                let arc = self.add_c(c, -r)?;
                self.select(in_cone, tip, arc)?
            }
            Node::RoundedRectangle { .. }
            | Node::Pie { .. }
            | Node::Arc { .. }
            | Node::Moon { .. }
            | Node::Heart { .. }
            | Node::Egg { .. }
            | Node::Horseshoe { .. }
            | Node::RoundedCross { .. }
            | Node::QuadraticBezier { .. }
            | Node::Ellipse { .. }
            | Node::Parabola { .. }
            | Node::ParabolaSegment { .. }
            | Node::CubicBezier { .. } => self.shape_2d(shape.node(), p)?,
            Node::Polygon { points } => self.polygon(p, std::slice::from_ref(points))?,
            Node::Outline { loops } => self.polygon(p, loops)?,
            Node::InfiniteCylinder { radius } => {
                let x2 = self.un(Op::Square, p[0])?;
                let y2 = self.un(Op::Square, p[1])?;
                let r2 = self.bin(Op::Add, x2, y2)?;
                let r = self.un(Op::Sqrt, r2)?;
                self.add_c(r, -radius)?
            }
            Node::HexPrism { radius, height } => {
                prim(self, Op::HexPrism, &[*radius, height * 0.5])?
            }
            Node::TriPrism { radius, height } => {
                prim(self, Op::TriPrism, &[*radius, height * 0.5])?
            }
            Node::Blobs(set) => {
                let blobs = &mut self.tables.blobs;
                let index = blobs
                    .iter()
                    .position(|b| Arc::ptr_eq(b, set))
                    .unwrap_or_else(|| {
                        blobs.push(set.clone());
                        blobs.len() - 1
                    });
                self.raw(Op::Blobs, p, &[], Some(index as u32))?
            }
            Node::Grid(_) | Node::Image(_) => {
                // An image is a grid field of the xy plane.
                let grid: Arc<dyn sdfray_shape::GridField> = match shape.node() {
                    Node::Image(image) => image.clone(),
                    Node::Grid(grid) => grid.clone(),
                    _ => {
                        return Err(ShapeError::InvalidStructure {
                            node: shape.kind(),
                            reason: "was compiled as a grid".into(),
                        })
                    }
                };
                let grid = &grid;
                let grids = &mut self.tables.grids;
                let index = grids
                    .iter()
                    .position(|g| Arc::ptr_eq(g, grid))
                    .unwrap_or_else(|| {
                        grids.push(grid.clone());
                        grids.len() - 1
                    });
                self.raw(Op::Grid, p, &[], Some(index as u32))?
            }
            Node::Var(axis) => match axis {
                Axis::X => p[0],
                Axis::Y => p[1],
                Axis::Z => p[2],
            },
            Node::Const(v) => self.konst(*v)?,
            _ => {
                return Err(ShapeError::InvalidStructure {
                    node: shape.kind(),
                    reason: "has children and was compiled as a leaf".into(),
                })
            }
        })
    }
}

/// Compiles `shape` to a tape.
pub fn compile(shape: &Shape) -> Result<Tape, ShapeError> {
    if shape.node_count() > sdfray_shape::MAX_NODES {
        return Err(ShapeError::TooLarge {
            what: "shape graph",
            count: shape.node_count(),
            limit: sdfray_shape::MAX_NODES,
        });
    }
    // Deep graphs recurse deeply: compile on a thread with a generous stack.
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .stack_size(512 << 20)
            .spawn_scoped(scope, || compile_on_this_thread(shape))
            .map_err(|e| ShapeError::InvalidStructure {
                node: "compile",
                reason: format!("could not start the compiler thread: {e}"),
            })?
            .join()
            .unwrap_or_else(|_| {
                Err(ShapeError::InvalidStructure {
                    node: "compile",
                    reason: "the compiler failed unexpectedly".into(),
                })
            })
    })
}

fn compile_on_this_thread(shape: &Shape) -> Result<Tape, ShapeError> {
    let mut b = Builder {
        instrs: Vec::new(),
        params: Vec::new(),
        tables: Tables::default(),
        cse: HashMap::new(),
        memo: HashMap::new(),
        depth: 0,
    };
    let x = b.raw(Op::VarX, [NONE; 3], &[], None)?;
    let y = b.raw(Op::VarY, [NONE; 3], &[], None)?;
    let z = b.raw(Op::VarZ, [NONE; 3], &[], None)?;
    let out = b.compile(shape, [x, y, z])?;
    Ok(finish(b, out, shape))
}

/// Drops dead instructions and assigns registers.
fn finish(b: Builder, out: Id, shape: &Shape) -> Tape {
    let (instrs, reg_count, output) = lower(&b.instrs, out);
    Tape::from_parts(
        instrs,
        b.params.into(),
        Arc::new(b.tables),
        reg_count,
        output,
        shape,
    )
}

/// Lowers an SSA program (instruction `i` writes value `i`; arguments name
/// values) to registers: instructions the value `out` does not depend on are
/// dropped, and registers are reused by linear scan over last uses. Returns
/// the instructions, the register count and the register of `out`.
pub(crate) fn lower(ssa: &[Instr], out: Id) -> (Vec<Instr>, usize, u32) {
    let n = ssa.len();
    let mut live = vec![false; n];
    live[out as usize] = true;
    for i in (0..n).rev() {
        if live[i] {
            let ins = &ssa[i];
            for &a in &ins.args[..ins.op.arity()] {
                live[a as usize] = true;
            }
        }
    }
    let mut last_use = vec![0usize; n];
    for (i, _) in live.iter().enumerate().filter(|(_, &l)| l) {
        let ins = &ssa[i];
        for &a in &ins.args[..ins.op.arity()] {
            last_use[a as usize] = i;
        }
    }
    last_use[out as usize] = usize::MAX;
    let mut reg_of = vec![u32::MAX; n];
    let mut free: Vec<u32> = Vec::new();
    let mut reg_count = 0u32;
    let mut instrs = Vec::with_capacity(live.iter().filter(|&&l| l).count());
    for i in 0..n {
        if !live[i] {
            continue;
        }
        let ins = ssa[i];
        let mut args = [0u32; 3];
        for (k, &a) in ins.args[..ins.op.arity()].iter().enumerate() {
            args[k] = reg_of[a as usize];
        }
        let used = &ins.args[..ins.op.arity()];
        for (k, &a) in used.iter().enumerate() {
            // An argument given twice is freed once.
            if last_use[a as usize] == i && !used[..k].contains(&a) {
                free.push(reg_of[a as usize]);
            }
        }
        let r = free.pop().unwrap_or_else(|| {
            reg_count += 1;
            reg_count - 1
        });
        reg_of[i] = r;
        instrs.push(Instr {
            op: ins.op,
            out: r,
            args,
            imm: ins.imm,
        });
        // An instruction nobody reads (only possible for the output) keeps its register.
    }
    (instrs, reg_count.max(1) as usize, reg_of[out as usize])
}

/// `(sin, cos)` of half an opening of `angle` degrees (at most 360). The
/// sine is kept ≥ 0: in f32, half of 360° rounds past π and its sine comes
/// out as −8.7e-8, which put points on the axis (x = 0) past a full ring's
/// ends.
fn half_opening(angle: f32) -> (f32, f32) {
    let (s, c) = (angle * 0.5).to_radians().sin_cos();
    (s.max(0.0), c)
}
