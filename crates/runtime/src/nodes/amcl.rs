use hri_nav::{Amcl, AmclParams, LaserScan, Pose2, PoseEstimate};

use crate::Result;
use hri_bus::msg::{Message, map_to_odom};
use hri_bus::{Context, HandlerResult, Interface, Node};

/// `amcl`: localises from `odom` and `scan` on the first `map` it receives; publishes `amcl_pose` when the
/// filter updates (and the initial estimate as soon as it has a map), and with it the map → odom transform
/// on `tf`, so that other nodes localise between updates from the odometry. Like ROS's amcl, it sends the
/// last transform again with every scan that does not update the filter (a still robot's filter does not
/// update), so that a node that starts late, as a process of a distributed run may, can still localise.
pub struct AmclNode {
    params: AmclParams,
    initial: PoseEstimate,
    seed: u64,
    filter: Option<Amcl>,
    scan: Option<LaserScan>,
    odom: Pose2,
    /// The last map → odom transform sent.
    last_tf: Option<Pose2>,
}

impl AmclNode {
    /// A filter that starts around `initial` (ROS's `initial_pose`), seeded.
    pub fn new(params: AmclParams, initial: PoseEstimate, seed: u64) -> Result<AmclNode> {
        params.check()?;
        Ok(AmclNode { params, initial, seed, filter: None, scan: None, odom: initial.pose, last_tf: None })
    }
}

impl AmclNode {
    fn publish(&mut self, ctx: &mut Context) -> Result<()> {
        let Some(f) = &self.filter else { return Ok(()) };
        let e = f.estimate();
        ctx.publish("amcl_pose", Message::PoseEstimate(e))?;
        let tf = map_to_odom(e.pose, self.odom);
        self.last_tf = Some(tf);
        Ok(ctx.publish("tf", Message::Transform(tf))?)
    }
}

impl Node for AmclNode {
    fn name(&self) -> &str {
        "amcl"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["map", "odom", "scan"], &["amcl_pose", "tf"], None)
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        match msg {
            // The first map is the one localised in (a closed door is a small change the laser model
            // tolerates, as amcl on a static map does).
            Message::Map(m) if self.filter.is_none() => {
                let f = Amcl::new(&m.to_grid()?, self.params.clone(), self.initial, self.seed)?;
                self.filter = Some(f);
                self.publish(ctx)?;
            }
            // The scan waits for the odometry reading of the same instant (the base publishes it next).
            Message::Scan(s) => self.scan = Some(s.clone()),
            Message::Odometry(o) => {
                self.odom = o.pose;
                let Some(f) = &mut self.filter else { return Ok(()) };
                let scan = self.scan.take();
                if f.update(o.pose, scan.as_ref()) {
                    self.publish(ctx)?;
                } else if let (Some(_), Some(tf)) = (scan, self.last_tf) {
                    ctx.publish("tf", Message::Transform(tf))?;
                }
            }
            _ => {}
        }
        Ok(())
    }
}
