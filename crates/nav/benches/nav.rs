//! Navigation speed: A* across the large office, and one amcl update (500 particles, 180 beams).
#![allow(missing_docs, clippy::unwrap_used)]

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use hri_nav::*;

fn bench(c: &mut Criterion) {
    let maps = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps");
    let large = read_map(maps.join("office-large/office-large.yaml")).unwrap();
    let free: Vec<Cell> = large.free_cells().collect();
    let (a, b) = (free[0], free[free.len() - 1]);
    c.bench_function("astar_office_large_corner_to_corner", |bch| bch.iter(|| astar(&large, a, b).unwrap()));
    let office = read_map(maps.join("office/office.yaml")).unwrap();
    let (x, y) = office.cell_center(office.free_cells().nth(2000).unwrap());
    let pose = Pose2 { x, y, yaw: 0.3 };
    let scan = simulate_scan(&office, pose, 180, -std::f64::consts::PI, std::f64::consts::TAU, 8.0);
    let params = AmclParams { particles: 500, max_beams: 180, ..AmclParams::default() };
    let initial = PoseEstimate { pose, covariance: [[0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.02]] };
    let mut amcl = Amcl::new(&office, params, initial, 1).unwrap();
    amcl.update(pose, None);
    let mut k = 0u32;
    c.bench_function("amcl_update_500_particles_180_beams", |bch| {
        bch.iter(|| {
            // Alternate between two odometry poses 0.25 m apart so that every call updates.
            k += 1;
            let odom = Pose2 { x: pose.x + if k.is_multiple_of(2) { 0.0 } else { 0.25 }, ..pose };
            amcl.update(odom, Some(&scan))
        })
    });
    c.bench_function("simulate_scan_180_beams", |bch| {
        bch.iter(|| simulate_scan(&office, pose, 180, -std::f64::consts::PI, std::f64::consts::TAU, 8.0))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
