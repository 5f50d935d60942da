//! Exact and particle beliefs; the simulation contract: seeded, deterministic, parallel equals serial.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::{
    Agent, AlphaVectorPolicy, Belief, DiscreteUpdater, Error, Generative, ParticleBelief, ParticleUpdater,
    PolicyAgent, Pomdp, Simulation, Updater, episode_rng, examples,
};

#[test]
fn exact_update_matches_bayes_rule_on_tiger() {
    let m = examples::tiger();
    let up = DiscreteUpdater::new(&m);
    let b = up.update(m.initial_belief(), 0, 0).unwrap();
    assert!((b.prob(0) - 0.85).abs() < 1e-12);
    let b = up.update(&b, 0, 0).unwrap();
    // 0.85^2 / (0.85^2 + 0.15^2)
    assert!((b.prob(0) - 0.7225 / (0.7225 + 0.0225)).abs() < 1e-12);
    // Opening a door resets the tiger.
    let b = up.update(&b, 1, 1).unwrap();
    assert!((b.prob(0) - 0.5).abs() < 1e-12);
}

#[test]
fn an_impossible_observation_is_an_error_not_nan() {
    let src = "discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 2\nT: 0 identity\nO: 0 : 0 : 0 1\nO: 0 : 1 : 1 1\n";
    let m: Pomdp = src.parse().unwrap();
    let up = DiscreteUpdater::new(&m);
    let b = Belief::point(2, 0).unwrap();
    match up.update(&b, 0, 1) {
        Err(Error::ImpossibleObservation { action: 0, observation: 1 }) => {}
        other => panic!("expected ImpossibleObservation, got {other:?}"),
    }
    assert!(up.update(&b, 0, 5).is_err());
    assert!(up.update(&b, 3, 0).is_err());
}

#[test]
fn propagator_branches_agree_with_the_updater() {
    let m = Pomdp::from_path(common::model_path("Hallway.pomdp")).unwrap();
    let up = DiscreteUpdater::new(&m);
    let mut prop = hri_pomdp::Propagator::new(&m);
    let mut out = Vec::new();
    for a in 0..m.n_actions() {
        prop.branches(&m, m.initial_belief(), a, &mut out);
        let total: f64 = out.iter().map(|b| b.prob).sum();
        assert!((total - 1.0).abs() < 1e-9);
        for br in &out {
            let b = up.update(m.initial_belief(), a, br.obs).unwrap();
            for (s, p) in b.iter() {
                assert!((br.belief.prob(s) - p).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn particle_filter_follows_the_exact_belief() {
    let m = examples::tiger();
    let mut rng = episode_rng(3, 0);
    let b = ParticleBelief::from_initial(&m, 20_000, &mut rng).unwrap();
    let up = ParticleUpdater { n_particles: 20_000, max_attempts: 1_000_000 };
    let b = up.update(&m, &b, 0, &0, &mut rng).unwrap();
    let left = b.particles().iter().filter(|&&s| s == 0).count() as f64 / b.len() as f64;
    assert!((left - 0.85).abs() < 0.02, "{left}");
    assert!(ParticleUpdater { n_particles: 0, max_attempts: 1 }.check().is_err());
}

#[test]
fn particle_depletion_is_an_error() {
    let src = "discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 2\nstart: 1 0\nT: 0 identity\nO: 0 : 0 : 0 1\nO: 0 : 1 : 1 1\n";
    let m: Pomdp = src.parse().unwrap();
    let mut rng = episode_rng(1, 1);
    let b = ParticleBelief::from_initial(&m, 10, &mut rng).unwrap();
    let up = ParticleUpdater { n_particles: 10, max_attempts: 100 };
    assert!(matches!(up.update(&m, &b, 0, &1, &mut rng), Err(Error::ParticleDepletion { .. })));
}

fn listen_then_open() -> AlphaVectorPolicy {
    hri_pomdp::Sarsop::default().solve_with_progress(&examples::tiger(), &mut |_| {}).unwrap().policy
}

#[test]
fn same_seed_same_episode_and_parallel_equals_serial() {
    let m = examples::tiger();
    let policy = listen_then_open();
    let sim = Simulation { max_steps: 60, record_history: true };
    let run = |seed| {
        let mut agent = PolicyAgent::new(&policy);
        sim.run(&m, &mut agent, &mut episode_rng(seed, 0)).unwrap()
    };
    let (a, b, c) = (run(11), run(11), run(12));
    assert_eq!(a, b);
    assert_ne!(a.history, c.history);
    assert!(a.truncated && !a.terminated && a.steps == 60);
    let serial = sim.evaluate(&m, || PolicyAgent::new(&policy), 300, 5, false).unwrap();
    let parallel = sim.evaluate(&m, || PolicyAgent::new(&policy), 300, 5, true).unwrap();
    assert_eq!(serial, parallel);
    assert!(serial.discounted_return.ci_low < serial.discounted_return.mean);
    assert_eq!(serial.returns.len(), 300);
}

#[test]
fn episodes_stop_at_terminal_states() {
    let m = Pomdp::from_path(common::model_path("RockSample_4_4.pomdp")).unwrap();
    assert!((0..m.n_states()).any(|s| m.is_terminal_state(s)));
    // Moving east forever reaches the exit (the terminal state) in a few steps.
    struct East;
    impl Agent<Pomdp> for East {
        fn reset<R: rand::Rng + ?Sized>(&mut self, _: &Pomdp, _: &mut R) -> hri_pomdp::Result<()> {
            Ok(())
        }
        fn act<R: rand::Rng + ?Sized>(&mut self, _: &Pomdp, _: &mut R) -> hri_pomdp::Result<usize> {
            Ok(1)
        }
        fn observe<R: rand::Rng + ?Sized>(
            &mut self,
            _: &Pomdp,
            _: usize,
            _: &usize,
            _: &mut R,
        ) -> hri_pomdp::Result<()> {
            Ok(())
        }
    }
    let r = Simulation::for_model(&m, 1e-3).unwrap().run(&m, &mut East, &mut episode_rng(0, 0)).unwrap();
    assert!(r.terminated && !r.truncated, "{r:?}");
    assert!(r.steps <= 5);
    assert!(!m.is_terminal(&m.initial_state(&mut episode_rng(0, 1))));
}
