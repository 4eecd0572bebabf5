//! numpy arrays in and out: `(N, 3)` points and rays, read in place.
//!
//! Points are read where numpy keeps them, without a copy of the array:
//! the batch evaluator splits C-ordered `(N, 3)` rows into x, y, z (and
//! rounds float64 to float32) one chunk of [`sdfray_eval::CHUNK`] points at
//! a time into its own buffers, checking each value for NaN in the same
//! pass; Fortran-ordered float32 arrays are already three columns and are
//! read in place (scanned for NaN a chunk at a time). Work is spread over
//! rayon's threads with the GIL released, and the first bad row is named in
//! the error. An array numpy keeps at a misaligned address (a view at a byte
//! offset into a buffer) cannot be read as a Rust slice: it is copied first
//! ([`aligned`]); non-contiguous arrays are refused, naming the argument.

use crate::errors::invalid;
use crate::interrupt::{interruptible, Stop};
use crate::shape::NativeShape;
use glam::Vec3;
use numpy::{
    PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, GradientBatchEvaluator, ScalarEvaluator};
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Points per job: large enough to amortize a job, small enough to balance.
const JOB: usize = 1 << 14;

/// A coordinate type numpy may hand us (f32 or f64; the conversion and the
/// in-place view are [`sdfray_eval::Coord`]'s).
pub trait Coord: numpy::Element + sdfray_eval::Coord {}

impl Coord for f32 {}

impl Coord for f64 {}

/// How three coordinates per point lie in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// `x0 y0 z0 x1 y1 z1 ...` (C order).
    Rows,
    /// `x0 x1 ... y0 y1 ... z0 z1 ...` (Fortran order).
    Columns,
}

/// A borrowed `(N, 3)` array of points.
pub struct PointsView<'a, T> {
    pub data: &'a [T],
    pub n: usize,
    pub layout: Layout,
}

impl<T: Coord> PointsView<'_, T> {
    #[inline]
    pub fn get(&self, i: usize) -> Vec3 {
        match self.layout {
            Layout::Rows => Vec3::new(
                self.data[3 * i].to_f32(),
                self.data[3 * i + 1].to_f32(),
                self.data[3 * i + 2].to_f32(),
            ),
            Layout::Columns => Vec3::new(
                self.data[i].to_f32(),
                self.data[self.n + i].to_f32(),
                self.data[2 * self.n + i].to_f32(),
            ),
        }
    }
}

/// An `(N, 3)` array of either float type, borrowed read-only.
pub enum Points<'py> {
    F32(PyReadonlyArray2<'py, f32>),
    F64(PyReadonlyArray2<'py, f64>),
}

fn check_layout(shape: &[usize], c: bool, f: bool, what: &str) -> PyResult<Layout> {
    if shape[1] != 3 {
        return Err(invalid(format!(
            "{what} must have shape (N, 3), not ({}, {})",
            shape[0], shape[1]
        )));
    }
    if c {
        Ok(Layout::Rows)
    } else if f {
        Ok(Layout::Columns)
    } else {
        Err(invalid(format!(
            "{what} must be contiguous (C or Fortran order): pass numpy.ascontiguousarray({what})"
        )))
    }
}

/// `a` borrowed read-only, or an aligned copy of it when numpy keeps it at an
/// address that is no multiple of its element size (a view at a byte offset
/// into a buffer): Rust reads only aligned values. The copy keeps the layout
/// (C or Fortran order). `what` names the argument in errors.
pub fn aligned<'py, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: Bound<'py, PyArray<T, D>>,
    what: &str,
) -> PyResult<PyReadonlyArray<'py, T, D>> {
    let a = if a.is_aligned() {
        a
    } else {
        a.call_method1("copy", ("K",))?
            .cast_into::<PyArray<T, D>>()
            .map_err(|_| invalid(format!("{what}: numpy could not copy the array")))?
    };
    a.try_readonly()
        .map_err(|_| invalid(format!("{what} is being written through another view")))
}

impl<'py> Points<'py> {
    /// Reads `obj` (a float32 or float64 ndarray of shape `(N, 3)`, C or
    /// Fortran order; misaligned arrays are copied); the message of a refusal
    /// names `what`.
    pub fn extract(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Points<'py>> {
        if let Ok(a) = obj.cast::<PyArray2<f32>>() {
            check_layout(
                a.shape(),
                a.is_c_contiguous(),
                a.is_fortran_contiguous(),
                what,
            )?;
            return Ok(Points::F32(aligned(a.clone(), what)?));
        }
        if let Ok(a) = obj.cast::<PyArray2<f64>>() {
            check_layout(
                a.shape(),
                a.is_c_contiguous(),
                a.is_fortran_contiguous(),
                what,
            )?;
            return Ok(Points::F64(aligned(a.clone(), what)?));
        }
        Err(invalid(format!(
            "{what} must be a float32 or float64 numpy array of shape (N, 3)"
        )))
    }

    pub fn len(&self) -> usize {
        match self {
            Points::F32(a) => a.shape()[0],
            Points::F64(a) => a.shape()[0],
        }
    }
}

fn view<'a, T: Coord>(a: &'a PyReadonlyArray2<'_, T>) -> PyResult<PointsView<'a, T>> {
    let n = a.shape()[0];
    let layout = if a.is_c_contiguous() {
        Layout::Rows
    } else {
        Layout::Columns
    };
    // Checked contiguous and aligned in `extract`, so `as_slice` succeeds.
    let data = a
        .as_slice()
        .map_err(|e| invalid(format!("points cannot be read in place: {e}")))?;
    Ok(PointsView { data, n, layout })
}

/// Runs `f` on a view of the points, whichever their float type (`?` on
/// the view: the enclosing function returns a `PyResult`).
macro_rules! with_view {
    ($points:expr, |$v:ident| $body:expr) => {
        match $points {
            Points::F32(a) => {
                let $v = view(a)?;
                $body
            }
            Points::F64(a) => {
                let $v = view(a)?;
                $body
            }
        }
    };
}

fn nan_error(what: &str, row: usize) -> PyErr {
    invalid(format!("{what}[{row}] contains NaN"))
}

/// Runs `work` on `rows` points: so that Ctrl-C stops it when there are
/// enough of them to take a while (the thread that makes this possible
/// costs more than the work on small arrays).
fn run<T: Send>(py: Python<'_>, rows: usize, work: impl FnOnce(&Stop) -> T + Send) -> PyResult<T> {
    if rows >= INTERRUPTIBLE_ROWS {
        interruptible(py, work)
    } else {
        Ok(py.detach(|| work(&Stop::default())))
    }
}

/// Arrays from this many rows on can be interrupted.
const INTERRUPTIBLE_ROWS: usize = 1 << 16;

/// `f` at every point into `out`; `Err(row)` names the first row with NaN.
/// Jobs not begun when `stop` is set are skipped (the caller raises).
fn eval_into<T: Coord>(
    tape: &Tape,
    pts: &PointsView<'_, T>,
    out: &mut [f32],
    stop: &Stop,
) -> Result<(), usize> {
    let first_nan = AtomicUsize::new(usize::MAX);
    let n = pts.n;
    out.par_chunks_mut(JOB).enumerate().for_each_init(
        || BatchEvaluator::new(tape),
        |ev, (job, out)| {
            if stop.is_set() {
                return;
            }
            let rows = job * JOB..job * JOB + out.len();
            let d = pts.data;
            let checked = match pts.layout {
                Layout::Rows => ev.eval_interleaved(&d[3 * rows.start..3 * rows.end], out),
                Layout::Columns => ev.eval_checked(
                    &d[rows.clone()],
                    &d[n + rows.start..n + rows.end],
                    &d[2 * n + rows.start..2 * n + rows.end],
                    out,
                ),
            };
            if let Err(nan) = checked {
                first_nan.fetch_min(rows.start + nan.index, Ordering::Relaxed);
            }
        },
    );
    match first_nan.into_inner() {
        usize::MAX => Ok(()),
        row => Err(row),
    }
}

/// `∇f` at every point into `out` (`3 N` values, row-major).
fn gradient_into<T: Coord>(
    tape: &Tape,
    pts: &PointsView<'_, T>,
    out: &mut [f32],
    stop: &Stop,
) -> Result<(), usize> {
    let first_nan = AtomicUsize::new(usize::MAX);
    out.par_chunks_mut(3 * JOB).enumerate().for_each_init(
        || GradientBatchEvaluator::new(tape),
        |ev, (job, out)| {
            if stop.is_set() {
                return;
            }
            let base = job * JOB;
            let points: Vec<Vec3> = (0..out.len() / 3).map(|k| pts.get(base + k)).collect();
            if let Some(k) = points.iter().position(|p| p.is_nan()) {
                first_nan.fetch_min(base + k, Ordering::Relaxed);
                return;
            }
            let mut values = vec![0.0; points.len()];
            let mut grads = vec![Vec3::ZERO; points.len()];
            ev.eval(&points, &mut values, &mut grads);
            for (g, grad) in out.chunks_exact_mut(3).zip(grads) {
                g.copy_from_slice(&grad.to_array());
            }
        },
    );
    match first_nan.into_inner() {
        usize::MAX => Ok(()),
        row => Err(row),
    }
}

/// `f` at each row of `points` (`(N, 3)` float32 or float64), as `(N,)`
/// float32: into `out` when given (a C-contiguous float32 array of N), else
/// into a new array.
#[pyfunction]
#[pyo3(signature = (shape, points, out=None))]
pub fn eval<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    points: &Bound<'py, PyAny>,
    out: Option<Bound<'py, PyArray1<f32>>>,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let points = Points::extract(points, "points")?;
    let tape = shape.tape_detached(py)?;
    let n = points.len();
    let out = match out {
        Some(out) => out,
        // SAFETY: every element is written below before the array is returned
        // (an error drops the array unseen).
        None => unsafe { PyArray1::<f32>::new(py, [n], false) },
    };
    if !out.is_aligned() {
        return Err(invalid(
            "out must be an aligned float32 array (this one starts at a byte offset into its buffer)",
        ));
    }
    let mut guard = out
        .try_readwrite()
        .map_err(|_| invalid("out must be a writable array that no other view is borrowing"))?;
    let slice = guard
        .as_slice_mut()
        .map_err(|_| invalid("out must be C-contiguous"))?;
    if slice.len() != n {
        return Err(invalid(format!(
            "out has {} elements but points has {n} rows",
            slice.len()
        )));
    }
    let result = with_view!(&points, |v| run(py, n, |stop| eval_into(
        &tape, &v, slice, stop
    )));
    drop(guard);
    result?.map_err(|row| nan_error("points", row))?;
    Ok(out)
}

/// `∇f` at each row of `points`, as `(N, 3)` float32.
#[pyfunction]
pub fn gradient<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let points = Points::extract(points, "points")?;
    let tape = shape.tape_detached(py)?;
    let n = points.len();
    // SAFETY: as in `eval`.
    let out = unsafe { PyArray2::<f32>::new(py, [n, 3], false) };
    // SAFETY: as in `eval`; a new array is aligned and contiguous.
    let slice = unsafe { out.as_slice_mut() }
        .map_err(|e| invalid(format!("gradient: cannot write the result: {e}")))?;
    let result = with_view!(&points, |v| {
        run(py, n, |stop| gradient_into(&tape, &v, slice, stop))
    });
    result?.map_err(|row| nan_error("points", row))?;
    Ok(out)
}

/// `f` at each row by the scalar evaluator, one point at a time: the oracle
/// the batch evaluator is tested against (private: for the tests).
#[pyfunction(name = "_scalar_eval")]
pub fn scalar_eval<'py>(
    py: Python<'py>,
    shape: &NativeShape,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let points = Points::extract(points, "points")?;
    let tape = shape.tape_detached(py)?;
    let values: Vec<f32> = with_view!(&points, |v| {
        let mut ev = ScalarEvaluator::new(&tape);
        (0..v.n)
            .map(|i| {
                let p = v.get(i);
                ev.eval(p.x, p.y, p.z)
            })
            .collect()
    });
    Ok(PyArray1::from_vec(py, values))
}

const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

/// Rays as `Vec3`s: borrowed in place from C-ordered float32 arrays,
/// converted otherwise. `what` names the argument in errors.
pub fn vectors<'a, T: Coord>(v: &PointsView<'a, T>) -> std::borrow::Cow<'a, [Vec3]> {
    if let (Layout::Rows, Some(s)) = (v.layout, T::as_f32(v.data)) {
        if s.as_ptr().cast::<Vec3>().is_aligned() {
            // SAFETY: `Vec3` is `#[repr(C)]` of three f32 (size 12, align 4), the
            // pointer is aligned for it, and `s` holds exactly `3 n` f32.
            let vs = unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<Vec3>(), v.n) };
            return std::borrow::Cow::Borrowed(vs);
        }
    }
    std::borrow::Cow::Owned((0..v.n).map(|i| v.get(i)).collect())
}

/// Copies rays out of `points`, or borrows them.
pub fn with_vectors<R>(points: &Points<'_>, f: impl FnOnce(&[Vec3]) -> R) -> PyResult<R> {
    Ok(with_view!(points, |v| f(&vectors(&v))))
}
