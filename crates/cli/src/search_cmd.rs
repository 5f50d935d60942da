//! `hri search ...`: the visual-search planner's experiments.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use hri_search::experiments::ExperimentOutput;
use hri_search::experiments::kernel::KernelExperiment;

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
}

/// Arguments of `hri search experiment`.
#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// The experiment.
    pub name: ExperimentName,
    /// Output folder (default: results/search-NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A small configuration that finishes in about a minute (for smoke tests).
    #[arg(long)]
    pub quick: bool,
    /// Trials per point (default: 1000, or 60 with --quick).
    #[arg(long)]
    pub trials: Option<usize>,
}

pub fn run(command: SearchCommand) -> Result<()> {
    match command {
        SearchCommand::Experiment(args) => experiment(args),
    }
}

fn progress_bar(total: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} [{{elapsed}} < {{eta}}]"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

fn experiment(args: ExperimentArgs) -> Result<()> {
    let name = match args.name {
        ExperimentName::Kernel => "kernel",
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("results/search-{name}")));
    let output = match args.name {
        ExperimentName::Kernel => kernel(&args)?,
    };
    output.write(&out).with_context(|| format!("writing the results into {}", out.display()))?;
    plot(&output, &out.join("plot.png"))?;
    for note in &output.notes {
        println!("{note}");
    }
    println!(
        "results: {}/results.csv, plot: {}/plot.png, config: {}/config.json",
        out.display(),
        out.display(),
        out.display()
    );
    Ok(())
}

fn kernel(args: &ExperimentArgs) -> Result<ExperimentOutput> {
    let mut config = if args.quick { KernelExperiment::quick() } else { KernelExperiment::default() };
    config.seed = args.seed;
    if let Some(t) = args.trials {
        config.trials = t;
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
        other => anyhow::bail!("no plot for experiment {other}"),
    }
}
