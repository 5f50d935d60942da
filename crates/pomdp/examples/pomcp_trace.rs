//! Prints one POMCP episode step by step:
//! `cargo run --release --example pomcp_trace -- MODEL [SIMS] [C] [blind|rocks] [EPISODE]`
//! (`rocks`: the rock-aware rollout, for the RockSample_7_8 file).
use hri_pomdp::{ParticleUpdater, Pomcp, PomcpAgent, PomcpParams, Pomdp, Simulation, episode_rng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let model = Pomdp::from_path(args.get(1).ok_or("usage: pomcp_trace MODEL [SIMS] [C]")?)?;
    let sims = args.get(2).map_or(Ok(10_000), |s| s.parse())?;
    let c = args.get(3).map_or(Ok(20.0), |s| s.parse())?;
    let max_backup_visits = std::env::var("POMCP_K").ok().and_then(|k| k.parse().ok()).unwrap_or(1);
    let params =
        PomcpParams { simulations: sims, exploration: c, max_backup_visits, ..PomcpParams::default() };
    let episode = args.get(5).map_or(Ok(0), |s| s.parse())?;
    match args.get(4).map(String::as_str) {
        Some("rocks") => {
            let rollout = hri_pomdp::problems::RockRollout::for_pomdp(
                &hri_pomdp::problems::RockSample::rs_7_8(),
                &model,
            )?;
            // Its returns are noisy: mean backups, as `hri pomdp bench` runs it.
            let params = PomcpParams { backup: hri_pomdp::Backup::Mean, ..params };
            trace(&model, Pomcp::new(&model, params, rollout)?, episode)
        }
        _ => trace(&model, Pomcp::new(&model, params, hri_pomdp::BlindRollout::new(&model)?)?, episode),
    }
}

fn trace<P: hri_pomdp::Rollout<Pomdp>>(
    model: &Pomdp,
    planner: Pomcp<Pomdp, P>,
    episode: u64,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut agent = PomcpAgent::new(planner, ParticleUpdater::default())?;
    let sim = Simulation { max_steps: 60, record_history: true };
    let r = sim.run(model, &mut agent, &mut episode_rng(1, episode))?;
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
