//! Easing curves `e(t)` on `[0, 1]` for the bends and transitions (the
//! names and curves of fogleman/sdf's `ease` module, which follow Robert
//! Penner's easing equations).
//!
//! Every curve is built from one "in" curve `g` of its family:
//! `out(t) = 1 − g(1 − t)` and `in_out(t) = ½·g(2t)` below ½,
//! `1 − ½·g(2 − 2t)` above. So the slopes `e′` of all three lie in the range
//! of `g′` over `[0, 1]`, which [`Ease::slope_range`] states (the Lipschitz
//! bounds of the nodes that use a curve are built from it):
//!
//! | family | `g(t)` | `g′` over `[0, 1]` |
//! |---|---|---|
//! | linear | `t` | 1 |
//! | quad, cubic, quart, quint | `tⁿ` | `[0, n]` |
//! | sine | `1 − cos(πt/2)` | `[0, π/2]` |
//! | expo | `2^(10(t − 1))` | `[0, 10·ln 2]` |
//! | circ | `1 − √(1 − t²)` | unbounded at `t = 1` |
//! | elastic | `−2^(10(t − 1))·sin(4π(t − 1 − ⅛))` | `[−1.63, 9.22]` (sampled on 2·10⁶ points; `|g″| < 400` puts the error below 10⁻³) |
//! | back (k = 1.70158; in_out: k·1.525) | `t²((k + 1)t − k)` | `[−k²/(3(k + 1)), k + 3]` |
//! | bounce | `1 − b(1 − t)`, `b` Penner's four parabolas | `[−3.3, 5.5]` |
//! | square | a step | unbounded (a jump) |
//!
//! fogleman/sdf pins `in_expo(0)` to 0, `out_expo(1)` to 1 and both ends of
//! `in_out_expo`, a jump of 2⁻¹⁰ (2⁻¹¹ for `in_out`); sdfray's expo curves
//! are the formula at the ends too, so they are continuous (and differ
//! there by that much).

/// The curve family (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    Linear,
    Quad,
    Cubic,
    Quart,
    Quint,
    Sine,
    Expo,
    Circ,
    Elastic,
    Back,
    Bounce,
    Square,
}

/// How a family's "in" curve is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    In,
    Out,
    InOut,
}

/// An easing curve: a family and a mode (`linear` has one mode, `In`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ease {
    pub family: Family,
    pub mode: Mode,
}

const FAMILIES: [(Family, &str); 12] = [
    (Family::Linear, "linear"),
    (Family::Quad, "quad"),
    (Family::Cubic, "cubic"),
    (Family::Quart, "quart"),
    (Family::Quint, "quint"),
    (Family::Sine, "sine"),
    (Family::Expo, "expo"),
    (Family::Circ, "circ"),
    (Family::Elastic, "elastic"),
    (Family::Back, "back"),
    (Family::Bounce, "bounce"),
    (Family::Square, "square"),
];

/// Penner's overshoot for `back`.
pub const BACK: f64 = 1.70158;

impl Default for Ease {
    fn default() -> Self {
        Ease::LINEAR
    }
}

impl Ease {
    pub const LINEAR: Ease = Ease {
        family: Family::Linear,
        mode: Mode::In,
    };

    /// Every curve, `linear` first (34: fogleman/sdf's list).
    #[must_use]
    pub fn all() -> Vec<Ease> {
        let mut v = vec![Ease::LINEAR];
        for (family, _) in &FAMILIES[1..] {
            for mode in [Mode::In, Mode::Out, Mode::InOut] {
                v.push(Ease {
                    family: *family,
                    mode,
                });
            }
        }
        v
    }

    /// fogleman/sdf's name: `linear`, `in_quad`, `out_quad`, `in_out_quad`, ...
    #[must_use]
    pub fn name(self) -> String {
        let family = FAMILIES
            .iter()
            .find(|(f, _)| *f == self.family)
            .map_or("linear", |(_, n)| n);
        if self.family == Family::Linear {
            return "linear".into();
        }
        let mode = match self.mode {
            Mode::In => "in",
            Mode::Out => "out",
            Mode::InOut => "in_out",
        };
        format!("{mode}_{family}")
    }

    /// The curve of a name ([`Ease::name`]'s), if there is one.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Ease> {
        Ease::all().into_iter().find(|e| e.name() == name)
    }

    /// Back's overshoot constant for this mode.
    #[must_use]
    pub fn back_k(self) -> f64 {
        if self.mode == Mode::InOut {
            BACK * 1.525
        } else {
            BACK
        }
    }

    /// The range of `e′` over `[0, 1]` (infinite for circ and square; see
    /// the module docs for each family's).
    #[must_use]
    pub fn slope_range(self) -> (f32, f32) {
        match self.family {
            Family::Linear => (1.0, 1.0),
            Family::Quad => (0.0, 2.0),
            Family::Cubic => (0.0, 3.0),
            Family::Quart => (0.0, 4.0),
            Family::Quint => (0.0, 5.0),
            Family::Sine => (0.0, std::f32::consts::FRAC_PI_2 * 1.000_001),
            Family::Expo => (0.0, 10.0 * std::f32::consts::LN_2 * 1.000_001),
            Family::Elastic => (-1.63, 9.22),
            Family::Back => {
                let k = self.back_k();
                (
                    (-k * k / (3.0 * (k + 1.0)) * 1.000_001) as f32,
                    ((k + 3.0) * 1.000_001) as f32,
                )
            }
            Family::Bounce => (-3.3 * 1.000_001, 5.5 * 1.000_001),
            Family::Circ | Family::Square => (f32::NEG_INFINITY, f32::INFINITY),
        }
    }

    /// The largest `|e′|` over `[0, 1]`.
    #[must_use]
    pub fn max_slope(self) -> f32 {
        let (lo, hi) = self.slope_range();
        lo.abs().max(hi.abs())
    }

    /// The range of `e` over `[0, 1]` (within `[0, 1]` except for the
    /// overshooting elastic and back curves).
    #[must_use]
    pub fn value_range(self) -> (f32, f32) {
        let g_min = match self.family {
            // Sampled minimum of g over [0, 1]: −0.2044060 (outward).
            Family::Elastic => -0.204_41,
            Family::Back => {
                let k = self.back_k();
                let t = 2.0 * k / (3.0 * (k + 1.0));
                (t * t * ((k + 1.0) * t - k) * 1.000_001) as f32
            }
            _ => 0.0,
        };
        match self.mode {
            Mode::In => (g_min, 1.0),
            Mode::Out => (0.0, 1.0 - g_min),
            Mode::InOut => (0.5 * g_min, 1.0 - 0.5 * g_min),
        }
    }

    /// `e(t)` in f64 for `t` in `[0, 1]` (a reference; the compiler emits
    /// the same formulas as tape instructions).
    #[must_use]
    pub fn eval(self, t: f64) -> f64 {
        let g = |t: f64| self.eval_in(t);
        match (self.family, self.mode) {
            (Family::Square, Mode::In) => f64::from(u8::from(t >= 1.0)),
            (Family::Square, Mode::Out) => f64::from(u8::from(t > 0.0)),
            (Family::Square, Mode::InOut) => f64::from(u8::from(t >= 0.5)),
            (_, Mode::In) => g(t),
            (_, Mode::Out) => 1.0 - g(1.0 - t),
            (_, Mode::InOut) => {
                if t < 0.5 {
                    0.5 * g(2.0 * t)
                } else {
                    1.0 - 0.5 * g(2.0 - 2.0 * t)
                }
            }
        }
    }

    /// The family's "in" curve `g`.
    fn eval_in(self, t: f64) -> f64 {
        use std::f64::consts::PI;
        match self.family {
            Family::Linear => t,
            Family::Quad => t * t,
            Family::Cubic => t * t * t,
            Family::Quart => t * t * t * t,
            Family::Quint => t * t * t * t * t,
            Family::Sine => 1.0 - (t * PI / 2.0).cos(),
            Family::Expo => (10.0 * (t - 1.0)).exp2(),
            Family::Circ => 1.0 - (1.0 - t * t).max(0.0).sqrt(),
            Family::Elastic => -(10.0 * (t - 1.0)).exp2() * ((t - 1.125) * 4.0 * PI).sin(),
            Family::Back => {
                let k = self.back_k();
                t * t * ((k + 1.0) * t - k)
            }
            Family::Bounce => 1.0 - out_bounce(1.0 - t),
            Family::Square => f64::from(u8::from(t >= 1.0)),
        }
    }
}

/// Penner's bounce: four parabolas meeting at 4/11, 8/11 and 9/10.
#[must_use]
pub fn out_bounce(t: f64) -> f64 {
    if t < 4.0 / 11.0 {
        121.0 * t * t / 16.0
    } else if t < 8.0 / 11.0 {
        363.0 / 40.0 * t * t - 99.0 / 10.0 * t + 17.0 / 5.0
    } else if t < 9.0 / 10.0 {
        4356.0 / 361.0 * t * t - 35442.0 / 1805.0 * t + 16061.0 / 1805.0
    } else {
        54.0 / 5.0 * t * t - 513.0 / 25.0 * t + 268.0 / 25.0
    }
}
