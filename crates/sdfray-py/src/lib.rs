//! `sdfray._native`: the compiled half of the `sdfray` Python package.
//!
//! The curated API lives in Python (`python/sdfray/`, one module per concern): argument
//! normalization, operators, docstrings. This module owns what must be fast
//! or must touch Rust types: shape handles ([`shape`]), numpy points and rays
//! ([`arrays`]), tracing and rendering ([`trace`]), scene files ([`scene`]),
//! and the mapping of Rust errors to Python exceptions ([`errors`]). Every
//! long call releases the GIL. Keyword parameters are resolved in
//! [`options`], which is plain Rust shared with the benchmark example.

mod arrays;
mod convert;
mod errors;
mod gpu;
mod grid;
mod interrupt;
mod mesh;
mod options;
mod scene;
mod shape;
mod trace;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    use shape::*;
    // Load numpy's C API now: loaded on first use instead, inside a call that
    // Ctrl-C interrupts, numpy's import would fail halfway.
    m.py().import("numpy")?;
    let _ = numpy::PyArray1::<f32>::zeros(m.py(), 0, false);
    m.add_class::<NativeShape>()?;
    m.add_function(wrap_pyfunction!(sphere, m)?)?;
    m.add_function(wrap_pyfunction!(box_, m)?)?;
    m.add_function(wrap_pyfunction!(round_box, m)?)?;
    m.add_function(wrap_pyfunction!(torus, m)?)?;
    m.add_function(wrap_pyfunction!(capped_torus, m)?)?;
    m.add_function(wrap_pyfunction!(capsule, m)?)?;
    m.add_function(wrap_pyfunction!(cylinder, m)?)?;
    m.add_function(wrap_pyfunction!(infinite_cylinder, m)?)?;
    m.add_function(wrap_pyfunction!(slab, m)?)?;
    m.add_function(wrap_pyfunction!(rectangle, m)?)?;
    m.add_function(wrap_pyfunction!(polygon, m)?)?;
    m.add_function(wrap_pyfunction!(outline, m)?)?;
    m.add_function(wrap_pyfunction!(text, m)?)?;
    m.add_function(wrap_pyfunction!(crate::shape::image, m)?)?;
    m.add_function(wrap_pyfunction!(rounded_x, m)?)?;
    m.add_function(wrap_pyfunction!(vesica, m)?)?;
    m.add_function(wrap_pyfunction!(line, m)?)?;
    m.add_function(wrap_pyfunction!(crate::shape::image_array, m)?)?;
    m.add_function(wrap_pyfunction!(rounded_rectangle, m)?)?;
    m.add_function(wrap_pyfunction!(pie, m)?)?;
    m.add_function(wrap_pyfunction!(arc, m)?)?;
    m.add_function(wrap_pyfunction!(moon, m)?)?;
    m.add_function(wrap_pyfunction!(heart, m)?)?;
    m.add_function(wrap_pyfunction!(egg, m)?)?;
    m.add_function(wrap_pyfunction!(horseshoe, m)?)?;
    m.add_function(wrap_pyfunction!(rounded_cross, m)?)?;
    m.add_function(wrap_pyfunction!(hexagram, m)?)?;
    m.add_function(wrap_pyfunction!(quadratic_bezier, m)?)?;
    m.add_function(wrap_pyfunction!(cubic_bezier, m)?)?;
    m.add_function(wrap_pyfunction!(ellipse, m)?)?;
    m.add_function(wrap_pyfunction!(parabola, m)?)?;
    m.add_function(wrap_pyfunction!(parabola_segment, m)?)?;
    m.add_function(wrap_pyfunction!(regular_polygon, m)?)?;
    m.add_function(wrap_pyfunction!(star, m)?)?;
    m.add_function(wrap_pyfunction!(cross, m)?)?;
    m.add_function(wrap_pyfunction!(trapezoid, m)?)?;
    m.add_function(wrap_pyfunction!(parallelogram, m)?)?;
    m.add_function(wrap_pyfunction!(cone, m)?)?;
    m.add_function(wrap_pyfunction!(plane, m)?)?;
    m.add_function(wrap_pyfunction!(ellipsoid, m)?)?;
    m.add_function(wrap_pyfunction!(octahedron, m)?)?;
    m.add_function(wrap_pyfunction!(hex_prism, m)?)?;
    m.add_function(wrap_pyfunction!(tri_prism, m)?)?;
    m.add_function(wrap_pyfunction!(expr, m)?)?;
    m.add_function(wrap_pyfunction!(load_vm, m)?)?;
    m.add_function(wrap_pyfunction!(blobs, m)?)?;
    m.add_function(wrap_pyfunction!(encode_shapes, m)?)?;
    m.add_function(wrap_pyfunction!(decode_shapes, m)?)?;
    m.add_function(wrap_pyfunction!(ease_names, m)?)?;
    m.add_function(wrap_pyfunction!(ease_eval, m)?)?;
    m.add_function(wrap_pyfunction!(ease_ranges, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::eval, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::gradient, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::scalar_eval, m)?)?;
    m.add_function(wrap_pyfunction!(trace::trace, m)?)?;
    m.add_function(wrap_pyfunction!(trace::conservative_warning, m)?)?;
    m.add_function(wrap_pyfunction!(trace::camera_rays, m)?)?;
    m.add_function(wrap_pyfunction!(trace::render, m)?)?;
    m.add_function(wrap_pyfunction!(trace::render_2d, m)?)?;
    m.add_function(wrap_pyfunction!(trace::check_window, m)?)?;
    m.add_function(wrap_pyfunction!(trace::write_png, m)?)?;
    m.add_function(wrap_pyfunction!(trace::encode_png, m)?)?;
    m.add_function(wrap_pyfunction!(trace::write_depth, m)?)?;
    m.add_function(wrap_pyfunction!(trace::write_steps_map, m)?)?;
    m.add_class::<grid::NativeGrid>()?;
    m.add_function(wrap_pyfunction!(grid::bake_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(grid::bake_shape_grid, m)?)?;
    m.add_function(wrap_pyfunction!(grid::load_grid, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::save_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(scene::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::settings, m)?)?;
    m.add_function(wrap_pyfunction!(scene::write_scene, m)?)?;
    m.add_function(wrap_pyfunction!(scene::write_text, m)?)?;
    m.add_function(wrap_pyfunction!(scene::describe_shape, m)?)?;
    m.add("HIT", sdfray_trace::Outcome::Hit as u8)?;
    m.add("MISS", sdfray_trace::Outcome::Miss as u8)?;
    m.add("EXHAUSTED", sdfray_trace::Outcome::Exhausted as u8)?;
    m.add("INVALID", sdfray_trace::Outcome::Invalid as u8)?;
    m.add(
        "METHODS",
        sdfray_trace::Method::ALL.map(|x| x.name()).to_vec(),
    )?;
    m.add(
        "REFINERS",
        sdfray_trace::Refiner::ALL.map(|x| x.name()).to_vec(),
    )?;
    m.add(
        "NORMALS",
        sdfray_trace::NormalMethod::ALL.map(|x| x.name()).to_vec(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
