//! `hri vision ...`: colour models, illumination and the evaluations of VISION.md.
//!
//! This file is long because `hri vision` has ten subcommands, each argument struct beside its handler;
//! what they compute is library code in hri-vision, hri-sim and hri-search.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use hri_vision::experiments::illumination::T2;
use hri_vision::{
    ChoiceParams, ClusterParams, ColourSpace, CornerParams, DetectorParams, Frame, Grey, Illumination,
    IlluminationSet, Judgement, LabelMap, LabelModels, LkParams, LookupTable, Pyramid, Selection,
    good_features, moving_clusters, track_pyramids,
};

/// Bootstrap visual learning.
#[derive(Subcommand, Debug)]
pub enum VisionCommand {
    /// Colour models: learn them from a labelled image, label images with them, judge the light.
    #[command(subcommand)]
    Colors(ColorsCommand),
    /// Each step against its Python reference on the same pixels (run scripts/vision-reference first): parity
    /// and speed side by side, one thread each.
    Bench(BenchArgs),
    /// Measure each recognition operator (every component alone and the merge) on validation images: its
    /// confusion matrix over the classes and its run time, written as the operator models the planner's
    /// LL-POMDPs read (`hri search experiment hierarchy --operators FILE`).
    Operators(OperatorsArgs),
    /// Learn layered object models from labelled images (`labels.csv` with `path,label,split`) and save them.
    Learn(LearnObjectsArgs),
    /// Recognise an image with learned object models: each component's and the merged class probabilities,
    /// printed and drawn as a bar chart.
    Recognize(RecognizeArgs),
    /// Track corners through a sequence of frames and report the moving clusters (candidate objects).
    Track(TrackArgs),
    /// ORB keypoints of an image (OpenCV's `ORB_create` conventions); with a second image, cross-checked
    /// Hamming matches, and with their homography (OpenCV FileStorage XML) repeatability and precision.
    Keypoints(KeypointsArgs),
    /// The synthetic-render check of bootstrap learning: in the simulated office an unknown object slides
    /// across the camera's view while another stands still; it must be learned from the motion (and the
    /// still one not) and recognised in a later frame where it stands elsewhere.
    MotionCheck(MotionCheckArgs),
    /// Run an evaluation protocol of VISION.md: writes results.csv, summary.json, plot.png, config.json.
    #[command(subcommand)]
    Eval(EvalCommand),
}

/// Arguments of `hri vision motion-check`.
#[derive(Args, Debug)]
pub struct MotionCheckArgs {
    /// The world whose map the camera stands in (default: the built-in office).
    #[arg(long, value_name = "FILE")]
    pub world: Option<PathBuf>,
    /// The room to stand in.
    #[arg(long, default_value = "room 1")]
    pub room: String,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the result as one JSON object on stdout, and nothing else there.
    #[arg(long)]
    pub json: bool,
}

/// What to do with colour models.
#[derive(Subcommand, Debug)]
pub enum ColorsCommand {
    /// Learn one model per label (bootstrap choice among 1-3 Gaussians and a histogram) and save them.
    Learn(LearnArgs),
    /// Label an image with learned models through the look-up table; writes a grey label PNG.
    Label(LabelArgs),
    /// Judge an image's light against stored ones: the same as one of them, or new.
    Illum(IllumArgs),
}

/// Arguments of `hri vision colors learn`.
#[derive(Args, Debug)]
pub struct LearnArgs {
    /// The image.
    pub image: PathBuf,
    /// Its label map: a grey PNG of the same size, 0 = unlabelled.
    #[arg(long)]
    pub labels: PathBuf,
    /// Colour space: rgb, hsv, lab or chromaticity.
    #[arg(long, default_value = "chromaticity")]
    pub space: String,
    /// Where the models go.
    #[arg(long, default_value = "models.json")]
    pub out: PathBuf,
}

/// Arguments of `hri vision colors label`.
#[derive(Args, Debug)]
pub struct LabelArgs {
    /// The models (from `colors learn`).
    #[arg(long)]
    pub models: PathBuf,
    /// The image to label.
    pub image: PathBuf,
    /// Where the label PNG goes (grey value = label).
    #[arg(long, default_value = "labels.png")]
    pub out: PathBuf,
    /// Bits per channel of the look-up table (7: 2 MB, 6: 256 kB).
    #[arg(long, default_value_t = 7)]
    pub bits: u32,
}

/// Arguments of `hri vision colors illum`.
#[derive(Args, Debug)]
pub struct IllumArgs {
    /// Images under the lights already known (one per light).
    #[arg(long = "known", required = true)]
    pub known: Vec<PathBuf>,
    /// The image to judge.
    pub image: PathBuf,
}

/// Arguments of `hri vision learn`.
#[derive(Args, Debug)]
pub struct LearnObjectsArgs {
    /// The dataset folder (`labels.csv` with `path,label,split`); default DATA/vision-data/caltech101-10.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The data root (default: $HRI_DATA, else the repository's small testdata/; pass the full corpus for real figures).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Comma-separated splits to learn from.
    #[arg(long, default_value = "train")]
    pub split: String,
    /// Where the models go.
    #[arg(long, default_value = "object-models.json")]
    pub out: PathBuf,
    /// Revise these models (from an earlier `hri vision learn`) with the images instead of learning anew:
    /// the images are encoded with the models' vocabulary and every component is refitted on its old
    /// training images and the new ones. Their classes must be the models' classes.
    #[arg(long, value_name = "MODELS")]
    pub revise: Option<PathBuf>,
}

/// Arguments of `hri vision recognize`.
#[derive(Args, Debug)]
pub struct RecognizeArgs {
    /// The image.
    pub image: PathBuf,
    /// The models (from `hri vision learn`).
    #[arg(long, default_value = "object-models.json")]
    pub models: PathBuf,
    /// Where the evidence chart goes.
    #[arg(long, default_value = "recognition.png")]
    pub plot: PathBuf,
}

/// Arguments of `hri vision operators`.
#[derive(Args, Debug)]
pub struct OperatorsArgs {
    /// The class being searched for (the LL-POMDP's target hypothesis).
    #[arg(long, default_value = "cup")]
    pub target: String,
    /// The dataset folder (`labels.csv` with `path,label,split`); default DATA/vision-data/caltech101-10.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The data root (default: $HRI_DATA, else the repository's small testdata/; pass the full corpus for real figures).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Pseudo-count added to every confusion cell before normalising (few validation images per class).
    #[arg(long, default_value_t = 0.1)]
    pub pseudo_count: f64,
    /// Where the operator models go.
    #[arg(long, default_value = "results/vision-operators/operators.json")]
    pub out: PathBuf,
}

/// Arguments of `hri vision bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// What scripts/vision-reference wrote.
    #[arg(long, default_value = "results/vision-reference")]
    pub reference: PathBuf,
}

/// Arguments of `hri vision track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// Frames in order (at least two).
    #[arg(required = true, num_args = 2..)]
    pub frames: Vec<PathBuf>,
    /// Corners to track.
    #[arg(long, default_value_t = 1000)]
    pub corners: usize,
    /// Where the last frame with the clusters' boxes drawn goes.
    #[arg(long, default_value = "tracks.png")]
    pub out: PathBuf,
}

/// Arguments of `hri vision keypoints`.
#[derive(Args, Debug)]
pub struct KeypointsArgs {
    /// The image.
    pub image: PathBuf,
    /// A second image to match against.
    pub second: Option<PathBuf>,
    /// Keypoints wanted.
    #[arg(long, default_value_t = 500)]
    pub features: usize,
    /// Pyramid levels.
    #[arg(long, default_value_t = 8)]
    pub levels: usize,
    /// FAST threshold.
    #[arg(long, default_value_t = 20)]
    pub fast_threshold: u8,
    /// The homography from the first image to the second (OpenCV FileStorage XML, as the Oxford data's
    /// `H1to3p.xml`): scores repeatability and matching precision.
    #[arg(long)]
    pub homography: Option<PathBuf>,
    /// Pixels within which a mapped point counts as the same.
    #[arg(long, default_value_t = 3.0)]
    pub tolerance: f64,
    /// The (last) image with its keypoints drawn: matched ones green (red where the homography says the
    /// match is wrong), the others grey.
    #[arg(long, default_value = "keypoints.png")]
    pub out: PathBuf,
    /// Print the keypoints, descriptors (hex), matches and scores as one JSON object on stdout, and nothing
    /// else there (the summary lines go to stderr).
    #[arg(long)]
    pub json: bool,
    /// Also write that JSON object to this file.
    #[arg(long, value_name = "FILE")]
    pub save: Option<PathBuf>,
}

/// Which protocol.
#[derive(Subcommand, Debug)]
pub enum EvalCommand {
    /// T1: layered object models on caltech101-10 (train on train, measure on val): accuracy, components, bootstrap learning.
    T1(T1Args),
    /// T2: colour-model choice, illumination change detection, adaptation and false alarms (MLS tiles).
    T2(T2Args),
    /// T3: tracking parity and speed against OpenCV (run scripts/vision-reference first), moving clusters on vtest.
    T3(T3Args),
}

/// Arguments of `hri vision eval t1`.
#[derive(Args, Debug)]
pub struct T1Args {
    /// The dataset folder (`labels.csv` with `path,label,split`); default DATA/vision-data/caltech101-10.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The data root (default: $HRI_DATA, else the repository's small testdata/; pass the full corpus for real figures).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Comma-separated splits to train on.
    #[arg(long, default_value = "train")]
    pub train_split: String,
    /// Comma-separated splits to measure on.
    #[arg(long, default_value = "val")]
    pub eval_split: String,
    /// Output folder (default results/vision-t1).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `hri vision eval t3`.
#[derive(Args, Debug)]
pub struct T3Args {
    /// What scripts/vision-reference wrote (opencv.json and the grey images).
    #[arg(long, default_value = "results/vision-reference")]
    pub reference: PathBuf,
    /// The data root, for the vtest frames (default: $HRI_DATA, else the repository's testdata/, which has
    /// only 12 of the 100 frames T3 reads: pass the full corpus).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output folder (default results/vision-t3).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `hri vision eval t2`.
#[derive(Args, Debug)]
pub struct T2Args {
    /// The MLS folder (`illuminations.csv`, `images/`, `labels/`); default DATA/vision-data/mls-colorchecker-illum.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The data root, also for the same-light frames of opencv-samples (default: $HRI_DATA, else the
    /// repository's testdata/, which holds every file T2 reads).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output folder (default results/vision-t2).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Adaptation by matching regions: weight of the squared brightness difference against the
    /// chromaticity ones when patches are matched to regions of the new frame.
    #[arg(long, default_value_t = hri_vision::MatchParams::default().brightness_weight)]
    pub brightness_weight: f64,
    /// Adaptation by matching regions: a candidate region fills at least this fraction of its bounding box.
    #[arg(long, default_value_t = hri_vision::MatchParams::default().min_fill)]
    pub min_fill: f64,
}

pub fn run(command: VisionCommand) -> Result<()> {
    match command {
        VisionCommand::Colors(ColorsCommand::Learn(args)) => colors_learn(&args),
        VisionCommand::Colors(ColorsCommand::Label(args)) => colors_label(&args),
        VisionCommand::Colors(ColorsCommand::Illum(args)) => colors_illum(&args),
        VisionCommand::Track(args) => track(&args),
        VisionCommand::Keypoints(args) => keypoints(&args),
        VisionCommand::MotionCheck(args) => motion_check(&args),
        VisionCommand::Bench(args) => bench(&args),
        VisionCommand::Operators(args) => operators(&args),
        VisionCommand::Learn(args) => learn_objects(&args),
        VisionCommand::Recognize(args) => recognize(&args),
        VisionCommand::Eval(EvalCommand::T1(args)) => eval_t1(&args),
        VisionCommand::Eval(EvalCommand::T2(args)) => eval_t2(&args),
        VisionCommand::Eval(EvalCommand::T3(args)) => eval_t3(&args),
    }
}

fn parse_space(name: &str) -> Result<ColourSpace> {
    ColourSpace::ALL
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| anyhow::anyhow!("--space `{name}`: use rgb, hsv, lab or chromaticity"))
}

fn colors_learn(args: &LearnArgs) -> Result<()> {
    let space = parse_space(&args.space)?;
    let frame = Frame::read(&args.image)?;
    let labels = LabelMap::read(&args.labels)?;
    if (labels.width, labels.height) != (frame.width, frame.height) {
        bail!(
            "{}: the label map is {}x{} but the image is {}x{}; they must be the same size",
            args.labels.display(),
            labels.width,
            labels.height,
            frame.width,
            frame.height
        );
    }
    let mut samples: Vec<(u8, Vec<[u8; 3]>)> = Vec::new();
    for (l, p) in labels.labels.iter().zip(&frame.pixels) {
        if *l == 0 {
            continue;
        }
        match samples.iter_mut().find(|s| s.0 == *l) {
            Some(s) => s.1.push(*p),
            None => samples.push((*l, vec![*p])),
        }
    }
    samples.sort_by_key(|s| s.0);
    if samples.is_empty() {
        bail!("{}: no labelled pixels (every value is 0)", args.labels.display());
    }
    println!(
        "learning {} labels in {} space ({} pixels)...",
        samples.len(),
        space.name(),
        frame.pixels.len()
    );
    let models = LabelModels::fit(space, &samples, &Selection::Bootstrap(ChoiceParams::default()))?;
    println!(
        "{:>6} {:>8} {:>16}  out-of-bag log-likelihood per candidate (mean ± sd)",
        "label", "pixels", "chosen"
    );
    for ((label, px), choice) in samples.iter().zip(&models.choices) {
        let scores: Vec<String> =
            choice.scores.iter().map(|c| format!("{} {:.2}±{:.2}", c.kind.name(), c.mean, c.sd)).collect();
        println!("{label:>6} {:>8} {:>16}  {}", px.len(), choice.chosen.name(), scores.join(", "));
    }
    models.write(&args.out)?;
    println!("models: {}", args.out.display());
    Ok(())
}

fn colors_label(args: &LabelArgs) -> Result<()> {
    let models = LabelModels::read(&args.models)?;
    let frame = Frame::read(&args.image)?;
    let t0 = std::time::Instant::now();
    let lut = LookupTable::build(&models, args.bits)?;
    let built = t0.elapsed();
    let rgb: Vec<u8> = frame.pixels.iter().flatten().copied().collect();
    let mut out = Vec::new();
    let t1 = std::time::Instant::now();
    lut.label_into(&rgb, &mut out);
    let labelled = t1.elapsed();
    LabelMap { width: frame.width, height: frame.height, labels: out.clone() }.write(&args.out)?;
    println!(
        "{}x{} labelled in {:.3} ms (table of {} bits per channel built in {:.0} ms)",
        frame.width,
        frame.height,
        labelled.as_secs_f64() * 1e3,
        args.bits,
        built.as_secs_f64() * 1e3
    );
    for l in &models.labels {
        let n = out.iter().filter(|x| *x == l).count();
        println!("label {l:>3}: {:>5.1}%", 100.0 * n as f64 / out.len().max(1) as f64);
    }
    println!("labels: {}", args.out.display());
    Ok(())
}

fn colors_illum(args: &IllumArgs) -> Result<()> {
    let params = DetectorParams::default();
    let mut set = IlluminationSet::new(params.clone())?;
    for path in &args.known {
        let frame = Frame::read(path)?;
        set.lights.push(Illumination::learn(&path.display().to_string(), &frame, None, Vec::new(), &params)?);
    }
    let frame = Frame::read(&args.image)?;
    let distances = set.distances(&frame)?;
    println!("{:<50} {:>10} {:>10}", "known light", params.distance.name(), "threshold");
    for (l, d) in set.lights.iter().zip(&distances) {
        println!("{:<50} {d:>10.4} {:>10.4}", l.name, l.threshold);
    }
    match set.judge(&frame)? {
        Judgement::Known { index, distance } => {
            println!(
                "{}: known light, {} (distance {distance:.4})",
                args.image.display(),
                set.lights[index].name
            )
        }
        Judgement::New { nearest, distance } => println!(
            "{}: a new light (nearest {}, distance {distance:.4} above its threshold)",
            args.image.display(),
            set.lights[nearest].name
        ),
    }
    Ok(())
}

fn learn_objects(args: &LearnObjectsArgs) -> Result<()> {
    let data = match &args.dataset {
        Some(d) => d.clone(),
        None => crate::data::vision_root(args.data.as_deref())?.join("vision-data/caltech101-10"),
    };
    let splits: Vec<&str> = args.split.split(',').map(str::trim).collect();
    let images: Vec<_> = hri_vision::objects::read_labels(&data)?
        .into_iter()
        .filter(|i| splits.contains(&i.split.as_str()))
        .collect();
    if images.is_empty() {
        bail!("no image of split `{}` in {}/labels.csv", args.split, data.display());
    }
    let t0 = std::time::Instant::now();
    let models = match &args.revise {
        Some(path) => {
            let mut models = hri_vision::ObjectModels::read(path)?;
            let y: Vec<usize> = images
                .iter()
                .map(|i| {
                    models.classes.iter().position(|c| *c == i.label).with_context(|| {
                        format!(
                            "{}: class `{}` is not one of the models' ({}); learn anew to add a class",
                            i.path.display(),
                            i.label,
                            models.classes.join(", ")
                        )
                    })
                })
                .collect::<Result<_>>()?;
            eprintln!("[{:>6.1} s] features of {} new images...", t0.elapsed().as_secs_f64(), images.len());
            let features: Vec<_> = images
                .iter()
                .map(|i| {
                    hri_vision::objects::raw_features(&i.path, &models.params)
                        .map(|r| models.vocabulary.encode(&r))
                })
                .collect::<std::result::Result<_, _>>()?;
            eprintln!("[{:>6.1} s] revising...", t0.elapsed().as_secs_f64());
            models.revise(&features, &y)?;
            models
        }
        None => {
            let params = hri_vision::objects::ObjectParams::default();
            let (models, _, _) =
                hri_vision::experiments::recognition::learn_models(&images, &params, &|stage| {
                    eprintln!("[{:>6.1} s] {stage}...", t0.elapsed().as_secs_f64())
                })?;
            models
        }
    };
    println!(
        "{} images ({} training images in the models), {} classes: {}",
        images.len(),
        models.components.first().map_or(0, |c| c.loo_probabilities.len()),
        models.classes.len(),
        models.classes.join(", ")
    );
    for (name, (c, w)) in
        hri_vision::objects::COMPONENTS.iter().zip(models.components.iter().zip(&models.weights))
    {
        println!("{name:<22} leave-one-out accuracy {:.3}, merge weight {w}", c.loo_accuracy);
    }
    let per_class = models.subcategories.per_class(models.classes.len());
    let split: Vec<String> = models
        .classes
        .iter()
        .zip(&per_class)
        .filter(|(_, n)| **n > 1)
        .map(|(c, n)| format!("{c} {n}"))
        .collect();
    println!(
        "sub-category models: {} for {} classes{}",
        per_class.iter().sum::<usize>(),
        models.classes.len(),
        if split.is_empty() { String::new() } else { format!(" (split: {})", split.join(", ")) }
    );
    models.write(&args.out)?;
    println!("object models: {}", args.out.display());
    Ok(())
}

fn recognize(args: &RecognizeArgs) -> Result<()> {
    let models = hri_vision::ObjectModels::read(&args.models)?;
    let r = models.recognise_file(&args.image)?;
    let best = (0..models.classes.len()).max_by(|&a, &b| r.merged[a].total_cmp(&r.merged[b])).unwrap_or(0);
    print!("{:<14}", "class");
    for name in hri_vision::objects::COMPONENTS {
        print!(" {name:>21}");
    }
    println!(" {:>10}", "merged");
    for (i, class) in models.classes.iter().enumerate() {
        print!("{class:<14}");
        for c in &r.components {
            print!(" {:>21.3}", c[i]);
        }
        println!(" {:>10.3}{}", r.merged[i], if i == best { "  <-" } else { "" });
    }
    println!("{}: {} (merged probability {:.3})", args.image.display(), models.classes[best], r.merged[best]);
    let mut series: Vec<(String, Vec<f64>)> = hri_vision::objects::COMPONENTS
        .iter()
        .zip(&r.components)
        .map(|(n, p)| (n.to_string(), p.clone()))
        .collect();
    series.push(("merged".into(), r.merged.clone()));
    crate::plot::write_bars(
        &args.plot,
        &format!("{}: per-component and merged evidence", args.image.display()),
        &models.classes,
        &series,
    )?;
    println!("evidence chart: {}", args.plot.display());
    Ok(())
}

fn operators(args: &OperatorsArgs) -> Result<()> {
    use hri_search::{DecisionRewards, Operator, OperatorModels, RoiPolicy};
    // Before the long evaluation: the operators are made from its counts at the end.
    if !(args.pseudo_count >= 0.0 && args.pseudo_count.is_finite()) {
        bail!("--pseudo-count {} must be a non-negative number", args.pseudo_count);
    }
    let mut config =
        hri_vision::experiments::recognition::T1::standard(&crate::data::vision_root(args.data.as_deref())?);
    if let Some(d) = &args.dataset {
        config.data = d.clone();
    }
    config.bootstrap_rounds = 0;
    let t0 = std::time::Instant::now();
    let (summary, _) =
        config.run(&|stage| eprintln!("[{:>6.1} s] {stage}...", t0.elapsed().as_secs_f64()))?;
    let target = summary.classes.iter().position(|c| *c == args.target).with_context(|| {
        format!("--target `{}` is not a class; the classes are {}", args.target, summary.classes.join(", "))
    })?;
    let counts = |m: &[Vec<usize>]| -> Vec<Vec<f64>> {
        m.iter().map(|row| row.iter().map(|&v| v as f64).collect()).collect()
    };
    let mut ops: Vec<Operator> = Vec::new();
    let components = summary.component_confusions.iter().zip(&summary.component_seconds);
    for ((name, m), (_, secs)) in components {
        ops.push(Operator::from_counts(name, *secs, summary.classes.clone(), &counts(m), args.pseudo_count)?);
    }
    let merged = counts(&summary.confusion);
    ops.push(Operator::from_counts(
        "merged",
        summary.merged_seconds,
        summary.classes.clone(),
        &merged,
        args.pseudo_count,
    )?);
    let models =
        OperatorModels { hypotheses: summary.classes.clone(), target, operators: ops, once_per_roi: false };
    models.check()?;
    if let Some(dir) = args.out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    models.write(&args.out)?;
    println!("\n{:<22} {:>10} {:>12} {:>14}", "operator", "ms/image", "accuracy", "P(target|target)");
    for (op, m) in models
        .operators
        .iter()
        .zip(summary.component_confusions.iter().map(|c| &c.1).chain([&summary.confusion]))
    {
        let right: usize = (0..m.len()).map(|i| m[i][i]).sum();
        let total: usize = m.iter().flatten().sum();
        println!(
            "{:<22} {:>10.2} {:>12.3} {:>14.3}",
            op.name,
            op.cost_s * 1e3,
            right as f64 / total.max(1) as f64,
            op.confusion[target][target]
        );
    }
    // The planner's LL-POMDP over these operators, with a uniform prior: what it would do.
    let prior = vec![1.0 / models.hypotheses.len() as f64; models.hypotheses.len()];
    let policy = RoiPolicy::solve(&models, &DecisionRewards::default(), &prior, 0.05)?;
    let (tp, fp) = policy.detection_rates();
    let (ct, co) = policy.expected_costs();
    println!(
        "\nLL-POMDP (uniform prior, target `{}`): declares the target with probability {tp:.3} when it is there and {fp:.3} when not; expected operator time {:.1} ms (target) / {:.1} ms (other)",
        args.target,
        ct * 1e3,
        co * 1e3
    );
    println!("operator models: {}", args.out.display());
    Ok(())
}

fn bench(args: &BenchArgs) -> Result<()> {
    let rows = hri_vision::bench::reference_bench(&args.reference)?;
    println!(
        "{:<13} {:<44} {:>10} {:>11} {:>11} {:>8}  parity metric",
        "step", "case", "parity", "ours ms", "ref ms", "ratio"
    );
    for r in &rows {
        println!(
            "{:<13} {:<44} {:>10.4} {:>11.2} {:>11.2} {:>8.2}  {} vs {}",
            r.step,
            r.case,
            r.value,
            r.ours_s * 1e3,
            r.reference_s * 1e3,
            r.ratio(),
            r.metric,
            r.reference
        );
    }
    println!("(ratio = our time / the reference's, one thread each; below 1 we are faster)");
    Ok(())
}

fn keypoints(args: &KeypointsArgs) -> Result<()> {
    use hri_vision::orb::{
        Orb, OrbParams, descriptor_to_hex, match_descriptors, match_is_right, match_precision, repeatability,
    };
    let params = OrbParams {
        features: args.features,
        levels: args.levels,
        fast_threshold: args.fast_threshold,
        ..OrbParams::default()
    };
    params.check()?;
    // With --json, stdout holds the JSON object only.
    let say = |line: String| {
        if args.json { eprintln!("{line}") } else { println!("{line}") }
    };
    // Read the homography first, so that a bad file fails before any work.
    let homography =
        args.homography.as_ref().map(|p| hri_vision::Homography::read_opencv_xml(p)).transpose()?;
    let detect = |path: &Path| -> Result<(Grey, Orb, f64)> {
        let img = Grey::read(path)?;
        let t = std::time::Instant::now();
        let orb = Orb::detect(&img, &params)?;
        Ok((img, orb, t.elapsed().as_secs_f64()))
    };
    let (first, o1, t1) = detect(&args.image)?;
    let per_level = |o: &Orb| {
        let mut n = vec![0usize; params.levels];
        for k in &o.keypoints {
            n[k.level] += 1;
        }
        n.iter().map(|c| c.to_string()).collect::<Vec<_>>().join("/")
    };
    say(format!(
        "{}: {}x{}, {} keypoints (per level {}) in {:.2} ms",
        args.image.display(),
        first.width,
        first.height,
        o1.keypoints.len(),
        per_level(&o1),
        1e3 * t1
    ));
    let mut json = serde_json::json!({ "image": args.image, "keypoints": o1.keypoints,
        "descriptors": o1.descriptors.iter().map(descriptor_to_hex).collect::<Vec<_>>() });
    let (last_path, drawn, marks) = match &args.second {
        None => (args.image.clone(), o1.keypoints.clone(), vec![]),
        Some(path) => {
            let (second, o2, t2) = detect(path)?;
            say(format!(
                "{}: {}x{}, {} keypoints (per level {}) in {:.2} ms",
                path.display(),
                second.width,
                second.height,
                o2.keypoints.len(),
                per_level(&o2),
                1e3 * t2
            ));
            let m = match_descriptors(&o1.descriptors, &o2.descriptors, true);
            let median = {
                let mut d: Vec<u32> = m.iter().map(|x| x.distance).collect();
                d.sort_unstable();
                d.get(d.len() / 2).copied().unwrap_or(0)
            };
            say(format!("{} cross-checked Hamming matches (median distance {median} bits of 256)", m.len()));
            let mut right = vec![true; m.len()];
            if let (Some(h_path), Some(h)) = (&args.homography, &homography) {
                let rep = repeatability(
                    &o1.keypoints,
                    &o2.keypoints,
                    h,
                    second.width,
                    second.height,
                    args.tolerance,
                );
                let precision = match_precision(&o1.keypoints, &o2.keypoints, &m, h, args.tolerance);
                for (r, x) in right.iter_mut().zip(&m) {
                    *r = match_is_right(&o1.keypoints, &o2.keypoints, x, h, args.tolerance);
                }
                say(format!(
                    "through {}: repeatability {:.3}, matching precision {:.3} ({} of {} within {} px)",
                    h_path.display(),
                    rep,
                    precision,
                    right.iter().filter(|r| **r).count(),
                    m.len(),
                    args.tolerance
                ));
                json["repeatability"] = serde_json::json!(rep);
                json["precision"] = serde_json::json!(precision);
            }
            json["second"] = serde_json::json!({ "image": path, "keypoints": o2.keypoints,
                "descriptors": o2.descriptors.iter().map(descriptor_to_hex).collect::<Vec<_>>() });
            json["matches"] = serde_json::json!(m);
            let marks: Vec<(usize, bool)> = m.iter().zip(&right).map(|(x, r)| (x.train, *r)).collect();
            (path.clone(), o2.keypoints, marks)
        }
    };
    let mut frame = Frame::read(&last_path)?;
    let mark = |frame: &mut Frame, k: &hri_vision::Keypoint, colour: [u8; 3]| {
        let r = (k.size / 8.0).max(2.0);
        frame.draw_box([k.x - r, k.y - r, k.x + r, k.y + r], colour);
    };
    for k in &drawn {
        mark(&mut frame, k, if args.second.is_some() { [160, 160, 160] } else { [0, 255, 0] });
    }
    for &(i, ok) in &marks {
        if let Some(k) = drawn.get(i) {
            mark(&mut frame, k, if ok { [0, 255, 0] } else { [255, 0, 0] });
        }
    }
    frame.write(&args.out)?;
    say(format!("drawn: {}", args.out.display()));
    if let Some(path) = &args.save {
        std::fs::write(path, serde_json::to_string(&json)?)
            .with_context(|| format!("writing {}", path.display()))?;
        say(format!("keypoints: {}", path.display()));
    }
    if args.json {
        println!("{json}");
    }
    Ok(())
}

fn track(args: &TrackArgs) -> Result<()> {
    let params = LkParams::default();
    let first = Grey::read(&args.frames[0])?;
    let start = good_features(&first, &CornerParams { max_corners: args.corners, ..CornerParams::default() });
    let mut pts = start.clone();
    let mut alive = vec![true; pts.len()];
    let mut prev = Pyramid::new(&first, &params);
    let bar = crate::experiment::progress_bar(args.frames.len() - 1, "frames");
    for path in &args.frames[1..] {
        let img = Grey::read(path)?;
        if (img.width, img.height) != (first.width, first.height) {
            bail!(
                "{}: {}x{}, but the first frame is {}x{}",
                path.display(),
                img.width,
                img.height,
                first.width,
                first.height
            );
        }
        let next = Pyramid::new(&img, &params);
        for (k, t) in track_pyramids(&prev, &next, &pts, &params).into_iter().enumerate() {
            alive[k] &= t.found;
            pts[k] = t.next;
        }
        prev = next;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let keep: Vec<usize> = (0..pts.len()).filter(|&k| alive[k]).collect();
    let s: Vec<[f32; 2]> = keep.iter().map(|&k| start[k]).collect();
    let e: Vec<[f32; 2]> = keep.iter().map(|&k| pts[k]).collect();
    let clusters = moving_clusters(&s, &e, args.frames.len() - 1, &ClusterParams::default());
    println!(
        "{} corners, {} tracked through {} frames, {} moving clusters",
        start.len(),
        s.len(),
        args.frames.len(),
        clusters.len()
    );
    for (i, c) in clusters.iter().enumerate() {
        println!(
            "cluster {i}: {} tracks, velocity ({:.2}, {:.2}) px/frame, region x {:.0}..{:.0}, y {:.0}..{:.0}",
            c.tracks.len(),
            c.velocity[0],
            c.velocity[1],
            c.region[0],
            c.region[2],
            c.region[1],
            c.region[3]
        );
    }
    // The last frame with the tracked points (green) and each cluster's box (red).
    let mut last = Frame::read(args.frames.last().context("no frames")?)?;
    for p in &e {
        last.put(p[0], p[1], [0, 255, 0]);
    }
    for c in &clusters {
        last.draw_box(c.region, [255, 0, 0]);
    }
    last.write(&args.out)?;
    println!("tracks and clusters drawn on the last frame: {}", args.out.display());
    Ok(())
}

fn eval_t1(args: &T1Args) -> Result<()> {
    let mut config =
        hri_vision::experiments::recognition::T1::standard(&crate::data::vision_root(args.data.as_deref())?);
    if let Some(d) = &args.dataset {
        config.data = d.clone();
    }
    let split =
        |s: &str| s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect::<Vec<_>>();
    config.train_splits = split(&args.train_split);
    config.eval_splits = split(&args.eval_split);
    let t0 = std::time::Instant::now();
    let (summary, output) =
        config.run(&|stage| eprintln!("[{:>6.1} s] {stage}...", t0.elapsed().as_secs_f64()))?;
    println!("\n{:<14} {:>7} {:>8}", "class", "images", "recall");
    for (c, n, r) in &summary.per_class {
        println!("{c:<14} {n:>7} {r:>8.3}");
    }
    println!("\nconfusion (rows: truth, columns: predicted, in the order above)");
    for row in &summary.confusion {
        println!("{}", row.iter().map(|v| format!("{v:>4}")).collect::<String>());
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/vision-t1"));
    let mut names: Vec<&str> = vec!["merged", "majority_vote"];
    names.extend(hri_vision::objects::COMPONENTS);
    finish_eval(
        &output,
        &summary,
        &dir,
        "T1 on caltech101-10 (val)",
        "component (0: merged and vote; 1..: each alone) / labels in use",
        &[("accuracy", "accuracy", &names), ("bootstrap learning", "accuracy", &["bootstrap_learning"])],
    )
}

fn eval_t2(args: &T2Args) -> Result<()> {
    let mut config = T2::standard(&crate::data::vision_root(args.data.as_deref())?);
    if let Some(d) = &args.dataset {
        config.data = d.clone();
    }
    config.matching.brightness_weight = args.brightness_weight;
    config.matching.min_fill = args.min_fill;
    config.matching.check()?;
    eprintln!("T2 on {} ...", config.data.display());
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
    finish_eval(
        &output,
        &summary,
        &dir,
        "T2 on the MLS tiles (x: tile index, as in summary.json)",
        "tile",
        &[
            (
                "relabelling patches 7-18 from the known objects only",
                "class-balanced accuracy",
                &[
                    "none",
                    "channel_gain",
                    "linear",
                    "cross_validated",
                    "cross_validated_em",
                    "matched_regions",
                ],
            ),
            (
                "model choice under the same light",
                "class-balanced accuracy",
                &["model_choice", "anchor_one_gaussian"],
            ),
        ],
    )
}

fn eval_t3(args: &T3Args) -> Result<()> {
    let config = hri_vision::experiments::tracking::T3::standard(
        &crate::data::vision_root(args.data.as_deref())?,
        &args.reference,
    );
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
    if !summary.orb.is_empty() {
        println!(
            "\n{:<12} {:>9} {:>15} {:>15} {:>10} {:>10}",
            "ORB image", "keypoints", "OpenCV's found", "ours in theirs", "ours ms", "OpenCV ms"
        );
        for p in &summary.orb {
            println!(
                "{:<12} {:>9} {:>14.1}% {:>14.1}% {:>10.2} {:>10.2}",
                p.name,
                p.keypoints,
                100.0 * p.opencv_found,
                100.0 * p.ours_found,
                1e3 * p.seconds,
                1e3 * p.opencv_seconds
            );
        }
    }
    println!("\n{:>6} {:>8} {:>8} {:>9}", "frame", "tracks", "moving", "clusters");
    for (f, n, m, c) in &summary.windows {
        println!("{f:>6} {n:>8} {:>7.1}% {c:>9}", 100.0 * m);
    }
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/vision-t3"));
    finish_eval(
        &output,
        &summary,
        &dir,
        "T3: motion candidates on vtest (x: first frame of the 10-frame window)",
        "frame",
        &[
            ("fraction of tracked points moving", "fraction", &["moving_fraction"]),
            ("moving clusters", "clusters", &["clusters"]),
        ],
    )
}

/// A panel of an evaluation's plot: title, y label, series.
type PanelSpec<'a> = (&'a str, &'a str, &'a [&'a str]);

/// What every `hri vision eval` ends with: results.csv, config.json, summary.json and plot.png in `dir`, then
/// the notes and where everything went.
fn finish_eval(
    output: &hri_report::ExperimentOutput,
    summary: &impl serde::Serialize,
    dir: &Path,
    title: &str,
    x_label: &str,
    panels: &[PanelSpec<'_>],
) -> Result<()> {
    output.write(dir).with_context(|| format!("writing {}", dir.display()))?;
    write_json(&dir.join("summary.json"), summary)?;
    let panels: Vec<crate::plot::Panel<'_>> = panels
        .iter()
        .map(|(title, y, names)| crate::plot::Panel {
            title: title.to_string(),
            y_label: y.to_string(),
            series: names.iter().map(|n| (n.to_string(), output.series(n))).collect(),
            log_y: false,
        })
        .collect();
    crate::plot::write_plot(&dir.join("plot.png"), title, x_label, &panels)?;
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

fn motion_check(args: &MotionCheckArgs) -> Result<()> {
    use hri_sim::synthetic::{MotionCheckParams, motion_bootstrap_check};
    let world = match &args.world {
        Some(path) => hri_sim::World::read(path, 1)
            .with_context(|| format!("loading the world {} (--world)", path.display()))?,
        None => hri_sim::World::office(1).context("building the built-in office")?,
    };
    let params =
        MotionCheckParams { room: args.room.clone(), seed: args.seed, ..MotionCheckParams::default() };
    let c = motion_bootstrap_check(&world, &params).with_context(|| format!("--room {}", args.room))?;
    if args.json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        println!(
            "{} slides across the view ({} frames, {:.2} m each) past a still {}, in {}",
            params.moving.class, params.frames, params.step_m, params.still.class, params.room
        );
        println!(
            "tracks followed: {} ({} moving); objects learned: {}",
            c.tracks, c.moving_tracks, c.learned
        );
        println!(
            "learned object vs its true pixels: IoU {:.2}; the still {} learned: {}",
            c.learned_iou,
            params.still.class,
            if c.still_object_learned { "yes" } else { "no" }
        );
        println!(
            "later, standing elsewhere: recognised pixels {:.0}% its own, {:.0}% of its pixels found (centre column {:.1}, true {:.1})",
            100.0 * c.later_precision,
            100.0 * c.later_recall,
            c.later_columns.1,
            c.later_columns.0
        );
    }
    if !c.passed() {
        bail!(
            "the check failed: the moving object must be learned (IoU >= 0.5), the still one not, and recognised later with precision and recall >= 0.8"
        );
    }
    if !args.json {
        println!("passed");
    }
    Ok(())
}
