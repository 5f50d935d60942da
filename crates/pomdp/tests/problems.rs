//! Typed benchmark problems agree with the explicit files they stand for.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::problems::RockSample;
use hri_pomdp::{
    Generative, ParticleUpdater, Pomcp, PomcpAgent, PomcpParams, Pomdp, RandomRollout, Simulation,
    check_model,
};

fn assert_same_model(ours: &Pomdp, file: &Pomdp) {
    assert_eq!(ours.n_states(), file.n_states());
    assert_eq!(ours.n_actions(), file.n_actions());
    assert_eq!(ours.n_observations(), file.n_observations());
    assert_eq!(ours.discount(), file.discount());
    for a in 0..ours.n_actions() {
        for s in 0..ours.n_states() {
            let (x, y) = (ours.transition_row(a, s), file.transition_row(a, s));
            assert_eq!(x.idx, y.idx, "T a={a} s={s}");
            assert!(x.val.iter().zip(y.val).all(|(p, q)| (p - q).abs() < 1e-9), "T a={a} s={s}");
            let (x, y) = (ours.observation_row(a, s), file.observation_row(a, s));
            assert_eq!(x.idx, y.idx, "O a={a} s={s}");
            // The files print six decimals.
            assert!(
                x.val.iter().zip(y.val).all(|(p, q)| (p - q).abs() < 1e-6),
                "O a={a} s={s}: {x:?} vs {y:?}"
            );
            assert!((ours.reward(a, s) - file.reward(a, s)).abs() < 1e-9, "R a={a} s={s}");
        }
    }
    for s in 0..ours.n_states() {
        assert!((ours.initial_belief().prob(s) - file.initial_belief().prob(s)).abs() < 1e-9);
    }
}

#[test]
fn rocksample_instances_are_the_files() {
    for (rs, file) in
        [(RockSample::rs_4_4(), "RockSample_4_4.pomdp"), (RockSample::rs_7_8(), "RockSample_7_8.pomdp")]
    {
        let ours = rs.to_pomdp().unwrap();
        assert!(!check_model(&ours).has_errors());
        assert_same_model(&ours, &Pomdp::from_path(common::model_path(file)).unwrap());
    }
}

#[test]
fn the_typed_model_steps_like_the_explicit_one() {
    let rs = RockSample::rs_4_4();
    let explicit = rs.to_pomdp().unwrap();
    let mut rng = hri_pomdp::episode_rng(4, 0);
    for _ in 0..200 {
        let s = rs.initial_state(&mut rng);
        for a in 0..rs.n_actions() {
            let step = rs.step(&s, a, &mut rng);
            let i = rs.state_index(&s);
            assert_eq!(explicit.transition_row(a, i).idx, &[rs.state_index(&step.next_state) as u32]);
            assert_eq!(explicit.reward(a, i), step.reward);
            assert!(explicit.observation_row(a, rs.state_index(&step.next_state)).get(step.obs) > 0.0);
        }
    }
}

#[test]
fn pomcp_plans_on_the_typed_model() {
    let rs = RockSample::rs_4_4();
    let params = PomcpParams { simulations: 2000, exploration: 20.0, ..PomcpParams::default() };
    let planner = Pomcp::new(&rs, params, RandomRollout).unwrap();
    let template = PomcpAgent::new(planner, ParticleUpdater::default()).unwrap();
    let sim = Simulation { max_steps: 100, record_history: false };
    let a = sim.evaluate(&rs, || template.clone(), 8, 3, true).unwrap();
    let b = sim.evaluate(&rs, || template.clone(), 8, 3, false).unwrap();
    assert_eq!(a, b);
    assert!(a.discounted_return.mean.is_finite());
}
