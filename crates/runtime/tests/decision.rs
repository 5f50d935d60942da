//! The planner's decisions on small beliefs, without the bus: each branch of `decide` (declare, ask, go to a
//! viewpoint, ask for a door, wait, give up) on a two-room map of 6x2 scene cells.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_bus::msg::Time;
use hri_feedback::HumanQuery;
use hri_nav::{Cell, CellRect, Door, MapLayout, OCCUPIED, OccupancyGrid, Pose2, inflate};
use hri_runtime::decision::{
    Decision, DecisionInputs, GiveUp, HlPolicy, PlannerParams, Room, SearchState, decide, decide_with_moves,
    scene_policy, stand_cell,
};
use hri_search::{GridBelief, PolicyKernel, SceneMap, SensorModel};

/// Map cells per scene cell.
const BLOCK: usize = 12;

/// Two rooms of 3x2 scene cells (7.2 m x 2.4 m at 0.1 m), a wall at column 36 with a door in rows 8..=15.
struct Office {
    map: OccupancyGrid,
    closed: OccupancyGrid,
    layout: MapLayout,
    params: PlannerParams,
    query: HumanQuery,
}

fn office() -> Office {
    let mut map = OccupancyGrid::free(72, 24, 0.1).unwrap();
    for y in (0..24).filter(|y| !(8..=15).contains(y)) {
        map.set(Cell::new(36, y), OCCUPIED);
    }
    let door = CellRect::from([36, 8, 36, 15]);
    let mut closed = map.clone();
    door.cells().for_each(|c| closed.set(c, OCCUPIED));
    let layout = MapLayout {
        rooms: vec![
            hri_nav::Room { name: "left".into(), cells: [0, 0, 35, 23].into() },
            hri_nav::Room { name: "right".into(), cells: [37, 0, 71, 23].into() },
        ],
        doors: vec![Door { name: "door 1".into(), cells: door }],
    };
    // Range 1: a viewpoint sees its own and the neighbouring scene cells, not the whole map.
    let sensor = SensorModel { range: 1, detection: vec![0.9, 0.6], false_positive: 0.03 };
    let params = PlannerParams { scene_block: BLOCK, sensor, ..PlannerParams::default() };
    let query = HumanQuery::new(params.question_cost, params.person_prior, 10.0).unwrap();
    Office { map, closed, layout, params, query }
}

/// The rooms' scene cells, as the planner makes them.
fn rooms(o: &Office, scene: &SceneMap) -> Vec<Room> {
    Room::of_layout(&o.layout, &o.map, scene, BLOCK)
}

/// A belief with `mass` spread evenly over `cells` and the rest over the other free cells.
fn belief(scene: &SceneMap, cells: &[usize], mass: f64) -> GridBelief {
    let mut b = GridBelief::uniform(scene.grid()).unwrap();
    let n = scene.grid().len();
    let rest = n - cells.len();
    let probs: Vec<f64> = (0..n)
        .map(|i| if cells.contains(&i) { mass / cells.len() as f64 } else { (1.0 - mass) / rest as f64 })
        .collect();
    b.set_probs(scene.grid(), &probs).unwrap();
    b
}

/// What every test varies: the map the robot has now, the belief, what was asked, and the moment.
struct Case<'a> {
    map: &'a OccupancyGrid,
    belief: &'a GridBelief,
    asked: Vec<String>,
    asked_doors: Vec<String>,
    unreachable: Vec<usize>,
    out_of_reach_since: Option<Time>,
    speaks: bool,
    answer_s: f64,
    pose: Pose2,
    teammates: Vec<Cell>,
    policy: HlPolicy,
}

impl<'a> Case<'a> {
    fn new(map: &'a OccupancyGrid, belief: &'a GridBelief) -> Self {
        Case {
            map,
            belief,
            asked: Vec::new(),
            asked_doors: Vec::new(),
            unreachable: Vec::new(),
            out_of_reach_since: None,
            speaks: true,
            answer_s: 8.0,
            // In the left room, two scene cells from the wall.
            pose: Pose2 { x: 1.0, y: 1.2, yaw: 0.0 },
            teammates: Vec::new(),
            policy: HlPolicy::GreedyInfoGain,
        }
    }

    fn decide(&self, o: &Office, scene: &SceneMap, now: f64) -> Decision {
        self.decide_on(o, scene, &inflate(self.map, o.params.robot_radius), now)
    }

    fn decide_on(&self, o: &Office, scene: &SceneMap, inflated: &OccupancyGrid, now: f64) -> Decision {
        self.decide_as(o, scene, inflated, now, false)
    }

    /// As a planner with a search learner decides (`decide_with_moves`).
    fn decide_with_learner(&self, o: &Office, scene: &SceneMap, now: f64) -> Decision {
        self.decide_as(o, scene, &inflate(self.map, o.params.robot_radius), now, true)
    }

    fn decide_as(
        &self,
        o: &Office,
        scene: &SceneMap,
        inflated: &OccupancyGrid,
        now: f64,
        learner: bool,
    ) -> Decision {
        let rooms = rooms(o, scene);
        // A kernel of the sensor's shape (learning one is `hri-search`'s to test).
        let kernel = PolicyKernel::from_orbit_weights(1, &[0.9, 0.6, 0.6]).unwrap();
        let policy = scene_policy(self.policy, Some(&kernel)).unwrap();
        let state = SearchState {
            params: &o.params,
            query: &o.query,
            policy: policy.as_ref(),
            belief: self.belief,
            scene,
            map: self.map,
            inflated,
            built: Some(&o.map),
            layout: &o.layout,
            rooms: &rooms,
            asked: &self.asked,
            asked_doors: &self.asked_doors,
            unreachable: &self.unreachable,
            out_of_reach_since: self.out_of_reach_since,
            speaks: self.speaks,
            answer_s: self.answer_s,
        };
        let inputs =
            DecisionInputs { now: Time::from_secs(now), pose: self.pose, teammates: &self.teammates };
        if learner {
            decide_with_moves(&state, &inputs, true).unwrap().0
        } else {
            decide(&state, &inputs).unwrap()
        }
    }
}

fn scene_of(o: &Office, map: &OccupancyGrid) -> SceneMap {
    SceneMap::from_map(map, BLOCK, o.params.sensor.clone()).unwrap()
}

fn right_room(o: &Office, scene: &SceneMap) -> Vec<usize> {
    rooms(o, scene)[1].cells()
}

#[test]
fn a_sure_cell_is_declared() {
    let o = office();
    let scene = scene_of(&o, &o.map);
    let target = scene.grid().index(Cell::new(4, 1));
    let b = belief(&scene, &[target], 0.96);
    let d = Case::new(&o.map, &b).decide(&o, &scene, 0.0);
    match d {
        Decision::Declare { cell, probability } => {
            assert_eq!(cell, Cell::new(4, 1));
            assert!((probability - 0.96).abs() < 1e-9, "{probability}");
        }
        other => panic!("expected a declaration, got {other:?}"),
    }
    // Just under the threshold it is not declared.
    let b = belief(&scene, &[target], 0.94);
    assert!(!matches!(Case::new(&o.map, &b).decide(&o, &scene, 0.0), Decision::Declare { .. }));
}

#[test]
fn a_room_is_asked_about_when_the_answer_is_worth_it_and_only_once() {
    let o = office();
    let scene = scene_of(&o, &o.map);
    let b = GridBelief::uniform(scene.grid()).unwrap();
    let case = Case::new(&o.map, &b);
    let Decision::Ask { room, gain, .. } = case.decide(&o, &scene, 0.0) else {
        panic!("expected a question")
    };
    // Half the belief in each room: ln 2 - H(0.8) = 0.19 nats from a person right 80% of the time.
    assert!((gain - (2f64.ln() - (-(0.8f64 * 0.8f64.ln() + 0.2 * 0.2f64.ln())))).abs() < 0.02, "{gain}");
    let name = rooms(&o, &scene)[room].name.clone();
    // Asked already: the other room; both asked: no question, the robot goes to look.
    let asked_one = Case { asked: vec![name.clone()], ..Case::new(&o.map, &b) };
    match asked_one.decide(&o, &scene, 0.0) {
        Decision::Ask { room: other, .. } => assert_ne!(other, room),
        d => panic!("expected the other room, got {d:?}"),
    }
    let asked_both = Case { asked: vec!["left".into(), "right".into()], ..Case::new(&o.map, &b) };
    assert!(matches!(asked_both.decide(&o, &scene, 0.0), Decision::GoTo { .. }));
    // A teammate who does not speak to the person does not ask.
    let quiet = Case { speaks: false, ..Case::new(&o.map, &b) };
    assert!(matches!(quiet.decide(&o, &scene, 0.0), Decision::GoTo { .. }));
    // A question worth less than its cost is not asked: nearly all the belief in one room.
    let sure = belief(&scene, &right_room(&o, &scene), 0.999);
    assert!(!matches!(Case::new(&o.map, &sure).decide(&o, &scene, 0.0), Decision::Ask { .. }));
}

#[test]
fn by_time_a_question_is_asked_when_it_saves_more_search_than_its_answer_takes() {
    let mut o = office();
    o.params.ask.by = hri_runtime::asking::AskBy::Time;
    let scene = scene_of(&o, &o.map);
    let b = GridBelief::uniform(scene.grid()).unwrap();
    // Half the belief in each room and the robot in the doorway between them: told which, it does not
    // look in the wrong one first. (From inside the left room it would look there first anyway.)
    let door = Pose2 { x: 3.6, y: 1.2, yaw: 0.0 };
    let quick = Case { answer_s: 1.0, pose: door, ..Case::new(&o.map, &b) };
    match quick.decide(&o, &scene, 0.0) {
        Decision::Ask { saves_s: Some(s), .. } => assert!(s > 0.0, "{s}"),
        d => panic!("expected a question valued by time, got {d:?}"),
    }
    // An answer that takes longer than any search it could save is not waited for.
    let slow = Case { answer_s: 600.0, pose: door, ..Case::new(&o.map, &b) };
    assert!(matches!(slow.decide(&o, &scene, 0.0), Decision::GoTo { .. }));
    // By information (the default) the time an answer takes does not count.
    o.params.ask.by = hri_runtime::asking::AskBy::Information;
    assert!(matches!(slow.decide(&o, &scene, 0.0), Decision::Ask { saves_s: None, .. }));
}

#[test]
fn the_viewpoint_is_reachable_and_leaves_unreachable_cells_and_teammates_alone() {
    let o = office();
    let scene = scene_of(&o, &o.map);
    let target = right_room(&o, &scene);
    let b = belief(&scene, &target, 0.9);
    let case = Case { speaks: false, ..Case::new(&o.map, &b) };
    let Decision::GoTo { look, goal } = case.decide(&o, &scene, 0.0) else { panic!("expected a viewpoint") };
    // The goal is a free cell of the inflated map inside the scene cell looked from.
    let inflated = inflate(&o.map, o.params.robot_radius);
    assert!(inflated.is_free(goal));
    assert_eq!((goal.x / BLOCK, goal.y / BLOCK), (look.x, look.y));
    assert_eq!(stand_cell(&inflated, look, BLOCK, |c| inflated.is_free(c)), Some(goal));
    // The same state decides the same.
    assert_eq!(case.decide(&o, &scene, 0.0), Decision::GoTo { look, goal });
    // That viewpoint unreachable (a goal that ended NotArrived): another one.
    let i = scene.grid().index(look);
    let blocked = Case { unreachable: vec![i], speaks: false, ..Case::new(&o.map, &b) };
    match blocked.decide(&o, &scene, 0.0) {
        Decision::GoTo { look: other, .. } => assert_ne!(other, look),
        d => panic!("expected another viewpoint, got {d:?}"),
    }
    // A teammate going there: nothing within two scene cells of it.
    let shared = Case { teammates: vec![look], speaks: false, ..Case::new(&o.map, &b) };
    match shared.decide(&o, &scene, 0.0) {
        Decision::GoTo { look: other, .. } => assert!(other.chebyshev(look) > 2, "{other:?} near {look:?}"),
        d => panic!("expected a viewpoint away from the teammate, got {d:?}"),
    }
}

#[test]
fn a_belief_behind_a_closed_door_asks_for_the_door_then_waits_then_gives_up() {
    let o = office();
    let scene = scene_of(&o, &o.closed);
    let b = belief(&scene, &right_room(&o, &scene), 0.999);
    let case = Case { speaks: false, ..Case::new(&o.closed, &b) };
    let Decision::AskToOpen { door, reach } = case.decide(&o, &scene, 30.0) else {
        panic!("expected a request to open the door")
    };
    assert_eq!(door, "door 1");
    assert_eq!(reach.since, Time::from_secs(30.0));
    assert!(reach.mass < o.params.min_reachable_mass, "{}", reach.mass);
    // Asked about that door already: wait, counting from when it began.
    let since = Some(Time::from_secs(30.0));
    let asked = Case {
        asked_doors: vec![door],
        out_of_reach_since: since,
        speaks: false,
        ..Case::new(&o.closed, &b)
    };
    let Decision::Wait { reach } = asked.decide(&o, &scene, 60.0) else { panic!("expected a wait") };
    assert_eq!(reach.since, Time::from_secs(30.0));
    // After `wait_for_reach_s` of it: give up.
    let late = 30.0 + o.params.wait_for_reach_s;
    match asked.decide(&o, &scene, late) {
        Decision::GiveUp(g @ GiveUp::OutOfReach { .. }) => {
            assert_eq!(g.reason(), "the rest of the belief is out of reach");
            assert!(g.log().unwrap().starts_with("gives up: the viewpoints within reach see"));
        }
        d => panic!("expected to give up, got {d:?}"),
    }
    // Without asking for help: straight to waiting.
    let mut o2 = office();
    o2.params.ask_for_help = false;
    assert!(matches!(case.decide(&o2, &scene, 30.0), Decision::Wait { .. }));
    // The door open again: the belief is within reach and the robot goes to look.
    let open = scene_of(&o, &o.map);
    let b = belief(&open, &right_room(&o, &open), 0.999);
    let case = Case { speaks: false, ..Case::new(&o.map, &b) };
    assert!(matches!(case.decide(&o, &open, 60.0), Decision::GoTo { .. }));
}

#[test]
fn with_a_learner_the_door_is_asked_for_once_more_belief_lies_behind_it_than_in_any_room_within_reach() {
    let o = office();
    let scene = scene_of(&o, &o.closed);
    // 60% behind the closed door: the planner alone goes on looking where it can (40% is within reach);
    // with a learner, opening the door is worth more than any room's move.
    let b = belief(&scene, &right_room(&o, &scene), 0.6);
    // Both rooms asked about already: no room question comes first.
    let asked = vec!["left".to_string(), "right".to_string()];
    let case = Case { asked: asked.clone(), ..Case::new(&o.closed, &b) };
    assert!(matches!(case.decide(&o, &scene, 30.0), Decision::GoTo { .. }));
    let Decision::AskToOpen { door, reach } = case.decide_with_learner(&o, &scene, 30.0) else {
        panic!("expected the learner's request to open the door")
    };
    assert_eq!(door, "door 1");
    assert!((reach.mass - 0.4).abs() < 0.05, "{}", reach.mass);
    // Once asked, or with a third behind the door (less than the left room holds), it goes to look.
    let door_asked = Case { asked_doors: vec![door], ..case };
    assert!(matches!(door_asked.decide_with_learner(&o, &scene, 40.0), Decision::GoTo { .. }));
    let third = belief(&scene, &right_room(&o, &scene), 0.3);
    let case = Case { asked: asked.clone(), ..Case::new(&o.closed, &third) };
    assert!(matches!(case.decide_with_learner(&o, &scene, 30.0), Decision::GoTo { .. }));
    // A robot that does not speak to the person does not ask.
    let quiet = Case { speaks: false, ..Case::new(&o.closed, &b) };
    assert!(matches!(quiet.decide_with_learner(&o, &scene, 30.0), Decision::GoTo { .. }));
}

#[test]
fn the_search_gives_up_off_the_map_when_stuck_without_viewpoints_or_with_nothing_to_learn() {
    let o = office();
    let scene = scene_of(&o, &o.map);
    let b = belief(&scene, &right_room(&o, &scene), 0.9);
    let off = Case { pose: Pose2 { x: -3.0, y: 1.0, yaw: 0.0 }, speaks: false, ..Case::new(&o.map, &b) };
    assert_eq!(off.decide(&o, &scene, 0.0), Decision::GiveUp(GiveUp::OffMap));
    // Nowhere free near the robot on the inflated map.
    let mut walls = o.map.clone();
    (0..24).for_each(|y| (0..72).for_each(|x| walls.set(Cell::new(x, y), OCCUPIED)));
    let here = Case { speaks: false, ..Case::new(&o.map, &b) };
    assert_eq!(here.decide_on(&o, &scene, &walls, 0.0), Decision::GiveUp(GiveUp::Stuck));
    // Teammates at every viewpoint: none left for this robot.
    let everywhere: Vec<Cell> = (0..scene.grid().len()).map(|i| scene.grid().cell(i)).collect();
    let crowded = Case { teammates: everywhere, speaks: false, ..Case::new(&o.map, &b) };
    assert_eq!(crowded.decide(&o, &scene, 0.0), Decision::GiveUp(GiveUp::NoViewpoint));
    // No viewpoint worth its travel.
    let mut o2 = office();
    o2.params.min_gain = 1e6;
    match here.decide(&o2, &scene, 0.0) {
        Decision::GiveUp(GiveUp::NothingToLearn { best_gain }) => assert!(best_gain > 0.0 && best_gain < 1e6),
        d => panic!("expected nothing to learn, got {d:?}"),
    }
}

#[test]
fn each_scene_policy_picks_a_reachable_viewpoint_by_its_own_score() {
    let o = office();
    let scene = scene_of(&o, &o.map);
    // Half the belief on one far cell of the right room, the rest even.
    let far = scene.grid().index(Cell::new(5, 0));
    let b = belief(&scene, &[far], 0.5);
    let mut case = Case::new(&o.map, &b);
    case.asked = rooms(&o, &scene).into_iter().map(|r| r.name).collect();
    let mut looks = Vec::new();
    for policy in [HlPolicy::GreedyInfoGain, HlPolicy::Convolutional, HlPolicy::MostLikely] {
        case.policy = policy;
        let Decision::GoTo { look, goal } = case.decide(&o, &scene, 0.0) else {
            panic!("{policy:?}: {:?}", case.decide(&o, &scene, 0.0))
        };
        assert!(inflate(&o.map, o.params.robot_radius).is_free(goal), "{policy:?}");
        looks.push((policy, look));
    }
    // The most likely cell, whatever the distance; the convolutional policy within the sensor's range of
    // the mass (range 1).
    assert_eq!(looks[2].1, Cell::new(5, 0), "{looks:?}");
    assert!(looks[1].1.chebyshev(Cell::new(5, 0)) <= 1, "{looks:?}");
    // Closed off by the door, the right room's mass counts for no policy: each looks in the left room.
    let closed_scene = scene_of(&o, &o.closed);
    let mut shut = Case::new(&o.closed, &b);
    shut.asked = case.asked.clone();
    for policy in [HlPolicy::GreedyInfoGain, HlPolicy::Convolutional, HlPolicy::MostLikely] {
        shut.policy = policy;
        match shut.decide(&o, &closed_scene, 0.0) {
            Decision::GoTo { look, .. } => assert!(look.x <= 2, "{policy:?}: {look:?}"),
            other => panic!("{policy:?}: {other:?}"),
        }
    }
}
