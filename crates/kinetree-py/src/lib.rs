//! The native half of the `kinetree` Python package (`kinetree._kinetree`):
//! the model, the kinematics and dynamics functions as users call them (a
//! contiguous float64 argument is borrowed as it is; others are converted by
//! the Python half's `_rows`), IK and clips. Stacks run without the GIL.

mod analysis;
mod arrays;
mod call;
mod clip;
mod closed_form;
mod compute;
mod errors;
mod export;
mod ik;
mod model;
mod retarget;
mod simulate;

use pyo3::prelude::*;

#[pymodule]
fn _kinetree(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::PyModel>()?;
    m.add_class::<clip::PyClip>()?;
    m.add_function(wrap_pyfunction!(clip::load_clip, m)?)?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(compute::frame_placement, m)?)?;
    m.add_function(wrap_pyfunction!(compute::frame_placements, m)?)?;
    m.add_function(wrap_pyfunction!(compute::forward_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(compute::frame_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(compute::center_of_mass, m)?)?;
    m.add_function(wrap_pyfunction!(compute::rnea, m)?)?;
    m.add_function(wrap_pyfunction!(compute::gravity_torque, m)?)?;
    m.add_function(wrap_pyfunction!(compute::nonlinear_effects, m)?)?;
    m.add_function(wrap_pyfunction!(compute::aba, m)?)?;
    m.add_function(wrap_pyfunction!(compute::crba, m)?)?;
    m.add_function(wrap_pyfunction!(compute::kinetic_energy, m)?)?;
    m.add_function(wrap_pyfunction!(ik::solve_ik, m)?)?;
    m.add_function(wrap_pyfunction!(closed_form::ik_all_solutions, m)?)?;
    m.add_function(wrap_pyfunction!(closed_form::chain_structure, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::manipulability, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::workspace, m)?)?;
    m.add_function(wrap_pyfunction!(export::save_motion, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(retarget::retarget, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
