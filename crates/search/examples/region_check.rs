//! On the 5x5 training region itself: exact vs convolutional vs greedy, actions to each accuracy.
//! `cargo run --release -p hri-search --example region_check TRIALS`; `DETECTION=0.9,0.6` sets the sensor's
//! detection rates by distance (and so its range).
use hri_nav::OccupancyGrid;
use hri_search::experiments::kernel::KernelExperiment;
use hri_search::*;
use std::time::Duration;

fn main() -> Result<()> {
    let trials: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let mut cfg = KernelExperiment { trials, size: 5, ..KernelExperiment::default() };
    if let Ok(det) = std::env::var("DETECTION") {
        let rates: std::result::Result<Vec<f64>, _> = det.split(',').map(|x| x.trim().parse()).collect();
        let rates = rates.map_err(|e| Error::Param {
            field: "DETECTION",
            message: format!("{det:?}: {e}; give comma-separated probabilities"),
        })?;
        cfg.sensor = SensorModel::by_distance(rates, cfg.sensor.false_positive)?;
    }
    let scene = SceneMap::new(OccupancyGrid::free(5, 5, 1.0)?, cfg.sensor.clone())?;
    let exact = ExactScenePolicy::solve(
        &scene,
        &cfg.problem,
        cfg.solve_precision,
        cfg.solve_trials,
        Duration::from_secs(300),
    )?;
    let learned = PolicyKernel::learn(&exact, &cfg.problem, &cfg.fit)?;
    let mut policies: Vec<Box<dyn ScenePolicy>> = vec![
        Box::new(exact),
        Box::new(ConvolutionalPolicy {
            kernel: learned.kernel,
            travel: TravelWeighting::NONE,
            visible_only: false,
        }),
        Box::new(GreedyInfoGain { travel: TravelWeighting::NONE }),
    ];
    for p in policies.iter_mut() {
        let runs: Vec<_> =
            (0..trials).map(|i| cfg.trial(&scene, p.as_mut(), i as u64)).collect::<Result<_>>()?;
        let mean = |l: usize| runs.iter().map(|r| r.actions[l]).sum::<f64>() / runs.len() as f64;
        let corr = |l: usize| runs.iter().map(|r| r.correct[l]).sum::<f64>() / runs.len() as f64;
        println!(
            "{:>14}: @0.6 {:.2} @0.8 {:.2} @0.95 {:.2} correct@0.95 {:.3}",
            p.name(),
            mean(0),
            mean(4),
            mean(7),
            corr(7)
        );
    }
    Ok(())
}
