//! Conversions of render results that both the Python module and the
//! benchmark example (`examples/bench_native.rs`, which includes this file)
//! run, so that their timings cover the same work.

use rayon::prelude::*;

/// Linear RGB in `[0, 1]` to 8-bit sRGB, three bytes per pixel, in parallel.
#[must_use]
pub fn srgb8(rgb: &[[f32; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; rgb.len() * 3];
    out.par_chunks_mut(3 * 4096)
        .zip(rgb.par_chunks(4096))
        .for_each(|(o, px)| {
            for (o, c) in o.chunks_exact_mut(3).zip(px) {
                for k in 0..3 {
                    o[k] = sdfray_render::linear_to_srgb8(c[k]);
                }
            }
        });
    out
}
