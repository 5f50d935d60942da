//! `move_base`: goals to velocity commands ([`MoveBase`]). The map is inflated by the robot's radius, A*
//! plans over it, a pursuit controller follows the plan, laser returns mark new obstacles in an overlay, and
//! the plan is redone when one of them blocks it. A goal ends [`MoveResult::Arrived`],
//! [`MoveResult::Canceled`] (cancelled, or superseded by a new goal) or [`MoveResult::NotArrived`] (no path,
//! for example when the door to the goal's room is closed, or no progress for `stuck_timeout_s`).

use serde::{Deserialize, Serialize};

use crate::amcl::LaserScan;
use crate::error::{Error, Result};
use crate::grid::{Cell, OCCUPIED, OccupancyGrid, Pose2};
use crate::path::astar;

/// A velocity command (`geometry_msgs/Twist`'s planar part).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Forward speed, m/s.
    pub linear: f64,
    /// Turn rate, rad/s, counter-clockwise.
    pub angular: f64,
}

/// How a goal ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "result")]
pub enum MoveResult {
    /// Within the goal tolerance.
    Arrived,
    /// Cancelled, or replaced by a newer goal.
    Canceled,
    /// Given up; the reason says why.
    NotArrived {
        /// For example "no path to the goal" or "no progress for 10 s".
        reason: String,
    },
}

/// Parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveBaseParams {
    /// Robot radius; the map is inflated by it (metres).
    pub robot_radius: f64,
    /// Top forward speed, m/s.
    pub max_speed: f64,
    /// Top turn rate, rad/s.
    pub max_turn: f64,
    /// Arrived when this close to the goal (metres).
    pub goal_tolerance: f64,
    /// The controller aims this far along the plan (metres).
    pub lookahead: f64,
    /// Laser returns closer than this mark obstacles (metres).
    pub obstacle_range: f64,
    /// Give up after this long without getting 0.1 m closer to the goal (seconds).
    pub stuck_timeout_s: f64,
    /// A goal too close to an obstacle is moved to the nearest reachable point within this distance
    /// (metres; the global planner's `default_tolerance`).
    pub goal_search_radius: f64,
}

impl Default for MoveBaseParams {
    fn default() -> Self {
        MoveBaseParams {
            robot_radius: 0.2,
            max_speed: 0.5,
            max_turn: 1.5,
            goal_tolerance: 0.15,
            lookahead: 0.35,
            obstacle_range: 2.5,
            stuck_timeout_s: 10.0,
            goal_search_radius: 0.5,
        }
    }
}

impl MoveBaseParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        for (f, v) in [
            ("robot_radius", self.robot_radius),
            ("max_speed", self.max_speed),
            ("max_turn", self.max_turn),
            ("goal_tolerance", self.goal_tolerance),
            ("lookahead", self.lookahead),
            ("obstacle_range", self.obstacle_range),
            ("stuck_timeout_s", self.stuck_timeout_s),
            ("goal_search_radius", self.goal_search_radius),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(Error::Grid(format!(
                    "move_base parameter `{f}`: {v} must be a non-negative number"
                )));
            }
        }
        if self.max_speed == 0.0 || self.goal_tolerance == 0.0 {
            return Err(Error::Grid(
                "move_base parameters `max_speed` and `goal_tolerance` must be positive".into(),
            ));
        }
        Ok(())
    }
}

/// Cells within `radius` metres of an obstacle (or unknown) cell become occupied.
pub fn inflate(grid: &OccupancyGrid, radius: f64) -> OccupancyGrid {
    let r = (radius / grid.resolution()).ceil() as i64;
    let mut out = grid.clone();
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    for i in 0..grid.len() {
        let c = grid.cell(i);
        if grid.is_free(c) {
            continue;
        }
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy > r * r {
                    continue;
                }
                let (x, y) = (c.x as i64 + dx, c.y as i64 + dy);
                if x >= 0 && y >= 0 && x < w && y < h {
                    let n = Cell::new(x as usize, y as usize);
                    if grid.is_free(n) {
                        out.set(n, OCCUPIED);
                    }
                }
            }
        }
    }
    out
}

/// What [`MoveBase::step`] returns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveBaseStep {
    /// The command to send.
    pub cmd: Twist,
    /// The goal's end, when it ended in this step.
    pub result: Option<MoveResult>,
    /// The plan was redone in this step (a new obstacle blocked it).
    pub replanned: bool,
}

/// The navigation node's logic.
#[derive(Clone, Debug)]
pub struct MoveBase {
    params: MoveBaseParams,
    /// The map as given (static obstacles).
    base: OccupancyGrid,
    /// The map with the obstacles the laser added.
    map: OccupancyGrid,
    inflated: OccupancyGrid,
    goal: Option<Pose2>,
    /// Where the plan ends: the goal, or the nearest free point to it within `goal_search_radius`.
    target: Option<(f64, f64)>,
    plan: Vec<(f64, f64)>,
    next: usize,
    best_distance: f64,
    since_progress: f64,
    /// Plans made (the first and every replan).
    pub plans: usize,
}

impl MoveBase {
    /// A planner for `map`.
    pub fn new(map: &OccupancyGrid, params: MoveBaseParams) -> Result<Self> {
        params.check()?;
        Ok(Self {
            inflated: inflate(map, params.robot_radius),
            base: map.clone(),
            map: map.clone(),
            params,
            goal: None,
            target: None,
            plan: Vec::new(),
            next: 0,
            best_distance: f64::INFINITY,
            since_progress: 0.0,
            plans: 0,
        })
    }

    /// Replaces the map (a door closed or opened); the current goal is replanned at the next step.
    pub fn set_map(&mut self, map: &OccupancyGrid) {
        self.inflated = inflate(map, self.params.robot_radius);
        self.base = map.clone();
        self.map = map.clone();
        self.plan.clear();
    }

    /// The current plan (world points).
    pub fn plan(&self) -> &[(f64, f64)] {
        &self.plan
    }

    /// Whether a goal is active.
    pub fn active(&self) -> bool {
        self.goal.is_some()
    }

    /// Sets a new goal; a goal still active is superseded and reported [`MoveResult::Canceled`]. Obstacles
    /// the laser marked for the previous goal are forgotten (things move; they are marked again when seen).
    pub fn set_goal(&mut self, goal: Pose2) -> Option<MoveResult> {
        if self.map != self.base {
            self.map = self.base.clone();
            self.inflated = inflate(&self.map, self.params.robot_radius);
        }
        let old = self.goal.replace(goal).map(|_| MoveResult::Canceled);
        self.plan.clear();
        self.target = None;
        self.best_distance = f64::INFINITY;
        self.since_progress = 0.0;
        old
    }

    /// Cancels the active goal.
    pub fn cancel(&mut self) -> Option<MoveResult> {
        self.plan.clear();
        self.goal.take().map(|_| MoveResult::Canceled)
    }

    fn replan(&mut self, from: Pose2, goal: Pose2) -> bool {
        self.plans += 1;
        let (Some(s), Some(g)) =
            (self.inflated.world_to_cell(from.x, from.y), self.inflated.world_to_cell(goal.x, goal.y))
        else {
            return false;
        };
        // The robot may stand in the inflated margin (close to a wall): plan from the nearest free cell.
        let start = nearest_free(&self.inflated, s, 20).unwrap_or(s);
        let reach = (self.params.goal_search_radius / self.inflated.resolution()).ceil() as i64;
        let Some(g) = nearest_free(&self.inflated, g, reach) else { return false };
        let Some(path) = astar(&self.inflated, start, g) else { return false };
        self.plan = path.cells.iter().map(|c| self.inflated.cell_center(*c)).collect();
        self.target = self.plan.last().copied();
        self.next = 0;
        true
    }

    fn mark_obstacles(&mut self, pose: Pose2, scan: &LaserScan) -> bool {
        let mut blocked = false;
        for (i, &r) in scan.ranges.iter().enumerate() {
            if !(r.is_finite() && r < scan.range_max && r < self.params.obstacle_range) {
                continue;
            }
            let a = pose.yaw + scan.angle_min + i as f64 * scan.angle_increment;
            let (x, y) = (pose.x + r * a.cos(), pose.y + r * a.sin());
            // Returns next to a known wall are the wall (range noise), not a new obstacle.
            let near_known = |c: Cell| {
                (-2i64..=2).any(|dy| {
                    (-2i64..=2).any(|dx| {
                        self.base
                            .checked_cell(c.x as i64 + dx, c.y as i64 + dy)
                            .is_none_or(|n| !self.base.is_free(n))
                    })
                })
            };
            if let Some(c) = self.map.world_to_cell(x, y)
                && self.map.is_free(c)
                && !near_known(c)
            {
                self.map.set(c, OCCUPIED);
                blocked = true;
            }
        }
        if blocked {
            self.inflated = inflate(&self.map, self.params.robot_radius);
        }
        blocked
    }

    /// One control step from the robot's pose estimate and (optionally) a laser scan taken there.
    pub fn step(&mut self, pose: Pose2, scan: Option<&LaserScan>, dt: f64) -> MoveBaseStep {
        let mut out = MoveBaseStep { cmd: Twist::default(), result: None, replanned: false };
        let Some(goal) = self.goal else { return out };
        let (tx, ty) = self.target.unwrap_or((goal.x, goal.y));
        let to_goal = ((tx - pose.x).powi(2) + (ty - pose.y).powi(2))
            .sqrt()
            .min(((goal.x - pose.x).powi(2) + (goal.y - pose.y).powi(2)).sqrt());
        if to_goal <= self.params.goal_tolerance {
            self.goal = None;
            self.plan.clear();
            out.result = Some(MoveResult::Arrived);
            return out;
        }
        let new_obstacles = scan.is_some_and(|s| self.mark_obstacles(pose, s));
        let plan_blocked = new_obstacles
            && self.plan[self.next.min(self.plan.len())..]
                .iter()
                .any(|&(x, y)| self.inflated.world_to_cell(x, y).is_none_or(|c| !self.inflated.is_free(c)));
        if self.plan.is_empty() || plan_blocked {
            out.replanned = !self.plan.is_empty();
            if !self.replan(pose, goal) {
                self.goal = None;
                out.result = Some(MoveResult::NotArrived { reason: "no path to the goal".into() });
                return out;
            }
        }
        if to_goal < self.best_distance - 0.1 {
            self.best_distance = to_goal;
            self.since_progress = 0.0;
        } else {
            self.since_progress += dt;
            if self.since_progress > self.params.stuck_timeout_s {
                self.goal = None;
                self.plan.clear();
                out.result = Some(MoveResult::NotArrived {
                    reason: format!("no progress for {:.0} s", self.params.stuck_timeout_s),
                });
                return out;
            }
        }
        // Pursuit: the first plan point at least `lookahead` away, the goal itself at the end.
        while self.next + 1 < self.plan.len() {
            let (x, y) = self.plan[self.next];
            if ((x - pose.x).powi(2) + (y - pose.y).powi(2)).sqrt() >= self.params.lookahead {
                break;
            }
            self.next += 1;
        }
        let (tx, ty) = self.target.unwrap_or((goal.x, goal.y));
        let (ax, ay) = if self.next + 1 >= self.plan.len() { (tx, ty) } else { self.plan[self.next] };
        let heading = (ay - pose.y).atan2(ax - pose.x);
        let err = (heading - pose.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let p = &self.params;
        out.cmd = Twist {
            linear: p.max_speed * err.cos().max(0.0).powi(2) * (to_goal / 0.5).clamp(0.2, 1.0),
            angular: (2.0 * err).clamp(-p.max_turn, p.max_turn),
        };
        out
    }
}

/// The nearest free cell of `grid` within `reach` cells of `from` (square rings outwards; `from` itself when
/// free).
pub fn nearest_free(grid: &OccupancyGrid, from: Cell, reach: i64) -> Option<Cell> {
    if grid.is_free(from) {
        return Some(from);
    }
    for r in 1..=reach {
        for dy in -r..=r {
            for dx in -r..=r {
                if dx.abs() != r && dy.abs() != r {
                    continue;
                }
                if let Some(c) = grid.checked_cell(from.x as i64 + dx, from.y as i64 + dy)
                    && grid.is_free(c)
                {
                    return Some(c);
                }
            }
        }
    }
    None
}
