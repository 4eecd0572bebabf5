//! Structure-of-arrays batch evaluation: each instruction runs over a chunk of
//! [`CHUNK`] points before the next, so dispatch is paid once per chunk and the
//! lane loops vectorize (8 lanes of f32 with AVX2). The AVX2+FMA build of the
//! loop is picked at run time; the portable build is the fallback and is tested
//! on every machine. Both run the same kernels as the scalar evaluator in the
//! same order (no fused multiply-adds are introduced), so results are bit-exact.
//! On CPUs with AVX-512 the same loops are also built for 16 lanes
//! ([`Backend::Avx512`]), picked first.
//!
//! The tape is rewritten once, when the evaluator is made, into a plan of
//! steps over *slots*: scratch registers, constant chunks filled once, the
//! caller's input slices and the caller's output slice. Input and constant
//! instructions disappear (their readers read the caller's `xs`/`ys`/`zs` or the
//! constant directly), and the instruction computing the result writes straight
//! into `out`; only a partial last chunk is copied. Registers are assigned
//! afresh so that no step writes one of its own arguments: every lane loop is a
//! plain element-wise loop over distinct chunks, which LLVM vectorizes for the
//! backend's vector width (runs over the SSE2 and AVX2 builds were checked with
//! `objdump`). Register storage is cache-line aligned.
//!
//! Points that are not three f32 columns (interleaved `x y z` rows, or f64)
//! are read a chunk at a time into the evaluator's own chunk buffers, in the
//! pass that also checks them for NaN ([`BatchEvaluator::eval_interleaved`],
//! [`BatchEvaluator::eval_checked`]), so no copy of the whole input is made
//! and the copied chunk is still in L1 when the tape runs over it. Rows are
//! split by lane permutations with the AVX-512 and AVX2 backends (a plain
//! loop with the portable one), all tested against the plain loop bit for
//! bit. The next
//! chunk's points are prefetched while a chunk runs, so that the copy does
//! not wait for memory.

use sdfray_tape::{kernels, trig, Op, Real, Tables, Tape};

/// Points per chunk (32 AVX2 vectors of 8 lanes). With the registers of a
/// typical tape (about a hundred chunks for `colonnade.vm`, constants
/// included) the working set stays in L1/L2 while dispatch is paid once per
/// 256 points.
pub const CHUNK: usize = 256;

/// A partial chunk is run over a multiple of this many lanes (one AVX2 vector).
const W: usize = 8;

/// Which build of the lane loops runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// x86-64 AVX-512 (F, BW, DQ, VL) with AVX2 and FMA: 16 lanes of f32 per
    /// vector, chosen at run time when the CPU has them.
    Avx512,
    /// x86-64 AVX2 + FMA, chosen at run time when the CPU has them.
    Avx2,
    /// Plain Rust (SSE2 on x86-64): the fallback.
    Portable,
}

impl Backend {
    /// The fastest backend this CPU supports.
    #[must_use]
    pub fn detect() -> Backend {
        [Backend::Avx512, Backend::Avx2]
            .into_iter()
            .find(|b| b.available())
            .unwrap_or(Backend::Portable)
    }

    /// Whether this CPU can run the backend.
    #[must_use]
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use std::is_x86_feature_detected as has;
            match self {
                Backend::Portable => true,
                Backend::Avx2 => has!("avx2") && has!("fma"),
                Backend::Avx512 => {
                    has!("avx2")
                        && has!("fma")
                        && has!("avx512f")
                        && has!("avx512bw")
                        && has!("avx512dq")
                        && has!("avx512vl")
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Backend::Portable
        }
    }

    /// Whether the backend has the AVX2 instructions (AVX2 or AVX-512).
    #[must_use]
    pub fn has_avx2(self) -> bool {
        matches!(self, Backend::Avx2 | Backend::Avx512)
    }
}

/// A coordinate type the checked entry points read: `f32` as it is, `f64`
/// rounded to `f32` (as `as f32` rounds) a chunk at a time.
pub trait Coord: Copy + Send + Sync + sealed::Sealed + 'static {
    /// The value as an `f32`.
    fn to_f32(self) -> f32;
    /// The slice itself when it already holds `f32` (read in place).
    fn as_f32(s: &[Self]) -> Option<&[f32]>;
    /// The slice itself when it holds `f64` (for the AVX2 row split).
    fn as_f64(s: &[Self]) -> Option<&[f64]>;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

impl Coord for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline(always)]
    fn as_f32(s: &[f32]) -> Option<&[f32]> {
        Some(s)
    }
    #[inline(always)]
    fn as_f64(_: &[f32]) -> Option<&[f64]> {
        None
    }
}

impl Coord for f64 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }
    #[inline(always)]
    fn as_f32(_: &[f64]) -> Option<&[f32]> {
        None
    }
    #[inline(always)]
    fn as_f64(s: &[f64]) -> Option<&[f64]> {
        Some(s)
    }
}

/// The checked entry points found a point with a NaN coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NanPoint {
    /// Index of the first such point of the call.
    pub index: usize,
}

impl std::fmt::Display for NanPoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "point {} has a NaN coordinate", self.index)
    }
}

impl std::error::Error for NanPoint {}

/// Where the points of a call come from, a chunk at a time.
trait Source {
    /// Whether points are checked for NaN.
    const CHECK: bool;
    /// Number of points.
    fn len(&self) -> usize;
    /// The x, y and z of the full chunk at `start` in the caller's memory
    /// (`CHUNK` f32 each), when they can be read in place.
    fn in_place(&self, start: usize) -> Option<[*const f32; 3]>;
    /// Whether a point of `start..start + len` has a NaN coordinate (for
    /// chunks read in place).
    fn scan(&self, start: usize, len: usize) -> bool;
    /// Copies points `start..start + x.len()` into `x`, `y`, `z`; whether one
    /// of them has a NaN coordinate (always `false` without `CHECK`), with
    /// the evaluator's backend (for sources with a hand-vectorized copy).
    fn load(
        &self,
        start: usize,
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
        backend: Backend,
    ) -> bool;
    /// The first point of `start..start + len` with a NaN coordinate.
    fn first_nan(&self, start: usize, len: usize) -> usize;
    /// Asks for the points of the chunk at `start` (if any) to be brought
    /// into the cache while the current chunk runs, for sources that copy.
    #[inline(always)]
    fn prefetch(&self, _start: usize) {}
}

/// Asks for `s` to be brought into the L1 cache (a hint; no effect on values).
#[inline(always)]
fn prefetch<T>(s: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        let base = s.as_ptr().cast::<i8>();
        for offset in (0..std::mem::size_of_val(s)).step_by(64) {
            // SAFETY: SSE is part of x86-64; a prefetch reads nothing and
            // the address lies inside `s`.
            unsafe {
                std::arch::x86_64::_mm_prefetch(
                    base.wrapping_add(offset),
                    std::arch::x86_64::_MM_HINT_T0,
                );
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = s;
}

/// Whether a slice holds a NaN: branch-free, so it vectorizes.
#[inline(always)]
fn any_nan<T: Coord>(s: &[T]) -> bool {
    s.iter().fold(false, |acc, v| acc | v.to_f32().is_nan())
}

/// Three columns of one length.
struct Columns<'a, T, const CHECK: bool> {
    xs: &'a [T],
    ys: &'a [T],
    zs: &'a [T],
}

impl<T: Coord, const CHECK: bool> Source for Columns<'_, T, CHECK> {
    const CHECK: bool = CHECK;

    #[inline(always)]
    fn len(&self) -> usize {
        self.xs.len()
    }

    #[inline(always)]
    fn in_place(&self, start: usize) -> Option<[*const f32; 3]> {
        let [x, y, z] = [self.xs, self.ys, self.zs].map(T::as_f32);
        Some([
            x?[start..].as_ptr(),
            y?[start..].as_ptr(),
            z?[start..].as_ptr(),
        ])
    }

    #[inline(always)]
    fn scan(&self, start: usize, len: usize) -> bool {
        let r = start..start + len;
        any_nan(&self.xs[r.clone()]) | any_nan(&self.ys[r.clone()]) | any_nan(&self.zs[r])
    }

    #[inline(always)]
    fn load(
        &self,
        start: usize,
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
        _backend: Backend,
    ) -> bool {
        let mut nan = false;
        for (dst, src) in [(x, self.xs), (y, self.ys), (z, self.zs)] {
            let src = &src[start..start + dst.len()];
            for (d, s) in dst.iter_mut().zip(src) {
                *d = s.to_f32();
                nan |= CHECK & d.is_nan();
            }
        }
        nan
    }

    #[inline(always)]
    fn prefetch(&self, start: usize) {
        // f32 columns are read in place, as `eval` reads them.
        if T::as_f32(self.xs).is_none() {
            let end = (start + CHUNK).min(self.xs.len());
            for column in [self.xs, self.ys, self.zs] {
                if let Some(part) = column.get(start..end) {
                    prefetch(part);
                }
            }
        }
    }

    #[inline(always)]
    fn first_nan(&self, start: usize, len: usize) -> usize {
        (start..start + len)
            .position(|i| {
                self.xs[i].to_f32().is_nan()
                    || self.ys[i].to_f32().is_nan()
                    || self.zs[i].to_f32().is_nan()
            })
            .unwrap_or(0)
    }
}

/// Splits rows `x y z` into `x`, `y`, `z` (rounded to `f32`); whether one
/// of them is NaN.
#[inline(always)]
fn split_rows<T: Coord>(rows: &[T], x: &mut [f32], y: &mut [f32], z: &mut [f32]) -> bool {
    // A 32-bit flag per lane: the vector loop then needs no packing.
    let mut nan = 0u32;
    for (((p, x), y), z) in rows
        .chunks_exact(3)
        .zip(x)
        .zip(y.iter_mut())
        .zip(z.iter_mut())
    {
        *x = p[0].to_f32();
        *y = p[1].to_f32();
        *z = p[2].to_f32();
        nan |= u32::from(x.is_nan()) | u32::from(y.is_nan()) | u32::from(z.is_nan());
    }
    nan != 0
}

/// Splits `rows` into `x`, `y`, `z` `LANES` points at a time with `group`,
/// which gets a group's first row value (`3 · LANES` readable) and its first
/// lane in each column (`LANES` writable) and keeps its own NaN flag; the
/// points after the last whole group go through [`split_rows`], whose NaN
/// flag is returned.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn split_groups<T: Coord, const LANES: usize>(
    rows: &[T],
    x: &mut [f32],
    y: &mut [f32],
    z: &mut [f32],
    mut group: impl FnMut(*const T, [*mut f32; 3]),
) -> bool {
    let n = x.len().min(y.len()).min(z.len()).min(rows.len() / 3);
    let done = n / LANES * LANES;
    for g in (0..done).step_by(LANES) {
        group(
            rows[3 * g..].as_ptr(),
            [
                x[g..].as_mut_ptr(),
                y[g..].as_mut_ptr(),
                z[g..].as_mut_ptr(),
            ],
        );
    }
    split_rows(
        &rows[3 * done..3 * n],
        &mut x[done..n],
        &mut y[done..n],
        &mut z[done..n],
    )
}

/// The row split with AVX2: eight points (three vectors of rows) become one
/// vector each of x, y and z by two blends and one lane permutation per
/// column. `f64` rows are rounded to `f32` first by `vcvtpd2ps`, which rounds
/// to nearest even as `as f32` does, so the values are those of
/// [`split_rows`] bit for bit.
#[cfg(target_arch = "x86_64")]
mod rows_avx2 {
    use super::split_groups;
    use std::arch::x86_64::{
        __m256, _mm256_blend_ps, _mm256_cmp_ps, _mm256_cvtpd_ps, _mm256_loadu_pd, _mm256_loadu_ps,
        _mm256_movemask_ps, _mm256_or_ps, _mm256_permutevar8x32_ps, _mm256_set_m128,
        _mm256_setr_epi32, _mm256_setzero_ps, _mm256_storeu_ps, _CMP_UNORD_Q,
    };

    /// One group of eight points: `m0 = x0 y0 z0 x1 y1 z1 x2 y2`,
    /// `m1 = z2 x3 y3 z3 x4 y4 z4 x5`, `m2 = y5 z5 x6 y6 z6 x7 y7 z7`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn deinterleave(m0: __m256, m1: __m256, m2: __m256) -> [__m256; 3] {
        // x: m0 lanes 0 3 6, m1 lanes 1 4 7, m2 lanes 2 5.
        let x = _mm256_blend_ps::<0b0010_0100>(_mm256_blend_ps::<0b1001_0010>(m0, m1), m2);
        // y: m0 lanes 1 4 7, m1 lanes 2 5, m2 lanes 0 3 6.
        let y = _mm256_blend_ps::<0b0100_1001>(_mm256_blend_ps::<0b0010_0100>(m0, m1), m2);
        // z: m0 lanes 2 5, m1 lanes 0 3 6, m2 lanes 1 4 7.
        let z = _mm256_blend_ps::<0b1001_0010>(_mm256_blend_ps::<0b0100_1001>(m0, m1), m2);
        [
            _mm256_permutevar8x32_ps(x, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5)),
            _mm256_permutevar8x32_ps(y, _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6)),
            _mm256_permutevar8x32_ps(z, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7)),
        ]
    }

    /// Stores one group and folds its NaN lanes into `nan`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn store(v: [__m256; 3], x: *mut f32, y: *mut f32, z: *mut f32, nan: __m256) -> __m256 {
        // SAFETY: the caller passes eight writable f32 at each address.
        unsafe {
            _mm256_storeu_ps(x, v[0]);
            _mm256_storeu_ps(y, v[1]);
            _mm256_storeu_ps(z, v[2]);
        }
        let n = _mm256_or_ps(
            _mm256_cmp_ps::<_CMP_UNORD_Q>(v[0], v[1]),
            _mm256_cmp_ps::<_CMP_UNORD_Q>(v[2], v[2]),
        );
        _mm256_or_ps(nan, n)
    }

    /// [`split_rows`] for `f32` rows.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn split_f32(
        rows: &[f32],
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
    ) -> bool {
        let mut nan = _mm256_setzero_ps();
        let tail = split_groups::<f32, 8>(rows, x, y, z, |p, [x, y, z]| {
            // SAFETY: `split_groups` passes 24 readable values at `p` and
            // eight writable lanes at `x`, `y`, `z`.
            unsafe {
                let v = deinterleave(
                    _mm256_loadu_ps(p),
                    _mm256_loadu_ps(p.add(8)),
                    _mm256_loadu_ps(p.add(16)),
                );
                nan = store(v, x, y, z, nan);
            }
        });
        tail | (_mm256_movemask_ps(nan) != 0)
    }

    /// [`split_rows`] for `f64` rows.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn split_f64(
        rows: &[f64],
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
    ) -> bool {
        let mut nan = _mm256_setzero_ps();
        let tail = split_groups::<f64, 8>(rows, x, y, z, |p, [x, y, z]| {
            // SAFETY: as in `split_f32`, with 24 f64 at `p`.
            unsafe {
                let half = |k: usize| _mm256_cvtpd_ps(_mm256_loadu_pd(p.add(4 * k)));
                let v = deinterleave(
                    _mm256_set_m128(half(1), half(0)),
                    _mm256_set_m128(half(3), half(2)),
                    _mm256_set_m128(half(5), half(4)),
                );
                nan = store(v, x, y, z, nan);
            }
        });
        tail | (_mm256_movemask_ps(nan) != 0)
    }
}

/// The row split with AVX-512F, for CPUs that have it: sixteen points (three
/// 512-bit vectors of rows) become one vector each of x, y and z by two
/// two-table lane permutations per column. Values are those of
/// [`split_rows`] bit for bit (`vcvtpd2ps` rounds to nearest even).
#[cfg(target_arch = "x86_64")]
mod rows_avx512 {
    use super::split_groups;
    use std::arch::x86_64::{
        __m256, __m512, __m512i, _mm256_castps_pd, _mm512_castpd256_pd512, _mm512_castpd_ps,
        _mm512_cmp_ps_mask, _mm512_cvtpd_ps, _mm512_insertf64x4, _mm512_loadu_epi32,
        _mm512_loadu_pd, _mm512_loadu_ps, _mm512_permutex2var_ps, _mm512_storeu_ps, _CMP_UNORD_Q,
    };

    /// For column `c`: the first permutation gathers the lanes found in the
    /// first 32 floats, the second keeps those and takes the rest from the
    /// third vector.
    const fn indices(c: usize) -> ([i32; 16], [i32; 16]) {
        let mut first = [0; 16];
        let mut second = [0; 16];
        let mut k = 0;
        while k < 16 {
            let at = 3 * k + c;
            if at < 32 {
                first[k] = at as i32;
                second[k] = k as i32;
            } else {
                second[k] = (16 + at - 32) as i32;
            }
            k += 1;
        }
        (first, second)
    }

    const INDICES: [([i32; 16], [i32; 16]); 3] = [indices(0), indices(1), indices(2)];

    /// Splits one group of sixteen points and stores it; whether it has a NaN.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn group(
        m: [__m512; 3],
        x: *mut f32,
        y: *mut f32,
        z: *mut f32,
        idx: &[[__m512i; 2]; 3],
    ) -> bool {
        let mut nan = 0u16;
        for (c, dst) in [x, y, z].into_iter().enumerate() {
            let t = _mm512_permutex2var_ps(m[0], idx[c][0], m[1]);
            let v = _mm512_permutex2var_ps(t, idx[c][1], m[2]);
            nan |= _mm512_cmp_ps_mask::<_CMP_UNORD_Q>(v, v);
            // SAFETY: the caller passes sixteen writable f32 at each address.
            unsafe { _mm512_storeu_ps(dst, v) };
        }
        nan != 0
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn load_indices() -> [[__m512i; 2]; 3] {
        // SAFETY: each array holds sixteen i32.
        INDICES.map(|(a, b)| unsafe {
            [
                _mm512_loadu_epi32(a.as_ptr()),
                _mm512_loadu_epi32(b.as_ptr()),
            ]
        })
    }

    /// [`split_rows`] for `f32` rows.
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn split_f32(
        rows: &[f32],
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
    ) -> bool {
        let idx = load_indices();
        let mut nan = false;
        let tail = split_groups::<f32, 16>(rows, x, y, z, |p, [x, y, z]| {
            // SAFETY: `split_groups` passes 48 readable values at `p` and
            // sixteen writable lanes at `x`, `y`, `z`.
            unsafe {
                let m = [0, 16, 32].map(|k| _mm512_loadu_ps(p.add(k)));
                nan |= group(m, x, y, z, &idx);
            }
        });
        tail | nan
    }

    /// [`split_rows`] for `f64` rows.
    ///
    /// # Safety
    /// The CPU must have AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn split_f64(
        rows: &[f64],
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
    ) -> bool {
        let idx = load_indices();
        let mut nan = false;
        let tail = split_groups::<f64, 16>(rows, x, y, z, |p, [x, y, z]| {
            // SAFETY: as in `split_f32`, with 48 f64 at `p`.
            unsafe {
                let half = |k: usize| -> __m256 { _mm512_cvtpd_ps(_mm512_loadu_pd(p.add(8 * k))) };
                let join = |lo: __m256, hi: __m256| {
                    _mm512_castpd_ps(_mm512_insertf64x4::<1>(
                        _mm512_castpd256_pd512(_mm256_castps_pd(lo)),
                        _mm256_castps_pd(hi),
                    ))
                };
                let m = [
                    join(half(0), half(1)),
                    join(half(2), half(3)),
                    join(half(4), half(5)),
                ];
                nan |= group(m, x, y, z, &idx);
            }
        });
        tail | nan
    }
}

/// Interleaved points `x0 y0 z0 x1 y1 z1 ...`, always checked.
struct Rows<'a, T> {
    xyz: &'a [T],
}

impl<T: Coord> Source for Rows<'_, T> {
    const CHECK: bool = true;

    #[inline(always)]
    fn len(&self) -> usize {
        self.xyz.len() / 3
    }

    #[inline(always)]
    fn in_place(&self, _start: usize) -> Option<[*const f32; 3]> {
        None
    }

    #[inline(always)]
    fn scan(&self, start: usize, len: usize) -> bool {
        any_nan(&self.xyz[3 * start..3 * (start + len)])
    }

    #[inline(always)]
    fn load(
        &self,
        start: usize,
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
        backend: Backend,
    ) -> bool {
        let len = x.len();
        let rows = &self.xyz[3 * start..3 * (start + len)];
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the AVX2 and AVX-512 backends are only constructed when the
        // CPU reports their features (AVX-512F and AVX2 included).
        unsafe {
            match (backend, T::as_f32(rows), T::as_f64(rows)) {
                (Backend::Avx512, Some(r), _) => return rows_avx512::split_f32(r, x, y, z),
                (Backend::Avx512, _, Some(r)) => return rows_avx512::split_f64(r, x, y, z),
                (Backend::Avx2, Some(r), _) => return rows_avx2::split_f32(r, x, y, z),
                (Backend::Avx2, _, Some(r)) => return rows_avx2::split_f64(r, x, y, z),
                _ => {}
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = backend;
        split_rows(rows, x, y, z)
    }

    #[inline(always)]
    fn prefetch(&self, start: usize) {
        let end = (3 * (start + CHUNK)).min(self.xyz.len());
        if let Some(rows) = self.xyz.get(3 * start..end) {
            prefetch(rows);
        }
    }

    #[inline(always)]
    fn first_nan(&self, start: usize, len: usize) -> usize {
        self.xyz[3 * start..3 * (start + len)]
            .iter()
            .position(|v| v.to_f32().is_nan())
            .map_or(0, |k| k / 3)
    }
}

/// One register's lanes, as the lane loops see them.
type Chunk = [f32; CHUNK];

/// Storage of one register: cache-line aligned, so vector loads never split lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Block(Chunk);

/// Most parameters one instruction reads (capsule).
const MAX_PARAMS: usize = 8;

/// One instruction of the plan: `slot[out] = op(slot[args])`.
#[derive(Debug, Clone, Copy)]
struct Step {
    op: Op,
    out: u32,
    args: [u32; 3],
    /// The instruction's parameters, zero-padded (none for table ops).
    p: [f32; MAX_PARAMS],
    /// For [`Op::Blobs`] and [`Op::Grid`], the index into the tape's tables.
    imm: u32,
}

/// A slot's address for the current chunk. Only meaningful inside `eval`, which
/// rewrites every entry before any is read.
#[derive(Debug, Clone, Copy)]
struct SlotPtr(*mut f32);

// SAFETY: a `SlotPtr` is scratch: it is written at the start of every `eval`
// (which holds `&mut self`) before it is read, and never read outside it, so
// moving or sharing the evaluator never lets a stale pointer be dereferenced.
unsafe impl Send for SlotPtr {}
// SAFETY: as above; `&BatchEvaluator` gives no access to the pointers.
unsafe impl Sync for SlotPtr {}

/// Evaluates `f` over many points at once.
#[derive(Debug, Clone)]
pub struct BatchEvaluator {
    tape: Tape,
    steps: Vec<Step>,
    /// Scratch registers, then constant chunks (filled once).
    buf: Vec<Block>,
    /// Where the result is read when no step writes `out` (a tape whose output
    /// is an input or a constant).
    result: u32,
    /// Addresses of every slot: `buf`'s chunks, then x, y, z, out.
    slots: Vec<SlotPtr>,
    /// Padded copies for a partial last chunk: x, y, z, out.
    tail: Vec<Block>,
    backend: Backend,
}

impl BatchEvaluator {
    /// An evaluator with the fastest backend of this CPU.
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self::with_backend(tape, Backend::detect()).expect("detected backend is available")
    }

    /// An evaluator with a chosen backend; `None` when the CPU lacks it.
    #[must_use]
    pub fn with_backend(tape: &Tape, backend: Backend) -> Option<Self> {
        if !backend.available() {
            return None;
        }
        let (steps, buf, result) = plan(tape);
        let nslots = buf.len() + 4;
        Some(Self {
            tape: tape.clone(),
            steps,
            buf,
            result,
            slots: vec![SlotPtr(std::ptr::null_mut()); nslots],
            tail: vec![Block([0.0; CHUNK]); 4],
            backend,
        })
    }

    #[must_use]
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Evaluates `tape` from now on (a simplified tape of a region, say),
    /// keeping the backend and the scratch buffers' allocations where they suffice.
    pub fn set_tape(&mut self, tape: &Tape) {
        let (steps, buf, result) = plan(tape);
        self.tape = tape.clone();
        self.steps = steps;
        self.buf = buf;
        self.result = result;
        self.slots
            .resize(self.buf.len() + 4, SlotPtr(std::ptr::null_mut()));
    }

    /// Writes `f(xs[i], ys[i], zs[i])` to `out[i]`. All slices must have one length.
    ///
    /// # Panics
    /// When the slice lengths differ (a programming error).
    pub fn eval(&mut self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        assert!(
            xs.len() == ys.len() && ys.len() == zs.len() && zs.len() == out.len(),
            "BatchEvaluator::eval: slices of different lengths"
        );
        // Unchecked columns never report a NaN.
        let _ = self.run(&Columns::<f32, false> { xs, ys, zs }, out);
    }

    /// Like [`eval`](Self::eval), for columns of `f32` (read in place) or
    /// `f64` (rounded to `f32` a chunk at a time), and checked: each chunk is
    /// scanned for NaN before it runs. The values are bit for bit those of
    /// `eval` over the same points as `f32`.
    ///
    /// # Errors
    /// [`NanPoint`] with the first point that has a NaN coordinate; `out` is
    /// then written up to the chunk of that point, and unspecified after it.
    ///
    /// # Panics
    /// When the slice lengths differ (a programming error).
    pub fn eval_checked<T: Coord>(
        &mut self,
        xs: &[T],
        ys: &[T],
        zs: &[T],
        out: &mut [f32],
    ) -> Result<(), NanPoint> {
        assert!(
            xs.len() == ys.len() && ys.len() == zs.len() && zs.len() == out.len(),
            "BatchEvaluator::eval_checked: slices of different lengths"
        );
        self.run(&Columns::<T, true> { xs, ys, zs }, out)
            .map_err(|index| NanPoint { index })
    }

    /// Like [`eval_checked`](Self::eval_checked), for interleaved points
    /// `[x0, y0, z0, x1, y1, z1, ...]` (a C-ordered `(N, 3)` array): each
    /// chunk is split into x, y and z (and rounded to `f32`) in the pass
    /// that checks it for NaN, then run. The values are bit for bit those of
    /// `eval` over the same points as columns.
    ///
    /// # Errors
    /// As [`eval_checked`](Self::eval_checked).
    ///
    /// # Panics
    /// When `xyz.len() != 3 * out.len()` (a programming error).
    ///
    /// ```
    /// use sdfray_eval::BatchEvaluator;
    /// use sdfray_shape::Shape;
    /// use sdfray_tape::Tape;
    /// let tape = Tape::new(&Shape::sphere(1.0).unwrap()).unwrap();
    /// let mut ev = BatchEvaluator::new(&tape);
    /// let mut out = [0.0; 2];
    /// ev.eval_interleaved(&[0.0, 0.0, 0.0, 3.0, 0.0, 0.0], &mut out).unwrap();
    /// assert_eq!(out, [-1.0, 2.0]);
    /// let nan = ev.eval_interleaved(&[0.0, 0.0, 0.0, 3.0, f64::NAN, 0.0], &mut out);
    /// assert_eq!(nan.unwrap_err().index, 1);
    /// ```
    pub fn eval_interleaved<T: Coord>(
        &mut self,
        xyz: &[T],
        out: &mut [f32],
    ) -> Result<(), NanPoint> {
        assert!(
            xyz.len() == 3 * out.len(),
            "BatchEvaluator::eval_interleaved: {} coordinates for {} results",
            xyz.len(),
            out.len()
        );
        self.run(&Rows { xyz }, out)
            .map_err(|index| NanPoint { index })
    }

    fn run<S: Source>(&mut self, src: &S, out: &mut [f32]) -> Result<(), usize> {
        debug_assert_eq!(src.len(), out.len());
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is only constructed when the CPU reports AVX2 and FMA.
            Backend::Avx2 => unsafe { eval_avx2(self, src, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx512` is only constructed when the CPU reports its features.
            Backend::Avx512 => unsafe { eval_avx512(self, src, out) },
            _ => eval_body(self, src, out),
        }
    }
}

/// Where a value of the plan lives before registers are assigned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Src {
    /// The value of step `i`.
    Step(u32),
    /// Input 0, 1, 2 (x, y, z).
    Input(u32),
    /// Constant `k` of the constant pool.
    Const(u32),
}

/// Rewrites the tape into steps over slots (see the module documentation).
/// Returns the steps, the buffer (registers then constants, constants filled)
/// and the slot holding the result when no step writes `out`.
///
/// Registers are assigned afresh so that no step's output is one of its own
/// arguments: the lane loops then read and write distinct chunks, which lets
/// them vectorize without run-time overlap checks.
fn plan(tape: &Tape) -> (Vec<Step>, Vec<Block>, u32) {
    let params = tape.params();
    let instrs = tape.instrs();
    // 1. Rename: each tape register holds a `Src` at each point of the program.
    let mut consts: Vec<f32> = Vec::new();
    let mut bind: Vec<Src> = vec![Src::Input(0); tape.reg_count()];
    let mut ops: Vec<(Op, [Src; 3], u32)> = Vec::new();
    for ins in instrs {
        let mut args = [Src::Input(0); 3];
        for (k, &a) in ins.args[..ins.op.arity()].iter().enumerate() {
            args[k] = bind[a as usize];
        }
        bind[ins.out as usize] = match ins.op {
            Op::VarX => Src::Input(0),
            Op::VarY => Src::Input(1),
            Op::VarZ => Src::Input(2),
            Op::Const => {
                let v = params[ins.imm as usize];
                let k = match consts.iter().position(|c| c.to_bits() == v.to_bits()) {
                    Some(k) => k,
                    None => {
                        consts.push(v);
                        consts.len() - 1
                    }
                };
                Src::Const(k as u32)
            }
            op => {
                ops.push((op, args, ins.imm));
                Src::Step(ops.len() as u32 - 1)
            }
        };
    }
    let result = bind[tape.output() as usize];
    // 2. Last reader of each step's value.
    let mut last_use = vec![0usize; ops.len()];
    for (i, (op, args, _)) in ops.iter().enumerate() {
        for a in &args[..op.arity()] {
            if let Src::Step(j) = *a {
                last_use[j as usize] = i;
            }
        }
    }
    // 3. Registers: an output is assigned before the arguments it ends are freed.
    let mut reg_of = vec![u32::MAX; ops.len()];
    let mut free: Vec<u32> = Vec::new();
    let mut nregs = 0u32;
    const OUT: u32 = u32::MAX;
    for (i, (op, args, _)) in ops.iter().enumerate() {
        reg_of[i] = if result == Src::Step(i as u32) {
            OUT
        } else {
            free.pop().unwrap_or_else(|| {
                nregs += 1;
                nregs - 1
            })
        };
        for a in &args[..op.arity()] {
            if let Src::Step(j) = *a {
                let r = reg_of[j as usize];
                if last_use[j as usize] == i && r != OUT && !free.contains(&r) {
                    free.push(r);
                }
            }
        }
    }
    // 4. Slots: registers, constants, then x, y, z, out.
    let nbuf = nregs + consts.len() as u32;
    let slot = |s: Src| match s {
        Src::Step(j) => match reg_of[j as usize] {
            OUT => nbuf + 3,
            r => r,
        },
        Src::Input(k) => nbuf + k,
        Src::Const(k) => nregs + k,
    };
    let steps = ops
        .iter()
        .enumerate()
        .map(|(i, &(op, args, imm))| {
            let mut p = [0.0; MAX_PARAMS];
            if !op.uses_table() {
                let count = op.param_count();
                let at = imm as usize;
                p[..count].copy_from_slice(&params[at..at + count]);
            }
            Step {
                op,
                out: slot(Src::Step(i as u32)),
                args: args.map(slot),
                p,
                imm,
            }
        })
        .collect();
    let mut buf = vec![Block([0.0; CHUNK]); nbuf as usize];
    for (k, &c) in consts.iter().enumerate() {
        buf[nregs as usize + k] = Block([c; CHUNK]);
    }
    (steps, buf, slot(result))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn eval_avx512<S: Source>(
    e: &mut BatchEvaluator,
    src: &S,
    out: &mut [f32],
) -> Result<(), usize> {
    eval_body(e, src, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn eval_avx2<S: Source>(
    e: &mut BatchEvaluator,
    src: &S,
    out: &mut [f32],
) -> Result<(), usize> {
    eval_body(e, src, out)
}

/// Runs the plan over every chunk of `src` into `out`; `Err` with the first
/// point with a NaN coordinate when `src` checks.
#[inline(always)]
fn eval_body<S: Source>(e: &mut BatchEvaluator, src: &S, out: &mut [f32]) -> Result<(), usize> {
    let nbuf = e.buf.len();
    for (slot, chunk) in e.slots.iter_mut().zip(e.buf.iter_mut()) {
        *slot = SlotPtr(chunk.0.as_mut_ptr());
    }
    let io = nbuf;
    let out_slot = nbuf + 3;
    let result = e.result as usize;
    let n = out.len();
    let mut start = 0;
    while start < n {
        let len = CHUNK.min(n - start);
        let full = len == CHUNK;
        // A partial chunk runs over whole vectors only (padded copies).
        let lanes = if full { CHUNK } else { len.div_ceil(W) * W };
        let [tx, ty, tz, to] = &mut e.tail[..] else {
            unreachable!("four tail chunks")
        };
        let nan = match if full { src.in_place(start) } else { None } {
            Some([px, py, pz]) => {
                // Reads of x, y, z go to the caller's memory, which no step writes.
                e.slots[io] = SlotPtr(px.cast_mut());
                e.slots[io + 1] = SlotPtr(py.cast_mut());
                e.slots[io + 2] = SlotPtr(pz.cast_mut());
                S::CHECK && src.scan(start, len)
            }
            None => {
                let nan = src.load(
                    start,
                    &mut tx.0[..len],
                    &mut ty.0[..len],
                    &mut tz.0[..len],
                    e.backend,
                );
                for t in [&mut *tx, &mut *ty, &mut *tz] {
                    t.0[len..lanes].fill(0.0);
                }
                e.slots[io] = SlotPtr(tx.0.as_mut_ptr());
                e.slots[io + 1] = SlotPtr(ty.0.as_mut_ptr());
                e.slots[io + 2] = SlotPtr(tz.0.as_mut_ptr());
                nan
            }
        };
        if nan {
            return Err(start + src.first_nan(start, len));
        }
        // The next chunk's points arrive while this one runs.
        src.prefetch(start + CHUNK);
        e.slots[out_slot] = SlotPtr(if full {
            out[start..].as_mut_ptr()
        } else {
            to.0.as_mut_ptr()
        });
        // SAFETY: every slot points at CHUNK valid f32s for this chunk
        // (buffer chunks, tail copies, or full chunks of the caller's slices);
        // `plan` never makes a step write an input or a constant slot, nor one
        // of its own arguments; `out` is not otherwise used while the steps run.
        unsafe { run_chunk(lanes, &e.steps, &e.slots, e.tape.tables()) };
        if !full || result != out_slot {
            // SAFETY: `result` is a buffer chunk, a tail copy or an input
            // chunk, CHUNK f32s that do not overlap `out`.
            let src = unsafe { std::slice::from_raw_parts(e.slots[result].0, len) };
            out[start..start + len].copy_from_slice(src);
        }
        start += len;
    }
    Ok(())
}

/// `o[i] = f(a[i])` for `i < n` (`n ≤ CHUNK`).
#[inline(always)]
fn map1(n: usize, o: &mut Chunk, a: &Chunk, f: impl Fn(f32) -> f32) {
    for (o, &a) in o[..n].iter_mut().zip(&a[..n]) {
        *o = f(a);
    }
}

/// `trig::sin`/`cos` over lanes: the branch-free fast path for all lanes (it
/// vectorizes), then the library function for the rare lanes beyond its range.
#[inline(always)]
fn trig_lanes(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    fast: impl Fn(f32) -> f32,
    slow: impl Fn(f32) -> f32,
) {
    map1(n, o, a, fast);
    // Beyond the limit, or NaN: where `trig::sin`/`cos` call the library.
    // A branch-free scan first (it vectorizes); the fix-up loop runs only
    // for chunks that need it.
    let mut any = false;
    for &a in &a[..n] {
        any |= !(a.abs() <= trig::TRIG_REDUCTION_LIMIT);
    }
    if any {
        for (o, &a) in o[..n].iter_mut().zip(&a[..n]) {
            if !(a.abs() <= trig::TRIG_REDUCTION_LIMIT) {
                *o = slow(a);
            }
        }
    }
}

/// `o[i] = f(a[i], b[i])` for `i < n`.
#[inline(always)]
fn map2(n: usize, o: &mut Chunk, a: &Chunk, b: &Chunk, f: impl Fn(f32, f32) -> f32) {
    for ((o, &a), &b) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]) {
        *o = f(a, b);
    }
}

/// `o[i] = f(a[i], b[i], c[i])` for `i < n`.
#[inline(always)]
fn map3(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    b: &Chunk,
    c: &Chunk,
    f: impl Fn(f32, f32, f32) -> f32,
) {
    for (((o, &a), &b), &c) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]).zip(&c[..n]) {
        *o = f(a, b, c);
    }
}

/// `o[i] = kernel(a[i], b[i], c[i], p)` for `i < n`: the fused primitives.
///
/// The kernel is a function item (not a closure around one) so that its
/// `#[inline(always)]` holds inside the lane loop, which then vectorizes; the
/// parameters are a fixed-size array, so the kernel's indexing needs no checks.
#[inline(always)]
fn prim(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    b: &Chunk,
    c: &Chunk,
    p: &[f32; MAX_PARAMS],
    kernel: impl Fn(f32, f32, f32, &[f32]) -> f32,
) {
    for (((o, &a), &b), &c) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]).zip(&c[..n]) {
        *o = kernel(a, b, c, p);
    }
}

/// Runs every step over the first `n` lanes (`n ≤ CHUNK`) of one chunk.
///
/// # Safety
/// Every slot points at `CHUNK` f32s that nothing else accesses during the
/// call; no step's output slot is one of its argument slots or an input slot
/// (as `plan` builds them).
#[inline(always)]
unsafe fn run_chunk(n: usize, steps: &[Step], slots: &[SlotPtr], tables: &Tables) {
    for s in steps {
        // SAFETY: the caller's contract: every slot holds CHUNK f32s, and a
        // step's output slot is none of its argument slots (see `plan`).
        let (o, a, b, c) = unsafe {
            (
                &mut *slots[s.out as usize].0.cast::<Chunk>(),
                &*slots[s.args[0] as usize].0.cast_const().cast::<Chunk>(),
                &*slots[s.args[1] as usize].0.cast_const().cast::<Chunk>(),
                &*slots[s.args[2] as usize].0.cast_const().cast::<Chunk>(),
            )
        };
        // A local copy: the compiler need not reload parameters after each store.
        let p = s.p;
        match s.op {
            // Inputs and constants are slots, not steps.
            Op::VarX | Op::VarY | Op::VarZ | Op::Const => unreachable!("planned away"),
            Op::Neg => map1(n, o, a, |a| -a),
            Op::Abs => map1(n, o, a, Real::abs),
            Op::Sqrt => map1(n, o, a, Real::sqrt),
            Op::Square => map1(n, o, a, Real::square),
            Op::Exp => map1(n, o, a, Real::exp),
            Op::Ln => map1(n, o, a, Real::ln),
            Op::Sin => trig_lanes(n, o, a, trig::sin_in_range, f32::sin),
            Op::Cos => trig_lanes(n, o, a, trig::cos_in_range, f32::cos),
            Op::Tan => map1(n, o, a, Real::tan),
            Op::Asin => map1(n, o, a, Real::asin),
            Op::Acos => map1(n, o, a, Real::acos),
            Op::Atan => map1(n, o, a, Real::atan),
            Op::Floor => map1(n, o, a, Real::floor),
            Op::Not => map1(n, o, a, Real::not),
            Op::Add => map2(n, o, a, b, |a, b| a + b),
            Op::Sub => map2(n, o, a, b, |a, b| a - b),
            Op::Mul => map2(n, o, a, b, |a, b| a * b),
            Op::Div => map2(n, o, a, b, |a, b| a / b),
            Op::Min => map2(n, o, a, b, Real::min),
            Op::Max => map2(n, o, a, b, Real::max),
            Op::Pow => map2(n, o, a, b, Real::pow),
            Op::Atan2 => map2(n, o, a, b, Real::atan2),
            Op::Mod => map2(n, o, a, b, Real::modulo),
            Op::Lt => map2(n, o, a, b, Real::lt),
            Op::Gt => map2(n, o, a, b, |a, b| b.lt(a)),
            Op::Le => map2(n, o, a, b, Real::le),
            Op::Ge => map2(n, o, a, b, |a, b| b.le(a)),
            Op::Eq => map2(n, o, a, b, Real::eq_),
            Op::Repeat => map1(n, o, a, |a| a.repeat(p[0], p[1], p[2])),
            Op::AddC => {
                let k = p[0];
                map1(n, o, a, |a| a + k);
            }
            Op::MulC => {
                let k = p[0];
                map1(n, o, a, |a| a * k);
            }
            Op::Affine => {
                let (p0, p1, p2, p3) = (p[0], p[1], p[2], p[3]);
                map3(n, o, a, b, c, |a, b, c| a * p0 + b * p1 + c * p2 + p3);
            }
            Op::SmoothMin => {
                let k = p[0];
                map2(n, o, a, b, |a, b| kernels::smooth_min(a, b, k));
            }
            Op::SmoothMax => {
                let k = p[0];
                map2(n, o, a, b, |a, b| -kernels::smooth_min(-a, -b, k));
            }
            Op::Sphere => prim(n, o, a, b, c, &p, kernels::sphere::<f32>),
            Op::Box => prim(n, o, a, b, c, &p, kernels::cuboid::<f32>),
            Op::RoundBox => prim(n, o, a, b, c, &p, kernels::round_box::<f32>),
            Op::Torus => prim(n, o, a, b, c, &p, kernels::torus::<f32>),
            Op::CappedTorus => {
                prim(n, o, a, b, c, &p, kernels::capped_torus::<f32>);
            }
            Op::Capsule => prim(n, o, a, b, c, &p, kernels::capsule::<f32>),
            Op::Cylinder => prim(n, o, a, b, c, &p, kernels::cylinder::<f32>),
            Op::Cone => prim(n, o, a, b, c, &p, kernels::cone::<f32>),
            Op::Ellipsoid => prim(n, o, a, b, c, &p, kernels::ellipsoid::<f32>),
            Op::Octahedron => prim(n, o, a, b, c, &p, kernels::octahedron::<f32>),
            Op::HexPrism => prim(n, o, a, b, c, &p, kernels::hex_prism::<f32>),
            Op::TriPrism => prim(n, o, a, b, c, &p, kernels::tri_prism::<f32>),
            Op::Blobs => {
                let set = &tables.blobs[s.imm as usize];
                map3(n, o, a, b, c, |a, b, c| apply_blobs(set, a, b, c));
            }
            Op::Grid => {
                let grid = &*tables.grids[s.imm as usize];
                map3(n, o, a, b, c, |a, b, c| apply_grid(grid, a, b, c));
            }
        }
    }
}

#[inline(never)]
fn apply_blobs(set: &sdfray_shape::BlobSet, x: f32, y: f32, z: f32) -> f32 {
    <f32 as Real>::blobs(set, x, y, z)
}

#[inline(never)]
fn apply_grid(grid: &dyn sdfray_shape::GridField, x: f32, y: f32, z: f32) -> f32 {
    <f32 as Real>::grid(grid, x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use sdfray_shape::Shape;

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Every hand-vectorized row split this CPU can run gives the values and
    /// the NaN flag of the plain loop, on every length up to a few groups
    /// and with a NaN in any one coordinate.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_row_splits_equal_the_plain_loop() {
        type Split32 = unsafe fn(&[f32], &mut [f32], &mut [f32], &mut [f32]) -> bool;
        type Split64 = unsafe fn(&[f64], &mut [f32], &mut [f32], &mut [f32]) -> bool;
        let mut splits: Vec<(&str, Split32, Split64)> = Vec::new();
        if Backend::Avx2.available() {
            splits.push(("avx2", rows_avx2::split_f32, rows_avx2::split_f64));
        }
        if std::is_x86_feature_detected!("avx512f") {
            splits.push(("avx512", rows_avx512::split_f32, rows_avx512::split_f64));
        }
        // Values that round differently from f64 to f32, and extremes.
        let value = |i: usize| -> f64 {
            match i % 7 {
                0 => 1.0 + (i as f64) * 1e-9,
                1 => -(i as f64) * 0.1,
                2 => 1e39,
                3 => -1e-46,
                4 => f64::from(f32::MAX) * 1.5,
                5 => (i as f64).sin() * 1e6,
                _ => f64::from(i as u32) / 3.0,
            }
        };
        for (name, s32, s64) in splits {
            for n in 0..70 {
                for nan_at in std::iter::once(None).chain((0..3 * n).step_by(5).map(Some)) {
                    let mut rows64: Vec<f64> = (0..3 * n).map(value).collect();
                    if let Some(k) = nan_at {
                        rows64[k] = f64::NAN;
                    }
                    let rows32: Vec<f32> = rows64.iter().map(|&v| v as f32).collect();
                    let mut want = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
                    let [wx, wy, wz] = &mut want;
                    let want_nan = split_rows(&rows64, wx, wy, wz);
                    assert_eq!(want_nan, nan_at.is_some());
                    for (kind, got_nan, got) in [
                        ("f32", {
                            let mut g = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
                            let [x, y, z] = &mut g;
                            // SAFETY: only pushed when the CPU has the features.
                            (unsafe { s32(&rows32, x, y, z) }, g)
                        }),
                        ("f64", {
                            let mut g = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
                            let [x, y, z] = &mut g;
                            // SAFETY: as above.
                            (unsafe { s64(&rows64, x, y, z) }, g)
                        }),
                    ]
                    .map(|(k, (f, g))| (k, f, g))
                    {
                        assert_eq!(got_nan, want_nan, "{name} {kind} n={n} nan at {nan_at:?}");
                        for c in 0..3 {
                            for i in 0..n {
                                assert!(
                                    same(got[c][i], want[c][i]),
                                    "{name} {kind} n={n} column {c} point {i}: {} != {}",
                                    got[c][i],
                                    want[c][i]
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// Points spread over `[-2, 2]³` by xorshift.
    fn points(n: usize, seed: u64) -> [Vec<f32>; 3] {
        let mut s = seed | 1;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0
        };
        let mut p = [Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..n {
            for axis in &mut p {
                axis.push(next());
            }
        }
        p
    }

    fn check(shape: &Shape, lengths: &[usize]) {
        let tape = Tape::new(shape).expect("compiles");
        let mut scalar = crate::ScalarEvaluator::new(&tape);
        for backend in [Backend::Portable, Backend::Avx2, Backend::Avx512] {
            let Some(mut batch) = BatchEvaluator::with_backend(&tape, backend) else {
                continue;
            };
            for (k, &n) in lengths.iter().enumerate() {
                let [xs, ys, zs] = points(n, 7 + k as u64);
                let mut out = vec![f32::NAN; n];
                // A clone must not depend on the original's scratch.
                let mut twin = batch.clone();
                batch.eval(&xs, &ys, &zs, &mut out);
                let mut again = vec![0.0; n];
                twin.eval(&xs, &ys, &zs, &mut again);
                for i in 0..n {
                    let s = scalar.eval(xs[i], ys[i], zs[i]);
                    assert!(
                        same(s, out[i]) && same(s, again[i]),
                        "{backend:?}, n = {n}, point {i}: scalar {s}, batch {} / {}",
                        out[i],
                        again[i]
                    );
                }
            }
        }
    }

    const LENGTHS: [usize; 12] = [0, 1, 7, 8, 9, 255, 256, 257, 300, 512, 513, 3];

    #[test]
    fn every_length_matches_the_scalar_evaluator() {
        let v = Vec3::new;
        let parts = vec![
            Shape::sphere(0.7).unwrap(),
            Shape::cube(v(0.5, 0.9, 0.4))
                .unwrap()
                .rotate(v(1.0, 2.0, 0.5), 35.0)
                .unwrap()
                .translate(v(0.4, 0.0, 0.1))
                .unwrap(),
            Shape::torus(0.6, 0.2).unwrap().twist(40.0).unwrap(),
            Shape::cone(0.8, 0.5, 0.1).unwrap().onion(0.05).unwrap(),
        ];
        let u = Shape::union_all(parts.clone(), 0.0).unwrap();
        let s = Shape::union_all(parts, 0.2).unwrap();
        check(&u, &LENGTHS);
        check(
            &s.difference(&u.scale(0.5).unwrap(), 0.1).unwrap(),
            &LENGTHS,
        );
    }

    #[test]
    fn outputs_that_are_inputs_or_constants() {
        check(&Shape::x(), &LENGTHS);
        check(&Shape::z(), &LENGTHS);
        check(&Shape::constant(-1.25).unwrap(), &LENGTHS);
        // A value read by several steps, and an argument used twice.
        let x = Shape::x();
        let xx = Shape::binary(sdfray_shape::BinaryOp::Mul, &x, &x);
        check(
            &Shape::binary(sdfray_shape::BinaryOp::Sub, &xx, &Shape::y()),
            &LENGTHS,
        );
    }

    #[test]
    fn no_step_writes_one_of_its_arguments() {
        let shape = Shape::union_all(
            (0..12)
                .map(|i| {
                    Shape::sphere(0.2)
                        .unwrap()
                        .translate(Vec3::new(i as f32 * 0.3, 0.0, 0.0))
                        .unwrap()
                })
                .collect(),
            0.1,
        )
        .unwrap();
        let (steps, buf, _) = plan(&Tape::new(&shape).unwrap());
        assert!(!steps.is_empty());
        for s in &steps {
            assert!(!s.args[..s.op.arity()].contains(&s.out), "{s:?}");
            assert!(s.out as usize <= buf.len() + 3);
        }
    }

    /// A shape with a bit of everything, and tapes whose result is an input
    /// or a constant.
    fn entry_point_shapes() -> Vec<Shape> {
        let v = Vec3::new;
        let body = Shape::union_all(
            vec![
                Shape::sphere(0.7).unwrap(),
                Shape::cube(v(0.5, 0.9, 0.4))
                    .unwrap()
                    .rotate(v(1.0, 2.0, 0.5), 35.0)
                    .unwrap(),
                Shape::torus(0.6, 0.2).unwrap().twist(40.0).unwrap(),
            ],
            0.2,
        )
        .unwrap();
        vec![body, Shape::y(), Shape::constant(0.5).unwrap()]
    }

    /// The same points as f32 columns and rows, and as f64 columns and rows.
    type Layouts = ([Vec<f32>; 3], Vec<f32>, [Vec<f64>; 3], Vec<f64>);

    /// The points of `points` as rows `x y z x y z ...`, and in f64.
    fn layouts(n: usize, seed: u64) -> Layouts {
        let cols = points(n, seed);
        let rows: Vec<f32> = (0..n)
            .flat_map(|i| [cols[0][i], cols[1][i], cols[2][i]])
            .collect();
        // f64 values that are not f32s, so that rounding is exercised.
        let wide = |c: &Vec<f32>| -> Vec<f64> {
            c.iter()
                .enumerate()
                .map(|(i, &x)| f64::from(x) + (i % 7) as f64 * 1e-9)
                .collect()
        };
        let cols64 = [wide(&cols[0]), wide(&cols[1]), wide(&cols[2])];
        let rows64: Vec<f64> = (0..n)
            .flat_map(|i| [cols64[0][i], cols64[1][i], cols64[2][i]])
            .collect();
        (cols, rows, cols64, rows64)
    }

    #[test]
    fn every_entry_point_matches_eval_bit_for_bit() {
        for shape in entry_point_shapes() {
            let tape = Tape::new(&shape).unwrap();
            for backend in [Backend::Portable, Backend::Avx2, Backend::Avx512] {
                let Some(mut ev) = BatchEvaluator::with_backend(&tape, backend) else {
                    continue;
                };
                for (k, &n) in LENGTHS.iter().chain(&[1001, 4099]).enumerate() {
                    let (cols, rows, cols64, rows64) = layouts(n, 31 + k as u64);
                    let mut want = vec![0.0; n];
                    ev.eval(&cols[0], &cols[1], &cols[2], &mut want);
                    // The same points rounded from f64, as columns for `eval`.
                    let rounded: Vec<Vec<f32>> = cols64
                        .iter()
                        .map(|c| c.iter().map(|&x| x as f32).collect())
                        .collect();
                    let mut want64 = vec![0.0; n];
                    ev.eval(&rounded[0], &rounded[1], &rounded[2], &mut want64);
                    let mut got = vec![f32::NAN; n];
                    let check = |label: &str, got: &[f32], want: &[f32]| {
                        for i in 0..n {
                            assert!(
                                same(got[i], want[i]),
                                "{backend:?} {label}, n = {n}, point {i}: {} vs {}",
                                got[i],
                                want[i]
                            );
                        }
                    };
                    ev.eval_interleaved(&rows, &mut got).unwrap();
                    check("rows f32", &got, &want);
                    got.fill(f32::NAN);
                    ev.eval_checked(&cols[0], &cols[1], &cols[2], &mut got)
                        .unwrap();
                    check("columns f32", &got, &want);
                    got.fill(f32::NAN);
                    ev.eval_interleaved(&rows64, &mut got).unwrap();
                    check("rows f64", &got, &want64);
                    got.fill(f32::NAN);
                    ev.eval_checked(&cols64[0], &cols64[1], &cols64[2], &mut got)
                        .unwrap();
                    check("columns f64", &got, &want64);
                }
            }
        }
    }

    #[test]
    fn checked_entry_points_name_the_first_nan() {
        let tape = Tape::new(&entry_point_shapes()[0]).unwrap();
        for backend in [Backend::Portable, Backend::Avx2, Backend::Avx512] {
            let Some(mut ev) = BatchEvaluator::with_backend(&tape, backend) else {
                continue;
            };
            let n = 3 * CHUNK + 37;
            // (point, axis) of the NaNs; the first one is the answer.
            let cases: [&[(usize, usize)]; 6] = [
                &[(0, 0)],
                &[(CHUNK + 5, 2)],
                &[(n - 1, 1)],
                &[(2 * CHUNK + 3, 1), (2 * CHUNK + 1, 2)],
                &[(n - 2, 0), (CHUNK - 1, 2), (CHUNK + 9, 0)],
                &[(3 * CHUNK, 2)],
            ];
            for nans in cases {
                let first = nans.iter().map(|&(i, _)| i).min().unwrap();
                let (mut cols, _, mut cols64, _) = layouts(n, 5);
                for &(i, axis) in nans {
                    cols[axis][i] = f32::NAN;
                    cols64[axis][i] = f64::NAN;
                }
                let rows: Vec<f32> = (0..n)
                    .flat_map(|i| [cols[0][i], cols[1][i], cols[2][i]])
                    .collect();
                let rows64: Vec<f64> = (0..n)
                    .flat_map(|i| [cols64[0][i], cols64[1][i], cols64[2][i]])
                    .collect();
                let want = Err(NanPoint { index: first });
                // What `eval` gives (NaN included) for the f32 and rounded f64 points.
                let rounded: Vec<Vec<f32>> = cols64
                    .iter()
                    .map(|c| c.iter().map(|&x| x as f32).collect())
                    .collect();
                let mut all = vec![0.0; n];
                ev.eval(&cols[0], &cols[1], &cols[2], &mut all);
                let mut all64 = vec![0.0; n];
                ev.eval(&rounded[0], &rounded[1], &rounded[2], &mut all64);
                // The points before the NaN's chunk are evaluated.
                let done = first / CHUNK * CHUNK;
                let prefix = |out: &[f32], all: &[f32]| (0..done).all(|i| same(out[i], all[i]));
                let mut out = vec![0.0; n];
                assert_eq!(ev.eval_interleaved(&rows, &mut out), want, "{nans:?}");
                assert!(prefix(&out, &all), "{nans:?}");
                assert_eq!(ev.eval_interleaved(&rows64, &mut out), want, "{nans:?}");
                assert!(prefix(&out, &all64), "{nans:?}");
                assert_eq!(
                    ev.eval_checked(&cols[0], &cols[1], &cols[2], &mut out),
                    want,
                    "{nans:?}"
                );
                assert!(prefix(&out, &all), "{nans:?}");
                assert_eq!(
                    ev.eval_checked(&cols64[0], &cols64[1], &cols64[2], &mut out),
                    want,
                    "{nans:?}"
                );
                assert!(prefix(&out, &all64), "{nans:?}");
            }
        }
    }

    #[test]
    fn the_evaluator_can_move_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<BatchEvaluator>();
    }
}
