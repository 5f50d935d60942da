//! POMCP from the generative interface alone: it plays tiger well, is deterministic for a seed, and reports
//! its search.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::{
    BlindRollout, Generative, MdpRollout, ParticleBelief, ParticleUpdater, Planner, Pomcp, PomcpAgent,
    PomcpParams, Pomdp, RandomRollout, Simulation, Step, episode_rng, examples,
};
use rand::{Rng, RngExt};

#[test]
fn pomcp_listens_before_opening_on_tiger() {
    let m = examples::tiger();
    let params = PomcpParams { simulations: 2000, exploration: 110.0, ..PomcpParams::default() };
    let mut planner = Pomcp::new(&m, params, MdpRollout::new(&m).unwrap()).unwrap();
    let mut rng = episode_rng(1, 0);
    let b = ParticleBelief::from_initial(&m, 1000, &mut rng).unwrap();
    let d = planner.plan(&m, &b, &mut rng).unwrap();
    assert_eq!(d.action, 0, "{:?}", d.stats);
    assert_eq!(d.stats.simulations, 2000);
    assert!(d.stats.tree_nodes > 10);
    assert_eq!(d.stats.root.iter().map(|r| r.0 as usize).sum::<usize>(), 2000);
}

#[test]
fn pomcp_episodes_are_deterministic_and_good() {
    let m = examples::tiger();
    let params = PomcpParams { simulations: 500, exploration: 110.0, ..PomcpParams::default() };
    let rollout = MdpRollout::new(&m).unwrap();
    let make = || {
        PomcpAgent::new(Pomcp::new(&m, params, rollout.clone()).unwrap(), ParticleUpdater::default()).unwrap()
    };
    let sim = Simulation { max_steps: 40, record_history: false };
    let a = sim.evaluate(&m, make, 40, 9, true).unwrap();
    let b = sim.evaluate(&m, make, 40, 9, false).unwrap();
    assert_eq!(a, b);
    assert!(a.discounted_return.mean > 0.0, "{:?}", a.discounted_return);
}

/// A model that is only generative: a walk on a line where the goal is at the right end.
struct Line;

impl Generative for Line {
    type State = i32;
    type Obs = bool;
    fn n_actions(&self) -> usize {
        2
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> i32 {
        rng.random_range(0..3)
    }
    fn step<R: Rng + ?Sized>(&self, s: &i32, a: usize, _rng: &mut R) -> Step<i32, bool> {
        let next = if a == 1 { s + 1 } else { (s - 1).max(0) };
        Step { next_state: next, obs: next >= 5, reward: if next >= 5 { 10.0 } else { -1.0 } }
    }
    fn is_terminal(&self, s: &i32) -> bool {
        *s >= 5
    }
}

#[test]
fn pomcp_needs_only_a_generative_model() {
    let params = PomcpParams { simulations: 300, exploration: 30.0, ..PomcpParams::default() };
    let mut planner = Pomcp::new(&Line, params, RandomRollout).unwrap();
    let mut rng = episode_rng(2, 0);
    let b = ParticleBelief::from_initial(&Line, 100, &mut rng).unwrap();
    assert_eq!(planner.plan(&Line, &b, &mut rng).unwrap().action, 1);
}

#[test]
fn blind_rollout_on_rocksample_collects_and_exits() {
    let m = Pomdp::from_path(common::model_path("RockSample_4_4.pomdp")).unwrap();
    let params = PomcpParams { simulations: 10_000, exploration: 20.0, ..PomcpParams::default() };
    let rollout = BlindRollout::new(&m).unwrap();
    let make = || {
        PomcpAgent::new(Pomcp::new(&m, params, rollout.clone()).unwrap(), ParticleUpdater::default()).unwrap()
    };
    let eval = Simulation::for_model(&m, 1e-3).unwrap().evaluate(&m, make, 20, 1, true).unwrap();
    // Exiting at once is worth 10 * 0.95^3 = 8.57; the optimum is 17.92.
    assert!(eval.discounted_return.mean > 12.0, "{:?}", eval.discounted_return);
    assert_eq!(eval.truncated, 0);
    assert!(
        PomcpParams { simulations: 0, ..params }.check().unwrap_err().to_string().contains("`simulations`")
    );
}

#[test]
fn the_search_never_tries_what_the_rollout_forbids() {
    use hri_pomdp::problems::{RockRollout, RockSample};
    let rs = RockSample::rs_7_8();
    let params = PomcpParams { simulations: 3000, exploration: 20.0, ..PomcpParams::default() };
    let mut planner = Pomcp::new(&rs, params, RockRollout::new(&rs).unwrap()).unwrap();
    let mut rng = episode_rng(2, 0);
    let b = ParticleBelief::from_initial(&rs, 1000, &mut rng).unwrap();
    let d = planner.plan(&rs, &b, &mut rng).unwrap();
    // At the start (0, 3): west drives off the grid and there is no rock to sample.
    assert_eq!(d.stats.root[3].0, 0, "{:?}", d.stats.root);
    assert_eq!(d.stats.root[rs.sample_action()].0, 0, "{:?}", d.stats.root);
    assert_eq!(d.stats.root.iter().map(|r| r.0 as usize).sum::<usize>(), 3000);
    // Checking every rock and moving on the grid stay open.
    assert!(d.stats.root[4..4 + rs.rocks.len()].iter().all(|r| r.0 > 0), "{:?}", d.stats.root);
}

#[test]
fn the_exact_tracker_draws_its_particles_from_the_bayes_filter() {
    use hri_pomdp::{Belief, BeliefTracker, DiscreteUpdater, ExactTracker, Updater};
    let m = examples::tiger();
    let mut tracker = ExactTracker::new(4000).unwrap();
    let mut rng = episode_rng(5, 0);
    tracker.reset(&m, &mut rng).unwrap();
    // Listen (action 0) and hear the tiger on the left (observation 0), twice.
    let mut exact: Belief = m.initial_belief().clone();
    for _ in 0..2 {
        tracker.update(&m, 0, &0, &mut rng).unwrap();
        exact = DiscreteUpdater::new(&m).update(&exact, 0, 0).unwrap();
    }
    let particles = tracker.particles().unwrap().particles();
    let share = particles.iter().filter(|&&s| s == 0).count() as f64 / particles.len() as f64;
    assert!((share - exact.prob(0)).abs() < 0.03, "{share} vs {}", exact.prob(0));
    // An agent with it plays tiger like the one with the rejection filter.
    let params = PomcpParams { simulations: 500, exploration: 110.0, ..PomcpParams::default() };
    let rollout = MdpRollout::new(&m).unwrap();
    let make = || {
        PomcpAgent::with_tracker(
            Pomcp::new(&m, params, rollout.clone()).unwrap(),
            ExactTracker::new(1000).unwrap(),
        )
    };
    let sim = Simulation { max_steps: 40, record_history: false };
    let a = sim.evaluate(&m, make, 40, 9, true).unwrap();
    assert_eq!(a, sim.evaluate(&m, make, 40, 9, false).unwrap());
    assert!(a.discounted_return.mean > 0.0, "{:?}", a.discounted_return);
}
