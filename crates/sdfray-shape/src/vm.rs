//! Matt Keeter's `.vm` clause format (the Fidget / MPR benchmark models):
//! one clause a line, `_<hex id> <opcode> <args...>`, `#` comments, the last
//! clause is the output. Arguments are earlier ids, or a number for `const`.

use crate::{excerpt, BinaryOp, Location, Result, Shape, ShapeError, UnaryOp};
use std::collections::HashMap;

/// Most clauses accepted in one file.
pub const MAX_CLAUSES: usize = 4_000_000;

/// Parses `.vm` text; `source` names it in errors.
pub fn parse(text: &str, source: &str) -> Result<Shape> {
    let mut values: HashMap<&str, Shape> = HashMap::new();
    let mut last: Option<Shape> = None;
    let mut clauses = 0usize;
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.split('#').next().unwrap_or("");
        if line.trim().is_empty() {
            continue;
        }
        clauses += 1;
        if clauses > MAX_CLAUSES {
            return Err(ShapeError::TooLarge {
                what: ".vm file",
                count: clauses,
                limit: MAX_CLAUSES,
            });
        }
        let col_of = |token: &str| token.as_ptr() as usize - raw.as_ptr() as usize + 1;
        let err = |column: usize, message: String| ShapeError::Parse {
            location: Location {
                source: source.to_string(),
                line: line_no,
                column,
            },
            message,
        };
        let tokens: Vec<&str> = line.split_whitespace().collect();
        if tokens.len() < 2 {
            return Err(err(
                col_of(tokens[0]),
                "expected `_<id> <opcode> <args...>`".into(),
            ));
        }
        let (id, opcode, args) = (tokens[0], tokens[1], &tokens[2..]);
        if values.contains_key(id) {
            return Err(err(
                col_of(id),
                format!("id `{}` is defined twice", excerpt(id)),
            ));
        }
        let arg = |i: usize| -> Result<Shape> {
            let token = args[i];
            values.get(token).cloned().ok_or_else(|| {
                err(
                    col_of(token),
                    format!(
                        "`{}` is not an earlier clause (forward or unknown reference)",
                        excerpt(token)
                    ),
                )
            })
        };
        let arity = |n: usize| -> Result<()> {
            if args.len() == n {
                Ok(())
            } else {
                Err(err(
                    col_of(opcode),
                    format!(
                        "`{}` takes {n} arguments, got {}",
                        excerpt(opcode),
                        args.len()
                    ),
                ))
            }
        };
        let shape = match opcode {
            "var-x" | "var-y" | "var-z" => {
                arity(0)?;
                match opcode {
                    "var-x" => Shape::x(),
                    "var-y" => Shape::y(),
                    _ => Shape::z(),
                }
            }
            "const" => {
                arity(1)?;
                let v: f32 = args[0].parse().map_err(|_| {
                    err(
                        col_of(args[0]),
                        format!("`{}` is not a number", excerpt(args[0])),
                    )
                })?;
                Shape::constant(v).map_err(|_| {
                    err(
                        col_of(args[0]),
                        format!("`{}` is not finite", excerpt(args[0])),
                    )
                })?
            }
            _ => {
                let name = match opcode {
                    "recip" => "recip",
                    "copy" => "copy",
                    "ln" | "log" => "ln",
                    "compare" => "compare",
                    other => other,
                };
                if name == "copy" {
                    arity(1)?;
                    arg(0)?
                } else if name == "recip" {
                    arity(1)?;
                    let one = Shape::constant(1.0)?;
                    Shape::binary(BinaryOp::Div, &one, &arg(0)?)
                } else if name == "compare" {
                    // Fidget's compare: -1, 0 or 1 as a < b, a == b, a > b.
                    arity(2)?;
                    let (a, b) = (arg(0)?, arg(1)?);
                    let gt = Shape::binary(BinaryOp::Gt, &a, &b);
                    let lt = Shape::binary(BinaryOp::Lt, &a, &b);
                    Shape::binary(BinaryOp::Sub, &gt, &lt)
                } else if let Some(op) = UnaryOp::from_name(name) {
                    arity(1)?;
                    Shape::unary(op, &arg(0)?)
                } else if let Some(op) = BinaryOp::from_name(name) {
                    arity(2)?;
                    Shape::binary(op, &arg(0)?, &arg(1)?)
                } else {
                    return Err(err(
                        col_of(opcode),
                        format!("unknown opcode `{}`", excerpt(opcode)),
                    ));
                }
            }
        };
        values.insert(id, shape.clone());
        last = Some(shape);
    }
    last.ok_or_else(|| ShapeError::Parse {
        location: Location {
            source: source.to_string(),
            line: 1,
            column: 1,
        },
        message: "no clauses: a .vm file needs at least one".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input_with_positions() {
        let e = parse("_0 var-x\n_1 add _0 _2\n_2 var-y\n", "m.vm").unwrap_err();
        assert!(e.to_string().starts_with("m.vm:2:11"), "{e}");
        let e = parse("_0 frobnicate\n", "m.vm").unwrap_err();
        assert!(e.to_string().contains("unknown opcode"), "{e}");
        let e = parse("_0 var-x\n_1 add _0\n", "m.vm").unwrap_err();
        assert!(e.to_string().contains("takes 2 arguments"), "{e}");
        let e = parse("# only a comment\n", "m.vm").unwrap_err();
        assert!(e.to_string().contains("no clauses"), "{e}");
        let e = parse("_0 const abc\n", "m.vm").unwrap_err();
        assert!(e.to_string().contains("m.vm:1:10"), "{e}");
    }

    #[test]
    fn parses_a_sphere() {
        let s = parse(
            "# sphere\n_0 var-x\n_1 var-y\n_2 var-z\n_3 square _0\n_4 square _1\n_5 square _2\n_6 add _3 _4\n_7 add _6 _5\n_8 sqrt _7\n_9 const 1\n_a sub _8 _9\n",
            "s.vm",
        )
        .unwrap();
        assert_eq!(s.node_count(), 11);
    }
}
