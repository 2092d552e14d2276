//! The `kinetree` command: a thin layer over the library that reads files,
//! parses arguments and prints. Errors go to stderr as `error: …` with a
//! non-zero exit code; a closed output pipe is not an error.

/// `println!` that hands a closed pipe back as an error, which `main` takes
/// as the end of the output, instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::batch::print_out(&format!($($arg)*))
    };
}

mod args;
mod batch;
mod commands;
mod picture;
mod progress;
mod source;

use std::process::ExitCode;

use clap::{Arg, ArgAction, ArgMatches, Command};

/// What a MODEL argument may be, said once for every command.
const MODEL_HELP: &str = "a model file: URDF (.urdf), MuJoCo MJCF (.xml), BVH (.bvh), glTF (.gltf, .glb); or builtin:NAME (planar2, arm6, humanoid, chain10, chain10_ball)";

fn model_arg() -> Arg {
    Arg::new("model")
        .value_name("MODEL")
        .required(true)
        .help(MODEL_HELP)
}

fn floating_arg() -> Arg {
    Arg::new("floating-base")
        .long("floating-base")
        .action(ArgAction::SetTrue)
        .help("put a 6-DOF floating joint named root_joint at the root")
}

fn inputs(cmd: Command) -> Command {
    cmd.arg(Arg::new("q").long("q").value_name("JSON").help(
        "joint values keyed by joint name, e.g. '{\"joint1\": 0.5}'; omitted joints are neutral; values outside the limits are a warning",
    ))
    .arg(batch_arg("one JSON object per line with \"q\" (and an \"id\", echoed back); - for stdin").conflicts_with("q"))
}

fn batch_arg(help: &'static str) -> Arg {
    Arg::new("batch")
        .long("batch")
        .value_name("FILE.jsonl")
        .help(help)
}

fn ik_options(cmd: Command) -> Command {
    cmd.arg(
        Arg::new("solver")
            .long("solver")
            .value_name("NAME")
            .help("auto, transpose, pinv, dls, adaptive-dls, sdls, lm, ccd, fabrik (default auto: lm; ccd and fabrik place positions only)"),
    )
    .arg(
        Arg::new("tolerance")
            .long("tolerance")
            .value_name("TOL")
            .default_value("1e-5")
            .value_parser(clap::value_parser!(f64))
            .help("position (m) and rotation (rad) error norms to reach"),
    )
    .arg(
        Arg::new("max-time-ms")
            .long("max-time-ms")
            .value_name("MS")
            .default_value("5")
            .value_parser(clap::value_parser!(f64))
            .help("time budget per solve, restarts included"),
    )
    .arg(
        Arg::new("max-iterations")
            .long("max-iterations")
            .value_name("N")
            .default_value("6")
            .value_parser(clap::value_parser!(usize))
            .help("iterations of one attempt before a restart (more while it is still closing in)"),
    )
    .arg(
        Arg::new("max-restarts")
            .long("max-restarts")
            .value_name("N")
            .value_parser(clap::value_parser!(usize))
            .help("attempts after the first (default: as many as the time budget allows); with a large --max-time-ms, a budget that does not depend on the clock"),
    )
    .arg(
        Arg::new("max-step")
            .long("max-step")
            .value_name("RAD")
            .default_value("1.0")
            .value_parser(clap::value_parser!(f64))
            .help("largest change of one joint in one iteration"),
    )
    .arg(
        Arg::new("random-seed")
            .long("random-seed")
            .value_name("N")
            .default_value("1")
            .value_parser(clap::value_parser!(u64))
            .help("seed of the random restarts"),
    )
}

fn cli() -> Command {
    Command::new("kinetree")
        .version(env!("CARGO_PKG_VERSION"))
        .about("Articulated characters and kinematic chains: load, pose, measure.")
        .subcommand_required(true)
        .arg_required_else_help(true)
        .subcommand(
            Command::new("info")
                .about("The tree: joints, kinds, parents, limits; nq, nv, DOF, mass; warnings")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(
                    Arg::new("json")
                        .long("json")
                        .action(ArgAction::SetTrue)
                        .help("print JSON"),
                ),
        )
        .subcommand(inputs(
            Command::new("fk")
                .about("Forward kinematics: the world pose of every link (JSON)")
                .arg(model_arg())
                .arg(floating_arg()),
        ))
        .subcommand(inputs(
            Command::new("jacobian")
                .about("The 6 × nv Jacobian of a frame, rows [vx, vy, vz, wx, wy, wz] (JSON)")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(
                    Arg::new("frame")
                        .long("frame")
                        .value_name("LINK")
                        .required(true)
                        .help("the link (or joint or frame) whose Jacobian to compute"),
                )
                .arg(
                    Arg::new("reference")
                        .long("reference")
                        .value_name("AXES")
                        .default_value("local-world-aligned")
                        .value_parser(["world", "local", "local-world-aligned"])
                        .help("the axes the velocity is expressed in"),
                ),
        ))
        .subcommand(inputs(
            Command::new("dynamics")
                .about("Inverse and forward dynamics, mass matrix, CoM, kinetic energy (JSON); batch lines {\"id\", \"q\", \"v\", \"a\", \"tau\"}")
                .arg(model_arg())
                .arg(floating_arg()),
        ))
        .subcommand(
            Command::new("simulate")
                .about("Forward dynamics over time; writes the trajectory as JSON lines {\"t\", \"q\", \"v\", energies}; with --ground, --self-collision, --box or --push, with contacts (lines add \"contacts\"; OUT.bvh writes the motion)")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(Arg::new("duration").long("duration").allow_negative_numbers(true).value_name("S").required(true).value_parser(clap::value_parser!(f64)).help("simulated time (s)"))
                .arg(Arg::new("dt").long("dt").allow_negative_numbers(true).value_name("DT").required(true).value_parser(clap::value_parser!(f64)).help("time step (s)"))
                .arg(Arg::new("integrator").long("integrator").default_value("rk4").value_parser(["semi-implicit-euler", "rk4"]))
                .arg(
                    Arg::new("controller")
                        .long("controller")
                        .default_value("passive")
                        .value_parser(["passive", "gravity-compensation", "pd", "torques"])
                        .help("what drives the joints"),
                )
                .arg(Arg::new("target").long("target").value_name("JSON").help("pd: the joint values to reach, keyed by name"))
                .arg(Arg::new("omega").long("omega").value_name("RAD/S").default_value("10").value_parser(clap::value_parser!(f64)).help("pd: natural frequency of each joint's critically damped response"))
                .arg(Arg::new("no-gravity-compensation").long("no-gravity-compensation").action(ArgAction::SetTrue).help("pd: without gravity compensation"))
                .arg(Arg::new("torques").long("torques").value_name("FILE.jsonl").help("torques: lines {\"t\", \"tau\"}, interpolated linearly"))
                .arg(Arg::new("q0").long("q0").visible_alias("q").value_name("JSON").help("initial joint values (default neutral, or the file's own start)"))
                .arg(Arg::new("v0").long("v0").visible_alias("v").value_name("JSON").help("initial joint velocities (default zero)"))
                .arg(Arg::new("ground").long("ground").action(ArgAction::SetTrue).help("contacts: a floor through the origin, normal to up (MJCF files bring their own)"))
                .arg(Arg::new("up").long("up").value_parser(["y", "z"]).help("contacts: the up axis, against gravity (default y for BVH and glTF, z otherwise)"))
                .arg(Arg::new("self-collision").long("self-collision").action(ArgAction::SetTrue).help("contacts: links against each other (not a link and the one above it)"))
                .arg(Arg::new("box").long("box").value_name("CX,CY,CZ,HX,HY,HZ").action(ArgAction::Append).help("contacts: a static box (center, half extents; m)"))
                .arg(Arg::new("push").long("push").value_name("LINK:FX,FY,FZ@T0-T1").action(ArgAction::Append).help("contacts: a force (N, world axes) on a link's origin from T0 to T1 (s)"))
                .arg(Arg::new("restitution").long("restitution").allow_negative_numbers(true).value_name("E").value_parser(clap::value_parser!(f64)).help("contacts: coefficient of restitution in [0, 1] (default 0)"))
                .arg(Arg::new("friction").long("friction").allow_negative_numbers(true).value_name("MU").value_parser(clap::value_parser!(f64)).help("contacts: Coulomb friction coefficient (default 0.8)"))
                .arg(Arg::new("capsule-radius").long("capsule-radius").allow_negative_numbers(true).value_name("RATIO").value_parser(clap::value_parser!(f64)).help("contacts: radius of the capsules generated along bones, × bone length (default 0.15)"))
                .arg(Arg::new("density").long("density").allow_negative_numbers(true).value_name("KG/M3").value_parser(clap::value_parser!(f64)).help("contacts: density of the shapes of a model without masses (default 1000)"))
                .arg(Arg::new("joint-damping").long("joint-damping").allow_negative_numbers(true).value_name("B").value_parser(clap::value_parser!(f64)).help("contacts: viscous damping of every joint (N·m·s/rad; default the file's, or 0.05 where the file has none)"))
                .arg(Arg::new("drop").long("drop").allow_negative_numbers(true).value_name("H").value_parser(clap::value_parser!(f64)).help("contacts: raise the floating base by H metres (along up) first"))
                .arg(Arg::new("from-clip").long("from-clip").allow_negative_numbers(true).value_name("T").value_parser(clap::value_parser!(f64)).help("contacts: start from a BVH clip's pose and velocity at T seconds (a ragdoll)"))
                .arg(Arg::new("scale").long("scale").allow_negative_numbers(true).value_name("S").value_parser(clap::value_parser!(f64)).help("contacts: metres per BVH unit (default: a figure taller than 3 units is made 1.7 m)"))
                .arg(Arg::new("no-damping").long("no-damping").action(ArgAction::SetTrue).help("ignore the joints' damping"))
                .arg(Arg::new("no-friction").long("no-friction").action(ArgAction::SetTrue).help("ignore the joints' friction"))
                .arg(Arg::new("every").long("every").value_name("N").default_value("1").value_parser(clap::value_parser!(u32).range(1..)).help("write every Nth step"))
                .arg(Arg::new("out").long("out").short('o').value_name("FILE").default_value("-").help("output JSON-lines file; - for stdout")),
        )
        .subcommand(
            Command::new("render")
                .about("Draws a pose, or a strip of a BVH clip's frames, to PNG or SVG")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(Arg::new("q").long("q").value_name("JSON").help("joint values keyed by name (default neutral, or the clip's first frame)"))
                .arg(Arg::new("time").long("time").value_name("T").allow_negative_numbers(true).help("a clip's pose at T seconds"))
                .arg(Arg::new("times").long("times").value_name("LIST").help("a strip: a clip's poses at these times (s), comma-separated"))
                .arg(Arg::new("frames").long("frames").value_name("LIST").help("a strip: a BVH clip's frames by index, comma-separated"))
                .arg(Arg::new("camera").long("camera").value_name("VIEW").default_value("iso").help("front, side, back, top, iso, or AZ,EL in degrees"))
                .arg(Arg::new("size").long("size").value_name("WxH").default_value("800x600").help("pixels per panel"))
                .arg(Arg::new("up").long("up").value_parser(["y", "z"]).help("the up axis (default y for BVH and glTF, z otherwise)"))
                .arg(Arg::new("axes").long("axes").action(ArgAction::SetTrue).help("draw each joint's axes (x red, y green, z blue)"))
                .arg(Arg::new("labels").long("labels").action(ArgAction::SetTrue).help("name the joints"))
                .arg(Arg::new("no-grid").long("no-grid").action(ArgAction::SetTrue).help("no floor grid"))
                .arg(Arg::new("out").long("out").short('o').value_name("OUT.png|OUT.svg").required(true)),
        )
        .subcommand(
            Command::new("view")
                .about("A live view in the browser on 127.0.0.1: orbit, joint sliders, drag a target solved by IK, play a BVH clip")
                .arg(Arg::new("model").value_name("MODEL").help("a model file (URDF, MJCF, BVH, glTF) or builtin:NAME; a BVH or animated glTF plays as a clip (default builtin:humanoid)"))
                .arg(floating_arg())
                .arg(Arg::new("port").long("port").value_name("N").default_value("8080").value_parser(clap::value_parser!(u16)).help("the port (0: any free one; the address is printed)"))
                .arg(Arg::new("up").long("up").value_parser(["y", "z"]).help("the up axis (default y for BVH and glTF, z otherwise)")),
        )
        .subcommand(
            Command::new("plot")
                .about("Plots a BVH clip's joint angles (degrees) or effector positions over time, keys marked, to PNG or SVG")
                .arg(model_arg())
                .arg(Arg::new("joints").long("joints").value_name("LIST").help("joint names, comma-separated (default the first nine rotation channels)"))
                .arg(Arg::new("effectors").long("effectors").value_name("LINKS").conflicts_with("joints").help("plot these links' positions (x, y, z in the file's units) instead"))
                .arg(Arg::new("size").long("size").value_name("WxH").default_value("1000x500"))
                .arg(Arg::new("out").long("out").short('o').value_name("OUT.png|OUT.svg").required(true)),
        )
        .subcommand(
            Command::new("inverse-dynamics")
                .about("Torques along a motion: lines {\"t\", \"q\"} in, {\"t\", \"tau\", \"v\", \"a\"} out")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(Arg::new("motion").long("motion").value_name("FILE.jsonl").default_value("-").help("the motion; - for stdin")),
        )
        .subcommand(ik_options(
            Command::new("ik")
                .about("Inverse kinematics: joint values that put a frame at a target pose (JSON)")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(Arg::new("frame").long("frame").value_name("LINK").required(true).help("the link (or frame) to place"))
                .arg(Arg::new("target").long("target").value_name("POSE").help("{\"translation\": [x, y, z], \"rotation\": [[…], […], […]]}; batch lines may give their own"))
                .arg(Arg::new("base").long("base").value_name("LINK").help("solve the chain base→frame only; targets are in the base link's frame"))
                .arg(Arg::new("position-only").long("position-only").action(ArgAction::SetTrue).help("only the position counts"))
                .arg(Arg::new("seed").long("seed").value_name("Q").help("starting joint values (default: the middle of the limits)"))
                .arg(Arg::new("secondary").long("secondary").value_name("LINK").help("a second link to place, in the null space of the first goal (numerical solvers)"))
                .arg(Arg::new("secondary-target").long("secondary-target").value_name("POSE").requires("secondary").help("its target, in the same frame as --target (position only without \"rotation\"); batch lines may give \"secondary_target\""))
                .arg(batch_arg("one JSON object per line: {\"id\", \"target\", \"seed\", \"secondary_target\"}, each optional beside the flags; - for stdin")),
        ))
        .subcommand(ik_options(
            Command::new("ik-bench")
                .about("The TRAC-IK protocol on a corpus target file: success rate, mean and median µs")
                .arg(Arg::new("meta").value_name("META.json").required_unless_present("model").help("e.g. ../shared/corpus/ik/panda.meta.json"))
                .arg(Arg::new("model").long("model").value_name("MODEL").help("instead of META.json: a model, with --base, --tip and --random N"))
                .arg(Arg::new("base").long("base").value_name("LINK"))
                .arg(Arg::new("tip").long("tip").value_name("LINK"))
                .arg(Arg::new("position-only").long("position-only").action(ArgAction::SetTrue).help("only the tip's position counts"))
                .arg(Arg::new("random").long("random").value_name("N").value_parser(clap::value_parser!(usize)).help("number of random reachable targets"))
                .arg(Arg::new("limit").long("limit").value_name("N").value_parser(clap::value_parser!(usize)).help("solve only the first N targets")),
        ))
        .subcommand(
            Command::new("workspace")
                .about("Where a frame can reach: Monte Carlo over the joint limits; volume (or area), bounds, reach")
                .arg(model_arg())
                .arg(Arg::new("frame").long("frame").value_name("LINK").required(true))
                .arg(Arg::new("base").long("base").value_name("LINK").help("express points in this link's frame (its joints held at neutral)"))
                .arg(Arg::new("samples").long("samples").value_name("N").default_value("100000").value_parser(clap::value_parser!(usize)).help("samples to draw; alone, exactly N; by default the start, doubled until the volume converges"))
                .arg(Arg::new("precision").long("precision").value_name("FRACTION").value_parser(clap::value_parser!(f64)).help("double the samples until the last doubling changes the volume by at most this fraction [default: 0.01]"))
                .arg(Arg::new("max-samples").long("max-samples").value_name("N").value_parser(clap::value_parser!(usize)).help("the most samples a converging run draws [default: 64000000]"))
                .arg(Arg::new("voxel").long("voxel").value_name("M").value_parser(clap::value_parser!(f64)).help("voxel edge (m); default 2.5% of the reach bound"))
                .arg(Arg::new("seed").long("seed").value_name("S").default_value("1").value_parser(clap::value_parser!(u64)))
                .arg(Arg::new("out").long("out").value_name("points.ply|points.csv").help("write every sampled point"))
                .arg(Arg::new("plot").long("plot").value_name("OUT.png").help("draw the reached voxels: top, front and side views"))
                .arg(Arg::new("json").long("json").action(ArgAction::SetTrue).help("print JSON")),
        )
        .subcommand(
            Command::new("manipulability")
                .about("Yoshikawa manipulability, condition number and singular values of a frame's Jacobian")
                .arg(model_arg())
                .arg(floating_arg())
                .arg(Arg::new("frame").long("frame").value_name("LINK").required(true))
                .arg(Arg::new("q").long("q").value_name("JSON").help("joint values keyed by name (default neutral)"))
                .arg(Arg::new("rows").long("rows").default_value("all").value_parser(["all", "position", "planar-xy"])),
        )
        .subcommand(
            Command::new("sample")
                .about("BVH: world positions and rotations of joints and End Sites at frames or times; glTF: node world matrices and skin joint matrices at times (JSON)")
                .arg(Arg::new("file").value_name("FILE.bvh|FILE.glb|FILE.gltf").required(true))
                .arg(Arg::new("animation").long("animation").value_name("K|NAME").help("glTF: the animation, by index or name (default the first)"))
                .arg(Arg::new("frames").long("frames").value_name("LIST").help("frame numbers from 0, e.g. 0,10,20-25 (default: all)"))
                .arg(Arg::new("times").long("times").value_name("LIST").conflicts_with("frames").help("times in seconds, e.g. 0.5,1.25"))
                .arg(Arg::new("interp").long("interp").default_value("linear").value_parser(["step", "linear", "cubic"]))
                .arg(Arg::new("loop").long("loop").action(ArgAction::SetTrue).help("wrap times past the end (default: clamp)")),
        )
        .subcommand(
            Command::new("skin")
                .about("Skinned vertex positions of a glTF's first skinned primitive at times (JSON)")
                .arg(Arg::new("file").value_name("FILE.glb|FILE.gltf").required(true))
                .arg(Arg::new("animation").long("animation").value_name("K|NAME"))
                .arg(Arg::new("times").long("times").value_name("LIST").help("times in seconds (default 0)"))
                .arg(Arg::new("vertices").long("vertices").value_name("LIST").help("vertex numbers, e.g. 0,5,10-12 (default all)"))
                .arg(Arg::new("method").long("method").default_value("linear").value_parser(["linear", "dual-quaternion"]))
                .arg(Arg::new("mesh").long("mesh").value_name("K").value_parser(clap::value_parser!(usize)).help("the skinned mesh, by index (default the first)"))
                .arg(Arg::new("primitive").long("primitive").value_name("K").value_parser(clap::value_parser!(usize)).help("its primitive, by index (default 0)"))
                .arg(Arg::new("out").long("out").value_name("mesh.obj").help("write the last time's vertices as OBJ")),
        )
        .subcommand(
            Command::new("convert")
                .about("Rewrites a motion: BVH or glTF in, BVH or GLB out; another frame rate (resampled), another unit (scaled)")
                .arg(Arg::new("input").value_name("IN.bvh|IN.gltf|IN.glb").required(true))
                .arg(Arg::new("output").value_name("OUT.bvh|OUT.glb").required(true))
                .arg(Arg::new("fps").long("fps").value_name("N").value_parser(clap::value_parser!(f64)).help("resample to N frames per second"))
                .arg(Arg::new("scale").long("scale").value_name("S").value_parser(clap::value_parser!(f64)).help("multiply lengths by S (0.01: cm → m)"))
                .arg(Arg::new("interp").long("interp").default_value("linear").value_parser(["step", "linear", "cubic"]).help("interpolation when resampling")),
        )
        .subcommand(
            Command::new("animate")
                .about("Motion from keys: joint keys become splines, goal keys are solved by IK frame by frame (format in README)")
                .arg(Arg::new("keys").value_name("KEYS.json").required(true))
                .arg(Arg::new("model").long("model").value_name("MODEL").required(true).help(MODEL_HELP))
                .arg(floating_arg())
                .arg(Arg::new("out").long("out").short('o').value_name("OUT.bvh").required(true)),
        )
        .subcommand(
            Command::new("bench")
                .about(
                    "Median time per call (ns) of each algorithm over 1000 random configurations",
                )
                .arg(model_arg())
                .arg(floating_arg())
                .arg(
                    Arg::new("iters")
                        .long("iters")
                        .value_name("N")
                        .default_value("20000")
                        .value_parser(clap::value_parser!(u32).range(1..))
                        .help("calls per timing round (9 rounds)"),
                )
                .arg(
                    Arg::new("only")
                        .long("only")
                        .value_name("NAME")
                        .value_parser(["fk_joints", "fk_frames", "jacobian_all", "frame_jacobian", "rnea", "aba", "crba", "com"])
                        .help("time only this algorithm"),
                ),
        )
}

fn run(matches: &ArgMatches) -> anyhow::Result<ExitCode> {
    match matches.subcommand() {
        Some(("info", m)) => commands::info::run(m),
        Some(("fk", m)) => commands::kinematics::run_fk(m),
        Some(("jacobian", m)) => commands::kinematics::run_jacobian(m),
        Some(("bench", m)) => commands::bench::run(m),
        Some(("sample", m)) => commands::animation::run_sample(m),
        Some(("skin", m)) => commands::gltf::run_skin(m),
        Some(("convert", m)) => commands::animation::run_convert(m),
        Some(("animate", m)) => commands::animation::run_animate(m),
        Some(("workspace", m)) => commands::analysis::run_workspace(m),
        Some(("manipulability", m)) => commands::analysis::run_manipulability(m),
        Some(("ik", m)) => commands::ik::run_ik(m),
        Some(("ik-bench", m)) => commands::ik::run_ik_bench(m),
        Some(("dynamics", m)) => commands::dynamics::run_dynamics(m),
        Some(("simulate", m)) => commands::dynamics::run_simulate(m),
        Some(("render", m)) => commands::render::run_render(m),
        Some(("plot", m)) => commands::render::run_plot(m),
        Some(("view", m)) => commands::view::run_view(m),
        Some(("inverse-dynamics", m)) => commands::dynamics::run_inverse_dynamics(m),
        _ => Ok(ExitCode::from(2)),
    }
}

fn main() -> ExitCode {
    let matches = cli().get_matches();
    match run(&matches) {
        Ok(code) => code,
        Err(e) => {
            if is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
