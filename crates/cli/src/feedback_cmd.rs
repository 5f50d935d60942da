//! `hri feedback ...`: environments and (as issue 4 grows) the ARL experiments.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use crate::experiment::{OutputArgs, finish, progress_bar};
use crate::run_cmd::AskByArg;
use clap::{Args, Subcommand, ValueEnum};
use hri_feedback::experiments::keepaway::KeepawayExperiment;
use hri_feedback::experiments::tetris::TetrisExperiment;
use hri_feedback::experiments::{ExperimentOutput, Row};
use hri_feedback::{
    Dellacherie, Keepaway, Merge, RandomPlayer, TeacherParams, Tetris, TetrisPlayer, hand_coded, play,
    play_keepaway,
};
use hri_pomdp::MeanCi;
use hri_runtime::asking::AskBy;
use hri_runtime::experiments::{SERIES as SEARCH_SERIES, SearchExperiment};
use rayon::prelude::*;

/// Reinforcement learning with human feedback: environments and baselines.
#[derive(Subcommand, Debug)]
pub enum FeedbackCommand {
    /// Measure an environment's baselines and speed: prints a table.
    Bench(BenchArgs),
    /// Reproduce a learning result: writes results.csv, plot.png and config.json.
    Experiment(ExperimentArgs),
    /// Teach a learner yourself, in the terminal, with y/n after each of its moves.
    #[command(subcommand)]
    Teach(TeachCommand),
}

/// What to teach.
#[derive(Subcommand, Debug)]
pub enum TeachCommand {
    /// The Tetris player: each placement is drawn; answer y, n, Enter (nothing) or q.
    Tetris(crate::teach::TeachArgs),
}

/// Which experiment.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ExperimentName {
    /// Keepaway 3v2: R only, H only, ARL and ARL with gamma credit assignment, beside the fixed keepers.
    Keepaway,
    /// The same with a teacher that is intentionally wrong for the middle third of training.
    WrongTeacher,
    /// The same with a teacher who leaves after the first third: ARL + gamma with and without invoking its
    /// kept best policies when no feedback is present.
    TeacherLeaves,
    /// Tetris 10x10: lines per game for R only, H only, ARL and the baselines, beside random and Dellacherie.
    Tetris,
    /// The robot's search over a sequence of missions in the office where the box has habits: virtual
    /// seconds to declare for the planner alone and its search learner by R only, H only, ARL, ARL + gamma
    /// credit and TAMER+RL.
    Search,
    /// The same with a person who says the opposite in the middle third of the missions.
    SearchWrongPerson,
}

/// Arguments of `hri feedback experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// The experiment.
    pub name: ExperimentName,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Independent learners per method (default 30 for Keepaway, 200 for Tetris, 10 sequences for the
    /// search; 3 with --quick).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Training episodes (games, missions) per learner (Keepaway 3000, Tetris 400, search 30; fewer with
    /// --quick).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// The search's world file (its target's habits are what the person knows).
    #[arg(long, value_name = "FILE", default_value = "worlds/office-habits.yaml")]
    pub world: PathBuf,
    /// The search: the planner's own room questions per mission (0 by default, so that the series differ
    /// only in how the rooms are chosen).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub max_questions: usize,
    /// The search: the planner also asks "which room is it in?" (as `hri run --which-room`).
    #[arg(long)]
    pub which_room: bool,
    /// The search: how the planner values its questions (as `hri run --ask-by`).
    #[arg(long, value_enum, default_value_t = AskByArg::Information)]
    pub ask_by: AskByArg,
    /// The simulated teacher's feedback rate L: the probability of judging a decision (Keepaway 0.3, Tetris
    /// 0.1 per placement).
    #[arg(long, value_name = "L")]
    pub feedback_rate: Option<f64>,
    /// An ablation: hold the ARL merge's weights at `w_h` = W_H (and `w_r` = 1 − W_H, W_H in [0.05, 0.95])
    /// instead of revising them; TAMER+RL keeps its own annealed bias.
    #[arg(long, value_name = "W_H")]
    pub fixed_weights: Option<f64>,
}

impl ExperimentArgs {
    /// The teacher's rate and the merge weights the options ask for, alike in Keepaway and Tetris; the
    /// search's own options refused there.
    fn apply_to(&self, teacher: &mut TeacherParams, merge: &mut Merge) -> Result<()> {
        if self.which_room || self.ask_by != AskByArg::Information || self.max_questions > 0 {
            bail!(
                "--max-questions, --which-room and --ask-by are the search's: use them with `hri feedback experiment search`"
            );
        }
        if let Some(l) = self.feedback_rate {
            teacher.rate = l;
        }
        if let Some(w) = self.fixed_weights {
            *merge = Merge::fixed(w);
        }
        Ok(())
    }
}

/// Which environment.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EnvName {
    /// Tetris (placement level).
    Tetris,
    /// 3 vs 2 Keepaway.
    Keepaway,
}

/// Arguments of `hri feedback bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The environment.
    pub env: EnvName,
    /// Board as WIDTHxHEIGHT.
    #[arg(long, default_value = "10x20")]
    pub board: String,
    /// Games (episodes) per player (run in parallel; game i uses seed SEED + i for every player).
    #[arg(long, default_value_t = 20)]
    pub games: usize,
    /// Cut each game after this many placements (reported as truncated); none by default.
    #[arg(long)]
    pub max_placements: Option<u64>,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(command: FeedbackCommand) -> Result<()> {
    match command {
        FeedbackCommand::Bench(args) => match args.env {
            EnvName::Tetris => bench_tetris(&args),
            EnvName::Keepaway => bench_keepaway(&args),
        },
        FeedbackCommand::Experiment(args) => experiment(&args),
        FeedbackCommand::Teach(TeachCommand::Tetris(args)) => crate::teach::teach_tetris(&args),
    }
}

fn experiment(args: &ExperimentArgs) -> Result<()> {
    match args.name {
        ExperimentName::Tetris => return experiment_tetris(args),
        ExperimentName::Search | ExperimentName::SearchWrongPerson => return experiment_search(args),
        _ => {}
    }
    let mut config =
        if args.output.quick { KeepawayExperiment::quick() } else { KeepawayExperiment::default() };
    config.seed = args.output.seed;
    if let Some(n) = args.seeds {
        config.seeds = n;
    }
    if let Some(n) = args.episodes {
        config.episodes = n;
        config.block = config.block.min(n);
    }
    args.apply_to(&mut config.arl.teacher, &mut config.arl.merge)?;
    let name = match args.name {
        ExperimentName::Keepaway
        | ExperimentName::Tetris
        | ExperimentName::Search
        | ExperimentName::SearchWrongPerson => "keepaway",
        ExperimentName::WrongTeacher => {
            config.arl.teacher.wrong_from = Some(config.episodes / 3);
            config.arl.teacher.wrong_until = Some(2 * config.episodes / 3);
            "wrong-teacher"
        }
        ExperimentName::TeacherLeaves => {
            config.arl.teacher.leaves_after = Some(config.episodes / 3);
            "teacher-leaves"
        }
    };
    config.check()?;
    println!(
        "training the oracle ({} episodes), then {} keepers per method (R only, H only, ARL, ARL + gamma credit, TAMER+RL, Policy Shaping) for {} episodes each...",
        config.oracle_episodes, config.seeds, config.episodes
    );
    let bar = progress_bar(6 * config.seeds, "learners");
    let out = config.run(&|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    print_curves(&out, "episodes", &["random", "hold", "hand_coded"], "s");
    let title = match (
        config.arl.teacher.wrong_from,
        config.arl.teacher.wrong_until,
        config.arl.teacher.leaves_after,
    ) {
        (Some(a), Some(b), _) => {
            format!("Keepaway 3v2: the teacher is wrong on purpose in episodes {a}..{b}")
        }
        (_, _, Some(l)) => format!("Keepaway 3v2: the teacher leaves at episode {l}"),
        _ => "Keepaway 3v2: reward, human feedback and their merge".to_string(),
    };
    let series = [
        ("r_only", "R only (Sarsa)"),
        ("h_only", "H only (TAMER-style)"),
        ("arl", "ARL"),
        ("arl_gamma", "ARL + gamma credit"),
        ("tamer_rl", "TAMER+RL"),
        ("policy_shaping", "Policy Shaping"),
        ("arl_gamma_no_archive", "ARL + gamma, no kept policies"),
        ("hand_coded", "hand-coded"),
        ("random", "random"),
    ];
    let panel = format!("mean over {} learners, 95% intervals", config.seeds);
    finish(&out, &args.output.dir("feedback", name), |out, path| {
        plot_curves(out, path, &title, "training episode", &panel, "episode seconds", &series)
    })
}

fn experiment_tetris(args: &ExperimentArgs) -> Result<()> {
    let mut config = if args.output.quick { TetrisExperiment::quick() } else { TetrisExperiment::default() };
    config.seed = args.output.seed;
    if let Some(n) = args.seeds {
        config.seeds = n;
    }
    if let Some(n) = args.episodes {
        config.games = n;
        config.block = config.block.min(n);
    }
    args.apply_to(&mut config.arl.teacher, &mut config.arl.merge)?;
    config.check()?;
    println!(
        "Tetris {}x{}: {} players per method (R only, H only, ARL, ARL + gamma credit, TAMER+RL, Policy Shaping) for {} games each, games cut at {} placements...",
        config.arl.width, config.arl.height, config.seeds, config.games, config.arl.max_placements
    );
    let bar = progress_bar(6 * config.seeds, "learners");
    let out = config.run(&|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    print_curves(&out, "games", &["random", "dellacherie"], "lines");
    let series = [
        ("r_only", "R only (policy gradient)"),
        ("h_only", "H only (TAMER)"),
        ("arl", "ARL"),
        ("arl_gamma", "ARL + gamma credit"),
        ("tamer_rl", "TAMER+RL"),
        ("policy_shaping", "Policy Shaping"),
        ("dellacherie", "Dellacherie"),
        ("random", "random"),
    ];
    let title =
        format!("Tetris {}x{}: reward, human feedback and their merge", config.arl.width, config.arl.height);
    let panel = format!("mean over {} learners, 95% intervals", config.seeds);
    finish(&out, &args.output.dir("feedback", "tetris"), |out, path| {
        plot_curves(out, path, &title, "training game", &panel, "lines per game", &series)
    })
}

fn experiment_search(args: &ExperimentArgs) -> Result<()> {
    let mut config = if args.output.quick { SearchExperiment::quick() } else { SearchExperiment::default() };
    config.seed = args.output.seed;
    config.world = args.world.display().to_string();
    config.max_questions = args.max_questions;
    config.which_room = args.which_room;
    config.ask_by = args.ask_by.by();
    config.wrong_person = matches!(args.name, ExperimentName::SearchWrongPerson);
    if let Some(n) = args.seeds {
        config.sequences = n;
    }
    if let Some(n) = args.episodes {
        config.missions = n;
        config.block = config.block.min(n);
    }
    if args.feedback_rate.is_some() {
        bail!(
            "--feedback-rate is for Keepaway and Tetris: in the search the simulated person judges {:.0}% of the moves the robot says aloud",
            100.0 * hri_runtime::nodes::JUDGES_MOVES
        );
    }
    if let Some(w) = args.fixed_weights {
        config.learner.merge = Merge::fixed(w);
    }
    config.check().context("--seeds, --episodes, --fixed-weights")?;
    // Each mission places the objects by its own seed; a bad file is named before the work starts.
    let world = |seed: u64| Ok(hri_sim::World::read(&args.world, seed)?);
    world(config.seed).with_context(|| {
        format!(
            "loading the world {} (--world; run from the repository, or give the file)",
            args.world.display()
        )
    })?;
    let wrong = if config.wrong_person {
        format!(", the person wrong in missions {}..{}", config.missions / 3 + 1, 2 * config.missions / 3)
    } else {
        String::new()
    };
    let asking = match (config.which_room, config.ask_by) {
        (false, AskBy::Information) => String::new(),
        (which, by) => {
            format!(" ({}valued by {})", if which { "\"which room?\" among them, " } else { "" }, by.name())
        }
    };
    println!(
        "{} sequence{} of {} missions in {} per series (planner, R only, H only, ARL, ARL + gamma credit, TAMER+RL), {} room questions a mission{asking}{wrong}...",
        config.sequences,
        if config.sequences == 1 { "" } else { "s" },
        config.missions,
        config.world,
        config.max_questions
    );
    let bar = progress_bar(SEARCH_SERIES.len() * config.sequences, "sequences");
    let out = config.run(&world, &|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    print_search(&out);
    let series = [
        ("planner", "planner (no learning)"),
        ("r_only", "R only"),
        ("h_only", "H only (TAMER)"),
        ("arl", "ARL"),
        ("arl_gamma", "ARL + gamma credit"),
        ("tamer_rl", "TAMER+RL"),
    ];
    let title = if config.wrong_person {
        format!(
            "The robot's search: the person is wrong in missions {}..{}",
            config.missions / 3 + 1,
            2 * config.missions / 3
        )
    } else {
        "The robot's search: reward, a person's judgements and their merge".to_string()
    };
    let panel = format!(
        "mean over {} sequence{}, blocks of {} missions, 95% intervals",
        config.sequences,
        if config.sequences == 1 { "" } else { "s" },
        config.block
    );
    finish(&out, &args.output.dir("feedback", &out.name), |out, path| {
        plot_curves(out, path, &title, "mission", &panel, "virtual seconds to declare", &series)
    })
}

/// The search's curves as a table: a row per block, a column per series and `w_h`.
fn print_search(out: &ExperimentOutput) {
    let names: Vec<&str> = SEARCH_SERIES.iter().map(|(n, _)| *n).chain(["w_h"]).collect();
    print_table(out, "missions", &names, 1);
}

/// A row per x of the `names` series, each mean with its interval to `decimals` places.
fn print_table(out: &ExperimentOutput, x_name: &str, names: &[&str], decimals: usize) {
    print!("{x_name:>9}");
    for n in names {
        print!(" {n:>20}");
    }
    println!();
    let columns: Vec<Vec<&Row>> = names.iter().map(|n| out.series(n)).collect();
    for i in 0..columns.first().map_or(0, Vec::len) {
        print!("{:>9}", columns[0][i].x);
        for c in &columns {
            let (m, lo, hi, d) = (c[i].mean, c[i].ci_low, c[i].ci_high, decimals);
            print!(" {:>20}", format!("{m:.d$} [{lo:.d$}, {hi:.d$}]"));
        }
        println!();
    }
}

/// Prints the learning curves of every method and `w_h` as a table, then the flat baselines.
fn print_curves(out: &ExperimentOutput, x_name: &str, baselines: &[&str], unit: &str) {
    let names = ["r_only", "h_only", "arl", "arl_gamma", "tamer_rl", "policy_shaping", "w_h"];
    print_table(out, x_name, &names, 2);
    for name in baselines {
        if let Some(r) = out.series(name).first() {
            println!(
                "{name:>12}: {:.2} {unit} [{:.2}, {:.2}] over {} episodes",
                r.mean, r.ci_low, r.ci_high, r.n
            );
        }
    }
}

/// Two panels: the methods' curves, and `arl_gamma`'s merge weights.
fn plot_curves(
    out: &ExperimentOutput,
    path: &Path,
    title: &str,
    x_label: &str,
    panel: &str,
    y_label: &str,
    names: &[(&str, &str)],
) -> Result<()> {
    let pick = |names: &[(&str, &str)]| -> Vec<(String, Vec<&Row>)> {
        // A series the run did not produce (the no-archive runs come only with a teacher who leaves) gets
        // no legend entry.
        names
            .iter()
            .map(|(s, l)| (l.to_string(), out.series(s)))
            .filter(|(_, rows)| !rows.is_empty())
            .collect()
    };
    let series = pick(names);
    let weights = pick(&[("w_h", "w_h"), ("w_r", "w_r")]);
    crate::plot::write_plot(
        path,
        title,
        x_label,
        &[
            crate::plot::Panel { title: panel.into(), y_label: y_label.into(), series, log_y: false },
            crate::plot::Panel {
                title: "merge weights of ARL + gamma credit".into(),
                y_label: "weight".into(),
                series: weights,
                log_y: false,
            },
        ],
    )
}

fn bench_keepaway(args: &BenchArgs) -> Result<()> {
    if args.games == 0 {
        bail!("--games must be at least 1");
    }
    println!("Keepaway 3v2, 20 m square, {} episodes per policy (seeds {}..)", args.games, args.seed);
    println!("{:<12} {:>30} {:>16} {:>8}", "policy", "episode seconds [95% CI]", "cycles/s", "time s");
    for name in ["random", "hold", "hand-coded"] {
        let t0 = Instant::now();
        let results: Vec<(f64, u64)> = (0..args.games)
            .into_par_iter()
            .map(|i| {
                let seed = args.seed + i as u64;
                let mut env = Keepaway::new();
                let mut rng = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
                let secs = play_keepaway(&mut env, seed, |obs| match name {
                    "random" => {
                        rng ^= rng << 13;
                        rng ^= rng >> 7;
                        rng ^= rng << 17;
                        (rng % 3) as usize
                    }
                    "hold" => 0,
                    _ => hand_coded(obs),
                })?;
                Ok((secs, env.cycles()))
            })
            .collect::<Result<_, hri_feedback::Error>>()?;
        let secs = t0.elapsed().as_secs_f64();
        let durations: Vec<f64> = results.iter().map(|r| r.0).collect();
        let cycles: u64 = results.iter().map(|r| r.1).sum();
        let m = MeanCi::of(&durations);
        println!(
            "{:<12} {:>30} {:>16.0} {:>8.1}",
            name,
            format!("{:.2} [{:.2}, {:.2}]", m.mean, m.ci_low, m.ci_high),
            cycles as f64 / secs / rayon::current_num_threads() as f64,
            secs
        );
    }
    println!("(cycles/s is per thread; {} threads)", rayon::current_num_threads());
    Ok(())
}

fn bench_tetris(args: &BenchArgs) -> Result<()> {
    let (w, h) = args
        .board
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<usize>().ok()?, h.parse::<usize>().ok()?)))
        .with_context(|| format!("--board `{}`: write WIDTHxHEIGHT, e.g. 10x20", args.board))?;
    Tetris::new(w, h)?;
    if args.games == 0 {
        bail!("--games must be at least 1");
    }
    println!(
        "Tetris {w}x{h}, {} games per player (seeds {}..), placement limit {:?}",
        args.games, args.seed, args.max_placements
    );
    println!(
        "{:<12} {:>30} {:>16} {:>10} {:>16} {:>8}",
        "player", "lines per game [95% CI]", "placements", "truncated", "placements/s", "time s"
    );
    for name in ["random", "dellacherie"] {
        let t0 = Instant::now();
        let results: Vec<_> = (0..args.games)
            .into_par_iter()
            .map(|i| {
                let seed = args.seed + i as u64;
                let mut game = Tetris::new(w, h)?;
                game.max_placements = args.max_placements;
                let mut player: Box<dyn TetrisPlayer> =
                    if name == "random" { Box::new(RandomPlayer::new(seed)) } else { Box::new(Dellacherie) };
                play(&mut game, player.as_mut(), seed)
            })
            .collect::<Result<_, _>>()?;
        let secs = t0.elapsed().as_secs_f64();
        let lines: Vec<f64> = results.iter().map(|r| r.lines as f64).collect();
        let placements: u64 = results.iter().map(|r| r.placements).sum();
        let truncated = results.iter().filter(|r| r.truncated).count();
        let m = MeanCi::of(&lines);
        let threads = rayon::current_num_threads() as f64;
        println!(
            "{:<12} {:>30} {:>16.0} {:>10} {:>16.0} {:>8.1}",
            name,
            format!("{:.1} [{:.1}, {:.1}]", m.mean, m.ci_low, m.ci_high),
            placements as f64 / args.games as f64,
            truncated,
            placements as f64 / secs / threads,
            secs
        );
    }
    println!("(placements/s is per thread; {} threads)", rayon::current_num_threads());
    Ok(())
}
