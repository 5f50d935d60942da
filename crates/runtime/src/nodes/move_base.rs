use hri_nav::{LaserScan, MoveBase, MoveBaseParams, MoveResult, Twist};

use super::localiser::{CYCLE, Localiser};
use crate::Result;
use hri_bus::msg::{GoalResult, Message};
use hri_bus::{Context, HandlerResult, Interface, Node};

/// `move_base`: goals from `move_base/goal` (the planner) or `navigation_goals` (people) to `cmd_vel` at
/// 10 Hz on the latest `map`, localised by `tf` and `odom`, replanning around what `scan` shows; each goal ends with
/// a `move_base/result` carrying its id (a new goal cancels the old one, and so does a `move_base/cancel`
/// naming it).
pub struct MoveBaseNode {
    params: MoveBaseParams,
    planner: Option<MoveBase>,
    pose: Localiser,
    scan: Option<LaserScan>,
    goal: Option<u64>,
}

impl MoveBaseNode {
    /// A node with these parameters (it waits for the first map).
    pub fn new(params: MoveBaseParams) -> Result<MoveBaseNode> {
        params.check()?;
        Ok(MoveBaseNode { params, planner: None, pose: Localiser::default(), scan: None, goal: None })
    }

    fn finish(&mut self, ctx: &mut Context, result: MoveResult) -> Result<()> {
        if let Some(id) = self.goal.take() {
            ctx.publish("cmd_vel", Message::Twist(Twist::default()))?;
            ctx.publish("move_base/result", Message::GoalResult(GoalResult { id, result }))?;
        }
        Ok(())
    }
}

impl Node for MoveBaseNode {
    fn name(&self) -> &str {
        "move_base"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            &["map", "tf", "odom", "scan", "move_base/goal", "move_base/cancel", "navigation_goals"],
            &["cmd_vel", "move_base/result"],
            Some(CYCLE),
        )
    }

    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> HandlerResult {
        if self.pose.take(msg) {
            return Ok(());
        }
        match msg {
            Message::Map(m) => {
                let grid = m.to_grid()?;
                match &mut self.planner {
                    Some(p) => p.set_map(&grid),
                    None => self.planner = Some(MoveBase::new(&grid, self.params.clone())?),
                }
            }
            Message::Scan(s) => self.scan = Some(s.clone()),
            Message::Goal(g) if topic.ends_with("move_base/cancel") => {
                if self.goal == Some(g.id)
                    && let Some(result) = self.planner.as_mut().and_then(MoveBase::cancel)
                {
                    self.finish(ctx, result)?;
                }
            }
            Message::Goal(g) => {
                let Some(planner) = &mut self.planner else {
                    let id = g.id;
                    let result = MoveResult::NotArrived { reason: "no map yet".into() };
                    return Ok(
                        ctx.publish("move_base/result", Message::GoalResult(GoalResult { id, result }))?
                    );
                };
                if let Some(old) = planner.set_goal(g.pose) {
                    self.finish(ctx, old)?;
                }
                if topic == "navigation_goals" {
                    ctx.log(format!("goal from {}: ({:.1}, {:.1})", g.from, g.pose.x, g.pose.y));
                }
                self.goal = Some(g.id);
            }
            _ => {}
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        let (Some(planner), Some(pose)) = (&mut self.planner, self.pose.pose()) else { return Ok(()) };
        if self.goal.is_none() || !planner.active() {
            return Ok(());
        }
        let step = planner.step(pose, self.scan.take().as_ref(), CYCLE.secs());
        match step.result {
            Some(r) => Ok(self.finish(ctx, r)?),
            None => Ok(ctx.publish("cmd_vel", Message::Twist(step.cmd))?),
        }
    }
}
