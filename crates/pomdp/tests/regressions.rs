//! Regression tests for problems found in review: inputs that could panic, allocate without bound, or give
//! a wrong bound.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::format::{ParseOptions, read_policy_xml, read_pomdp_str};
use hri_pomdp::solvers::{BoundParams, blind_lower_bound, fast_informed_bound, mdp_value_iteration};
use hri_pomdp::{
    AlphaVector, AlphaVectorPolicy, Error, Generative, ParticleBelief, Planner, PolicyAgent, Pomcp,
    PomcpParams, Pomdp, PomdpBuilder, Rollout, Sarsop, SarsopParams, Simulation, Solver, Space, episode_rng,
    examples,
};
use rand::Rng;

#[test]
fn a_policy_for_another_model_is_an_error_in_simulation() {
    let m = examples::tiger();
    let short = AlphaVectorPolicy::new(1, 3, vec![AlphaVector { action: 0, values: vec![0.0] }]).unwrap();
    let sim = Simulation { max_steps: 10, record_history: false };
    let err = sim.evaluate(&m, || PolicyAgent::new(&short), 4, 1, true).unwrap_err();
    assert!(matches!(err, Error::Mismatch { .. }), "{err}");
    // And `best` on a belief of the wrong length does not panic.
    assert_eq!(short.best(m.initial_belief()).value, f64::NEG_INFINITY);
}

struct Wild;
impl Rollout<Pomdp> for Wild {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &Pomdp, _: &ParticleBelief<usize>, _: &mut R) {}
    fn action<R: Rng + ?Sized>(&self, _: &Pomdp, _: &usize, _: &(), _: &mut R) -> usize {
        99
    }
}

#[test]
fn an_out_of_range_rollout_action_does_not_panic_nor_does_advance() {
    let m = examples::tiger();
    let mut planner =
        Pomcp::new(&m, PomcpParams { simulations: 200, ..PomcpParams::default() }, Wild).unwrap();
    let mut rng = episode_rng(1, 0);
    let b = ParticleBelief::from_initial(&m, 50, &mut rng).unwrap();
    let d = planner.plan(&m, &b, &mut rng).unwrap();
    assert!(d.action < 3);
    planner.advance(7, &0);
    planner.plan(&m, &b, &mut rng).unwrap();
}

#[test]
fn the_belief_floor_is_capped_and_keeps_bounds_valid() {
    assert!(SarsopParams { belief_floor: 1e-3, ..SarsopParams::default() }.check().is_err());
    let m = examples::tiger();
    let s = Sarsop::new(SarsopParams { belief_floor: 1e-6, ..SarsopParams::default() }).solve(&m).unwrap();
    assert!(s.info.last.lower_bound <= 19.3722 && s.info.last.upper_bound >= 19.3711);
}

#[test]
fn tiny_files_cannot_make_the_reader_allocate_much() {
    // 9 million rows declared and none given: an error quickly, with the findings capped.
    let src = "discount: 0.9\nvalues: reward\nstates: 3000\nactions: 3000\nobservations: 1\n";
    let t0 = std::time::Instant::now();
    match read_pomdp_str(src, None, &ParseOptions::default()) {
        Err(Error::InvalidModel { report }) => {
            assert_eq!(report.findings.len(), hri_pomdp::MAX_FINDINGS);
            assert!(report.omitted > 0 && report.has_errors());
        }
        other => panic!("{other:?}"),
    }
    assert!(t0.elapsed().as_secs() < 20);
    let src =
        "discount: 0.9\nvalues: reward\nstates: 100000\nactions: 1000\nobservations: 1\nT: * identity\n";
    let err = read_pomdp_str(src, None, &ParseOptions::default()).unwrap_err();
    assert!(err.to_string().contains("max_rows"), "{err}");
    // Sparse policy vectors are bounded in total.
    let many = "<SparseVector action=\"0\" obsValue=\"0\"/>".repeat(10);
    let xml = format!(
        "<Policy><AlphaVector vectorLength=\"40000000\" numObsValue=\"1\">{many}</AlphaVector></Policy>"
    );
    assert!(read_policy_xml(&xml, None).unwrap_err().to_string().contains("values"));
    let xml = "<Policy><AlphaVector vectorLength=\"1\" numObsValue=\"2\"><Vector action=\"0\">1</Vector></AlphaVector></Policy>";
    assert!(read_policy_xml(xml, None).unwrap_err().to_string().contains("numObsValue"));
}

#[test]
fn overwriting_a_row_does_not_count_against_the_entry_limit() {
    let mut src =
        String::from("discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\nO: * uniform\n");
    for _ in 0..200 {
        src.push_str("T: 0 : 0\n1 0\n");
    }
    src.push_str("T: 0 : 1 : 1 1\n");
    let opts = ParseOptions { max_entries: 150, ..ParseOptions::small() };
    read_pomdp_str(&src, None, &opts).unwrap();
}

#[test]
fn the_builder_reports_out_of_range_rows() {
    let mut b = PomdpBuilder::new(Space::indexed(2), Space::indexed(2), Space::indexed(1));
    b.reward(0, 3, 42.0);
    assert!(matches!(b.build(), Err(Error::OutOfRange { space: "state", index: 3, len: 2 })));
    let mut b = PomdpBuilder::new(Space::indexed(2), Space::indexed(2), Space::indexed(1));
    b.transition(5, 0, 0, 1.0);
    assert!(matches!(b.build(), Err(Error::OutOfRange { space: "action", index: 5, len: 2 })));
}

#[test]
fn bounds_stay_finite_under_a_zero_time_limit() {
    let m = Pomdp::from_path(common::model_path("Hallway.pomdp")).unwrap();
    let p = BoundParams { time_limit: Some(std::time::Duration::ZERO), ..BoundParams::default() };
    let mdp = mdp_value_iteration(&m, &p).unwrap();
    assert!(mdp.q.iter().all(|x| x.is_finite()));
    let fib = fast_informed_bound(&m, &mdp, &p).unwrap();
    assert!(fib.q.iter().all(|x| x.is_finite()));
    assert!(blind_lower_bound(&m, &p).unwrap().iter().all(|v| v.values.iter().all(|x| x.is_finite())));
}

#[test]
fn a_bad_horizon_epsilon_is_an_error() {
    let m = examples::tiger();
    assert!(Simulation::for_model(&m, 0.0).is_err());
    assert!(Simulation::for_model(&m, f64::NAN).is_err());
    assert!(m.n_actions() == Generative::n_actions(&m));
}
