//! Perceptual colour maps for step-count heatmaps.
//!
//! Both are polynomial fits that output sRGB-encoded colours (as the
//! published tables are), so their values are written to 8-bit images as
//! they are, with no further transfer function:
//!
//! - viridis (van der Walt & Smith, matplotlib 2015): the degree-6 minimax
//!   fit by Matt Zucker, "fitting polynomials to matplotlib colormaps",
//!   <https://www.shadertoy.com/view/WlfXRN> (CC0), of the BIDS colormap
//!   data <https://github.com/BIDS/colormap> (CC0);
//! - turbo (Anton Mikhailov, Google 2019): the polynomial approximation by
//!   Ruofei Du, <https://gist.github.com/mikhailov-work/0d177465a8151eb6ede1768d51d476c7>
//!   (Apache-2.0).

/// A colour map from `[0, 1]` to sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorMap {
    /// Perceptually uniform, dark blue to yellow; the default.
    #[default]
    Viridis,
    /// A brighter rainbow with more contrast, dark blue through green to dark red.
    Turbo,
}

impl ColorMap {
    /// Every colour map.
    pub const ALL: [ColorMap; 2] = [ColorMap::Viridis, ColorMap::Turbo];

    /// The map's name as used on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ColorMap::Viridis => "viridis",
            ColorMap::Turbo => "turbo",
        }
    }

    /// Parses a name (`viridis` or `turbo`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<ColorMap> {
        ColorMap::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The sRGB colour (components in `[0, 1]`) at `x`, clamped to `[0, 1]`;
    /// NaN maps to 0.
    #[must_use]
    pub fn eval(self, x: f32) -> [f32; 3] {
        let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) } as f64;
        let rgb = match self {
            ColorMap::Viridis => viridis(x),
            ColorMap::Turbo => turbo(x),
        };
        rgb.map(|c| c.clamp(0.0, 1.0) as f32)
    }

    /// The colour at `x` as 8-bit sRGB.
    #[must_use]
    pub fn eval_u8(self, x: f32) -> [u8; 3] {
        self.eval(x).map(|c| (c * 255.0 + 0.5) as u8)
    }
}

/// Degree-6 polynomial in Horner form, per channel.
fn horner(c: &[[f64; 3]], x: f64) -> [f64; 3] {
    let mut acc = [0.0; 3];
    for coeffs in c.iter().rev() {
        for k in 0..3 {
            acc[k] = acc[k] * x + coeffs[k];
        }
    }
    acc
}

fn viridis(x: f64) -> [f64; 3] {
    const C: [[f64; 3]; 7] = [
        [
            0.277_727_327_223_417_7,
            0.005_407_344_544_966_578,
            0.334_099_805_335_306_1,
        ],
        [
            0.105_093_043_108_577_4,
            1.404_613_529_898_575,
            1.384_590_162_594_685,
        ],
        [
            -0.330_861_828_725_556_3,
            0.214_847_559_468_213,
            0.095_095_163_028_236_59,
        ],
        [
            -4.634_230_498_983_486,
            -5.799_100_973_351_585,
            -19.332_440_956_279_87,
        ],
        [
            6.228_269_936_347_081,
            14.179_933_366_805_09,
            56.690_552_600_681_05,
        ],
        [
            4.776_384_997_670_288,
            -13.745_145_377_746_01,
            -65.353_032_633_372_34,
        ],
        [
            -5.435_455_855_934_631,
            4.645_852_612_178_535,
            26.312_435_249_583_2,
        ],
    ];
    horner(&C, x)
}

fn turbo(x: f64) -> [f64; 3] {
    // The approximation's coefficients of 1, x, x², x³, x⁴, x⁵ per channel.
    const C: [[f64; 3]; 6] = [
        [0.135_721_38, 0.091_402_61, 0.106_673_30],
        [4.615_392_60, 2.194_188_39, 12.641_946_08],
        [-42.660_322_58, 4.842_966_58, -60.582_048_36],
        [132.131_082_34, -14.185_033_33, 110.362_767_71],
        [-152.942_393_96, 4.277_298_57, -89.903_109_12],
        [59.286_379_43, 2.829_566_04, 27.348_249_73],
    ];
    horner(&C, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 3], b: [f32; 3], tol: f32) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn viridis_matches_its_published_end_points() {
        // matplotlib's viridis table: first and last entries.
        assert!(close(
            ColorMap::Viridis.eval(0.0),
            [0.267, 0.005, 0.329],
            0.015
        ));
        assert!(close(
            ColorMap::Viridis.eval(1.0),
            [0.993, 0.906, 0.144],
            0.015
        ));
        // The middle entry (index 128 of 256).
        assert!(close(
            ColorMap::Viridis.eval(0.5),
            [0.128, 0.567, 0.551],
            0.015
        ));
    }

    #[test]
    fn turbo_matches_its_published_end_points() {
        // Mikhailov's table: first and last entries (the fit is looser there,
        // and darker than the table at 0); the middle is a bright green.
        assert!(close(
            ColorMap::Turbo.eval(0.0),
            [0.190, 0.072, 0.232],
            0.13
        ));
        assert!(close(ColorMap::Turbo.eval(1.0), [0.480, 0.016, 0.011], 0.1));
        let mid = ColorMap::Turbo.eval(0.5);
        assert!(
            mid[1] > 0.9 && mid[1] > mid[0] && mid[1] > mid[2],
            "{mid:?}"
        );
    }

    #[test]
    fn viridis_lightness_increases_monotonically() {
        // Perceptual maps: luminance grows with the value.
        let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let mut prev = -1.0;
        for i in 0..=100 {
            let l = lum(ColorMap::Viridis.eval(i as f32 / 100.0));
            assert!(l > prev, "luminance not increasing at {i}");
            prev = l;
        }
    }

    #[test]
    fn inputs_are_clamped() {
        for m in ColorMap::ALL {
            assert_eq!(m.eval(-3.0), m.eval(0.0));
            assert_eq!(m.eval(7.0), m.eval(1.0));
            assert_eq!(m.eval(f32::NAN), m.eval(0.0));
            assert_eq!(ColorMap::from_name(m.name()), Some(m));
        }
    }
}
