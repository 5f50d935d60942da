//! Prints one POMCP episode step by step: `cargo run --release --example pomcp_trace -- MODEL [SIMS] [C]`.
use hri_pomdp::{ParticleUpdater, Pomcp, PomcpAgent, PomcpParams, Pomdp, Simulation, episode_rng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let model = Pomdp::from_path(args.get(1).ok_or("usage: pomcp_trace MODEL [SIMS] [C]")?)?;
    let sims = args.get(2).map_or(Ok(10_000), |s| s.parse())?;
    let c = args.get(3).map_or(Ok(20.0), |s| s.parse())?;
    let params = PomcpParams { simulations: sims, exploration: c, ..PomcpParams::default() };
    let planner = Pomcp::new(&model, params, hri_pomdp::BlindRollout::new(&model)?)?;
    let mut agent = PomcpAgent::new(planner, ParticleUpdater::default())?;
    let sim = Simulation { max_steps: 60, record_history: true };
    let r = sim.run(&model, &mut agent, &mut episode_rng(1, 0))?;
    for (step, d) in r.history.iter().zip(&agent.decisions) {
        let best: Vec<String> = d.root.iter().map(|(n, v)| format!("{n}:{v:.2}")).collect();
        println!(
            "s={} a={} o={} r={} | {}",
            model.states().name(step.state),
            model.actions().name(step.action),
            step.obs,
            step.reward,
            best.join(" ")
        );
    }
    println!("return {:.3} in {} steps", r.discounted_return, r.steps);
    Ok(())
}
