//! amcl on the shipped office map: a robot drives through every room for ten simulated minutes with noisy
//! odometry and a noisy laser; the estimate must stay within 0.2 m and 10 degrees, and a filter started from
//! a wrong pose with a spread cloud must find the robot.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use hri_nav::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn office() -> (OccupancyGrid, MapLayout) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/office");
    let grid = read_map(dir.join("office.yaml")).unwrap();
    let layout = MapLayout::read(dir.join("office.layout.yaml")).unwrap();
    (grid, layout)
}

/// The robot's tour: A* paths between the rooms' centres, in world coordinates.
fn tour(grid: &OccupancyGrid, layout: &MapLayout) -> Vec<(f64, f64)> {
    let centre = |name: &str| {
        let r = layout.room(name).unwrap();
        let c = r.cells;
        Cell::new((c.x0 + c.x1) / 2, (c.y0 + c.y1) / 2)
    };
    let stops = ["room 1", "room 2", "room 5", "room 4", "room 3", "room 1"].map(centre);
    let mut points = Vec::new();
    for w in stops.windows(2) {
        let path = astar(grid, w[0], w[1]).expect("the office's rooms are connected");
        points.extend(path.cells.iter().map(|c| grid.cell_center(*c)));
    }
    points
}

struct Run {
    max_error_m: f64,
    max_error_deg: f64,
    final_error_m: f64,
    updates: usize,
}

/// Drives the tour for `seconds` at 10 Hz from the tour's start, filtering with `amcl`; errors are measured
/// from `settle` seconds on.
fn drive(grid: &OccupancyGrid, amcl: &mut Amcl, seconds: f64, settle: f64, seed: u64) -> Run {
    let points = tour(grid, &office().1);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (x0, y0) = points[0];
    let mut truth = Pose2 { x: x0, y: y0, yaw: 0.0 };
    let mut odom = truth;
    let mut target = 1usize;
    let (dt, mut t) = (0.1, 0.0);
    let mut run = Run { max_error_m: 0.0, max_error_deg: 0.0, final_error_m: 0.0, updates: 0 };
    let mut step = 0usize;
    while t < seconds {
        // Follow the tour: aim 0.3 m ahead, turn at up to 1.5 rad/s, go at 0.5 m/s when facing the aim.
        while target + 1 < points.len()
            && ((points[target].0 - truth.x).powi(2) + (points[target].1 - truth.y).powi(2)).sqrt() < 0.3
        {
            target += 1;
        }
        if target + 1 >= points.len() {
            target = 1;
        }
        let (ax, ay) = points[target];
        let err = wrap_angle((ay - truth.y).atan2(ax - truth.x) - truth.yaw);
        let w = err.clamp(-1.5, 1.5);
        let v = 0.5 * err.cos().max(0.0);
        let (d_trans, d_rot) = (v * dt, w * dt);
        truth.x += d_trans * (truth.yaw + d_rot / 2.0).cos();
        truth.y += d_trans * (truth.yaw + d_rot / 2.0).sin();
        truth.yaw = wrap_angle(truth.yaw + d_rot);
        // Odometry: 5% translation noise, rotation noise growing with the turn, and a slow heading drift.
        let o_trans = d_trans * (1.0 + sample_normal(&mut rng, 0.05));
        let o_rot = d_rot + sample_normal(&mut rng, 0.05 * d_rot.abs() + 0.002);
        odom.x += o_trans * (odom.yaw + o_rot / 2.0).cos();
        odom.y += o_trans * (odom.yaw + o_rot / 2.0).sin();
        odom.yaw = wrap_angle(odom.yaw + o_rot);
        t += dt;
        step += 1;
        if step.is_multiple_of(4) {
            let mut scan = simulate_scan(grid, truth, 180, -std::f64::consts::PI, std::f64::consts::TAU, 8.0);
            scan.ranges.iter_mut().for_each(|r| {
                if *r < 8.0 {
                    *r = (*r + sample_normal(&mut rng, 0.02)).max(0.0);
                }
            });
            if amcl.update(odom, Some(&scan)) && t >= settle {
                let e = amcl.estimate().pose;
                let d = ((e.x - truth.x).powi(2) + (e.y - truth.y).powi(2)).sqrt();
                run.max_error_m = run.max_error_m.max(d);
                run.max_error_deg = run.max_error_deg.max(wrap_angle(e.yaw - truth.yaw).abs().to_degrees());
                run.final_error_m = d;
                run.updates += 1;
            }
        }
    }
    run
}

fn start_pose(grid: &OccupancyGrid) -> Pose2 {
    let (x, y) = tour(grid, &office().1)[0];
    Pose2 { x, y, yaw: 0.0 }
}

#[test]
fn the_pose_error_stays_small_over_ten_simulated_minutes() {
    let (grid, _) = office();
    let start = start_pose(&grid);
    let initial =
        PoseEstimate { pose: start, covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]] };
    let mut amcl = Amcl::new(&grid, AmclParams::default(), initial, 7).unwrap();
    let run = drive(&grid, &mut amcl, 600.0, 0.0, 11);
    eprintln!("10 min: {} updates, max {:.3} m, {:.2} deg", run.updates, run.max_error_m, run.max_error_deg);
    assert!(run.updates > 500, "{} updates", run.updates);
    assert!(run.max_error_m < 0.2, "max position error {:.3} m", run.max_error_m);
    assert!(run.max_error_deg < 10.0, "max heading error {:.1} deg", run.max_error_deg);
}

#[test]
fn a_wrong_initial_pose_with_a_spread_cloud_is_recovered() {
    let (grid, _) = office();
    let start = start_pose(&grid);
    // 1 m and 30 degrees off, with a cloud wide enough to contain the truth.
    let wrong = Pose2 { x: start.x + 0.8, y: start.y - 0.6, yaw: 0.5 };
    let initial =
        PoseEstimate { pose: wrong, covariance: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.6]] };
    let params = AmclParams { particles: 3000, ..AmclParams::default() };
    let mut amcl = Amcl::new(&grid, params, initial, 3).unwrap();
    let run = drive(&grid, &mut amcl, 90.0, 45.0, 5);
    eprintln!(
        "recovery: after 45 s max {:.3} m, {:.2} deg; final {:.3} m",
        run.max_error_m, run.max_error_deg, run.final_error_m
    );
    assert!(
        run.max_error_m < 0.2 && run.max_error_deg < 10.0,
        "after 45 s: {:.3} m, {:.1} deg",
        run.max_error_m,
        run.max_error_deg
    );
}

#[test]
fn the_filter_is_deterministic_for_a_seed_and_rejects_bad_parameters() {
    let (grid, _) = office();
    let initial = PoseEstimate {
        pose: start_pose(&grid),
        covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]],
    };
    let mut a = Amcl::new(&grid, AmclParams::default(), initial, 1).unwrap();
    let mut b = Amcl::new(&grid, AmclParams::default(), initial, 1).unwrap();
    drive(&grid, &mut a, 20.0, 0.0, 2);
    drive(&grid, &mut b, 20.0, 0.0, 2);
    assert_eq!(a.particles(), b.particles());
    let e = Amcl::new(&grid, AmclParams { sigma_hit: 0.0, ..AmclParams::default() }, initial, 1).unwrap_err();
    assert!(e.to_string().contains("sigma_hit"), "{e}");
}
