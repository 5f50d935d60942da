//! `hri search ...`: the visual-search planner's experiments.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use hri_search::experiments::ExperimentOutput;
use hri_search::experiments::hierarchy::HierarchyExperiment;
use hri_search::experiments::kernel::KernelExperiment;
use hri_search::experiments::team::TeamExperiment;
use hri_search::{OperatorModels, SensorModel};

use crate::experiment::{OutputArgs, finish, progress_bar};
use crate::plot::{Panel, write_plot};

/// Visual search: the HL/IL/LL planner.
#[derive(Subcommand, Debug)]
pub enum SearchCommand {
    /// Reproduce a published planning result: writes results.csv, plot.png and config.json.
    Experiment(ExperimentArgs),
}

/// Which experiment.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ExperimentName {
    /// Convolutional vs greedy scene policies: actions and distance to reach each accuracy (15x15 grid).
    Kernel,
    /// Hierarchical (IL over LL) vs joint POMDP: planning time and accuracy for 1..6 ROIs.
    Hierarchy,
    /// Belief sharing vs ad-hoc collaboration: team travel to localise the target, 2 and 3 robots, lossy links.
    Team,
}

/// Arguments of `hri search experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// The experiment.
    pub name: ExperimentName,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Trials (kernel) or simulated images (hierarchy) per point (default: 1000; fewer with --quick).
    #[arg(long)]
    pub trials: Option<usize>,
    /// hierarchy: operator models (JSON: hypotheses, target, operators with cost_s, outcomes, confusion);
    /// default: the built-in colour / keypoints / segments models.
    #[arg(long)]
    pub operators: Option<PathBuf>,
    /// hierarchy: time limit of each joint-POMDP solve, seconds (default 120, 10 with --quick).
    #[arg(long)]
    pub joint_timeout: Option<f64>,
    /// kernel: the scene sensor's detection probability at each Chebyshev distance from the viewpoint,
    /// comma-separated (its length sets the range; default 0.9,0.7,0.4).
    #[arg(long, value_delimiter = ',', value_name = "P,P,...")]
    pub detection: Option<Vec<f64>>,
    /// kernel: the scene sensor's false-positive rate (default 0.05).
    #[arg(long)]
    pub false_positive: Option<f64>,
}

pub fn run(command: SearchCommand) -> Result<()> {
    match command {
        SearchCommand::Experiment(args) => experiment(args),
    }
}

fn experiment(args: ExperimentArgs) -> Result<()> {
    let name = match args.name {
        ExperimentName::Kernel => "kernel",
        ExperimentName::Hierarchy => "hierarchy",
        ExperimentName::Team => "team",
    };
    let output = match args.name {
        ExperimentName::Kernel => kernel(&args)?,
        ExperimentName::Hierarchy => hierarchy(&args)?,
        ExperimentName::Team => team(&args)?,
    };
    finish(&output, &args.output.dir("search", name), plot)
}

fn kernel(args: &ExperimentArgs) -> Result<ExperimentOutput> {
    let mut config = if args.output.quick { KernelExperiment::quick() } else { KernelExperiment::default() };
    config.seed = args.output.seed;
    if let Some(t) = args.trials {
        config.trials = t;
    }
    if let Some(d) = &args.detection {
        if d.is_empty() {
            bail!("--detection needs at least one probability (the viewpoint cell's)");
        }
        config.sensor = SensorModel::by_distance(d.clone(), config.sensor.false_positive)?;
    }
    if let Some(f) = args.false_positive {
        config.sensor.false_positive = f;
    }
    config.check()?;
    println!(
        "solving the {r}x{r} region with SARSOP ({} trials), fitting a {k}x{k} kernel, then {} trials per policy on a {s}x{s} grid...",
        config.solve_trials,
        config.trials,
        r = config.region,
        k = 2 * config.fit.radius + 1,
        s = config.size
    );
    let bar = progress_bar(config.trials * 3, "trials");
    let outcome = config.run(&|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    let fit = &outcome.fit;
    println!(
        "region bounds [{:.3}, {:.3}] after {} SARSOP trials; kernel fit on {} beliefs: least-squares R² {:.3}; the kernel picks the exact policy's cell on {:.1}% of them (a cell within 1% of its value on {:.1}%)",
        outcome.region_bounds.0,
        outcome.region_bounds.1,
        outcome.region_trials,
        fit.beliefs,
        fit.r_squared,
        100.0 * fit.agreement,
        100.0 * fit.near_agreement
    );
    let weights: Vec<String> =
        fit.orbit_weights.iter().map(|((a, b), w)| format!("({a},{b}) {w:.3}")).collect();
    println!("kernel weights by offset orbit: {}", weights.join(", "));
    let out = outcome.output;
    println!(
        "{:>8} {:>24} {:>24} {:>24} {:>26}",
        "accuracy",
        "convolutional actions",
        "greedy actions",
        "most likely actions",
        "convolutional − greedy"
    );
    let (conv, greedy, ml) = (out.series("convolutional"), out.series("greedy"), out.series("most_likely"));
    let diff = out.series("convolutional_minus_greedy");
    let mut all_better = true;
    for (((c, g), m), d) in conv.iter().zip(&greedy).zip(&ml).zip(&diff) {
        let fmt =
            |r: &hri_search::experiments::Row| format!("{:.2} [{:.2}, {:.2}]", r.mean, r.ci_low, r.ci_high);
        println!("{:>8.2} {:>24} {:>24} {:>24} {:>26}", c.x, fmt(c), fmt(g), fmt(m), fmt(d));
        if (0.6 - 1e-9..=0.95 + 1e-9).contains(&c.x) && c.mean >= g.mean {
            all_better = false;
        }
    }
    let (cd, gd) = (out.series("convolutional_distance"), out.series("greedy_distance"));
    if let (Some(c), Some(g)) = (cd.last(), gd.last()) {
        println!("distance to {:.2}: convolutional {:.1} cells, greedy {:.1} cells", c.x, c.mean, g.mean);
    }
    println!(
        "target (convolutional needs fewer actions than greedy at every level 0.6..0.95): {}",
        if all_better { "met" } else { "NOT met" }
    );
    Ok(out)
}

fn hierarchy(args: &ExperimentArgs) -> Result<ExperimentOutput> {
    let mut config =
        if args.output.quick { HierarchyExperiment::quick() } else { HierarchyExperiment::default() };
    config.seed = args.output.seed;
    if let Some(n) = args.trials {
        config.episodes = n;
    }
    if let Some(t) = args.joint_timeout {
        config.joint_timeout_s = t;
    }
    if let Some(path) = &args.operators {
        config.models = OperatorModels::read(path)
            .with_context(|| format!("reading the operator models {}", path.display()))?;
        let h = config.models.hypotheses.len();
        config.others = (0..h).map(|x| if x == config.models.target { 0.0 } else { 1.0 }).collect();
    }
    config.check()?;
    println!(
        "{} operators over {} hypotheses; ROIs {:?}; {} simulated images per point; joint solves stop after {:.0} s",
        config.models.operators.len(),
        config.models.hypotheses.len(),
        config.rois,
        config.episodes,
        config.joint_timeout_s
    );
    let bar = progress_bar(config.rois.len(), "ROI counts");
    let out = config.run(&|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    println!(
        "{:>4} {:>8} {:>24} {:>24} {:>8} {:>24} {:>24}",
        "ROIs",
        "states",
        "hierarchical time s",
        "joint time s",
        "speedup",
        "hierarchical accuracy",
        "joint accuracy"
    );
    let get = |s: &str| out.series(s);
    let (ht, jt, ha, ja, js) = (
        get("hierarchical_time"),
        get("joint_time"),
        get("hierarchical_accuracy"),
        get("joint_accuracy"),
        get("joint_states"),
    );
    let fmt = |r: &hri_search::experiments::Row| format!("{:.4} [{:.4}, {:.4}]", r.mean, r.ci_low, r.ci_high);
    for i in 0..ht.len() {
        println!(
            "{:>4} {:>8} {:>24} {:>24} {:>7.1}x {:>24} {:>24}",
            ht[i].x,
            js[i].mean,
            fmt(ht[i]),
            fmt(jt[i]),
            jt[i].mean / ht[i].mean.max(1e-12),
            fmt(ha[i]),
            fmt(ja[i])
        );
    }
    if let Some(i) = ht.iter().position(|r| r.x == 3.0) {
        let converged = out.series("joint_converged").get(i).is_some_and(|r| r.mean == 1.0);
        let speed = jt[i].mean / ht[i].mean.max(1e-12);
        let gap = (ha[i].mean - ja[i].mean).abs();
        println!(
            "target at 3 ROIs (at least 100x faster, accuracy within 2 points of a converged joint policy): {:.0}x, {:.1} points{} -> {}",
            speed,
            100.0 * gap,
            if converged { "" } else { " (the joint solve did not converge)" },
            if speed >= 100.0 && gap <= 0.02 { "met" } else { "NOT met" }
        );
    }
    Ok(out)
}

fn team(args: &ExperimentArgs) -> Result<ExperimentOutput> {
    let mut config = if args.output.quick { TeamExperiment::quick() } else { TeamExperiment::default() };
    config.seed = args.output.seed;
    if let Some(n) = args.trials {
        config.trials = n;
    }
    config.check()?;
    println!(
        "{}x{} grid; teams of {:?}; message loss {:?}; {} trials per point; found at accuracy {}",
        config.size, config.size, config.robots, config.losses, config.trials, config.accuracy
    );
    let bar = progress_bar(config.robots.len() * config.losses.len(), "settings");
    let out = config.run(&|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    println!(
        "{:>6} {:>5} {:>24} {:>24} {:>26}",
        "robots", "loss", "belief sharing (cells)", "ad hoc (cells)", "sharing − ad hoc"
    );
    let fmt = |r: &hri_search::experiments::Row| format!("{:.1} [{:.1}, {:.1}]", r.mean, r.ci_low, r.ci_high);
    let mut all_less = true;
    for &g in &config.robots {
        let (s, a, d) = (
            out.series_in("belief_sharing", g),
            out.series_in("ad_hoc", g),
            out.series_in("sharing_minus_ad_hoc", g),
        );
        for ((s, a), d) in s.iter().zip(&a).zip(&d) {
            println!("{:>6} {:>5.2} {:>24} {:>24} {:>26}", g, s.x, fmt(s), fmt(a), fmt(d));
            all_less &= s.mean < a.mean;
        }
    }
    println!(
        "target (belief sharing travels less at every loss level): {}",
        if all_less { "met" } else { "NOT met" }
    );
    Ok(out)
}

fn plot(output: &ExperimentOutput, path: &std::path::Path) -> Result<()> {
    let pick = |names: &[(&str, &str)]| -> Vec<(String, Vec<&hri_search::experiments::Row>)> {
        names
            .iter()
            .map(|(s, label)| (label.to_string(), output.series(s)))
            .filter(|(_, r)| !r.is_empty())
            .collect()
    };
    match output.name.as_str() {
        "kernel" => write_plot(
            path,
            "Convolutional vs greedy scene policies (15x15 grid, 5x5 kernel)",
            "desired accuracy",
            &[
                Panel {
                    title: "actions to reach the accuracy".into(),
                    y_label: "actions".into(),
                    series: pick(&[
                        ("convolutional", "convolutional"),
                        ("greedy", "greedy (information gain)"),
                        ("most_likely", "most likely cell"),
                    ]),
                    log_y: false,
                },
                Panel {
                    title: "distance travelled".into(),
                    y_label: "cells".into(),
                    series: pick(&[
                        ("convolutional_distance", "convolutional"),
                        ("greedy_distance", "greedy (information gain)"),
                        ("most_likely_distance", "most likely cell"),
                    ]),
                    log_y: false,
                },
            ],
        ),
        "hierarchy" => write_plot(
            path,
            "Hierarchical (IL + LL) vs joint POMDP over all ROIs",
            "number of ROIs",
            &[
                Panel {
                    title: match output.series("joint_converged").iter().find(|r| r.mean < 1.0) {
                        Some(r) => format!(
                            "planning time (log scale); joint stopped at its time limit from {} ROIs",
                            r.x
                        ),
                        None => "planning time (log scale)".into(),
                    },
                    y_label: "seconds".into(),
                    series: pick(&[("hierarchical_time", "hierarchical"), ("joint_time", "joint")]),
                    log_y: true,
                },
                Panel {
                    title: "decision accuracy".into(),
                    y_label: "fraction right".into(),
                    series: pick(&[("hierarchical_accuracy", "hierarchical"), ("joint_accuracy", "joint")]),
                    log_y: false,
                },
            ],
        ),
        "team" => {
            let groups: Vec<usize> = {
                let mut g: Vec<usize> = output.rows.iter().filter_map(|r| r.group).collect();
                g.sort_unstable();
                g.dedup();
                g
            };
            let panels: Vec<Panel<'_>> = groups
                .iter()
                .map(|&g| Panel {
                    title: format!("{g} robots"),
                    y_label: "team distance travelled (cells)".into(),
                    series: vec![
                        ("belief sharing".to_string(), output.series_in("belief_sharing", g)),
                        ("ad hoc".to_string(), output.series_in("ad_hoc", g)),
                    ],
                    log_y: false,
                })
                .collect();
            write_plot(
                path,
                "Belief sharing vs ad-hoc collaboration under message loss",
                "message loss fraction",
                &panels,
            )
        }
        other => bail!("no plot for experiment {other}"),
    }
}
