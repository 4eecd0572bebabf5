//! How one level's node values are stored: f32, f16, u16 or u8, and the
//! quantization that keeps every stored value a lower bound of the distance.
//!
//! Every conversion rounds **toward zero**, so `|stored| ≤ |value|` with the
//! same sign: a stored positive value never exceeds the distance it came from,
//! and a stored negative value never claims more depth than there is. The
//! integer storages are fixed point in units of the level's voxel size `h`:
//! codes `−M..=M` (M = 127 for u8, 32767 for u16) span `±k·h`, one step is
//! `k·h / M`, and a saturated code (`±M`) means "at least `k·h`" (a valid lower
//! bound of anything beyond). This module does not interpolate; `grid` does.

use crate::error::{GridError, Result};
use half::f16;

/// The number type of a level's node values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Storage {
    /// 32-bit floats, stored as given (clamped to `±k·h` only when k is finite).
    F32,
    /// 16-bit floats, rounded toward zero.
    F16,
    /// Signed fixed point, 65535 codes over `±k·h`.
    U16,
    /// Signed fixed point, 255 codes over `±k·h`.
    U8,
}

impl Storage {
    pub const ALL: [Storage; 4] = [Storage::F32, Storage::F16, Storage::U16, Storage::U8];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Storage::F32 => "f32",
            Storage::F16 => "f16",
            Storage::U16 => "u16",
            Storage::U8 => "u8",
        }
    }

    /// Parses `f32`, `f16`, `u16` or `u8`.
    pub fn from_name(name: &str) -> Result<Storage> {
        Storage::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                GridError::InvalidParameter(format!(
                    "unknown storage `{name}`: expected f32, f16, u16 or u8"
                ))
            })
    }

    /// Bytes of one node value.
    #[must_use]
    pub fn bytes_per_value(self) -> usize {
        match self {
            Storage::F32 => 4,
            Storage::F16 | Storage::U16 => 2,
            Storage::U8 => 1,
        }
    }

    /// Whether values are fixed point (and so need a finite clamp `k`).
    #[must_use]
    pub fn is_fixed_point(self) -> bool {
        matches!(self, Storage::U16 | Storage::U8)
    }

    /// The clamp `k` (in voxels) used when none is given: 4 for u8, 16 for u16,
    /// none (infinite) for the float storages.
    #[must_use]
    pub fn default_clamp_voxels(self) -> f32 {
        match self {
            Storage::U8 => 4.0,
            Storage::U16 => 16.0,
            Storage::F32 | Storage::F16 => f32::INFINITY,
        }
    }

    /// The largest code magnitude of a fixed-point storage.
    #[must_use]
    pub(crate) fn max_code(self) -> i32 {
        match self {
            Storage::U8 => 127,
            Storage::U16 => 32767,
            Storage::F32 | Storage::F16 => 0,
        }
    }

    /// The tag used in `.sdfgrid` files.
    #[must_use]
    pub(crate) fn tag(self) -> u32 {
        match self {
            Storage::F32 => 0,
            Storage::F16 => 1,
            Storage::U16 => 2,
            Storage::U8 => 3,
        }
    }

    pub(crate) fn from_tag(tag: u32) -> Option<Storage> {
        Storage::ALL.into_iter().find(|s| s.tag() == tag)
    }
}

impl std::fmt::Display for Storage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Checks a clamp `k` (voxels) for a storage: finite and ≥ 1 for fixed point,
/// > 0 (possibly infinite) for floats.
pub(crate) fn check_clamp(storage: Storage, clamp_voxels: f32) -> Result<()> {
    let ok = if storage.is_fixed_point() {
        clamp_voxels.is_finite() && (1.0..=65536.0).contains(&clamp_voxels)
    } else {
        clamp_voxels > 0.0 && !clamp_voxels.is_nan()
    };
    if ok {
        Ok(())
    } else {
        Err(GridError::InvalidParameter(format!(
            "clamp k = {clamp_voxels} voxels is not valid for {storage} storage \
             (fixed point needs a finite k in [1, 65536]; floats need k > 0)"
        )))
    }
}

/// Checks that a fixed-point level's clamp `k·h` and code step `k·h / max
/// code` are positive finite numbers: a huge voxel size overflows them (every
/// decoded value NaN or infinite), a tiny one underflows the step (every
/// value 0).
pub(crate) fn check_steps(storage: Storage, voxel: f32, clamp_voxels: f32) -> Result<()> {
    let q = Quantizer::new(storage, voxel, clamp_voxels);
    if !storage.is_fixed_point() || (q.limit.is_finite() && q.step.is_finite() && q.step > 0.0) {
        Ok(())
    } else {
        Err(GridError::InvalidParameter(format!(
            "a voxel size of {voxel} with k = {clamp_voxels} gives {storage} code steps of {}, \
             not a positive finite number",
            q.step
        )))
    }
}

/// The conversion between distances and stored values of one level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantizer {
    storage: Storage,
    /// `k·h`: values are clamped to `±limit` (infinite: no clamp).
    limit: f32,
    /// One fixed-point step `k·h / M` (0 for floats).
    step: f32,
}

impl Quantizer {
    /// The quantizer of a level of voxel size `voxel` clamped to `±clamp_voxels` voxels.
    #[must_use]
    pub fn new(storage: Storage, voxel: f32, clamp_voxels: f32) -> Quantizer {
        let limit = clamp_voxels * voxel;
        let step = if storage.is_fixed_point() {
            limit / storage.max_code() as f32
        } else {
            0.0
        };
        Quantizer {
            storage,
            limit,
            step,
        }
    }

    #[must_use]
    pub fn storage(&self) -> Storage {
        self.storage
    }

    /// `k·h`, the largest magnitude stored (infinite when unclamped).
    #[must_use]
    pub fn limit(&self) -> f32 {
        self.limit
    }

    /// One fixed-point step (0 for floats).
    #[must_use]
    pub fn step(&self) -> f32 {
        self.step
    }

    /// The largest amount by which the stored value of `value` falls short of
    /// it in magnitude, below the clamp: one step for fixed point, one f16 ulp
    /// for f16, 0 for f32.
    #[must_use]
    pub fn max_error(&self, value: f32) -> f32 {
        match self.storage {
            Storage::F32 => 0.0,
            Storage::F16 => value.abs() * (1.0 / 1024.0) + 6.0e-8,
            Storage::U16 | Storage::U8 => self.step,
        }
    }

    /// Whether a decoded value is saturated ("at least `k·h`" in magnitude).
    #[must_use]
    pub fn is_saturated(&self, decoded: f32) -> bool {
        decoded.abs() >= self.limit
    }

    fn clamp(&self, value: f32) -> f32 {
        value.clamp(-self.limit, self.limit)
    }

    /// The fixed-point code of `value`, rounded toward zero, clamped to `±M`.
    fn code(&self, value: f32) -> i32 {
        let max = self.storage.max_code();
        let v = self.clamp(value);
        if v.abs() >= self.limit {
            return if v > 0.0 { max } else { -max };
        }
        // The largest code magnitude whose decoded value stays within |v|: the
        // rounded quotient may land one off either way.
        let sign = if v < 0.0 { -1 } else { 1 };
        let mut magnitude = ((v.abs() / self.step).trunc() as i32).clamp(0, max);
        while magnitude < max && ((magnitude + 1) as f32 * self.step) <= v.abs() {
            magnitude += 1;
        }
        while magnitude > 0 && (magnitude as f32 * self.step) > v.abs() {
            magnitude -= 1;
        }
        sign * magnitude
    }

    /// `value` as an f16, rounded toward zero and clamped to the f16 range.
    fn toward_zero_f16(&self, value: f32) -> f16 {
        let v = self.clamp(value);
        let h = f16::from_f32(v);
        if h.is_infinite() {
            return if v > 0.0 { f16::MAX } else { f16::MIN };
        }
        if h.to_f32().abs() > v.abs() {
            // One ulp toward zero (the sign bit is kept).
            f16::from_bits(h.to_bits() - 1)
        } else {
            h
        }
    }

    /// Round trip: what storing `value` and reading it back gives.
    #[must_use]
    pub fn round_trip(&self, value: f32) -> f32 {
        match self.storage {
            Storage::F32 => self.clamp(value),
            Storage::F16 => self.toward_zero_f16(value).to_f32(),
            Storage::U16 | Storage::U8 => self.code(value) as f32 * self.step,
        }
    }

    /// Encodes finite values into a sample array of this storage.
    pub(crate) fn encode(&self, values: &[f32]) -> Samples {
        use rayon::prelude::*;
        match self.storage {
            Storage::F32 => Samples::F32(values.par_iter().map(|&v| self.clamp(v)).collect()),
            Storage::F16 => Samples::F16(
                values
                    .par_iter()
                    .map(|&v| self.toward_zero_f16(v))
                    .collect(),
            ),
            Storage::U16 => Samples::U16(
                values
                    .par_iter()
                    .map(|&v| (self.code(v) + 32768) as u16)
                    .collect(),
            ),
            Storage::U8 => Samples::U8(
                values
                    .par_iter()
                    .map(|&v| (self.code(v) + 128) as u8)
                    .collect(),
            ),
        }
    }
}

/// Node values of one level in their storage type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Samples {
    F32(Vec<f32>),
    F16(Vec<f16>),
    /// Offset binary: code + 32768 (a stored 0, code −32768, reads as −32767).
    U16(Vec<u16>),
    /// Offset binary: code + 128 (a stored 0, code −128, reads as −127).
    U8(Vec<u8>),
}

impl Samples {
    pub(crate) fn len(&self) -> usize {
        match self {
            Samples::F32(v) => v.len(),
            Samples::F16(v) => v.len(),
            Samples::U16(v) => v.len(),
            Samples::U8(v) => v.len(),
        }
    }

    /// Decodes the values at `indices` (one `match` for all of them).
    #[inline(always)]
    pub(crate) fn gather<const N: usize>(&self, step: f32, indices: [usize; N]) -> [f32; N] {
        let mut out = [0f32; N];
        match self {
            Samples::F32(v) => {
                for k in 0..N {
                    out[k] = v[indices[k]];
                }
            }
            Samples::F16(v) => {
                for k in 0..N {
                    out[k] = v[indices[k]].to_f32();
                }
            }
            Samples::U16(v) => {
                for k in 0..N {
                    out[k] = (i32::from(v[indices[k]]) - 32768).max(-32767) as f32 * step;
                }
            }
            Samples::U8(v) => {
                for k in 0..N {
                    out[k] = (i32::from(v[indices[k]]) - 128).max(-127) as f32 * step;
                }
            }
        }
        out
    }

    #[inline]
    pub(crate) fn get(&self, step: f32, index: usize) -> f32 {
        self.gather(step, [index])[0]
    }

    /// Every value decoded.
    pub(crate) fn decode_all(&self, step: f32) -> Vec<f32> {
        use rayon::prelude::*;
        (0..self.len())
            .into_par_iter()
            .map(|i| self.get(step, i))
            .collect()
    }

    /// The raw little-endian bytes.
    pub(crate) fn to_le_bytes(&self) -> Vec<u8> {
        match self {
            Samples::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Samples::F16(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Samples::U16(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Samples::U8(v) => v.clone(),
        }
    }

    /// Reads `count` values from little-endian bytes (`bytes.len()` must match).
    pub(crate) fn from_le_bytes(storage: Storage, bytes: &[u8]) -> Samples {
        match storage {
            Storage::F32 => Samples::F32(
                bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect(),
            ),
            Storage::F16 => Samples::F16(
                bytes
                    .chunks_exact(2)
                    .map(|c| f16::from_le_bytes([c[0], c[1]]))
                    .collect(),
            ),
            Storage::U16 => Samples::U16(
                bytes
                    .chunks_exact(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]]))
                    .collect(),
            ),
            Storage::U8 => Samples::U8(bytes.to_vec()),
        }
    }

    /// Whether every value is a finite number (always true for fixed point).
    pub(crate) fn all_finite(&self) -> bool {
        match self {
            Samples::F32(v) => v.iter().all(|x| x.is_finite()),
            Samples::F16(v) => v.iter().all(|x| x.is_finite()),
            Samples::U16(_) | Samples::U8(_) => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_rounds_toward_zero_within_one_step() {
        for storage in [Storage::U8, Storage::U16] {
            let q = Quantizer::new(storage, 0.05, 4.0);
            for i in -2000..=2000 {
                let v = i as f32 * 1.37e-4;
                let r = q.round_trip(v);
                assert!(r.abs() <= v.abs(), "{storage}: {r} above {v}");
                assert!(r == 0.0 || r.signum() == v.signum());
                if v.abs() < q.limit() {
                    assert!((v - r).abs() < q.step() * 1.0001, "{storage}: {v} → {r}");
                } else {
                    assert_eq!(r.abs(), q.limit());
                }
                // Re-encoding a decoded value is exact.
                assert_eq!(q.round_trip(r), r);
            }
            assert_eq!(q.round_trip(1.0), q.limit());
            assert_eq!(q.round_trip(-1.0), -q.limit());
            assert!(q.is_saturated(q.round_trip(7.0)));
        }
    }

    #[test]
    fn f16_rounds_toward_zero() {
        let q = Quantizer::new(Storage::F16, 0.01, f32::INFINITY);
        for i in 1..5000 {
            let v = (i as f32 * 0.7123).sin() * 3.0;
            let r = q.round_trip(v);
            assert!(r.abs() <= v.abs());
            assert!((v - r).abs() <= q.max_error(v));
        }
        assert_eq!(q.round_trip(1e6), 65504.0);
    }

    #[test]
    fn encode_matches_round_trip() {
        for storage in Storage::ALL {
            let q = Quantizer::new(storage, 0.1, storage.default_clamp_voxels());
            let values: Vec<f32> = (0..100).map(|i| (i as f32 - 50.0) * 0.0173).collect();
            let s = q.encode(&values);
            for (i, &v) in values.iter().enumerate() {
                assert_eq!(s.get(q.step(), i), q.round_trip(v));
            }
            let back = Samples::from_le_bytes(storage, &s.to_le_bytes());
            assert_eq!(back, s);
        }
    }
}
