//! The `hri` command line. Thin: it parses arguments, calls library code and prints.

mod bench;
mod data;
mod experiment;
mod feedback_cmd;
mod learner;
mod plot;
mod pomdp_cmd;
mod process_cmd;
mod ros2_cmd;
mod run_cmd;
mod search_cmd;
mod showing;
mod sim_cmd;
mod sys;
mod teach;
mod vision_cmd;
mod web;

use clap::{Parser, Subcommand};

/// The HRI framework: a robot that learns what objects look like, plans where to look with a hierarchy of
/// POMDPs and asks people short questions only when the answer is worth it.
///
/// `hri run` is the main job: the robot searches the built-in office for an object (exit status 0 found,
/// 3 not found, 4 a wrong place declared; 1 an error, 2 a bad command line). The other commands reach
/// each engine on its own: POMDP models and solvers (`pomdp`), the search hierarchy's experiments
/// (`search`), learning from human feedback (`feedback`), bootstrap vision (`vision`), ROS 2 (`ros2`, and
/// `run --bus ros2`). Commands with `--json` print exactly one JSON object on stdout; everything else goes
/// to stderr.
#[derive(Parser, Debug)]
#[command(name = "hri", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The main job: the robot looks for an object in the simulated office (search planning, navigation,
    /// localisation, asking a person), on a virtual clock.
    Run(run_cmd::RunArgs),
    /// The robot's node graph (nodes, topics, who publishes and subscribes what) as text, DOT or SVG.
    Graph(run_cmd::GraphArgs),
    /// One of the robot's nodes (or a team robot's nodes, or the shared world) in its own process, its topics
    /// on ROS 2 over DDS.
    Node(process_cmd::NodeArgs),
    /// The simulated robot alone as a ROS 2 robot running Nav2 (standard topics, `navigate_to_pose`), for a
    /// brain elsewhere to drive.
    Sim(sim_cmd::SimArgs),
    /// The brain alone (vs_planner, vs_vision, the person) on a robot running Nav2, reached over standard
    /// ROS 2 interfaces (/map, /tf, /odom, the camera, navigate_to_pose).
    Robot(sim_cmd::RobotArgs),
    /// A team of robot processes and a world process over DDS, with injected belief loss and process faults.
    Team(process_cmd::TeamArgs),
    /// Replays a recorded run node by node and checks that every node publishes exactly what it did.
    Replay(run_cmd::ReplayArgs),
    /// Opens a finished run's recording in the web view, with a time slider (no robot runs).
    View(run_cmd::ViewArgs),
    /// ROS 2 over DDS: benchmarks.
    Ros2 {
        #[command(subcommand)]
        command: ros2_cmd::Ros2Command,
    },
    /// POMDP models: inspect, solve, simulate, benchmark.
    Pomdp {
        #[command(subcommand)]
        command: pomdp_cmd::PomdpCommand,
    },
    /// Reinforcement learning with human feedback: environments and baselines.
    Feedback {
        #[command(subcommand)]
        command: feedback_cmd::FeedbackCommand,
    },
    /// Visual search with the HL/IL/LL hierarchy: experiments.
    Search {
        #[command(subcommand)]
        command: search_cmd::SearchCommand,
    },
    /// Bootstrap visual learning: colour models, illumination, evaluations.
    Vision {
        #[command(subcommand)]
        command: vision_cmd::VisionCommand,
    },
}

/// mimalloc rather than the system allocator: the vision and search commands allocate and free frame-sized
/// buffers over and over, and glibc hands such blocks back to the kernel, so each new one page-faults
/// (measured: LK on a 640x480 pair 3.66 ms with glibc, 2.75 ms with its trim threshold raised).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let cli = Cli::parse();
    let ok = |r: anyhow::Result<()>| r.map(|()| 0);
    let result = match cli.command {
        // A run's verdict is its exit status (`run_cmd::Verdict`): 0 found, 3 not found, 4 a wrong place.
        Command::Run(args) => run_cmd::run(&args).map(run_cmd::Verdict::exit_code),
        Command::Team(args) => process_cmd::team(&args).map(run_cmd::Verdict::exit_code),
        Command::Graph(args) => ok(run_cmd::graph(&args)),
        Command::Replay(args) => ok(run_cmd::replay(&args)),
        Command::View(args) => ok(run_cmd::view(&args)),
        Command::Node(args) => ok(process_cmd::node(&args)),
        Command::Sim(args) => ok(sim_cmd::sim(&args)),
        Command::Robot(args) => sim_cmd::robot(&args).map(run_cmd::Verdict::exit_code),
        Command::Pomdp { command } => ok(pomdp_cmd::run(command)),
        Command::Ros2 { command } => ok(ros2_cmd::run(command)),
        Command::Search { command } => ok(search_cmd::run(command)),
        Command::Feedback { command } => ok(feedback_cmd::run(command)),
        Command::Vision { command } => ok(vision_cmd::run(command)),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    }
}
