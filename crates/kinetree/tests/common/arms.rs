//! Arms for the closed-form tests and benchmarks, from published
//! Denavit–Hartenberg tables (UR5e, PUMA 560, a KUKA KR-type offset
//! shoulder) and random members of each family. (Shared by
//! `tests/closed_form_arms.rs` and `benches/closed_form.rs`.)
#![allow(dead_code)]

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use kinetree::math::Real;
use kinetree::model::dh::{dh_arm, DhRow};
use kinetree::random::Rng;
use kinetree::Model;

/// An arm from standard DH rows (d, a, alpha), each joint limited to ±`limit`.
pub fn arm(name: &str, rows: &[(Real, Real, Real)], limit: Real) -> Model {
    let rows: Vec<DhRow> = rows
        .iter()
        .map(|&(d, a, alpha)| DhRow::new(d, a, alpha, limit))
        .collect();
    dh_arm(name, &rows).expect("a DH table builds")
}

pub fn ur5e() -> Model {
    arm(
        "ur5e",
        &[
            (0.1625, 0.0, FRAC_PI_2),
            (0.0, -0.425, 0.0),
            (0.0, -0.3922, 0.0),
            (0.1333, 0.0, FRAC_PI_2),
            (0.0997, 0.0, -FRAC_PI_2),
            (0.0996, 0.0, 0.0),
        ],
        TAU,
    )
}

pub fn puma560() -> Model {
    arm(
        "puma560",
        &[
            (0.0, 0.0, FRAC_PI_2),
            (0.0, 0.4318, 0.0),
            (0.15005, 0.0203, -FRAC_PI_2),
            (0.4318, 0.0, FRAC_PI_2),
            (0.0, 0.0, -FRAC_PI_2),
            (0.0, 0.0, 0.0),
        ],
        PI,
    )
}

pub fn kr_offset() -> Model {
    arm(
        "kr_offset",
        &[
            (0.675, 0.26, -FRAC_PI_2),
            (0.0, 0.68, 0.0),
            (0.0, 0.035, -FRAC_PI_2),
            (0.67, 0.0, FRAC_PI_2),
            (0.0, 0.0, -FRAC_PI_2),
            (0.158, 0.0, 0.0),
        ],
        PI,
    )
}

/// A random member of family `f` (0: spherical wrist, axes 2 ∥ 3; 1:
/// spherical wrist, axes 1 and 2 meeting; 2: UR type; 3: spherical shoulder).
pub fn random_member(rng: &mut Rng, f: usize) -> Model {
    let mut l = [0.0; 12];
    for x in l.iter_mut() {
        *x = rng.uniform(0.05, 0.6);
    }
    let twist = |x: Real| if x > 0.3 { 1.0 } else { -1.0 } * (0.4 + x * 2.0).min(2.7);
    let rows: Vec<(Real, Real, Real)> = match f {
        0 => vec![
            (l[0], l[1], twist(l[2])),
            (l[3], l[4], 0.0),
            (l[5], l[6], twist(l[7])),
            (l[8], 0.0, twist(l[9])),
            (0.0, 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
        1 => vec![
            (l[0], 0.0, twist(l[2])),
            (l[3], l[4], twist(l[1])),
            (l[5], l[6], twist(l[7])),
            (l[8], 0.0, twist(l[9])),
            (0.0, 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
        2 => vec![
            (l[0], l[1], twist(l[2])),
            (l[3], l[4], 0.0),
            (l[5], l[6], 0.0),
            (l[8], l[7], twist(l[9])),
            (l[10], 0.0, twist(l[2] + 0.1)),
            (l[11], 0.0, 0.0),
        ],
        _ => vec![
            (l[0], 0.0, twist(l[1])),
            (0.0, 0.0, twist(l[2])),
            (l[3], l[4], twist(l[5])),
            (l[6], l[7], twist(l[8])),
            (l[9], 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
    };
    arm("member", &rows, PI)
}
