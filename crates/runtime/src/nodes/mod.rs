//! The robot's standard nodes.
//!
//! | node | subscribes | publishes |
//! |---|---|---|
//! | [`MapServer`] (`map_server`) | `world/doors` | `map` |
//! | [`Simulator`] (`sim`: base driver, laser, camera, doors) | `cmd_vel`, `camera/capture`, `world/door_commands` | `odom`, `scan`, `base_pose_ground_truth`, `camera/image`, `world/doors` |
//! | [`AmclNode`] (`amcl`) | `map`, `odom`, `scan` | `amcl_pose`, `tf` |
//! | [`MoveBaseNode`] (`move_base`) | `map`, `tf`, `odom`, `scan`, `move_base/goal`, `navigation_goals` | `cmd_vel`, `move_base/result` |
//! | [`VisionNode`] (`vs_vision`) | `camera/image` | `v_pack` |
//! | [`DetectorModel`] (`vs_detector`: the HL sensor model instead of images) | `camera/capture`, `base_pose_ground_truth`, `map` | `v_pack` |
//! | [`Planner`] (`vs_planner`) | `map`, `tf`, `odom`, `move_base/result`, `v_pack`, `human/answer` | `move_base/goal`, `camera/capture`, `human/query`, `belief`, `planner/status` |
//! | [`HumanNode`] (`human`) | `human/query` | `human/answer`, `world/door_commands` |

mod amcl;
mod desk;
mod detector;
mod human;
mod localiser;
mod map_server;
mod move_base;
mod planner;
mod simulator;
pub(crate) mod vision;

pub use amcl::AmclNode;
pub use desk::{Desk, OpenQuestion, Refusal, SharedDesk};
pub use detector::DetectorModel;
pub use human::{HumanNode, JUDGES_MOVES, NAMED_WITHIN_M, Person, WHAT_IS_AT};
pub use map_server::MapServer;
pub use move_base::MoveBaseNode;
pub use planner::{HEADING_TO, Planner, SharedLearner, WHOLE_MAP, learner_rooms};
pub use simulator::Simulator;
pub use vision::{NAMING_IDS, VisionNode, WATCH_IDS};

pub use crate::decision::PlannerParams;
