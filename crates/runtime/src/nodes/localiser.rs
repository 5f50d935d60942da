//! Where a node is ([`Localiser`]: `tf` composed with the latest odometry, as ROS nodes localise) and the
//! rate the base, the controller and the planner cycle at.

use hri_nav::Pose2;

use hri_bus::msg::{Message, Time, localise};

/// Where the robot is, from `tf` (map → odom, from `amcl`) and the latest `odom`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Localiser {
    tf: Option<Pose2>,
    odom: Option<Pose2>,
}

impl Localiser {
    /// Takes `tf` and `odom` messages; returns whether the message was one of them.
    pub fn take(&mut self, msg: &Message) -> bool {
        match msg {
            Message::Transform(t) => self.tf = Some(*t),
            Message::Odometry(o) => self.odom = Some(o.pose),
            _ => return false,
        }
        true
    }

    /// The pose in the map, once a transform and an odometry reading have come.
    pub fn pose(&self) -> Option<Pose2> {
        Some(localise(self.tf?, self.odom?))
    }
}

/// 10 Hz, the rate of the base, the controller and the planner.
pub(crate) const CYCLE: Time = Time(100_000);
