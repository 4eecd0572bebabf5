//! Implicit expressions from text: `"sqrt(x*x + y*y + z*z) - 1"`.
//!
//! Grammar (lowest precedence first): comparisons `< > <= >= ==`, `+ −`, `* / %`,
//! unary `−`, `^` (right-associative power), then numbers, `x y z`, `pi`,
//! parentheses and calls `name(args)` to the unary and binary operators of
//! [`UnaryOp`] and [`BinaryOp`] by name. Errors give the column.
//!
//! [`to_text`] goes the other way: it prints an expression graph as text that
//! [`parse`] reads back into the same operations on the same constants.

use crate::{Axis, BinaryOp, Location, Node, Result, Shape, ShapeError, UnaryOp};

/// Deepest nesting accepted (protects the stack from hostile input).
pub const MAX_DEPTH: usize = 200;
/// Longest expression accepted, in bytes.
pub const MAX_LENGTH: usize = 1 << 20;

/// The functions of the documented grammar, by the names users write
/// (`log` and `sq` are accepted too, as `ln` and `square`). The other
/// operator names (`neg`, `not`, `add`, ...) also parse as calls, so that
/// printed text reads back, but error messages list only these.
pub const FUNCTIONS: [&str; 17] = [
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "square", "exp", "ln", "abs",
    "floor", "min", "max", "pow", "mod",
];

/// Parses an expression over x, y, z into a shape.
pub fn parse(text: &str) -> Result<Shape> {
    parse_named(text, "<expression>")
}

/// Like [`parse`], naming the source in errors.
pub fn parse_named(text: &str, source: &str) -> Result<Shape> {
    let mut p = Parser {
        text,
        pos: 0,
        depth: 0,
        source,
    };
    if text.len() > MAX_LENGTH {
        return Err(p.error(format!(
            "expression is {} bytes long, above the limit of {MAX_LENGTH}",
            text.len()
        )));
    }
    p.skip_ws();
    if p.pos == text.len() {
        return Err(p.error("empty expression: expected a formula in x, y, z".into()));
    }
    let e = p.comparison()?;
    p.skip_ws();
    if p.pos != text.len() {
        return Err(p.error(format!(
            "unexpected `{}`: expected an operator or the end",
            p.rest().chars().next().unwrap_or(' ').escape_debug()
        )));
    }
    Ok(e)
}

struct Parser<'a> {
    text: &'a str,
    pos: usize,
    depth: usize,
    source: &'a str,
}

impl Parser<'_> {
    fn rest(&self) -> &str {
        &self.text[self.pos..]
    }

    fn error(&self, message: String) -> ShapeError {
        let before = &self.text[..self.pos];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ShapeError::Parse {
            location: Location {
                source: self.source.to_string(),
                line,
                column,
            },
            message,
        }
    }

    fn skip_ws(&mut self) {
        let trimmed = self.rest().trim_start();
        self.pos = self.text.len() - trimmed.len();
    }

    fn eat(&mut self, token: &str) -> bool {
        self.skip_ws();
        if self.rest().starts_with(token) {
            self.pos += token.len();
            true
        } else {
            false
        }
    }

    fn enter(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error(format!("nesting deeper than {MAX_DEPTH} levels")));
        }
        Ok(())
    }

    fn comparison(&mut self) -> Result<Shape> {
        let mut lhs = self.additive()?;
        loop {
            let op = if self.eat("<=") {
                BinaryOp::Le
            } else if self.eat(">=") {
                BinaryOp::Ge
            } else if self.eat("==") {
                BinaryOp::Eq
            } else if self.eat("<") {
                BinaryOp::Lt
            } else if self.eat(">") {
                BinaryOp::Gt
            } else {
                return Ok(lhs);
            };
            let rhs = self.additive()?;
            lhs = Shape::binary(op, &lhs, &rhs);
        }
    }

    fn additive(&mut self) -> Result<Shape> {
        let mut lhs = self.multiplicative()?;
        loop {
            let op = if self.eat("+") {
                BinaryOp::Add
            } else if self.eat("-") {
                BinaryOp::Sub
            } else {
                return Ok(lhs);
            };
            let rhs = self.multiplicative()?;
            lhs = Shape::binary(op, &lhs, &rhs);
        }
    }

    fn multiplicative(&mut self) -> Result<Shape> {
        let mut lhs = self.unary()?;
        loop {
            let op = if self.eat("*") {
                BinaryOp::Mul
            } else if self.eat("/") {
                BinaryOp::Div
            } else if self.eat("%") {
                BinaryOp::Mod
            } else {
                return Ok(lhs);
            };
            let rhs = self.unary()?;
            lhs = Shape::binary(op, &lhs, &rhs);
        }
    }

    fn unary(&mut self) -> Result<Shape> {
        if self.eat("-") {
            self.enter()?;
            let a = self.unary()?;
            self.depth -= 1;
            return Ok(Shape::unary(UnaryOp::Neg, &a));
        }
        if self.eat("+") {
            return self.unary();
        }
        self.power()
    }

    fn power(&mut self) -> Result<Shape> {
        let base = self.primary()?;
        if self.eat("^") {
            self.enter()?;
            let exp = self.unary()?;
            self.depth -= 1;
            return Ok(Shape::binary(BinaryOp::Pow, &base, &exp));
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Shape> {
        self.skip_ws();
        let start = self.pos;
        let text = self.text;
        let rest = &text[self.pos..];
        let Some(c) = rest.chars().next() else {
            return Err(self.error("unexpected end: expected a number, x, y, z, or a call".into()));
        };
        if c == '(' {
            self.pos += 1;
            self.enter()?;
            let e = self.comparison()?;
            self.depth -= 1;
            if !self.eat(")") {
                return Err(self.error("expected `)`".into()));
            }
            return Ok(e);
        }
        if c.is_ascii_digit() || c == '.' {
            let len = number_length(rest);
            let token = &rest[..len];
            let value: f32 = token
                .parse()
                .map_err(|_| self.error(format!("`{}` is not a number", crate::excerpt(token))))?;
            self.pos += len;
            return Shape::constant(value).map_err(|_| {
                self.pos = start;
                self.error(format!(
                    "`{}` is not a finite number",
                    crate::excerpt(token)
                ))
            });
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let len = rest
                .find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_'))
                .unwrap_or(rest.len());
            let name = &rest[..len];
            self.pos += len;
            match name {
                "x" => return Ok(Shape::x()),
                "y" => return Ok(Shape::y()),
                "z" => return Ok(Shape::z()),
                "pi" => return Shape::constant(std::f32::consts::PI),
                _ => {}
            }
            if !self.eat("(") {
                self.pos = start;
                return Err(self.error(format!(
                    "unknown name `{}`: expected x, y, z, pi or a function call",
                    crate::excerpt(name)
                )));
            }
            self.enter()?;
            let mut args = vec![self.comparison()?];
            while self.eat(",") {
                args.push(self.comparison()?);
            }
            self.depth -= 1;
            if !self.eat(")") {
                return Err(self.error("expected `,` or `)`".into()));
            }
            let op_name = match name {
                "log" => "ln",
                "sq" => "square",
                other => other,
            };
            if let Some(op) = UnaryOp::from_name(op_name) {
                if args.len() != 1 {
                    self.pos = start;
                    return Err(self.error(format!(
                        "`{}` takes 1 argument, got {}",
                        crate::excerpt(name),
                        args.len()
                    )));
                }
                return Ok(Shape::unary(op, &args[0]));
            }
            if let Some(op) = BinaryOp::from_name(op_name) {
                if op_name == "min" || op_name == "max" {
                    if args.len() >= 2 {
                        let mut acc = args[0].clone();
                        for a in &args[1..] {
                            acc = Shape::binary(op, &acc, a);
                        }
                        return Ok(acc);
                    }
                } else if args.len() == 2 {
                    return Ok(Shape::binary(op, &args[0], &args[1]));
                }
                self.pos = start;
                return Err(self.error(format!(
                    "`{}` takes 2 arguments, got {}",
                    crate::excerpt(name),
                    args.len()
                )));
            }
            self.pos = start;
            return Err(self.error(format!(
                "unknown function `{}`: expected one of {}",
                crate::excerpt(name),
                FUNCTIONS.join(", ")
            )));
        }
        Err(self.error(format!(
            "unexpected `{}`: expected a number, x, y, z, `(` or a function call",
            c.escape_debug()
        )))
    }
}

/// Binding strength of the grammar's levels, loosest first.
const LEVEL_COMPARISON: u8 = 1;
const LEVEL_ADDITIVE: u8 = 2;
const LEVEL_MULTIPLICATIVE: u8 = 3;
const LEVEL_UNARY: u8 = 4;
const LEVEL_PRIMARY: u8 = 5;

/// The infix spelling and level of `op`; `None` for operators written as calls.
fn infix(op: BinaryOp) -> Option<(&'static str, u8)> {
    Some(match op {
        BinaryOp::Add => (" + ", LEVEL_ADDITIVE),
        BinaryOp::Sub => (" - ", LEVEL_ADDITIVE),
        BinaryOp::Mul => (" * ", LEVEL_MULTIPLICATIVE),
        BinaryOp::Div => (" / ", LEVEL_MULTIPLICATIVE),
        BinaryOp::Mod => (" % ", LEVEL_MULTIPLICATIVE),
        BinaryOp::Lt => (" < ", LEVEL_COMPARISON),
        BinaryOp::Gt => (" > ", LEVEL_COMPARISON),
        BinaryOp::Le => (" <= ", LEVEL_COMPARISON),
        BinaryOp::Ge => (" >= ", LEVEL_COMPARISON),
        BinaryOp::Eq => (" == ", LEVEL_COMPARISON),
        BinaryOp::Min | BinaryOp::Max | BinaryOp::Pow | BinaryOp::Atan2 => return None,
    })
}

/// Whether `shape` is a node of an expression (a variable, a constant or an
/// operator), i.e. one that [`to_text`] can print.
#[must_use]
pub fn is_expression_node(shape: &Shape) -> bool {
    matches!(
        shape.node(),
        Node::Var(_) | Node::Const(_) | Node::Unary(..) | Node::Binary(..)
    )
}

/// Prints an expression graph (variables, constants, unary and binary
/// operators) as text that [`parse`] reads back into the same operations on
/// the same constants (bit for bit; a negative constant reads back as the
/// negation of its magnitude, which has the same value).
///
/// Arithmetic and comparisons are written infix with the fewest parentheses
/// the grammar needs, the other operators as calls (`min(x, y)`,
/// `pow(x, 2.0)`, `sqrt(x)`). A subgraph used several times is written out at
/// each use.
///
/// # Errors
/// [`ShapeError::InvalidStructure`] naming the node when the graph holds a
/// node that is no expression (a primitive, an operator of the shape graph,
/// a colour) or a constant that is not finite, and when the text would be
/// longer than [`MAX_LENGTH`] or nest deeper than [`MAX_DEPTH`] (so that
/// `parse` would refuse it).
///
/// ```
/// use sdfray_shape::expr::{parse, to_text};
/// let e = parse("sqrt(x*x + y*y + z*z) - 1").unwrap();
/// assert_eq!(to_text(&e).unwrap(), "sqrt(x * x + y * y + z * z) - 1.0");
/// ```
pub fn to_text(shape: &Shape) -> Result<String> {
    enum Item<'a> {
        Node(&'a Shape, u8),
        Text(&'static str),
    }
    let too_long = || ShapeError::InvalidStructure {
        node: "expression",
        reason: format!(
            "written out as text (shared parts once per use) it is longer than {MAX_LENGTH} bytes"
        ),
    };
    let mut out = String::new();
    let mut visited = 0usize;
    let mut stack = vec![Item::Node(shape, LEVEL_COMPARISON)];
    while let Some(item) = stack.pop() {
        let (node, need) = match item {
            Item::Text(t) => {
                out.push_str(t);
                continue;
            }
            Item::Node(node, need) => (node, need),
        };
        // Every node writes at least one byte, so this bounds the work too.
        visited += 1;
        if out.len() > MAX_LENGTH || visited > MAX_LENGTH {
            return Err(too_long());
        }
        let level = match node.node() {
            Node::Const(c) if c.is_sign_negative() => LEVEL_UNARY,
            Node::Unary(UnaryOp::Neg, _) => LEVEL_UNARY,
            Node::Binary(op, ..) => infix(*op).map_or(LEVEL_PRIMARY, |(_, l)| l),
            _ => LEVEL_PRIMARY,
        };
        let wrap = level < need;
        if wrap {
            out.push('(');
            stack.push(Item::Text(")"));
        }
        match node.node() {
            Node::Var(axis) => out.push_str(match axis {
                Axis::X => "x",
                Axis::Y => "y",
                Axis::Z => "z",
            }),
            Node::Const(c) => {
                if !c.is_finite() {
                    return Err(ShapeError::InvalidStructure {
                        node: "const",
                        reason: format!("is not finite ({c}) and cannot be written as a number"),
                    });
                }
                if c.is_sign_negative() {
                    out.push('-');
                }
                // `{:?}` is the shortest text that reads back as the same f32.
                out.push_str(&format!("{:?}", c.abs()));
            }
            Node::Unary(UnaryOp::Neg, a) => {
                out.push('-');
                stack.push(Item::Node(a, LEVEL_UNARY));
            }
            Node::Unary(op, a) => {
                out.push_str(op.name());
                out.push('(');
                stack.push(Item::Text(")"));
                stack.push(Item::Node(a, LEVEL_COMPARISON));
            }
            Node::Binary(op, a, b) => match infix(*op) {
                Some((text, level)) => {
                    // Left-associative: the right operand binds tighter.
                    stack.push(Item::Node(b, level + 1));
                    stack.push(Item::Text(text));
                    stack.push(Item::Node(a, level));
                }
                None => {
                    out.push_str(op.name());
                    out.push('(');
                    stack.push(Item::Text(")"));
                    stack.push(Item::Node(b, LEVEL_COMPARISON));
                    stack.push(Item::Text(", "));
                    stack.push(Item::Node(a, LEVEL_COMPARISON));
                }
            },
            _ => {
                return Err(ShapeError::InvalidStructure {
                    node: node.kind(),
                    reason: "cannot be an operand of an expression written as text \
                             (such text holds x, y, z, numbers and operators only)"
                        .into(),
                })
            }
        }
    }
    if out.len() > MAX_LENGTH {
        return Err(too_long());
    }
    // Only hand out what reads back (the parser also limits nesting).
    parse(&out).map_err(|e| ShapeError::InvalidStructure {
        node: "expression",
        reason: format!("written out as text it cannot be read back: {e}"),
    })?;
    Ok(out)
}

fn number_length(s: &str) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_column() {
        let e = parse("x + * y").unwrap_err();
        assert!(e.to_string().contains("<expression>:1:5"), "{e}");
        let e = parse("").unwrap_err();
        assert!(e.to_string().contains("empty expression"), "{e}");
        let e = parse("foo(x)").unwrap_err();
        assert!(e.to_string().contains("unknown function `foo`"), "{e}");
        let e = parse("1 + foo(x)").unwrap_err();
        assert!(e.to_string().contains("<expression>:1:5"), "{e}");
        let e = parse("min(x)").unwrap_err();
        assert!(e.to_string().contains("takes 2 arguments"), "{e}");
        let e = parse("sqrt(x, y)").unwrap_err();
        assert!(e.to_string().contains("takes 1 argument"), "{e}");
        let e = parse("(x").unwrap_err();
        assert!(e.to_string().contains("expected `)`"), "{e}");
        let deep = "(".repeat(1000) + "x" + &")".repeat(1000);
        assert!(parse(&deep).unwrap_err().to_string().contains("nesting"));
    }

    /// Whether two expression graphs apply the same operators to the same
    /// variables and constants (bit for bit), shape for shape.
    fn same_tree(a: &Shape, b: &Shape) -> bool {
        let mut stack = vec![(a, b)];
        while let Some((a, b)) = stack.pop() {
            let ok = match (a.node(), b.node()) {
                (Node::Var(p), Node::Var(q)) => p == q,
                (Node::Const(p), Node::Const(q)) => p.to_bits() == q.to_bits(),
                (Node::Unary(p, _), Node::Unary(q, _)) => p == q,
                (Node::Binary(p, ..), Node::Binary(q, ..)) => p == q,
                _ => false,
            };
            if !ok {
                return false;
            }
            stack.extend(a.children().into_iter().zip(b.children()));
        }
        true
    }

    #[test]
    fn an_unknown_function_lists_the_documented_ones() {
        let message = parse("foo(x)").unwrap_err().to_string();
        let (_, list) = message
            .split_once("expected one of ")
            .unwrap_or_else(|| panic!("no list in: {message}"));
        let listed: Vec<&str> = list.split(", ").collect();
        assert_eq!(listed, FUNCTIONS, "{message}");
        for internal in ["neg", "not", "add", "sub", "mul", "div", "lt", "eq"] {
            assert!(!listed.contains(&internal), "{internal} in: {message}");
        }
        // Every listed function parses with its number of arguments.
        for name in FUNCTIONS {
            let one = parse(&format!("{name}(x)"));
            let two = parse(&format!("{name}(x, y)"));
            assert!(one.is_ok() || two.is_ok(), "`{name}` does not parse");
        }
        // The aliases parse too, as the documented functions.
        assert!(parse("log(x) + sq(y)").is_ok());
    }

    #[test]
    fn printed_expressions_read_back_as_the_same_tree() {
        let mut texts = vec![
            "sqrt(x*x + y*y + z*z) - 1",
            "x - (y - z)",
            "(x - y) - z",
            "x / (y * z) % 2.5",
            "(x + y) * (z - 1)",
            "-x^2 + (-x)^2",
            "--x - -y",
            "x ^ y ^ z",
            "(x < y) + (y >= z) * (x == z) - (x <= 1 > y)",
            "min(x, y, z) + max(x, 1e-7, 3.4028235e38) + atan2(y, x) + pow(x, 0.5)",
            "-(x + y)",
            "x - -(y * z)",
            "pi * 0.1 + 123456.78",
        ];
        let ops: Vec<String> = UnaryOp::ALL
            .iter()
            .map(|o| format!("{}(x - y)", o.name()))
            .chain(
                BinaryOp::ALL
                    .iter()
                    .map(|o| format!("{}(x, y + z)", o.name())),
            )
            .collect();
        texts.extend(ops.iter().map(String::as_str));
        for text in texts {
            let e = parse(text).unwrap();
            let printed = to_text(&e).unwrap();
            let back = parse(&printed).unwrap();
            assert!(same_tree(&e, &back), "{text} printed as {printed}");
            // Printing is stable.
            assert_eq!(to_text(&back).unwrap(), printed);
        }
    }

    #[test]
    fn printing_uses_the_fewest_parentheses() {
        let cases = [
            ("x - (y - z)", "x - (y - z)"),
            ("(x - y) - z", "x - y - z"),
            ("((x))", "x"),
            ("(x*y) + (z/2)", "x * y + z / 2.0"),
            ("x * (y + z)", "x * (y + z)"),
            ("-(x*y)", "-(x * y)"),
            ("(-x)*y", "-x * y"),
            ("x^2", "pow(x, 2.0)"),
            ("-x^2", "-pow(x, 2.0)"),
            ("(x < y) < z", "x < y < z"),
            ("x < (y < z)", "x < (y < z)"),
        ];
        for (text, want) in cases {
            assert_eq!(to_text(&parse(text).unwrap()).unwrap(), want, "{text}");
        }
    }

    #[test]
    fn negative_constants_read_back_as_negations() {
        for c in [-2.5f32, -0.0, -1e-30] {
            let e = Shape::constant(c).unwrap();
            let text = to_text(&e).unwrap();
            let back = parse(&text).unwrap();
            match back.node() {
                Node::Unary(UnaryOp::Neg, a) => match a.node() {
                    Node::Const(m) => assert_eq!((-m).to_bits(), c.to_bits(), "{text}"),
                    other => panic!("{text}: {other:?}"),
                },
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn what_cannot_be_printed_is_refused() {
        let sphere = Shape::sphere(1.0).unwrap();
        let mixed = Shape::binary(BinaryOp::Add, &Shape::x(), &sphere);
        match to_text(&mixed) {
            Err(ShapeError::InvalidStructure { node, .. }) => assert_eq!(node, "sphere"),
            other => panic!("{other:?}"),
        }
        let nan = Shape::from_node(Node::Const(f32::NAN));
        match to_text(&nan) {
            Err(ShapeError::InvalidStructure { node, .. }) => assert_eq!(node, "const"),
            other => panic!("{other:?}"),
        }
        // A shared term doubled 30 times: 2^30 terms written out.
        let mut e = Shape::x();
        for _ in 0..30 {
            e = Shape::binary(BinaryOp::Add, &e, &e);
        }
        let err = to_text(&e).unwrap_err().to_string();
        assert!(err.contains("longer than"), "{err}");
        // Nested deeper than the parser reads.
        let mut e = Shape::x();
        for _ in 0..(MAX_DEPTH + 10) {
            e = Shape::binary(BinaryOp::Sub, &Shape::y(), &e);
        }
        let err = to_text(&e).unwrap_err().to_string();
        assert!(err.contains("cannot be read back"), "{err}");
        // A long left fold needs no parentheses and is fine.
        let mut e = Shape::x();
        for _ in 0..10 * MAX_DEPTH {
            e = Shape::binary(BinaryOp::Sub, &e, &Shape::y());
        }
        assert!(same_tree(&parse(&to_text(&e).unwrap()).unwrap(), &e));
    }

    #[test]
    fn parses_precedence() {
        assert!(parse("-x^2 + 3*y - z/2 < 1e-3").is_ok());
        assert!(parse("max(x, y, z, 1.5e2)").is_ok());
    }
}
