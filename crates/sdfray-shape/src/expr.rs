//! Implicit expressions from text: `"sqrt(x*x + y*y + z*z) - 1"`.
//!
//! Grammar (lowest precedence first): comparisons `< > <= >= ==`, `+ −`, `* / %`,
//! unary `−`, `^` (right-associative power), then numbers, `x y z`, `pi`,
//! parentheses and calls `name(args)` to the unary and binary operators of
//! [`UnaryOp`] and [`BinaryOp`] by name. Errors give the column.

use crate::{BinaryOp, Location, Result, Shape, ShapeError, UnaryOp};

/// Deepest nesting accepted (protects the stack from hostile input).
pub const MAX_DEPTH: usize = 200;
/// Longest expression accepted, in bytes.
pub const MAX_LENGTH: usize = 1 << 20;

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
            p.rest().chars().next().unwrap_or(' ')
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
                .map_err(|_| self.error(format!("`{token}` is not a number")))?;
            self.pos += len;
            return Shape::constant(value).map_err(|_| {
                self.pos = start;
                self.error(format!("`{token}` is not a finite number"))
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
                    "unknown name `{name}`: expected x, y, z, pi or a function call"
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
                    return Err(
                        self.error(format!("`{name}` takes 1 argument, got {}", args.len()))
                    );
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
                return Err(self.error(format!("`{name}` takes 2 arguments, got {}", args.len())));
            }
            self.pos = start;
            let mut known: Vec<&str> = UnaryOp::ALL.iter().map(|o| o.name()).collect();
            known.extend(BinaryOp::ALL.iter().map(|o| o.name()));
            return Err(self.error(format!(
                "unknown function `{name}`: expected one of {}",
                known.join(", ")
            )));
        }
        Err(self.error(format!(
            "unexpected `{c}`: expected a number, x, y, z, `(` or a function call"
        )))
    }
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
        let e = parse("min(x)").unwrap_err();
        assert!(e.to_string().contains("takes 2 arguments"), "{e}");
        let e = parse("sqrt(x, y)").unwrap_err();
        assert!(e.to_string().contains("takes 1 argument"), "{e}");
        let e = parse("(x").unwrap_err();
        assert!(e.to_string().contains("expected `)`"), "{e}");
        let deep = "(".repeat(1000) + "x" + &")".repeat(1000);
        assert!(parse(&deep).unwrap_err().to_string().contains("nesting"));
    }

    #[test]
    fn parses_precedence() {
        assert!(parse("-x^2 + 3*y - z/2 < 1e-3").is_ok());
        assert!(parse("max(x, y, z, 1.5e2)").is_ok());
    }
}
