//! Typed benchmark problems agree with the explicit files they stand for.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::problems::{RockSample, Sensor};
use hri_pomdp::{
    Generative, ParticleUpdater, Pomcp, PomcpAgent, PomcpParams, Pomdp, RandomRollout, Simulation,
    check_model,
};

#[test]
fn rocksample_4_4_is_the_file() {
    instance_is_the_file(RockSample::rs_4_4(), "RockSample_4_4.pomdp");
}

/// The 19 MB file is in the full corpus only (not in testdata/).
#[test]
#[ignore = "reads the full corpus's RockSample_7_8.pomdp: HRI_DATA=<the corpus folder> cargo test -p hri-pomdp --test problems -- --ignored"]
fn rocksample_7_8_is_the_file() {
    instance_is_the_file(RockSample::rs_7_8(), "RockSample_7_8.pomdp");
}

fn instance_is_the_file(rs: RockSample, file: &str) {
    let ours = rs.to_pomdp().unwrap();
    assert!(!check_model(&ours).has_errors());
    let file = Pomdp::from_path(common::model_path(file)).unwrap();
    rs.matches(&file).unwrap();
    // And the check can fail: the same grid with another sensor is not this file.
    let sensor =
        if rs.sensor == Sensor::Exponential { Sensor::HalfDistance(20.0) } else { Sensor::Exponential };
    let err = RockSample { sensor, ..rs.clone() }.matches(&file).unwrap_err().to_string();
    assert!(err.contains("in O at action 4"), "{err}");
}

#[test]
fn the_typed_model_steps_like_the_explicit_one() {
    steps_like_its_explicit_form(&RockSample::rs_4_4(), 200, &mut hri_pomdp::episode_rng(4, 0));
}

/// From `starts` start states, every action of `rs` steps as its explicit form says: the same next
/// state and reward, an observation the explicit model allows.
fn steps_like_its_explicit_form(rs: &RockSample, starts: usize, rng: &mut impl rand::Rng) {
    let explicit = rs.to_pomdp().unwrap();
    for _ in 0..starts {
        let s = rs.initial_state(rng);
        for a in 0..rs.n_actions() {
            let step = rs.step(&s, a, rng);
            let i = rs.state_index(&s);
            assert_eq!(explicit.transition_row(a, i).idx, &[rs.state_index(&step.next_state) as u32]);
            assert_eq!(explicit.reward(a, i), step.reward);
            assert!(explicit.observation_row(a, rs.state_index(&step.next_state)).get(step.obs) > 0.0);
        }
    }
}

/// DESPOT's instances: under its rules a move into the edge or a sample off a rock costs 100 and stays;
/// the explicit form of (7,8) steps as the typed one; the names parse.
#[test]
fn despots_rocksample_stays_put_where_zmdps_crashes() {
    use hri_pomdp::problems::{BuiltIn, RockState, Rules};
    let rs = RockSample::despot(7, 8).unwrap();
    assert_eq!((rs.rules, rs.rocks.clone(), rs.start), (Rules::Despot, RockSample::rs_7_8().rocks, (0, 3)));
    let mut rng = hri_pomdp::episode_rng(1, 0);
    let edge = RockState { x: 0, y: 3, good: 0, terminal: false };
    let west = rs.step(&edge, 3, &mut rng);
    assert_eq!((west.next_state, west.reward), (edge, -100.0));
    let zmdp = RockSample::rs_7_8().step(&edge, 3, &mut rng);
    assert!(zmdp.next_state.terminal && zmdp.reward == -100.0);
    // Leaving to the east ends it under either rules.
    let east = rs.step(&RockState { x: 6, ..edge }, 1, &mut rng);
    assert!(east.next_state.terminal && east.reward == 10.0);
    steps_like_its_explicit_form(&rs, 100, &mut rng);
    for (n, k) in [(11, 11), (15, 15)] {
        let big = RockSample::despot(n, k).unwrap();
        big.check().unwrap();
        let map = big.to_despot_map();
        assert_eq!(map.lines().count(), n + 1);
        assert_eq!(map.matches('-').count(), k, "{map}");
        assert_eq!(map.lines().nth(n - big.start.1).unwrap().find('R'), Some(big.start.0));
    }
    assert!(RockSample::despot(9, 9).is_none());
    assert!(
        matches!(BuiltIn::parse("rocksample:11,11"), Some(Ok(BuiltIn::RockSample(r))) if r.rocks.len() == 11)
    );
    assert!(matches!(BuiltIn::parse("tag"), Some(Ok(BuiltIn::Tag(_)))));
    assert!(matches!(BuiltIn::parse("laser-tag"), Some(Ok(BuiltIn::LaserTag(_)))));
    let e = BuiltIn::parse("rocksample:9,9").unwrap().unwrap_err().to_string();
    assert!(e.contains("(11,11)"), "{e}");
    assert!(BuiltIn::parse("RockSample_7_8.pomdp").is_none());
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

/// The rock rollout acting alone (its knowledge revised by the real checks) is a sensible RockSample
/// policy: it leaves the grid and earns more than going straight to the exit.
#[test]
fn the_rock_rollout_alone_is_a_sensible_policy() {
    use hri_pomdp::problems::RockRollout;
    use hri_pomdp::{ParticleBelief, Rollout};
    let rs = RockSample::rs_7_8();
    let mut rollout = RockRollout::new(&rs).unwrap();
    let (mut total, episodes) = (0.0, 200);
    for e in 0..episodes {
        let mut rng = hri_pomdp::episode_rng(9, e);
        let particles = ParticleBelief::from_initial(&rs, 1000, &mut rng).unwrap();
        rollout.prepare(&rs, &particles);
        let mut mem = rollout.begin(&rs, &particles, &mut rng);
        let mut s = rs.initial_state(&mut rng);
        let (mut ret, mut w, mut steps) = (0.0, 1.0, 0);
        while !rs.is_terminal(&s) && steps < 200 {
            let a = rollout.action(&rs, &s, &mem, &mut rng);
            let step = rs.step(&s, a, &mut rng);
            rollout.advance(&rs, &mut mem, a, &step.next_state, &step.obs, &mut rng);
            ret += w * step.reward;
            w *= rs.discount;
            s = step.next_state;
            steps += 1;
        }
        assert!(rs.is_terminal(&s), "episode {e} did not end in 200 steps");
        total += ret;
    }
    let mean = total / episodes as f64;
    // Straight east from (0, 3): 10 γ^6 = 7.35.
    println!("rock rollout alone: mean discounted return {mean:.2}");
    assert!(mean > 10.0, "{mean}");
}

/// The weighting particle filter keeps only what explains the observation (Tag's is exact: the robot's
/// cell), and LaserTag's readings, which rejection cannot match, keep particles alive.
#[test]
fn the_weighted_filter_follows_the_observations() {
    use hri_pomdp::problems::{LaserTag, Tag};
    use hri_pomdp::{BeliefTracker, WeightedTracker};
    let tag = Tag::standard();
    let mut rng = hri_pomdp::episode_rng(9, 0);
    let mut t = WeightedTracker::new(500).unwrap();
    BeliefTracker::<Tag>::reset(&mut t, &tag, &mut rng).unwrap();
    let mut s = tag.initial_state(&mut rng);
    for a in [0, 1, 1, 2] {
        let step = tag.step(&s, a, &mut rng);
        if step.next_state.terminal {
            break;
        }
        t.update(&tag, a, &step.obs, &mut rng).unwrap();
        let p = BeliefTracker::<Tag>::particles(&t).unwrap();
        assert_eq!(p.len(), 500);
        assert!(p.particles().iter().all(|q| tag.observation(q) == step.obs));
        s = step.next_state;
    }
    let lt = LaserTag::standard();
    let mut t = WeightedTracker::new(300).unwrap();
    BeliefTracker::<LaserTag>::reset(&mut t, &lt, &mut rng).unwrap();
    let mut s = lt.initial_state(&mut rng);
    for a in [1, 1, 0, 3, 2] {
        let step = lt.step(&s, a, &mut rng);
        if step.next_state.terminal {
            break;
        }
        t.update(&lt, a, &step.obs, &mut rng).unwrap();
        let p = BeliefTracker::<LaserTag>::particles(&t).unwrap();
        assert!(p.particles().iter().all(|q| lt.observation_probability(q, step.obs) > 0.0));
        s = step.next_state;
    }
    assert!(WeightedTracker::<u8>::new(0).is_err());
}
