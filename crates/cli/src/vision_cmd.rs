//! `hri vision ...`: colour models, illumination and the evaluations of VISION.md.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use hri_vision::t2::T2;

/// Bootstrap visual learning.
#[derive(Subcommand, Debug)]
pub enum VisionCommand {
    /// Run an evaluation protocol of VISION.md: writes results.csv, summary.json, plot.png, config.json.
    #[command(subcommand)]
    Eval(EvalCommand),
}

/// Which protocol.
#[derive(Subcommand, Debug)]
pub enum EvalCommand {
    /// T2: colour-model choice, illumination change detection, adaptation and false alarms (MLS tiles).
    T2(T2Args),
    /// T3: tracking parity and speed against OpenCV (run scripts/vision-reference first), moving clusters on vtest.
    T3(T3Args),
}

/// Arguments of `hri vision eval t3`.
#[derive(Args, Debug)]
pub struct T3Args {
    /// What scripts/vision-reference wrote (opencv.json and the grey images).
    #[arg(long, default_value = "results/vision-reference")]
    pub reference: PathBuf,
    /// The shared data folder (for the vtest frames).
    #[arg(long, default_value = "../shared")]
    pub shared: PathBuf,
    /// Output folder (default results/vision-t3).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `hri vision eval t2`.
#[derive(Args, Debug)]
pub struct T2Args {
    /// The MLS folder (`illuminations.csv`, `images/`, `labels/`); default ../shared/vision-data/mls-colorchecker-illum.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// The shared data folder (for the same-light frames of opencv-samples).
    #[arg(long, default_value = "../shared")]
    pub shared: PathBuf,
    /// Output folder (default results/vision-t2).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(command: VisionCommand) -> Result<()> {
    match command {
        VisionCommand::Eval(EvalCommand::T2(args)) => eval_t2(&args),
        VisionCommand::Eval(EvalCommand::T3(args)) => eval_t3(&args),
    }
}

fn eval_t2(args: &T2Args) -> Result<()> {
    let mut config = T2::standard(&args.shared);
    if let Some(d) = &args.data {
        config.data = d.clone();
    }
    println!("T2 on {} ...", config.data.display());
    let (summary, output) = config.run().with_context(|| format!("T2 on {}", config.data.display()))?;
    println!("{:<24} {:>10} {:>10}", "tile", "chosen", "1 gaussian");
    for (t, a, b) in &summary.model_choice_per_tile {
        println!("{t:<24} {a:>10.3} {b:>10.3}");
    }
    println!(
        "\n{:<24} {:>8} {:>8} {:>24} {:>10} {:>10}",
        "tile", "expected", "judged", "nearest", "distance", "threshold"
    );
    for (t, e, j, n, d, th) in &summary.detection {
        println!("{t:<24} {e:>8} {j:>8} {n:>24} {d:>10.4} {th:>10.4}");
    }
    print!("\n{:<24}", "tile");
    for m in hri_vision::Adaptation::ALL {
        print!(" {:>16}", m.name());
    }
    println!();
    for (t, accs) in &summary.ablation {
        print!("{t:<24}");
        for a in accs {
            print!(" {a:>16.3}");
        }
        println!();
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/vision-t2"));
    output.write(&dir).with_context(|| format!("writing {}", dir.display()))?;
    write_json(&dir.join("summary.json"), &summary)?;
    let pick = |names: &[&str]| -> Vec<(String, Vec<&hri_pomdp::report::Row>)> {
        names.iter().map(|n| (n.to_string(), output.series(n))).collect()
    };
    crate::plot::write_plot(
        &dir.join("plot.png"),
        "T2 on the MLS tiles (x: tile index, as in summary.json)",
        "tile",
        &[
            crate::plot::Panel {
                title: "relabelling patches 7-18 from the known objects only".into(),
                y_label: "class-balanced accuracy".into(),
                series: pick(&["none", "channel_gain", "linear", "cross_validated", "cross_validated_em"]),
                log_y: false,
            },
            crate::plot::Panel {
                title: "model choice under the same light".into(),
                y_label: "class-balanced accuracy".into(),
                series: pick(&["model_choice", "anchor_one_gaussian"]),
                log_y: false,
            },
        ],
    )?;
    for note in &output.notes {
        println!("{note}");
    }
    println!(
        "results: {0}/results.csv, summary: {0}/summary.json, plot: {0}/plot.png, config: {0}/config.json",
        dir.display()
    );
    Ok(())
}

fn eval_t3(args: &T3Args) -> Result<()> {
    let config = hri_vision::t3::T3::standard(&args.shared, &args.reference);
    println!(
        "T3: parity with OpenCV from {}, clusters on {} ...",
        config.reference.display(),
        config.frames.display()
    );
    let (summary, output) = config.run()?;
    println!(
        "{:<12} {:>7} {:>12} {:>10} {:>10} {:>12} {:>12}",
        "pair", "points", "median EPE", "<=0.5 px", "corners", "LK ms", "OpenCV ms"
    );
    for p in &summary.pairs {
        println!(
            "{:<12} {:>7} {:>12.4} {:>9.1}% {:>9.1}% {:>12.2} {:>12.2}",
            p.name,
            p.points,
            p.median_epe_px,
            100.0 * p.within_half_px,
            100.0 * p.corner_agreement,
            1e3 * p.seconds_lk,
            1e3 * p.opencv_seconds_lk
        );
    }
    println!("\n{:>6} {:>8} {:>8} {:>9}", "frame", "tracks", "moving", "clusters");
    for (f, n, m, c) in &summary.windows {
        println!("{f:>6} {n:>8} {:>7.1}% {c:>9}", 100.0 * m);
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/vision-t3"));
    output.write(&dir).with_context(|| format!("writing {}", dir.display()))?;
    write_json(&dir.join("summary.json"), &summary)?;
    let pick = |names: &[&str]| -> Vec<(String, Vec<&hri_pomdp::report::Row>)> {
        names.iter().map(|n| (n.to_string(), output.series(n))).collect()
    };
    crate::plot::write_plot(
        &dir.join("plot.png"),
        "T3: motion candidates on vtest (x: first frame of the 10-frame window)",
        "frame",
        &[
            crate::plot::Panel {
                title: "fraction of tracked points moving".into(),
                y_label: "fraction".into(),
                series: pick(&["moving_fraction"]),
                log_y: false,
            },
            crate::plot::Panel {
                title: "moving clusters".into(),
                y_label: "clusters".into(),
                series: pick(&["clusters"]),
                log_y: false,
            },
        ],
    )?;
    for note in &output.notes {
        println!("{note}");
    }
    println!(
        "results: {0}/results.csv, summary: {0}/summary.json, plot: {0}/plot.png, config: {0}/config.json",
        dir.display()
    );
    Ok(())
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    std::fs::write(path, serde_json::to_string_pretty(value)?)
        .with_context(|| format!("writing {}", path.display()))
}
