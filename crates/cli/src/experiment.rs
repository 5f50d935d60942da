//! What every `hri AREA experiment NAME` command shares: the output, seed and quick flags, the progress bar,
//! and writing the table, config and plot.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use hri_report::ExperimentOutput;

/// The flags of every experiment (DESIGN.md: `--out DIR [--seed K] [--quick]`).
#[derive(Args, Debug)]
pub struct OutputArgs {
    /// Output folder (default: results/AREA-NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of every random draw (the first seed where several are used).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A small configuration that finishes in about a minute or less (for smoke tests).
    #[arg(long)]
    pub quick: bool,
}

impl OutputArgs {
    /// The output folder for experiment `name` of `area`.
    pub fn dir(&self, area: &str, name: &str) -> PathBuf {
        self.out.clone().unwrap_or_else(|| PathBuf::from(format!("results/{area}-{name}")))
    }
}

/// A progress bar over `total` units of `what`.
pub fn progress_bar(total: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} [{{elapsed}} < {{eta}}]"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Writes `results.csv` and `config.json` into `dir`, draws `plot.png` with `plot`, prints the notes and
/// where everything went.
pub fn finish(
    output: &ExperimentOutput,
    dir: &Path,
    plot: impl FnOnce(&ExperimentOutput, &Path) -> Result<()>,
) -> Result<()> {
    output.write(dir).with_context(|| format!("writing the results into {}", dir.display()))?;
    plot(output, &dir.join("plot.png"))?;
    for note in &output.notes {
        println!("{note}");
    }
    let d = dir.display();
    println!("results: {d}/results.csv, plot: {d}/plot.png, config: {d}/config.json");
    Ok(())
}
