//! # Nav2's `navigate_to_pose` action over DDS
//!
//! Every Nav2 robot serves the action `navigate_to_pose` (`nav2_msgs/action/NavigateToPose`): a client sends
//! a goal pose, gets feedback while the robot drives and a result when it arrives, fails or is cancelled.
//! A ROS 2 action is three services and two topics under `<action>/_action/`: `send_goal`, `cancel_goal`
//! and `get_result` (DDS topics `rq/...Request` and `rr/...Reply`, types
//! `nav2_msgs::action::dds_::NavigateToPose_SendGoal_Request_` and so on), `feedback` and `status`
//! (`action_msgs::msg::dds_::GoalStatusArray_`). The request/reply pairing goes as rmw_fastrtps pairs it
//! (the "enhanced" mapping: the request's sample identity comes back as the reply's related sample
//! identity), done by `ros2-client` on the same `rustdds` as the rest of this crate; the goals' state
//! machine (accepted, executing, canceling, and the three ends), the cancel policy of `rcl_action` and
//! the QoS of `rcl_action`'s defaults are ours, here.
//!
//! - [`NavigateServer`]: the robot's side (`hri sim --ros2`): [`NavigateServer::poll`] accepts goals and
//!   cancel requests as [`ServerEvent`]s, the caller drives and reports [`NavigateServer::feedback`] and
//!   [`NavigateServer::finish`].
//! - [`NavigateClient`]: the planner's side (`hri robot --ros2`): [`NavigateClient::send`],
//!   [`NavigateClient::cancel`], and [`NavigateClient::poll`] for [`ClientEvent`]s.
//!
//! ```no_run
//! use hri_ros2::dds::DdsParams;
//! use hri_ros2::nav2::{NavigateClient, NavigateServer, NavigateToPoseGoal, Outcome, ServerEvent};
//!
//! let params = DdsParams { domain: 17, ..Default::default() };
//! let mut server = NavigateServer::new(&params, "bt_navigator", "navigate_to_pose")?;
//! let mut client = NavigateClient::new(&params, "vs_planner", "navigate_to_pose")?;
//! let goal = client.send(NavigateToPoseGoal::default())?;
//! loop {
//!     for event in server.poll()? {
//!         if let ServerEvent::Goal { goal, .. } = event {
//!             server.finish(goal, Outcome::Succeeded, Default::default())?;
//!         }
//!     }
//!     if !client.poll()?.is_empty() { break; }
//! }
//! # let _ = goal;
//! # Ok::<(), hri_ros2::Error>(())
//! ```

use std::collections::BTreeMap;
use std::fmt;

use ros2_client::action::{
    ActionClient, ActionClientQosPolicies, ActionServer, ActionServerQosPolicies, CancelGoalRequest,
    CancelGoalResponse, GetResultResponse, GoalId, GoalInfo, GoalStatusEnum, SendGoalResponse,
};
use ros2_client::action_msgs::{CancelGoalResponseEnum, GoalStatus, GoalStatusArray};
use ros2_client::builtin_interfaces::Time as RosTime;
use ros2_client::qos::{Durability, History, QosProfile};
use ros2_client::{
    ActionTypeName, Context, Message, Name, Node, NodeName, NodeOptions, RmwRequestId, ServiceMapping,
};
use rustdds::DomainParticipant;
use serde::{Deserialize, Serialize};

use crate::dds::DdsParams;
use crate::types::{Duration, PoseStamped, cdr_string};
use crate::{Error, Result};

/// The action's name on a Nav2 robot.
pub const ACTION_NAME: &str = "navigate_to_pose";
/// The action's package and type.
pub const ACTION_TYPE: (&str, &str) = ("nav2_msgs", "NavigateToPose");

/// `NavigateToPose`'s goal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseGoal {
    /// Where to go (`header.frame_id` is the map's frame, `map`).
    pub pose: PoseStamped,
    /// The behaviour tree's file ("" for the navigator's default).
    #[serde(deserialize_with = "cdr_string")]
    pub behavior_tree: String,
}
impl Message for NavigateToPoseGoal {}

/// `NavigateToPose`'s result: [`NavigateToPoseResult::NONE`] or one of the navigator's error codes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseResult {
    /// 0 (`NONE`) when the goal succeeded.
    pub error_code: u16,
    /// What went wrong, for a person.
    #[serde(deserialize_with = "cdr_string")]
    pub error_msg: String,
}
impl Message for NavigateToPoseResult {}

impl NavigateToPoseResult {
    /// No error.
    pub const NONE: u16 = 0;
    /// An error the navigator has no code for.
    pub const UNKNOWN: u16 = 9000;
    /// The behaviour tree could not be loaded.
    pub const FAILED_TO_LOAD_BEHAVIOR_TREE: u16 = 9001;
    /// A transform was missing.
    pub const TF_ERROR: u16 = 9002;
    /// The goal ran out of time.
    pub const TIMEOUT: u16 = 9003;
}

/// `NavigateToPose`'s feedback.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseFeedback {
    /// Where the robot is (map frame).
    pub current_pose: PoseStamped,
    /// How long it has been navigating to this goal.
    pub navigation_time: Duration,
    /// How long it expects to need still.
    pub estimated_time_remaining: Duration,
    /// Recovery behaviours run so far.
    pub number_of_recoveries: i16,
    /// Metres left along the path.
    pub distance_remaining: f32,
}
impl Message for NavigateToPoseFeedback {}

/// A goal's id (the 16-byte UUID its client chose), printed as 32 hex digits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct GoalKey(GoalId);

impl fmt::Display for GoalKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

/// How a goal ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Reached (`SUCCEEDED`).
    Succeeded,
    /// Given up, or preempted by a newer goal (`ABORTED`).
    Aborted,
    /// Cancelled at the client's request (`CANCELED`).
    Canceled,
}

impl Outcome {
    fn status(self) -> GoalStatusEnum {
        match self {
            Outcome::Succeeded => GoalStatusEnum::Succeeded,
            Outcome::Aborted => GoalStatusEnum::Aborted,
            Outcome::Canceled => GoalStatusEnum::Canceled,
        }
    }
}

/// A goal's state as the action's `status` topic and `get_result` say it (`action_msgs/GoalStatus`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalState {
    /// Not known to the server (0).
    Unknown,
    /// Accepted, not started (1).
    Accepted,
    /// Being carried out (2).
    Executing,
    /// A cancel was accepted, the goal has not ended yet (3).
    Canceling,
    /// Ended (4, 5, 6).
    Ended(Outcome),
}

impl From<GoalStatusEnum> for GoalState {
    fn from(s: GoalStatusEnum) -> GoalState {
        match s {
            GoalStatusEnum::Unknown => GoalState::Unknown,
            GoalStatusEnum::Accepted => GoalState::Accepted,
            GoalStatusEnum::Executing => GoalState::Executing,
            GoalStatusEnum::Canceling => GoalState::Canceling,
            GoalStatusEnum::Succeeded => GoalState::Ended(Outcome::Succeeded),
            GoalStatusEnum::Canceled => GoalState::Ended(Outcome::Canceled),
            GoalStatusEnum::Aborted => GoalState::Ended(Outcome::Aborted),
        }
    }
}

fn is_active(s: GoalStatusEnum) -> bool {
    matches!(s, GoalStatusEnum::Accepted | GoalStatusEnum::Executing | GoalStatusEnum::Canceling)
}

fn dds_err(what: &str, e: impl fmt::Debug) -> Error {
    Error::Dds(format!("{what}: {e:?}"))
}

/// `rcl_action`'s default QoS: the three services reliable, volatile, keep last 10 (ROS 2's services
/// default), feedback the same (ROS 2's default), status reliable, transient local, keep last 1.
fn qos() -> (QosProfile, QosProfile, QosProfile) {
    let services = QosProfile::publisher_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let feedback = services.clone();
    let status = QosProfile::publisher_default()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 });
    (services, feedback, status)
}

/// A ROS 2 node on its own participant (so its `ros_discovery_info` is its own), where `params` say.
fn ros_node(params: &DdsParams, name: &str) -> Result<(Node, DomainParticipant)> {
    let participant = params.participant()?;
    let context = Context::from_domain_participant(participant.clone())
        .map_err(|e| dds_err("creating the ROS 2 context", e))?;
    let node_name = NodeName::new("/", name).map_err(|e| Error::Param {
        field: "node",
        message: format!("`{name}` is not a ROS 2 node name: {e:?}"),
    })?;
    let node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| dds_err("creating the ROS 2 node", e))?;
    Ok((node, participant))
}

/// Checks that `name` can be a ROS 2 topic or action name (letters, digits, `_` and `/`); the error names
/// `field`.
pub(crate) fn check_ros_name(field: &'static str, name: &str) -> Result<()> {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || "_/".contains(c)) {
        Ok(())
    } else {
        Err(Error::Param {
            field,
            message: format!("`{name}` is not a ROS 2 name: letters, digits, `_` and `/`"),
        })
    }
}

fn action_name(action: &str) -> Result<Name> {
    let full = if action.starts_with('/') { action.to_string() } else { format!("/{action}") };
    Name::parse(&full).map_err(|e| Error::Param {
        field: "action",
        message: format!("`{action}` is not a ROS 2 action name: {e:?}"),
    })
}

/// The cancel request's goal id and time. `ros2-client` keeps `CancelGoalRequest`'s one field private, so
/// the request is read through its own serialisation: the same CDR bytes as a bare `GoalInfo`.
fn cancel_target(request: &CancelGoalRequest) -> Result<GoalInfo> {
    let bytes = cdr::serialize::<_, _, cdr::CdrLe>(request, cdr::Infinite)
        .map_err(|e| dds_err("reading a cancel request", e))?;
    cdr::deserialize::<GoalInfo>(&bytes).map_err(|e| dds_err("reading a cancel request", e))
}

/// What a client asked of a [`NavigateServer`].
#[derive(Clone, Debug, PartialEq)]
pub enum ServerEvent {
    /// A new goal, accepted and executing; the caller drives to it and ends it with
    /// [`NavigateServer::finish`]. A Nav2 navigator preempts the goal it was carrying out: end that one
    /// [`Outcome::Aborted`].
    Goal {
        /// Its id.
        goal: GoalKey,
        /// What it asks.
        request: NavigateToPoseGoal,
    },
    /// A cancel request accepted for this goal (now `CANCELING`); end it [`Outcome::Canceled`] once the
    /// robot has stopped.
    Cancel {
        /// The goal.
        goal: GoalKey,
    },
}

struct ServerGoal {
    info: GoalInfo,
    status: GoalStatusEnum,
    result: Option<NavigateToPoseResult>,
    /// `get_result` requests waiting for the end.
    waiting: Vec<RmwRequestId>,
}

/// Ended goals kept for late `get_result` requests and in the status list.
const KEPT_ENDED: usize = 16;

/// The server of a `navigate_to_pose` action (the robot's side).
pub struct NavigateServer {
    _node: Node,
    server: ActionServer<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>,
    goals: BTreeMap<GoalId, ServerGoal>,
    /// Ended goals, oldest first.
    ended: Vec<GoalId>,
}

impl NavigateServer {
    /// Serves `action` (`navigate_to_pose` on a Nav2 robot) from a ROS 2 node named `node`.
    pub fn new(params: &DdsParams, node: &str, action: &str) -> Result<NavigateServer> {
        let (mut ros, _) = ros_node(params, node)?;
        let (services, feedback, status) = qos();
        let policies = ActionServerQosPolicies {
            goal_service: services.clone(),
            result_service: services.clone(),
            cancel_service: services,
            feedback_publisher: feedback,
            status_publisher: status,
        };
        let server = ros
            .create_action_server(
                ServiceMapping::Enhanced,
                &action_name(&params.remap.name(action))?,
                &ActionTypeName::new(ACTION_TYPE.0, ACTION_TYPE.1),
                policies,
            )
            .map_err(|e| dds_err("creating the action server", e))?;
        Ok(NavigateServer { _node: ros, server, goals: BTreeMap::new(), ended: Vec::new() })
    }

    /// Takes what clients sent since the last call: goals (accepted at once), cancel requests (answered
    /// by `rcl_action`'s policy: a goal id, every goal accepted at or before a time, or all), and
    /// `get_result` requests (answered when their goal ends).
    pub fn poll(&mut self) -> Result<Vec<ServerEvent>> {
        let mut events = Vec::new();
        let mut changed = false;
        while let Some((req, send)) =
            self.server.receive_goal().map_err(|e| dds_err("receiving a goal", e))?
        {
            if self.goals.contains_key(&send.goal_id) {
                continue; // a duplicate of a goal already known: rcl_action rejects it by ignoring it
            }
            let stamp = RosTime::now();
            self.server
                .send_goal_response(req, SendGoalResponse { accepted: true, stamp })
                .map_err(|e| dds_err("answering a goal", e))?;
            let info = GoalInfo { goal_id: send.goal_id, stamp };
            self.goals.insert(
                send.goal_id,
                ServerGoal { info, status: GoalStatusEnum::Executing, result: None, waiting: Vec::new() },
            );
            events.push(ServerEvent::Goal { goal: GoalKey(send.goal_id), request: send.goal });
            changed = true;
        }
        while let Some((req, cancel)) =
            self.server.receive_cancel_request().map_err(|e| dds_err("receiving a cancel request", e))?
        {
            let target = cancel_target(&cancel)?;
            let (response, canceling) = self.cancel(&target);
            for id in &canceling {
                events.push(ServerEvent::Cancel { goal: GoalKey(*id) });
            }
            changed |= !canceling.is_empty();
            self.server.send_cancel_response(req, response).map_err(|e| dds_err("answering a cancel", e))?;
        }
        while let Some((req, ask)) =
            self.server.receive_result_request().map_err(|e| dds_err("receiving a result request", e))?
        {
            match self.goals.get_mut(&ask.goal_id) {
                Some(g) if g.result.is_some() => {
                    let response =
                        GetResultResponse { status: g.status, result: g.result.clone().unwrap_or_default() };
                    self.server.send_result(req, response).map_err(|e| dds_err("sending a result", e))?;
                }
                Some(g) => g.waiting.push(req),
                None => {
                    let response = GetResultResponse {
                        status: GoalStatusEnum::Unknown,
                        result: NavigateToPoseResult::default(),
                    };
                    self.server.send_result(req, response).map_err(|e| dds_err("sending a result", e))?;
                }
            }
        }
        if changed {
            self.publish_status()?;
        }
        Ok(events)
    }

    /// `rcl_action`'s cancel policy: goal id zero and time zero cancel every goal; id zero and a time,
    /// those accepted at or before it; an id, that goal (and, with a time, those before it too).
    fn cancel(&mut self, target: &GoalInfo) -> (CancelGoalResponse, Vec<GoalId>) {
        let all = target.goal_id == GoalId::ZERO;
        let before = (target.stamp != RosTime::ZERO).then_some(target.stamp.to_nanos());
        let mut canceling = Vec::new();
        let mut infos = Vec::new();
        for (id, g) in &mut self.goals {
            let by_id = !all && *id == target.goal_id;
            let by_time = before.is_some_and(|t| g.info.stamp.to_nanos() <= t);
            let selected = by_id || by_time || (all && before.is_none());
            if selected && matches!(g.status, GoalStatusEnum::Accepted | GoalStatusEnum::Executing) {
                g.status = GoalStatusEnum::Canceling;
                canceling.push(*id);
                infos.push(g.info.clone());
            }
        }
        let return_code = if !canceling.is_empty() {
            CancelGoalResponseEnum::None
        } else if !all {
            match self.goals.get(&target.goal_id) {
                None => CancelGoalResponseEnum::UnknownGoal,
                Some(g) if !is_active(g.status) => CancelGoalResponseEnum::GoalTerminated,
                Some(_) => CancelGoalResponseEnum::Rejected,
            }
        } else {
            CancelGoalResponseEnum::Rejected
        };
        (CancelGoalResponse { return_code, goals_canceling: infos }, canceling)
    }

    /// Sends feedback on an executing goal.
    pub fn feedback(&self, goal: GoalKey, feedback: NavigateToPoseFeedback) -> Result<()> {
        self.server.send_feedback(goal.0, feedback).map(|_| ()).map_err(|e| dds_err("sending feedback", e))
    }

    /// The goals not ended yet, oldest first.
    pub fn active(&self) -> Vec<GoalKey> {
        let mut v: Vec<(&GoalInfo, GoalId)> =
            self.goals.iter().filter(|(_, g)| is_active(g.status)).map(|(id, g)| (&g.info, *id)).collect();
        v.sort_by_key(|(info, _)| info.stamp.to_nanos());
        v.into_iter().map(|(_, id)| GoalKey(id)).collect()
    }

    /// Ends a goal: its result goes to every client that asked for it, its status to the `status` topic.
    /// A goal that is unknown or already ended is an error.
    pub fn finish(&mut self, goal: GoalKey, outcome: Outcome, result: NavigateToPoseResult) -> Result<()> {
        let g = self.goals.get_mut(&goal.0).filter(|g| is_active(g.status)).ok_or_else(|| Error::Param {
            field: "goal",
            message: format!("goal {goal} is not an active goal of this server"),
        })?;
        g.status = outcome.status();
        for req in g.waiting.drain(..) {
            let response = GetResultResponse { status: g.status, result: result.clone() };
            self.server.send_result(req, response).map_err(|e| dds_err("sending a result", e))?;
        }
        g.result = Some(result);
        self.ended.push(goal.0);
        if self.ended.len() > KEPT_ENDED {
            let old = self.ended.remove(0);
            self.goals.remove(&old);
        }
        self.publish_status()
    }

    fn publish_status(&self) -> Result<()> {
        let status_list =
            self.goals.values().map(|g| GoalStatus { goal_info: g.info.clone(), status: g.status }).collect();
        self.server
            .send_goal_statuses(GoalStatusArray { status_list })
            .map(|_| ())
            .map_err(|e| dds_err("publishing the goals' status", e))
    }
}

/// What a [`NavigateClient`] heard about its goals.
#[derive(Clone, Debug, PartialEq)]
pub enum ClientEvent {
    /// The server accepted the goal.
    Accepted {
        /// The goal.
        goal: GoalKey,
    },
    /// The server rejected it; it will not be carried out.
    Rejected {
        /// The goal.
        goal: GoalKey,
    },
    /// Progress.
    Feedback {
        /// The goal.
        goal: GoalKey,
        /// What the server said.
        feedback: NavigateToPoseFeedback,
    },
    /// The goal ended.
    Finished {
        /// The goal.
        goal: GoalKey,
        /// How (`GoalState::Unknown` when the server had never heard of it).
        state: GoalState,
        /// The navigator's result.
        result: NavigateToPoseResult,
    },
}

struct ClientGoal {
    /// The `send_goal` request, until its answer.
    sent: Option<RmwRequestId>,
    /// The `get_result` request, once accepted.
    result: Option<RmwRequestId>,
}

/// The client of a `navigate_to_pose` action (the planner's side).
pub struct NavigateClient {
    _node: Node,
    participant: DomainParticipant,
    /// The DDS topics' common part, `navigate_to_pose/_action/`.
    base: String,
    client: ActionClient<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>,
    goals: BTreeMap<GoalId, ClientGoal>,
}

impl NavigateClient {
    /// A client of `action` (`navigate_to_pose` on a Nav2 robot) on a ROS 2 node named `node`.
    pub fn new(params: &DdsParams, node: &str, action: &str) -> Result<NavigateClient> {
        let (mut ros, participant) = ros_node(params, node)?;
        let (services, feedback, status) = qos();
        let policies = ActionClientQosPolicies {
            goal_service: services.clone(),
            result_service: services.clone(),
            cancel_service: services,
            feedback_subscription: feedback,
            status_subscription: status,
        };
        let action = params.remap.name(action);
        let name = action_name(&action)?;
        let base = format!("{}/_action/", action.trim_matches('/'));
        let client = ros
            .create_action_client(
                ServiceMapping::Enhanced,
                &name,
                &ActionTypeName::new(ACTION_TYPE.0, ACTION_TYPE.1),
                policies,
            )
            .map_err(|e| dds_err("creating the action client", e))?;
        Ok(NavigateClient { _node: ros, participant, base, client, goals: BTreeMap::new() })
    }

    /// Whether a server has been discovered: the readers of `send_goal` and `get_result` requests and the
    /// writers of their replies (a goal sent before may be lost; give the match a few hundred
    /// milliseconds more, as for any reliable volatile topic).
    pub fn server_ready(&self) -> bool {
        let readers = self.participant.discovered_readers();
        let writers = self.participant.discovered_writers();
        ["send_goal", "get_result"].iter().all(|service| {
            let request = format!("rq/{}{service}Request", self.base);
            let reply = format!("rr/{}{service}Reply", self.base);
            readers.iter().any(|r| r.subscription_topic_data.topic_name() == &request)
                && writers.iter().any(|w| w.publication_topic_data.topic_name == reply)
        })
    }

    /// Sends a goal; its answer comes as [`ClientEvent::Accepted`] or [`ClientEvent::Rejected`].
    pub fn send(&mut self, goal: NavigateToPoseGoal) -> Result<GoalKey> {
        let (req, id) = self.client.send_goal(goal).map_err(|e| dds_err("sending a goal", e))?;
        self.goals.insert(id, ClientGoal { sent: Some(req), result: None });
        Ok(GoalKey(id))
    }

    /// Asks the server to cancel a goal; it ends [`Outcome::Canceled`] (or otherwise, if it ended first).
    pub fn cancel(&mut self, goal: GoalKey) -> Result<()> {
        self.client.cancel_goal(goal.0).map(|_| ()).map_err(|e| dds_err("cancelling a goal", e))
    }

    /// The goals sent and not ended yet.
    pub fn pending(&self) -> Vec<GoalKey> {
        self.goals.keys().map(|id| GoalKey(*id)).collect()
    }

    /// Takes the answers, feedback and results that came since the last call.
    pub fn poll(&mut self) -> Result<Vec<ClientEvent>> {
        let mut events = Vec::new();
        while let Some((req, response)) = self
            .client
            .goal_client()
            .receive_response()
            .map_err(|e| dds_err("receiving a goal's answer", e))?
        {
            let Some((&id, _)) = self.goals.iter().find(|(_, g)| g.sent == Some(req)) else { continue };
            if response.accepted {
                let ask = self.client.request_result(id).map_err(|e| dds_err("asking for a result", e))?;
                if let Some(g) = self.goals.get_mut(&id) {
                    g.sent = None;
                    g.result = Some(ask);
                }
                events.push(ClientEvent::Accepted { goal: GoalKey(id) });
            } else {
                self.goals.remove(&id);
                events.push(ClientEvent::Rejected { goal: GoalKey(id) });
            }
        }
        while let Some((message, _)) =
            self.client.feedback_subscription().take().map_err(|e| dds_err("receiving feedback", e))?
        {
            if self.goals.contains_key(&message.goal_id) {
                events.push(ClientEvent::Feedback {
                    goal: GoalKey(message.goal_id),
                    feedback: message.feedback,
                });
            }
        }
        while let Some((req, response)) =
            self.client.result_client().receive_response().map_err(|e| dds_err("receiving a result", e))?
        {
            let Some((&id, _)) = self.goals.iter().find(|(_, g)| g.result == Some(req)) else { continue };
            self.goals.remove(&id);
            events.push(ClientEvent::Finished {
                goal: GoalKey(id),
                state: response.status.into(),
                result: response.result,
            });
        }
        // Cancel answers carry nothing the results do not: drained so they do not pile up.
        while self
            .client
            .cancel_client()
            .receive_response()
            .map_err(|e| dds_err("receiving a cancel's answer", e))?
            .is_some()
        {}
        Ok(events)
    }
}
