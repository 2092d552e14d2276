//! Inverse kinematics: put an arm's tool at a pose, and read the report.
//!
//! `cargo run -p kinetree-formats --example ik`

use kinetree::prelude::*;

pub fn main() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").expect("arm6 has tool0");
    // A target the arm can reach: where some configuration puts the tool.
    let mut data = Data::new(&model);
    let reachable = vec![0.3, -0.8, 1.1, -0.4, 0.5, 0.2];
    frames_forward_kinematics(&model, &mut data, &reachable).expect("sizes match");
    let target = data.world_from_frame[tool];
    let mut solver = IkSolver::new(&model);
    let seed = configuration::neutral(&model);
    let report = solver.solve(
        &[Goal::new(tool, target, GoalKind::Pose)],
        &seed,
        &IkOptions::default(),
    );
    println!(
        "{}: position error {:.2e} m, rotation error {:.2e} rad, {} iterations, {} restarts, {:?}",
        report.status.name(),
        report.position_error,
        report.rotation_error,
        report.iterations,
        report.restarts,
        report.time
    );
    println!("q = {:?}", report.q);
    // An answer is checked by FK, as the report's errors are.
    frames_forward_kinematics(&model, &mut data, &report.q).expect("sizes match");
    let reached = data.world_from_frame[tool].translation;
    println!("tool at {:?}, target {:?}", reached.0, target.translation.0);
}
