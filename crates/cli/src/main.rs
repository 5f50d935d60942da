//! The `hri` command line. Thin: it parses arguments, calls library code and prints.

mod bench;
mod data;
mod experiment;
mod feedback_cmd;
mod plot;
mod pomdp_cmd;
mod ros2_cmd;
mod run_cmd;
mod search_cmd;
mod sys;
mod teach;
mod vision_cmd;

use clap::{Parser, Subcommand};

/// The HRI framework: plan with POMDPs, learn from humans, run the robot.
#[derive(Parser, Debug)]
#[command(name = "hri", version, about, long_about = None, propagate_version = true)]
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
    Node(run_cmd::NodeArgs),
    /// A team of robot processes and a world process over DDS, with injected belief loss and process faults.
    Team(run_cmd::TeamArgs),
    /// Replays a recorded run node by node and checks that every node publishes exactly what it did.
    Replay(run_cmd::ReplayArgs),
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
    let result = match cli.command {
        Command::Run(args) => run_cmd::run(&args),
        Command::Graph(args) => run_cmd::graph(&args),
        Command::Replay(args) => run_cmd::replay(&args),
        Command::Node(args) => run_cmd::node(&args),
        Command::Team(args) => run_cmd::team(&args),
        Command::Pomdp { command } => pomdp_cmd::run(command),
        Command::Ros2 { command } => ros2_cmd::run(command),
        Command::Search { command } => search_cmd::run(command),
        Command::Feedback { command } => feedback_cmd::run(command),
        Command::Vision { command } => vision_cmd::run(command),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
