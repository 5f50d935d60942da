//! `hri pomdp ...`: info, solve, simulate, bench.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use hri_pomdp::{
    AlphaVectorPolicy, BlindSolver, FibSolver, MdpRollout, ParticleUpdater, PolicyAgent, Pomcp, PomcpAgent,
    PomcpParams, Pomdp, QmdpSolver, RandomRollout, Sarsop, SarsopParams, Simulation, Solver,
};
use serde_json::json;

use crate::sys::peak_rss_mb;

#[derive(Subcommand, Debug)]
pub enum PomdpCommand {
    /// Print a model's sizes, discount, memory and conformance findings.
    Info {
        /// A `.pomdp` file.
        model: PathBuf,
        /// Print one JSON object on stdout and nothing else (sizes, discount, memory, findings).
        #[arg(long)]
        json: bool,
        /// Refuse rows that sum to 1 only within pomdp-solve's and SARSOP's 1e-5 (default: renormalise them,
        /// with a warning naming each): for authors checking their own files.
        #[arg(long)]
        strict: bool,
    },
    /// Solve a model offline and write the policy.
    Solve(SolveArgs),
    /// Simulate a policy file or an online planner and report the discounted return with a 95% interval.
    Simulate(SimulateArgs),
    /// Run the solver on every model of a folder and compare with SARSOP's reference values.
    Bench(crate::bench::BenchArgs),
    /// Print a built-in problem's map in DESPOT's map format (`rock_sample -m FILE`, `lasertag -m FILE`),
    /// so that DESPOT runs exactly our instance: `rocksample:N,K`, `tag`, `laser-tag`.
    DespotMap {
        /// The built-in problem.
        problem: String,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum SolverKind {
    /// Point-based, both bounds (SARSOP class).
    Sarsop,
    /// QMDP upper bound.
    Qmdp,
    /// Fast informed bound (upper bound).
    Fib,
    /// Blind policies (lower bound).
    Blind,
}

#[derive(Args, Debug, Clone)]
pub struct SolveArgs {
    /// A `.pomdp` file.
    pub model: PathBuf,
    /// Which solver.
    #[arg(long, value_enum, default_value = "sarsop")]
    pub solver: SolverKind,
    /// Stop after this many seconds, counted from the start of the command: loading the model is part of
    /// it (default: no limit).
    #[arg(long)]
    pub timeout: Option<f64>,
    /// Stop when the gap between the bounds at the initial belief is at most this (the solver then refines
    /// a little further, to half of it, for at most as long again).
    #[arg(long, default_value_t = 1e-3)]
    pub precision: f64,
    /// Where to write the policy (`.policy` XML, or JSON when it ends in `.json`).
    /// Default: the model's file name with `.policy`.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Seconds between progress lines.
    #[arg(long, default_value_t = 1.0)]
    pub progress_every: f64,
    /// Print one JSON object on stdout and nothing else (progress and the summary line go to stderr).
    #[arg(long)]
    pub json: bool,
    /// Refuse rows that sum to 1 only within pomdp-solve's and SARSOP's 1e-5 (see `hri pomdp info --strict`).
    #[arg(long)]
    pub strict: bool,
    /// No progress lines.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum PlannerKind {
    /// Online Monte-Carlo tree search.
    Pomcp,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum RolloutKind {
    /// The underlying MDP's optimal policy.
    Mdp,
    /// Uniformly random actions.
    Random,
    /// Per state, the best action to repeat forever (pessimistic, safe).
    Blind,
    /// The MDP policy acting on a shadow particle drawn from the belief (acts on what it could believe).
    Shadow,
    /// QMDP over a few particles that follow the simulated history (acts on what the history supports).
    Qmdp,
    /// RockSample only: checks the rock it aims at until it is likely good or bad, then samples the good
    /// ones on the way (acts on per-rock probabilities revised by the checks it sees).
    Rocks,
    /// Tag and LaserTag only: the shortest path to the simulated opponent, and a tag on its cell.
    Chase,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum BackupKind {
    /// POMCP's: the mean of the returns sampled through an action.
    Mean,
    /// The reward plus the discounted value of the next node's most visited action.
    Max,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum BeliefKind {
    /// POMCP's rejection particle filter through the generative model (`--particles` of them).
    Particles,
    /// The exact Bayes filter of the explicit model, from which `--particles` are drawn after each step.
    Exact,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// A `.pomdp` file, or a built-in generative problem: `rocksample:7,8`, `rocksample:11,11`,
    /// `rocksample:15,15` (DESPOT's rules), `tag`, `laser-tag` (online planners only).
    pub model: PathBuf,
    /// A policy file (SARSOP `.policy` XML or our JSON).
    #[arg(long, conflicts_with = "planner", required_unless_present = "planner")]
    pub policy: Option<PathBuf>,
    /// An online planner instead of a policy file.
    #[arg(long, value_enum)]
    pub planner: Option<PlannerKind>,
    /// Number of episodes.
    #[arg(long, default_value_t = 1000)]
    pub episodes: usize,
    /// Seed of the first episode's RNG stream (episode i uses stream i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps per episode (default: long enough that the rest is worth < 1e-3).
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// POMCP: simulations per step (default 1000, or no limit when `--time-per-step` is given).
    #[arg(long)]
    pub sims: Option<usize>,
    /// POMCP: seconds per step (the search stops at `--sims` or this, whichever comes first).
    #[arg(long)]
    pub time_per_step: Option<f64>,
    /// POMCP: UCB exploration constant (default: the model's reward range, R_max - R_min, as POMCP
    /// recommends; RockSample does better near 20, the value of pomdp_py's example).
    #[arg(long)]
    pub exploration: Option<f64>,
    /// POMCP: rollout policy (default: `blind` for a model file, `rocks` for RockSample, `chase` for Tag
    /// and LaserTag).
    #[arg(long, value_enum)]
    pub rollout: Option<RolloutKind>,
    /// POMCP: particles in the belief.
    #[arg(long, default_value_t = 1000)]
    pub particles: usize,
    /// POMCP: how the belief is kept between steps.
    #[arg(long, value_enum, default_value = "particles")]
    pub belief: BeliefKind,
    /// POMCP with `--rollout qmdp`: particles that follow each simulation.
    #[arg(long, default_value_t = 8)]
    pub rollout_particles: usize,
    /// POMCP: how values flow up the tree (default: `mean` with `--rollout rocks`, whose returns are noisy
    /// enough to bias max backups upwards; `max` otherwise).
    #[arg(long, value_enum)]
    pub backup: Option<BackupKind>,
    /// POMCP with `--backup max`: visits the next node's most visited action needs before its value is
    /// backed up (noisy rollouts need more).
    #[arg(long, default_value_t = 1)]
    pub max_backup_visits: u32,
    /// POMCP: start every decision from a fresh tree instead of the subtree the real step reached.
    #[arg(long)]
    pub no_tree_reuse: bool,
    /// POMCP: deepest simulation step.
    #[arg(long, default_value_t = 100)]
    pub max_depth: usize,
    /// Run episodes one after another instead of in parallel (the same result, except with
    /// `--time-per-step`, where the number of simulations depends on the clock).
    #[arg(long)]
    pub serial: bool,
    /// Print one JSON object on stdout and nothing else (the progress bar and the summary line go to stderr).
    #[arg(long)]
    pub json: bool,
    /// Refuse rows that sum to 1 only within pomdp-solve's and SARSOP's 1e-5 (see `hri pomdp info --strict`).
    #[arg(long)]
    pub strict: bool,
}

pub fn run(cmd: PomdpCommand) -> Result<()> {
    match cmd {
        PomdpCommand::Info { model, json, strict } => info(&model, json, strict),
        PomdpCommand::Solve(args) => solve(&args),
        PomdpCommand::Simulate(args) => simulate(&args),
        PomdpCommand::Bench(args) => crate::bench::run(&args),
        PomdpCommand::DespotMap { problem } => {
            use hri_pomdp::problems::BuiltIn;
            let Some(p) = BuiltIn::parse(&problem) else {
                bail!("`{problem}` is no built-in problem: give one of {}", BuiltIn::NAMES);
            };
            print!(
                "{}",
                match p? {
                    BuiltIn::RockSample(m) => m.to_despot_map(),
                    BuiltIn::Tag(m) => m.floor().to_despot_map(),
                    BuiltIn::LaserTag(m) => m.floor().to_despot_map(),
                }
            );
            Ok(())
        }
    }
}

/// A duration from a command-line number of seconds, with an error naming the option.
fn seconds(option: &str, s: f64) -> Result<Duration> {
    Duration::try_from_secs_f64(s)
        .map_err(|_| anyhow::anyhow!("{option} {s}: expected a number of seconds >= 0"))
}

/// A model read from a file, with the reader's warnings and the time it took.
pub struct LoadedModel {
    pub model: Pomdp,
    pub warnings: hri_pomdp::ModelReport,
    pub load_s: f64,
}

/// Reads a model; `strict` refuses rows that sum to 1 only within the reference parsers' 1e-5.
pub fn load(path: &Path, strict: bool) -> Result<LoadedModel> {
    let t0 = Instant::now();
    let opts = if strict { hri_pomdp::ParseOptions::strict() } else { hri_pomdp::ParseOptions::default() };
    let loaded = hri_pomdp::load_pomdp_path(path, &opts)
        .with_context(|| format!("cannot load the model `{}`", path.display()))?;
    Ok(LoadedModel { model: loaded.model, warnings: loaded.warnings, load_s: t0.elapsed().as_secs_f64() })
}

/// [`load`], the reader's warnings printed on stderr.
fn load_and_warn(path: &Path, strict: bool) -> Result<(Pomdp, f64)> {
    let l = load(path, strict)?;
    for f in &l.warnings.findings {
        eprintln!("{f}");
    }
    if l.warnings.omitted > 0 {
        eprintln!("... and {} more warnings", l.warnings.omitted);
    }
    Ok((l.model, l.load_s))
}

fn info(path: &Path, json: bool, strict: bool) -> Result<()> {
    let LoadedModel { model, warnings: report, load_s } = load(path, strict)?;
    let (rlo, rhi) = model.reward_range();
    let terminal = (0..model.n_states()).filter(|&s| model.is_terminal_state(s)).count();
    let rss = peak_rss_mb();
    if json {
        let findings: Vec<String> = report.findings.iter().map(ToString::to_string).collect();
        println!(
            "{}",
            json!({
                "model": path, "states": model.n_states(), "actions": model.n_actions(),
                "observations": model.n_observations(), "discount": model.discount(), "nnz": model.nnz(),
                "reward_min": rlo, "reward_max": rhi, "start_support": model.initial_belief().support().len(),
                "terminal_states": terminal, "load_time_s": load_s, "model_mb": model.heap_bytes() as f64 / 1e6,
                "peak_rss_mb": rss, "warnings": report.warnings().count() + report.omitted, "findings": findings,
            })
        );
        return Ok(());
    }
    println!("model        {}", path.display());
    println!("states       {}", model.n_states());
    println!("actions      {}", model.n_actions());
    println!("observations {}", model.n_observations());
    println!("discount     {}", model.discount());
    println!("non-zeros    {} (T and O)", model.nnz());
    println!("rewards      [{rlo}, {rhi}]");
    println!("start        {} states with non-zero probability", model.initial_belief().support().len());
    println!("terminal     {terminal} absorbing zero-reward states");
    println!(
        "loaded in    {load_s:.3} s, model {:.1} MB, peak RSS {}",
        model.heap_bytes() as f64 / 1e6,
        fmt_mb(rss)
    );
    for f in &report.findings {
        println!("{f}");
    }
    if report.omitted > 0 {
        println!("... and {} more warnings", report.omitted);
    }
    Ok(())
}

fn fmt_mb(x: Option<f64>) -> String {
    x.map_or_else(|| "unknown".into(), |v| format!("{v:.0} MB"))
}

pub fn solve(args: &SolveArgs) -> Result<()> {
    let (model, load_s) = load_and_warn(&args.model, args.strict)?;
    let output = args.output.clone().unwrap_or_else(|| {
        let stem = args
            .model
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "model".into());
        PathBuf::from(format!("{stem}.policy"))
    });
    let t0 = Instant::now();
    let (policy, lb, ub, extra) = match args.solver {
        SolverKind::Sarsop => {
            let params = SarsopParams {
                precision: args.precision,
                // The user's limit covers the whole command: what loading took is spent already.
                timeout: args
                    .timeout
                    .map(|t| seconds("--timeout", t))
                    .transpose()?
                    .map(|t| t.saturating_sub(std::time::Duration::from_secs_f64(load_s))),
                progress_interval: seconds("--progress-every", args.progress_every.max(0.01))?,
                ..SarsopParams::default()
            };
            let quiet = args.quiet;
            if !quiet {
                eprintln!(
                    "{:>8} {:>9} {:>12} {:>12} {:>10} {:>8} {:>8} {:>9}",
                    "time_s", "trials", "lower", "upper", "gap", "alphas", "points", "beliefs"
                );
            }
            let mut print = |p: &hri_pomdp::solvers::Progress| {
                if !quiet {
                    eprintln!(
                        "{:>8.2} {:>9} {:>12.6} {:>12.6} {:>10.6} {:>8} {:>8} {:>9}",
                        p.time_s,
                        p.trials,
                        p.lower_bound,
                        p.upper_bound,
                        p.gap,
                        p.alpha_vectors,
                        p.upper_points,
                        p.beliefs
                    );
                }
            };
            let solved = Sarsop::new(params).solve_with_progress(&model, &mut print)?;
            let i = &solved.info;
            let stop = serde_json::to_value(i.stop)?;
            // The bounds at each progress line (`--progress-every`), for the time to reach a given bound.
            let history: Vec<serde_json::Value> = i
                .history
                .iter()
                .map(|p| json!({"time_s": p.time_s, "lower_bound": p.lower_bound, "upper_bound": p.upper_bound}))
                .collect();
            (
                solved.policy,
                i.last.lower_bound,
                Some(i.last.upper_bound),
                json!({"stop": stop, "trials": i.last.trials, "backups": i.last.backups, "beliefs": i.last.beliefs, "upper_points": i.last.upper_points, "init_time_s": i.init_time_s, "memory_bytes": serde_json::to_value(i.memory)?, "history": history}),
            )
        }
        SolverKind::Qmdp => {
            let s = QmdpSolver::default().solve(&model)?;
            (s.policy, f64::NAN, Some(s.info.value), json!({}))
        }
        SolverKind::Fib => {
            let s = FibSolver::default().solve(&model)?;
            (s.policy, f64::NAN, Some(s.info.value), json!({}))
        }
        SolverKind::Blind => {
            let s = BlindSolver::default().solve(&model)?;
            (s.policy, s.info.value, None, json!({}))
        }
    };
    let time_s = t0.elapsed().as_secs_f64();
    let mut policy = policy;
    policy.model = args.model.file_name().map(|s| s.to_string_lossy().into_owned());
    policy
        .write_path(&output)
        .with_context(|| format!("cannot write the policy to `{}`", output.display()))?;
    let gap = ub.map(|u| u - lb);
    if !args.quiet || !args.json {
        // With --json stdout holds the JSON object only.
        let line = format!(
            "solved {} in {time_s:.2} s (load {load_s:.2} s): lower {lb:.6}, upper {}, gap {}, {} alpha vectors -> {}",
            args.model.display(),
            ub.map_or("-".into(), |u| format!("{u:.6}")),
            gap.map_or("-".into(), |g| format!("{g:.6}")),
            policy.len(),
            output.display()
        );
        if args.json { eprintln!("{line}") } else { println!("{line}") }
    }
    if args.json {
        let mut obj = json!({
            "lower_bound": if lb.is_nan() { serde_json::Value::Null } else { json!(lb) },
            "upper_bound": ub, "gap": gap, "time_s": time_s, "load_time_s": load_s,
            "alpha_vectors": policy.len(), "policy": output, "peak_rss_mb": peak_rss_mb(),
        });
        if let (Some(o), Some(e)) = (obj.as_object_mut(), extra.as_object()) {
            for (k, v) in e {
                o.insert(k.clone(), v.clone());
            }
        }
        println!("{obj}");
    }
    Ok(())
}

pub fn simulate(args: &SimulateArgs) -> Result<()> {
    if let Some(problem) = hri_pomdp::problems::BuiltIn::parse(&args.model.to_string_lossy()) {
        return simulate_built_in(args, problem?);
    }
    let (model, _) = load_and_warn(&args.model, args.strict)?;
    let rollout_kind = args.rollout.unwrap_or(RolloutKind::Blind);
    let sim = match args.max_steps {
        Some(n) => Simulation { max_steps: n, record_history: false },
        None => Simulation::for_model(&model, 1e-3)?,
    };
    let bar = progress_bar(args.episodes);
    let tick = |_done: usize| bar.inc(1);
    let parallel = !args.serial;
    let t0 = Instant::now();
    let mut sims_per_s = None;
    let eval = if let Some(path) = &args.policy {
        let policy = AlphaVectorPolicy::from_path(path)
            .with_context(|| format!("cannot read the policy `{}`", path.display()))?
            .with_n_actions(model.n_actions())?;
        policy
            .check_against(&model)
            .with_context(|| format!("the policy `{}` does not fit the model", path.display()))?;
        sim.evaluate_with_progress(
            &model,
            || PolicyAgent::new(&policy),
            args.episodes,
            args.seed,
            parallel,
            tick,
        )?
    } else {
        let params = pomcp_params(args, model.reward_range(), rollout_kind)?;
        let updater = ParticleUpdater {
            n_particles: args.particles,
            max_attempts: args.particles.saturating_mul(1000),
        };
        let updater = match args.belief {
            BeliefKind::Particles => Tracker::Particles(hri_pomdp::ParticleTracker::new(updater)?),
            BeliefKind::Exact => Tracker::Exact(hri_pomdp::ExactTracker::new(args.particles)?),
        };
        let counter = std::sync::atomic::AtomicU64::new(0);
        let plan_time = std::sync::Mutex::new(0.0f64);
        let eval = match rollout_kind {
            RolloutKind::Chase => bail!("`--rollout chase` is for the built-in tag and laser-tag"),
            RolloutKind::Mdp => {
                let rollout = MdpRollout::new(&model)?;
                run_pomcp(
                    &sim, &model, params, rollout, updater, args, parallel, &tick, &counter, &plan_time,
                )?
            }
            RolloutKind::Blind => {
                let rollout = hri_pomdp::BlindRollout::new(&model)?;
                run_pomcp(
                    &sim, &model, params, rollout, updater, args, parallel, &tick, &counter, &plan_time,
                )?
            }
            RolloutKind::Shadow => {
                let rollout = hri_pomdp::ShadowMdpRollout::new(&model)?;
                run_pomcp(
                    &sim, &model, params, rollout, updater, args, parallel, &tick, &counter, &plan_time,
                )?
            }
            RolloutKind::Qmdp => {
                let rollout = hri_pomdp::QmdpRollout::new(&model, args.rollout_particles)?;
                run_pomcp(
                    &sim, &model, params, rollout, updater, args, parallel, &tick, &counter, &plan_time,
                )?
            }
            RolloutKind::Rocks => {
                let rollout = rock_rollout(&model)?;
                run_pomcp(
                    &sim, &model, params, rollout, updater, args, parallel, &tick, &counter, &plan_time,
                )?
            }
            RolloutKind::Random => run_pomcp(
                &sim,
                &model,
                params,
                RandomRollout,
                updater,
                args,
                parallel,
                &tick,
                &counter,
                &plan_time,
            )?,
        };
        let secs = plan_time.lock().map(|t| *t).unwrap_or(0.0);
        if secs > 0.0 {
            sims_per_s = Some(counter.load(std::sync::atomic::Ordering::Relaxed) as f64 / secs);
        }
        eval
    };
    bar.finish_and_clear();
    report_simulation(args, &eval, t0, sims_per_s);
    Ok(())
}

/// The POMCP parameters of `hri pomdp simulate`'s flags, for a model whose rewards span `(lo, hi)`.
fn pomcp_params(args: &SimulateArgs, (lo, hi): (f64, f64), rollout: RolloutKind) -> Result<PomcpParams> {
    let params = PomcpParams {
        simulations: args.sims.unwrap_or(if args.time_per_step.is_some() { usize::MAX } else { 1000 }),
        time_per_step: args.time_per_step.map(|t| seconds("--time-per-step", t)).transpose()?,
        exploration: args.exploration.unwrap_or((hi - lo).max(1e-6)),
        max_depth: args.max_depth,
        backup: match args.backup {
            Some(BackupKind::Mean) => hri_pomdp::Backup::Mean,
            Some(BackupKind::Max) => hri_pomdp::Backup::Max,
            None if rollout == RolloutKind::Rocks => hri_pomdp::Backup::Mean,
            None => hri_pomdp::Backup::Max,
        },
        reuse_tree: !args.no_tree_reuse,
        max_backup_visits: args.max_backup_visits,
        ..PomcpParams::default()
    };
    params.check()?;
    Ok(params)
}

/// The summary line (and with `--json` the object) of a simulation.
fn report_simulation(
    args: &SimulateArgs,
    eval: &hri_pomdp::Evaluation,
    t0: Instant,
    sims_per_s: Option<f64>,
) {
    let r = &eval.discounted_return;
    let line = format!(
        "{} episodes in {:.1} s: discounted return {:.4} [95% CI {:.4}, {:.4}], mean {:.1} steps{}",
        r.n,
        t0.elapsed().as_secs_f64(),
        r.mean,
        r.ci_low,
        r.ci_high,
        eval.mean_steps,
        sims_per_s.map_or(String::new(), |s| format!(", {s:.0} simulations/s per thread"))
    );
    if args.json {
        eprintln!("{line}");
        println!(
            "{}",
            json!({"mean": r.mean, "ci_low": r.ci_low, "ci_high": r.ci_high, "episodes": r.n, "std_dev": r.std_dev,
                   "mean_steps": eval.mean_steps, "simulations_per_s": sims_per_s, "time_s": t0.elapsed().as_secs_f64()})
        );
    } else {
        println!("{line}");
    }
}

/// `hri pomdp simulate` on a built-in generative problem: POMCP with a particle filter.
fn simulate_built_in(args: &SimulateArgs, problem: hri_pomdp::problems::BuiltIn) -> Result<()> {
    use hri_pomdp::problems::{BuiltIn, ChaseRollout, RockRollout};
    if args.policy.is_some() || args.planner.is_none() {
        bail!(
            "{} is a generative problem, with no explicit model for a policy file: simulate it with --planner pomcp",
            args.model.display()
        );
    }
    if args.belief == BeliefKind::Exact {
        bail!("--belief exact needs an explicit model file; a built-in problem keeps particles");
    }
    let (range, max_reward, default_rollout) = match &problem {
        BuiltIn::RockSample(_) => ((-100.0, 10.0), 100.0, RolloutKind::Rocks),
        BuiltIn::Tag(_) | BuiltIn::LaserTag(_) => ((-10.0, 10.0), 10.0, RolloutKind::Chase),
    };
    let kind = args.rollout.unwrap_or(default_rollout);
    let params = pomcp_params(args, range, kind)?;
    let updater =
        ParticleUpdater { n_particles: args.particles, max_attempts: args.particles.saturating_mul(1000) };
    let discount = match &problem {
        BuiltIn::RockSample(m) => m.discount,
        BuiltIn::Tag(m) => hri_pomdp::Generative::discount(m),
        BuiltIn::LaserTag(m) => hri_pomdp::Generative::discount(m.as_ref()),
    };
    let sim = Simulation {
        max_steps: args
            .max_steps
            .unwrap_or_else(|| hri_pomdp::simulation::horizon(discount, max_reward, 1e-3)),
        record_history: false,
    };
    let wrong = |name: &str| {
        anyhow::anyhow!(
            "`--rollout {name}` does not fit {}: use random, or {} (its default)",
            args.model.display(),
            default_rollout.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default()
        )
    };
    let name = kind.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
    let t0 = Instant::now();
    let run = Generic { sim: &sim, params, args };
    // LaserTag's readings are too many to match by rejection: its particles are weighted.
    let weighted = || hri_pomdp::WeightedTracker::new(args.particles);
    let random = hri_pomdp::RandomRollout;
    let (eval, sims_per_s) = match (&problem, kind) {
        (BuiltIn::RockSample(m), RolloutKind::Rocks) => {
            run.pomcp(m, RockRollout::new(m)?, hri_pomdp::ParticleTracker::new(updater)?)?
        }
        (BuiltIn::RockSample(m), RolloutKind::Random) => {
            run.pomcp(m, random, hri_pomdp::ParticleTracker::new(updater)?)?
        }
        (BuiltIn::Tag(m), RolloutKind::Chase) => {
            run.pomcp(m, ChaseRollout, hri_pomdp::ParticleTracker::new(updater)?)?
        }
        (BuiltIn::Tag(m), RolloutKind::Random) => {
            run.pomcp(m, random, hri_pomdp::ParticleTracker::new(updater)?)?
        }
        (BuiltIn::LaserTag(m), RolloutKind::Chase) => run.pomcp(m.as_ref(), ChaseRollout, weighted()?)?,
        (BuiltIn::LaserTag(m), RolloutKind::Random) => run.pomcp(m.as_ref(), random, weighted()?)?,
        _ => return Err(wrong(&name)),
    };
    report_simulation(args, &eval, t0, sims_per_s);
    Ok(())
}

/// What POMCP on a generative problem needs besides the problem and its rollout.
struct Generic<'a> {
    sim: &'a Simulation,
    params: PomcpParams,
    args: &'a SimulateArgs,
}

impl Generic<'_> {
    /// The evaluation, and the simulations per second of planning per thread.
    fn pomcp<M, P, T>(
        &self,
        model: &M,
        rollout: P,
        tracker: T,
    ) -> Result<(hri_pomdp::Evaluation, Option<f64>)>
    where
        M: hri_pomdp::Generative + Sync,
        P: hri_pomdp::Rollout<M> + Clone + Sync,
        T: hri_pomdp::BeliefTracker<M> + Clone + Sync,
        PomcpAgent<M, P, T>: Clone + Sync,
    {
        let bar = progress_bar(self.args.episodes);
        let tick = |_done: usize| bar.inc(1);
        let counter = std::sync::atomic::AtomicU64::new(0);
        let plan_time = std::sync::Mutex::new(0.0f64);
        let eval = run_pomcp(
            self.sim,
            model,
            self.params,
            rollout,
            tracker,
            self.args,
            !self.args.serial,
            &tick,
            &counter,
            &plan_time,
        )?;
        bar.finish_and_clear();
        let secs = plan_time.lock().map(|t| *t).unwrap_or(0.0);
        let sims = counter.load(std::sync::atomic::Ordering::Relaxed) as f64;
        Ok((eval, (secs > 0.0).then(|| sims / secs)))
    }
}

fn progress_bar(episodes: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(episodes as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} episodes ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// The rock-aware rollout for a model that is one of the RockSample instances we can generate.
fn rock_rollout(model: &Pomdp) -> Result<hri_pomdp::problems::RockRollout> {
    use hri_pomdp::problems::{RockRollout, RockSample};
    let mut why = Vec::new();
    for (name, rs) in [("RockSample_7_8", RockSample::rs_7_8()), ("RockSample_4_4", RockSample::rs_4_4())] {
        match RockRollout::for_pomdp(&rs, model) {
            Ok(r) => return Ok(r),
            Err(e) => why.push(format!("not {name}: {e}")),
        }
    }
    bail!(
        "`--rollout rocks` needs a RockSample model as ZMDP generates it ({}); use another rollout for this model",
        why.join("; ")
    )
}

/// The belief a POMCP agent of `hri pomdp simulate` keeps (`--belief`).
#[derive(Clone, Debug)]
enum Tracker {
    Particles(hri_pomdp::ParticleTracker<usize>),
    Exact(hri_pomdp::ExactTracker),
}

impl hri_pomdp::BeliefTracker<Pomdp> for Tracker {
    fn reset<R: rand::Rng + ?Sized>(&mut self, m: &Pomdp, rng: &mut R) -> hri_pomdp::Result<()> {
        match self {
            Tracker::Particles(t) => t.reset(m, rng),
            Tracker::Exact(t) => t.reset(m, rng),
        }
    }
    fn particles(&self) -> Option<&hri_pomdp::ParticleBelief<usize>> {
        match self {
            Tracker::Particles(t) => hri_pomdp::BeliefTracker::<Pomdp>::particles(t),
            Tracker::Exact(t) => t.particles(),
        }
    }
    fn update<R: rand::Rng + ?Sized>(
        &mut self,
        m: &Pomdp,
        a: usize,
        o: &usize,
        rng: &mut R,
    ) -> hri_pomdp::Result<()> {
        match self {
            Tracker::Particles(t) => t.update(m, a, o, rng),
            Tracker::Exact(t) => t.update(m, a, o, rng),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_pomcp<M, P, T>(
    sim: &Simulation,
    model: &M,
    params: PomcpParams,
    rollout: P,
    tracker: T,
    args: &SimulateArgs,
    parallel: bool,
    tick: &(dyn Fn(usize) + Sync),
    counter: &std::sync::atomic::AtomicU64,
    plan_time: &std::sync::Mutex<f64>,
) -> Result<hri_pomdp::Evaluation>
where
    M: hri_pomdp::Generative + Sync,
    P: hri_pomdp::Rollout<M> + Clone + Sync,
    T: hri_pomdp::BeliefTracker<M> + Clone + Sync,
    PomcpAgent<M, P, T>: Clone + Sync,
{
    // The agent records its decisions; an adapter sums them when the episode is dropped.
    struct Counting<'a, M: hri_pomdp::Generative, P: hri_pomdp::Rollout<M>, T: hri_pomdp::BeliefTracker<M>> {
        inner: PomcpAgent<M, P, T>,
        counter: &'a std::sync::atomic::AtomicU64,
        plan_time: &'a std::sync::Mutex<f64>,
    }
    impl<M: hri_pomdp::Generative, P: hri_pomdp::Rollout<M>, T: hri_pomdp::BeliefTracker<M>> Drop
        for Counting<'_, M, P, T>
    {
        fn drop(&mut self) {
            let sims: usize = self.inner.decisions.iter().map(|d| d.simulations).sum();
            let t: f64 = self.inner.decisions.iter().map(|d| d.time_s).sum();
            self.counter.fetch_add(sims as u64, std::sync::atomic::Ordering::Relaxed);
            if let Ok(mut x) = self.plan_time.lock() {
                *x += t;
            }
        }
    }
    impl<M: hri_pomdp::Generative, P: hri_pomdp::Rollout<M>, T: hri_pomdp::BeliefTracker<M>>
        hri_pomdp::Agent<M> for Counting<'_, M, P, T>
    {
        fn reset<R: rand::Rng + ?Sized>(&mut self, m: &M, rng: &mut R) -> hri_pomdp::Result<()> {
            self.inner.reset(m, rng)
        }
        fn act<R: rand::Rng + ?Sized>(&mut self, m: &M, rng: &mut R) -> hri_pomdp::Result<usize> {
            self.inner.act(m, rng)
        }
        fn observe<R: rand::Rng + ?Sized>(
            &mut self,
            m: &M,
            a: usize,
            o: &M::Obs,
            rng: &mut R,
        ) -> hri_pomdp::Result<()> {
            self.inner.observe(m, a, o, rng)
        }
    }
    let template = PomcpAgent::with_tracker(Pomcp::new(model, params, rollout)?, tracker);
    let make = || Counting { inner: template.clone(), counter, plan_time };
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    Ok(sim.evaluate_with_progress(model, make, args.episodes, args.seed, parallel, tick)?)
}
