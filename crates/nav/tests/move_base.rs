//! move_base on the shipped office: a simulated robot (exact pose, laser on the true world) reaches goals
//! in other rooms, replans around an obstacle that is not on the map, reports a closed door's room as not
//! reachable, and reports a superseded goal as cancelled.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use hri_nav::*;

fn office() -> (OccupancyGrid, MapLayout) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../maps/office");
    (read_map(dir.join("office.yaml")).unwrap(), MapLayout::read(dir.join("office.layout.yaml")).unwrap())
}

fn room_centre(grid: &OccupancyGrid, layout: &MapLayout, name: &str) -> Pose2 {
    let c = layout.room(name).unwrap().cells;
    let (x, y) = grid.cell_center(Cell::new((c.x0 + c.x1) / 2, (c.y0 + c.y1) / 2));
    Pose2 { x, y, yaw: 0.0 }
}

/// Runs the robot in `world` (the truth, which may have obstacles the planner's map lacks) until the goal
/// ends or `limit` seconds pass; returns the result, the time and how many times it replanned.
fn go(
    world: &OccupancyGrid,
    mb: &mut MoveBase,
    pose: &mut Pose2,
    limit: f64,
) -> (Option<MoveResult>, f64, usize) {
    let dt = 0.1;
    let mut t = 0.0;
    let mut replans = 0;
    while t < limit {
        let scan = simulate_scan(world, *pose, 180, -std::f64::consts::PI, std::f64::consts::TAU, 8.0);
        let step = mb.step(*pose, Some(&scan), dt);
        replans += usize::from(step.replanned);
        if step.result.is_some() {
            return (step.result, t, replans);
        }
        let Twist { linear, angular } = step.cmd;
        let next = Pose2 {
            x: pose.x + linear * dt * (pose.yaw + angular * dt / 2.0).cos(),
            y: pose.y + linear * dt * (pose.yaw + angular * dt / 2.0).sin(),
            yaw: pose.yaw + angular * dt,
        };
        // The world stops the robot at obstacles.
        if world.world_to_cell(next.x, next.y).is_some_and(|c| world.is_free(c)) {
            *pose = next;
        } else {
            pose.yaw = next.yaw;
        }
        t += dt;
    }
    (None, t, replans)
}

#[test]
fn goals_in_other_rooms_are_reached_and_an_unmapped_obstacle_is_avoided() {
    let (grid, layout) = office();
    let mut mb = MoveBase::new(&grid, MoveBaseParams::default()).unwrap();
    let mut pose = room_centre(&grid, &layout, "room 1");
    assert_eq!(mb.set_goal(room_centre(&grid, &layout, "room 5")), None);
    let (result, t, _) = go(&grid, &mut mb, &mut pose, 120.0);
    assert_eq!(result, Some(MoveResult::Arrived), "after {t:.1} s at {pose:?}");
    // A box in the corridor that the map does not have: the laser sees it and the plan goes around.
    let mut world = grid.clone();
    let corridor = layout.room("corridor").unwrap().cells;
    let mid_y = (corridor.y0 + corridor.y1) / 2;
    // It fills the corridor's lower two thirds, where the straight way between the doors runs.
    for x in 100..120 {
        for y in corridor.y0..=mid_y + 5 {
            world.set(Cell::new(x, y), OCCUPIED);
        }
    }
    mb.set_goal(room_centre(&grid, &layout, "room 1"));
    let (result, t, replans) = go(&world, &mut mb, &mut pose, 150.0);
    assert_eq!(result, Some(MoveResult::Arrived), "after {t:.1} s at {pose:?}");
    assert!(replans >= 1, "the plan was never redone");
}

#[test]
fn a_closed_door_makes_its_room_unreachable_and_a_new_goal_cancels_the_old() {
    let (mut grid, layout) = office();
    let mut pose = room_centre(&grid, &layout, "room 1");
    let room3 = room_centre(&grid, &layout, "room 3");
    layout.close_door(&mut grid, "door 3").unwrap();
    let mut mb = MoveBase::new(&grid, MoveBaseParams::default()).unwrap();
    mb.set_goal(room3);
    let (result, _, _) = go(&grid, &mut mb, &mut pose, 5.0);
    assert!(
        matches!(result, Some(MoveResult::NotArrived { ref reason }) if reason.contains("no path")),
        "{result:?}"
    );
    // Opening it again (a new map) makes the goal reachable.
    layout.open_door(&mut grid, "door 3").unwrap();
    mb.set_map(&grid);
    mb.set_goal(room3);
    assert!(mb.active());
    let superseded = mb.set_goal(room_centre(&grid, &layout, "room 2"));
    assert_eq!(superseded, Some(MoveResult::Canceled));
    assert_eq!(mb.cancel(), Some(MoveResult::Canceled));
    assert_eq!(mb.cancel(), None);
    assert!(MoveBase::new(&grid, MoveBaseParams { max_speed: -1.0, ..MoveBaseParams::default() }).is_err());
}
