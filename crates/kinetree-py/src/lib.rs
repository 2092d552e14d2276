//! The native half of the `kinetree` Python package (`kinetree._kinetree`).
//! It takes contiguous float64 arrays, flat, and returns flat arrays; the
//! Python half (`python/kinetree`) checks shapes, converts dtypes, reshapes
//! and documents. Every computation runs without the GIL.

mod arrays;
mod clip;
mod compute;
mod errors;
mod ik;
mod model;

use pyo3::prelude::*;

#[pymodule]
fn _kinetree(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::PyModel>()?;
    m.add_class::<clip::PyClip>()?;
    m.add_function(wrap_pyfunction!(clip::load_clip, m)?)?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(compute::frame_placements, m)?)?;
    m.add_function(wrap_pyfunction!(compute::forward_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(compute::frame_jacobians, m)?)?;
    m.add_function(wrap_pyfunction!(compute::centers_of_mass, m)?)?;
    m.add_function(wrap_pyfunction!(compute::rnea, m)?)?;
    m.add_function(wrap_pyfunction!(compute::gravity_torques, m)?)?;
    m.add_function(wrap_pyfunction!(compute::nonlinear_effects, m)?)?;
    m.add_function(wrap_pyfunction!(compute::aba, m)?)?;
    m.add_function(wrap_pyfunction!(compute::crba, m)?)?;
    m.add_function(wrap_pyfunction!(compute::kinetic_energies, m)?)?;
    m.add_function(wrap_pyfunction!(ik::solve_ik, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
