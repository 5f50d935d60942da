//! `hri run`: the main job — the robot looks for an object in the simulated office.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use hri_sim::{MissionParams, World, run_mission};

/// Arguments of `hri run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The maps folder (the built-in office is `office/` in it).
    #[arg(long, default_value = "maps")]
    pub maps: PathBuf,
    /// Seed of the world (where the target is) and of every noise in the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Give up after this many virtual seconds.
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
    /// Analyse scenes from rendered camera images with learned colour models instead of the HL sensor model.
    #[arg(long)]
    pub vision: bool,
    /// Output folder for summary.json and events.jsonl (default results/run).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &RunArgs) -> Result<()> {
    let world = World::office(&args.maps, args.seed).with_context(|| {
        format!(
            "loading the office from {} (run from the repository root, or pass --maps)",
            args.maps.display()
        )
    })?;
    let params =
        MissionParams { max_seconds: args.max_seconds, vision: args.vision, ..MissionParams::default() };
    println!(
        "office world (seed {}): the target is in {}; door 4 closes at 90 s; a person who is right 85% of the time",
        args.seed, world.target_room
    );
    let t0 = std::time::Instant::now();
    let report = run_mission(&world, &params, args.seed, &mut |e| println!("[{:>6.1} s] {}", e.t, e.what))?;
    println!(
        "\n{}: {:.0} virtual s ({:.1} s of computing), {:.1} m driven, {} scene analyses, {} questions, {} navigation goals ({} arrived), largest localisation error {:.2} m",
        if report.found { "FOUND" } else { "NOT FOUND" },
        report.seconds,
        t0.elapsed().as_secs_f64(),
        report.distance_m,
        report.analyses,
        report.questions.len(),
        report.goals.len(),
        report.goals.iter().filter(|g| **g == hri_nav::MoveResult::Arrived).count(),
        report.max_localisation_error_m
    );
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/run"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let events: String =
        report.events.iter().filter_map(|e| serde_json::to_string(e).ok()).map(|l| l + "\n").collect();
    std::fs::write(dir.join("events.jsonl"), events)
        .with_context(|| format!("writing {}/events.jsonl", dir.display()))?;
    let summary = serde_json::json!({ "seed": args.seed, "target_room": world.target_room, "params": params, "report": {
        "found": report.found, "declared": report.declared, "target_scene_cell": report.target_scene_cell,
        "seconds": report.seconds, "distance_m": report.distance_m, "analyses": report.analyses,
        "questions": report.questions, "goals": report.goals, "max_localisation_error_m": report.max_localisation_error_m }});
    std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}/summary.json", dir.display()))?;
    println!("events: {0}/events.jsonl, summary: {0}/summary.json", dir.display());
    Ok(())
}
