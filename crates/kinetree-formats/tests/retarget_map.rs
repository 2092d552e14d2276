//! The retarget map file: defaults a body gets when the map leaves them out.

#![allow(clippy::unwrap_used)]

use kinetree::retarget::{
    Mapping, BODY_POSITION_WEIGHT, FOOT_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT,
};
use kinetree_formats::retarget_map::MapFile;

#[test]
fn a_contact_body_without_weights_weighs_as_the_automatic_feet() {
    let h = kinetree::model::builtin::humanoid();
    let map: MapFile = kinetree_formats::input::from_str(
        r#"{"bodies": [{"source": "left_knee", "target": "left_knee"},
                       {"source": "left_ankle", "target": "left_ankle", "contact": true}]}"#,
    )
    .unwrap();
    let m = map
        .resolve(&h, &h, &Mapping { bodies: Vec::new() })
        .unwrap();
    let weights = |name: &str| {
        let b = m.bodies.iter().find(|b| b.name == name).unwrap();
        (b.position_weight, b.orientation_weight, b.contact)
    };
    assert_eq!(weights("left_knee"), (BODY_POSITION_WEIGHT, 0.0, false));
    assert_eq!(
        weights("left_ankle"),
        (FOOT_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT, true)
    );
}
