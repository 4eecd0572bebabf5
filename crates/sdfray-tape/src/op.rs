//! The opcodes: the one source of truth for every evaluator.
//!
//! Each instruction writes one register from up to three argument registers and
//! an immediate (an offset into the tape's parameters, or a blob-set index).

/// Every opcode of the tape. Evaluators `match` on it exhaustively, so a new
/// opcode does not compile until every evaluator handles it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Op {
    // inputs and constants
    VarX,
    VarY,
    VarZ,
    Const,
    // unary math
    Neg,
    Abs,
    Sqrt,
    Square,
    Exp,
    Ln,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Floor,
    Not,
    // binary math
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
    Pow,
    Atan2,
    Mod,
    Lt,
    Gt,
    Le,
    Ge,
    Eq,
    // fused with constants
    AddC,
    MulC,
    /// `p0·a + p1·b + p2·c + p3`: point transforms and planes.
    Affine,
    /// Domain repetition of one coordinate: `a − P·clamp(floor(a/P + ½), −n, n)`
    /// with `[P, 1/P, n]` (n = ∞ for infinite repetition).
    Repeat,
    SmoothMin,
    SmoothMax,
    // fused primitives over (x, y, z)
    Sphere,
    Box,
    RoundBox,
    Torus,
    CappedTorus,
    Capsule,
    Cylinder,
    Cone,
    Ellipsoid,
    Octahedron,
    HexPrism,
    TriPrism,
    /// Soft objects `T − Σ g_i`; the immediate indexes the tape's blob sets.
    Blobs,
    /// A sampled grid; the immediate indexes the tape's grids.
    Grid,
}

impl Op {
    /// Every opcode, in declaration order.
    pub const ALL: [Op; 52] = [
        Op::VarX,
        Op::VarY,
        Op::VarZ,
        Op::Const,
        Op::Neg,
        Op::Abs,
        Op::Sqrt,
        Op::Square,
        Op::Exp,
        Op::Ln,
        Op::Sin,
        Op::Cos,
        Op::Tan,
        Op::Asin,
        Op::Acos,
        Op::Atan,
        Op::Floor,
        Op::Not,
        Op::Add,
        Op::Sub,
        Op::Mul,
        Op::Div,
        Op::Min,
        Op::Max,
        Op::Pow,
        Op::Atan2,
        Op::Mod,
        Op::Lt,
        Op::Gt,
        Op::Le,
        Op::Ge,
        Op::Eq,
        Op::AddC,
        Op::MulC,
        Op::Affine,
        Op::Repeat,
        Op::SmoothMin,
        Op::SmoothMax,
        Op::Sphere,
        Op::Box,
        Op::RoundBox,
        Op::Torus,
        Op::CappedTorus,
        Op::Capsule,
        Op::Cylinder,
        Op::Cone,
        Op::Ellipsoid,
        Op::Octahedron,
        Op::HexPrism,
        Op::TriPrism,
        Op::Blobs,
        Op::Grid,
    ];

    /// Number of register arguments.
    #[must_use]
    pub fn arity(self) -> usize {
        use Op::*;
        match self {
            VarX | VarY | VarZ | Const => 0,
            Neg | Abs | Sqrt | Square | Exp | Ln | Sin | Cos | Tan | Asin | Acos | Atan | Floor
            | Not | AddC | MulC | Repeat => 1,
            Add | Sub | Mul | Div | Min | Max | Pow | Atan2 | Mod | Lt | Gt | Le | Ge | Eq
            | SmoothMin | SmoothMax => 2,
            Affine | Sphere | Box | RoundBox | Torus | CappedTorus | Capsule | Cylinder | Cone
            | Ellipsoid | Octahedron | HexPrism | TriPrism | Blobs | Grid => 3,
        }
    }

    /// Number of parameters read at the immediate offset.
    #[must_use]
    pub fn param_count(self) -> usize {
        use Op::*;
        match self {
            Const | AddC | MulC | SmoothMin | SmoothMax | Sphere | Octahedron => 1,
            Torus | Cylinder | HexPrism | TriPrism => 2,
            Box | Cone | Repeat => 3,
            Affine | RoundBox | CappedTorus | Ellipsoid => 4,
            Capsule => 8,
            _ => 0,
        }
    }

    /// Lower-case name, as in `.vm` files where one exists.
    #[must_use]
    pub fn name(self) -> &'static str {
        use Op::*;
        match self {
            VarX => "var-x",
            VarY => "var-y",
            VarZ => "var-z",
            Const => "const",
            Neg => "neg",
            Abs => "abs",
            Sqrt => "sqrt",
            Square => "square",
            Exp => "exp",
            Ln => "ln",
            Sin => "sin",
            Cos => "cos",
            Tan => "tan",
            Asin => "asin",
            Acos => "acos",
            Atan => "atan",
            Floor => "floor",
            Not => "not",
            Add => "add",
            Sub => "sub",
            Mul => "mul",
            Div => "div",
            Min => "min",
            Max => "max",
            Pow => "pow",
            Atan2 => "atan2",
            Mod => "mod",
            Lt => "lt",
            Gt => "gt",
            Le => "le",
            Ge => "ge",
            Eq => "eq",
            AddC => "add-c",
            MulC => "mul-c",
            Affine => "affine",
            Repeat => "repeat",
            SmoothMin => "smooth-min",
            SmoothMax => "smooth-max",
            Sphere => "sphere",
            Box => "box",
            RoundBox => "round-box",
            Torus => "torus",
            CappedTorus => "capped-torus",
            Capsule => "capsule",
            Cylinder => "cylinder",
            Cone => "cone",
            Ellipsoid => "ellipsoid",
            Octahedron => "octahedron",
            HexPrism => "hex-prism",
            TriPrism => "tri-prism",
            Blobs => "blobs",
            Grid => "grid",
        }
    }

    /// Whether the immediate indexes a side table (blob sets, grids) rather than parameters.
    #[must_use]
    pub fn uses_table(self) -> bool {
        matches!(self, Op::Blobs | Op::Grid)
    }

    /// Whether the op is a choice site: over a region where one argument
    /// provably decides it, [`Tape::simplify`](crate::Tape::simplify) can
    /// replace it by that argument (`min`, `max`, their smooth forms where
    /// the arguments are a blend width apart) or, for `abs`, by the
    /// argument or its negation. Clamps and n-ary unions and intersections
    /// compile to these.
    #[must_use]
    pub fn is_choice(self) -> bool {
        matches!(
            self,
            Op::Min | Op::Max | Op::SmoothMin | Op::SmoothMax | Op::Abs
        )
    }

    /// Whether the op is 1-Lipschitz in its point (the exact primitives and the
    /// ellipsoid bound): `|d f/d t| ≤ |d p/d t|`.
    #[must_use]
    pub fn is_unit_lipschitz(self) -> bool {
        self.is_exact_primitive() || self == Op::Ellipsoid
    }

    /// Whether the op is one of the fused exact primitives (1-Lipschitz in x, y, z).
    #[must_use]
    pub fn is_exact_primitive(self) -> bool {
        use Op::*;
        matches!(
            self,
            Sphere
                | Box
                | RoundBox
                | Torus
                | CappedTorus
                | Capsule
                | Cylinder
                | Cone
                | Octahedron
                | HexPrism
                | TriPrism
        )
    }
}
