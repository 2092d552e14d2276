//! Every example runs to the end without an error (CI also builds and runs
//! them as programs).

#[path = "../examples/clip.rs"]
mod clip;
#[path = "../examples/contact.rs"]
mod contact;
#[path = "../examples/dynamics.rs"]
mod dynamics;
#[path = "../examples/ik.rs"]
mod ik;
#[path = "../examples/load_and_fk.rs"]
mod load_and_fk;

#[test]
fn every_example_runs() {
    let results = [
        ("load_and_fk", load_and_fk::main()),
        ("dynamics", dynamics::main()),
        ("clip", clip::main()),
        ("contact", contact::main()),
    ];
    for (name, result) in results {
        if let Err(e) = result {
            panic!("the {name} example failed: {e}");
        }
    }
    ik::main();
}
