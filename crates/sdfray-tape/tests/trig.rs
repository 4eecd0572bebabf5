//! The fast sin/cos stay within their stated error of the true functions.

use sdfray_tape::trig::{cos, sin, TRIG_ERROR, TRIG_REDUCTION_LIMIT};

#[test]
fn fast_trig_is_within_its_stated_error_over_the_whole_fast_range() {
    let mut worst = 0.0f64;
    let n = 2_000_000;
    for k in 0..=n {
        // Dense near zero, spread out to the limit, both signs.
        let u = k as f64 / n as f64;
        for x in [u * 8.0, u * u * TRIG_REDUCTION_LIMIT as f64] {
            for x in [x as f32, -(x as f32)] {
                let xd = x as f64;
                worst = worst
                    .max((sin(x) as f64 - xd.sin()).abs())
                    .max((cos(x) as f64 - xd.cos()).abs());
            }
        }
    }
    assert!(
        worst <= TRIG_ERROR as f64,
        "largest error {worst:e} above the stated {TRIG_ERROR:e}"
    );
    assert!(worst > 0.0);
    // Beyond the limit the library functions take over.
    assert_eq!(sin(1e6), 1e6f32.sin());
    assert!(sin(f32::NAN).is_nan() && cos(f32::INFINITY).is_nan());
}

/// The branch-free kernels run on every lane, in range or not (callers fix up
/// the rest): they must never trap, whatever the input (debug builds check
/// integer overflow).
#[test]
fn in_range_kernels_accept_any_input() {
    use sdfray_tape::trig::{cos_in_range, sin_in_range};
    let specials = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN,
        -1e30,
        -3.0e7,
        -1.98e7,
        1.98e7,
        -0.0,
    ];
    for x in specials {
        std::hint::black_box((sin_in_range(x), cos_in_range(x)));
    }
    // And a sweep of bit patterns across the whole float range.
    let mut b = 0u32;
    while let Some(next) = b.checked_add(0x0001_0001) {
        let x = f32::from_bits(b);
        std::hint::black_box((sin_in_range(x), cos_in_range(x)));
        b = next;
    }
}
