//! # Launching the robot's nodes as ROS 2 processes
//!
//! What `hri run --bus ros2`, `hri node` and `hri team` are made of, as library code:
//!
//! - [`BridgeTopics`]: which topics a bridge carries, for a whole robot on one bus
//!   ([`BridgeTopics::of_robot`]) or for the nodes of one process ([`BridgeTopics::of_process`]);
//! - [`robot_bridge`], [`process_bridge`]: the [`DdsBridge`] node for each, announcing its nodes to ROS 2
//!   tools and bringing RViz's `goal_pose` in as `navigation_goals`;
//! - [`select_nodes`] picks a process's nodes (a node, a robot's namespace, or `world`);
//!   [`run_process`] runs them on DDS until the planner's verdict;
//! - [`Launch`] starts a process per unit on one shared clock, watches them, kills and restarts them at
//!   virtual times ([`Fault`]), reporting each [`LaunchEvent`] to a callback; [`record`] records what
//!   crosses DDS meanwhile.
//!
//! The caller builds the nodes and the command line of each process: this module knows processes,
//! topics and clocks, not what the robot's nodes do.
//!
//! ```
//! use hri_bus::Interface;
//! use hri_ros2::launch::BridgeTopics;
//!
//! // A planner process: it sends its status and belief, and hears the others' beliefs (a shared topic).
//! let planner = Interface {
//!     publishes: vec!["planner/status".into(), "belief".into()],
//!     subscribes: vec!["belief".into(), "amcl_pose".into()],
//!     ..Default::default()
//! };
//! let t = BridgeTopics::of_process(&planner);
//! assert_eq!(t.outgoing, ["belief", "planner/status", "rosout"]);
//! assert_eq!(t.incoming, ["amcl_pose", "belief"]);
//! ```

use std::process::{Child, Command, ExitStatus};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use hri_bus::msg::{LogMsg, Message, Time};
use hri_bus::{Executor, ExecutorParams, Interface, Node, Record, Recording, RunSummary};

use crate::dds::{DdsBridge, DdsParams, RosNode};
use crate::{Error, Result, ros_topic};

/// The topic whose message ends a process's run: the planner's verdict.
pub const STOP_TOPIC: &str = "planner/status";

/// The topics a bridge carries, each sorted and once.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BridgeTopics {
    /// Bus topics sent to DDS.
    pub outgoing: Vec<String>,
    /// DDS topics brought onto the bus.
    pub incoming: Vec<String>,
}

impl BridgeTopics {
    /// A whole robot on one bus: every bridged topic its nodes publish goes out (and `rosout`); each
    /// robot's `navigation_goals` comes in, so that a ROS 2 user can send goals.
    pub fn of_robot<'a>(interfaces: impl IntoIterator<Item = &'a Interface>) -> BridgeTopics {
        let mut outgoing: Vec<String> = Vec::new();
        let mut incoming: Vec<String> = Vec::new();
        for i in interfaces {
            outgoing.extend(i.publishes.iter().filter(|t| ros_topic(t).is_ok()).cloned());
            incoming.extend(i.subscribes.iter().filter(|t| t.ends_with("navigation_goals")).cloned());
        }
        outgoing.push("rosout".into());
        outgoing.retain(|t| !incoming.contains(t));
        BridgeTopics { outgoing: sorted(outgoing), incoming: sorted(incoming) }
    }

    /// The nodes of one process (their interfaces merged): what they publish goes out (and `rosout`);
    /// what they subscribe to comes in, except what they publish themselves, unless every robot shares
    /// it (a team's `belief`, the person's questions): those come in from the others too.
    pub fn of_process(iface: &Interface) -> BridgeTopics {
        let mut outgoing: Vec<String> =
            iface.publishes.iter().filter(|t| ros_topic(t).is_ok()).cloned().collect();
        outgoing.push("rosout".into());
        let incoming = iface
            .subscribes
            .iter()
            .filter(|t| {
                ros_topic(t).is_ok()
                    && (!iface.publishes.contains(t) || hri_bus::remap::SHARED_TOPICS.contains(&t.as_str()))
            })
            .cloned()
            .collect();
        BridgeTopics { outgoing: sorted(outgoing), incoming: sorted(incoming) }
    }
}

/// Sorted, each once.
fn sorted(mut topics: Vec<String>) -> Vec<String> {
    topics.sort();
    topics.dedup();
    topics
}

/// What a recorder of the robot's DDS traffic subscribes to: every bridged topic its nodes publish, and
/// `rosout`.
pub fn recorded_topics<'a>(interfaces: impl IntoIterator<Item = &'a Interface>) -> Vec<String> {
    let mut topics: Vec<String> = Vec::new();
    for i in interfaces {
        topics.extend(i.publishes.iter().filter(|t| ros_topic(t).is_ok()).cloned());
    }
    topics.push("rosout".into());
    sorted(topics)
}

/// The bus nodes as ROS 2 tools should list them (`ros2 node list`), each with its topics and, like
/// every ROS node, `rosout`.
pub fn ros_nodes<'a>(nodes: impl IntoIterator<Item = (&'a str, Interface)>) -> Vec<RosNode> {
    nodes
        .into_iter()
        .map(|(name, mut iface)| {
            iface.publishes.push("rosout".into());
            RosNode::new(name, &iface)
        })
        .collect()
}

/// A bridge node and the topics it carries.
pub struct Bridged {
    /// The bridge, to add to the executor beside the nodes.
    pub bridge: DdsBridge,
    /// What it carries.
    pub topics: BridgeTopics,
}

/// The bridge of `nodes` carrying `topics` every `period`, announcing the nodes; goals a ROS 2 user sets
/// (RViz's "2D Goal Pose" on `goal_pose`, a robot's `robotK/goal_pose` in a team) reach the
/// `navigation_goals` it brings in.
fn bridge_of<'a>(
    dds: &DdsParams,
    nodes: &[Box<dyn Node + 'a>],
    topics: BridgeTopics,
    period: Time,
) -> Result<Bridged> {
    let out: Vec<&str> = topics.outgoing.iter().map(String::as_str).collect();
    let inc: Vec<&str> = topics.incoming.iter().map(String::as_str).collect();
    let mut bridge = DdsBridge::new(dds, &out, &inc, period)?
        .announcing(ros_nodes(nodes.iter().map(|n| (n.name(), n.interface()))))?;
    for t in &topics.incoming {
        if let Some(ns) = t.strip_suffix("navigation_goals") {
            bridge = bridge.bringing_in_as(&format!("{ns}goal_pose"), t)?;
        }
    }
    Ok(Bridged { bridge, topics })
}

/// The bridge of a whole robot on one bus (`hri run --bus ros2`): [`BridgeTopics::of_robot`], every
/// 100 ms.
pub fn robot_bridge<'a>(dds: &DdsParams, nodes: &[Box<dyn Node + 'a>]) -> Result<Bridged> {
    let topics = BridgeTopics::of_robot(nodes.iter().map(|n| n.interface()).collect::<Vec<_>>().iter());
    bridge_of(dds, nodes, topics, Time(100_000))
}

/// The bridge of one process's nodes (`hri node`): [`BridgeTopics::of_process`], every 20 ms, ending
/// the run on the planner's verdict ([`STOP_TOPIC`]).
pub fn process_bridge<'a>(dds: &DdsParams, nodes: &[Box<dyn Node + 'a>]) -> Result<Bridged> {
    let mut iface = Interface::default();
    for n in nodes {
        let i = n.interface();
        iface.publishes.extend(i.publishes);
        iface.subscribes.extend(i.subscribes);
    }
    let mut b = bridge_of(dds, nodes, BridgeTopics::of_process(&iface), Time(20_000))?;
    b.bridge = b.bridge.stopping_on(STOP_TOPIC)?;
    Ok(b)
}

/// The nodes of one process, by `unit`: a node's full name (`robot2/amcl`), a robot's namespace
/// (`robot2`: all its nodes), or `world` (the nodes outside any namespace, which every robot shares).
/// The error lists the nodes there are.
pub fn select_nodes<'a>(nodes: Vec<Box<dyn Node + 'a>>, unit: &str) -> Result<Vec<Box<dyn Node + 'a>>> {
    let names: Vec<String> = nodes.iter().map(|n| n.name().to_string()).collect();
    let exact = names.iter().any(|n| n == unit);
    let prefix = format!("{unit}/");
    let chosen: Vec<Box<dyn Node + 'a>> = nodes
        .into_iter()
        .filter(|n| {
            let node = n.name();
            if exact {
                node == unit
            } else if unit == "world" {
                !node.contains('/')
            } else {
                node.starts_with(&prefix)
            }
        })
        .collect();
    if chosen.is_empty() {
        return Err(Error::NoSuchUnit { unit: unit.to_string(), nodes: names.join(", ") });
    }
    Ok(chosen)
}

/// Injected loss on a process's outgoing `belief` messages, as on a bad radio link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loss {
    /// The fraction dropped, in [0, 1].
    pub fraction: f64,
    /// The seed of the drops.
    pub seed: u64,
}

impl Loss {
    /// `fraction` of the beliefs of process `unit` dropped, seeded by the run's `seed` and the unit's
    /// name (each process drops differently, every run the same).
    pub fn for_unit(fraction: f64, seed: u64, unit: &str) -> Loss {
        Loss { fraction, seed: seed ^ unit.bytes().fold(0u64, |h, b| h.wrapping_mul(31) ^ u64::from(b)) }
    }
}

/// How a process on DDS runs: where it talks, its executor (one clock for all processes: set
/// `epoch_unix_ms`), and the virtual time it gives up at.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionParams {
    /// The DDS participant.
    pub dds: DdsParams,
    /// The executor; its `epoch_unix_ms` is the clock every process shares.
    pub executor: ExecutorParams,
    /// The run ends here if no verdict came.
    pub end: Time,
}

/// Runs `nodes` (one process's, from [`select_nodes`]) with their [`process_bridge`] until the planner's
/// verdict or `params.end`; `on_log` gets the `rosout` lines of these nodes and of the bridge. What the
/// nodes published as they stopped (the planner's verdict) is delivered to DDS before it returns.
pub fn run_process<'a>(
    nodes: Vec<Box<dyn Node + 'a>>,
    params: &SessionParams,
    loss: Option<Loss>,
    mut on_log: impl FnMut(Time, &LogMsg) + 'a,
) -> Result<RunSummary> {
    let Bridged { mut bridge, .. } = process_bridge(&params.dds, &nodes)?;
    if let Some(l) = loss {
        bridge = bridge.with_loss("belief", l.fraction, l.seed);
    }
    let mut ex = Executor::new(params.executor.clone())?;
    let mine: Vec<String> =
        nodes.iter().map(|n| n.name().to_string()).chain(["ros2_bridge".to_string()]).collect();
    for n in nodes {
        ex.add(n)?;
    }
    ex.add(Box::new(bridge))?;
    ex.observe(Box::new(move |r: &Record| {
        if let Message::Log(l) = &r.msg
            && mine.contains(&l.node)
        {
            on_log(r.t, l);
        }
    }));
    let summary = ex.run(params.end, None)?;
    // The last word out: what the node published as it stopped (the planner's verdict) reaches DDS.
    ex.deliver_pending(Time::from_secs(0.01))?;
    ex.finish()?;
    // Let DDS send it before the participant goes.
    std::thread::sleep(Duration::from_millis(500));
    Ok(summary)
}

/// Records `topics` from DDS (announced as the node `hri_recorder`) until the planner's verdict or
/// `params.end`; `on_record` sees each record as it comes.
pub fn record(
    topics: &[String],
    params: &SessionParams,
    mut on_record: impl FnMut(&Record),
) -> Result<Recording> {
    let inc: Vec<&str> = topics.iter().map(String::as_str).collect();
    let recorder = DdsBridge::new(&params.dds, &[], &inc, Time(20_000))?
        .announcing(ros_nodes([(
            "hri_recorder",
            Interface { subscribes: topics.to_vec(), ..Default::default() },
        )]))?
        .stopping_on(STOP_TOPIC)?;
    let records = std::cell::RefCell::new(Vec::new());
    let summary = {
        let mut ex = Executor::new(params.executor.clone())?;
        ex.add(Box::new(recorder))?;
        let rec = &records;
        ex.observe(Box::new(move |r: &Record| {
            on_record(r);
            rec.borrow_mut().push(r.clone());
        }));
        let summary = ex.run(params.end, None)?;
        ex.finish()?;
        summary
    };
    Ok(Recording { records: records.into_inner(), stop: summary.stopped })
}

/// A process killed at a virtual time and maybe started again at another.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// The unit (`robot2`).
    pub unit: String,
    /// Virtual seconds it is killed at.
    pub kill_at: f64,
    /// Virtual seconds it is started again at.
    pub restart_at: Option<f64>,
}

/// What happens to the processes of a [`Launch`], as it happens (from its watch threads).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LaunchEvent {
    /// A process not killed by a fault ended with a failure (bad arguments, a world it cannot read).
    ExitedEarly {
        /// The unit.
        unit: String,
        /// How it ended.
        status: ExitStatus,
    },
    /// Every process failed and no fault was injected: nothing will send a verdict. The caller should
    /// stop waiting.
    AllFailed,
    /// A fault killed a process.
    Killed {
        /// The unit.
        unit: String,
        /// Virtual seconds.
        at_s: f64,
    },
    /// A fault started a killed process again.
    Restarted {
        /// The unit.
        unit: String,
        /// Virtual seconds.
        at_s: f64,
    },
    /// A process had not stopped when [`Launch::stop`]'s time was up, and was killed.
    NotStopped {
        /// The unit.
        unit: String,
    },
}

/// The shared clock and the faults of a [`Launch`].
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchParams {
    /// Virtual time 0, in milliseconds since the Unix epoch (every process's `--epoch`).
    pub epoch_unix_ms: u64,
    /// Virtual seconds per wall-clock second.
    pub speed: f64,
    /// Kills and restarts, on the virtual clock.
    pub faults: Vec<Fault>,
}

impl LaunchParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(Error::Param {
                field: "speed",
                message: format!("{} is not a positive speed", self.speed),
            });
        }
        for f in &self.faults {
            let restart_ok = f.restart_at.is_none_or(|r| r.is_finite() && r > f.kill_at);
            if !(f.kill_at.is_finite() && f.kill_at >= 0.0 && restart_ok) {
                return Err(Error::Param {
                    field: "faults",
                    message: format!("{}: kill at a time >= 0 and restart after it", f.unit),
                });
            }
        }
        Ok(())
    }

    /// The wall-clock instant of virtual time `t` seconds.
    fn wall_time(&self, t: f64) -> SystemTime {
        UNIX_EPOCH + Duration::from_millis(self.epoch_unix_ms) + Duration::from_secs_f64(t / self.speed)
    }
}

type Children = Arc<Mutex<Vec<(String, Child)>>>;
type EventFn = Arc<dyn Fn(&LaunchEvent) + Send + Sync>;

/// The process table stays usable even if a watch thread panicked while holding it.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Node processes started on one clock, watched, and faulted at virtual times.
pub struct Launch {
    children: Children,
    on_event: EventFn,
}

impl Launch {
    /// Starts a process per unit (`command(unit)` makes its command line), a thread that watches them
    /// (a failure is reported once; [`LaunchEvent::AllFailed`] when every one failed and no fault was
    /// asked for), and a thread per fault. `on_event` is called from those threads.
    pub fn start(
        units: &[String],
        params: &LaunchParams,
        command: impl Fn(&str) -> Command + Send + Sync + 'static,
        on_event: impl Fn(&LaunchEvent) + Send + Sync + 'static,
    ) -> Result<Launch> {
        params.check()?;
        let command = Arc::new(command);
        let on_event: EventFn = Arc::new(on_event);
        let children: Children = Arc::new(Mutex::new(Vec::new()));
        for unit in units {
            let child =
                command(unit).spawn().map_err(|source| Error::Process { unit: unit.clone(), source })?;
            lock(&children).push((unit.clone(), child));
        }
        let killed: Vec<String> = params.faults.iter().map(|f| f.unit.clone()).collect();
        {
            let (children, on_event) = (children.clone(), on_event.clone());
            std::thread::spawn(move || watch(&children, &killed, &*on_event));
        }
        for f in params.faults.iter().cloned() {
            let (children, on_event, command, params) =
                (children.clone(), on_event.clone(), command.clone(), params.clone());
            std::thread::spawn(move || {
                sleep_until(params.wall_time(f.kill_at));
                for (unit, child) in lock(&children).iter_mut().filter(|(u, _)| *u == f.unit) {
                    let _ = child.kill();
                    let _ = child.wait();
                    on_event(&LaunchEvent::Killed { unit: unit.clone(), at_s: f.kill_at });
                }
                if let Some(r) = f.restart_at {
                    sleep_until(params.wall_time(r));
                    if let Ok(child) = command(&f.unit).spawn() {
                        let mut c = lock(&children);
                        on_event(&LaunchEvent::Restarted { unit: f.unit.clone(), at_s: r });
                        c.push((f.unit.clone(), child));
                    }
                }
            });
        }
        Ok(Launch { children, on_event })
    }

    /// Waits up to `within` for every process to end (each stops on the planner's verdict), then kills
    /// those still running ([`LaunchEvent::NotStopped`]).
    pub fn stop(self, within: Duration) -> Result<()> {
        let deadline = Instant::now() + within;
        let children = std::mem::take(&mut *lock(&self.children));
        for (unit, mut c) in children {
            let running = |c: &mut Child| {
                c.try_wait()
                    .map(|s| s.is_none())
                    .map_err(|source| Error::Process { unit: unit.clone(), source })
            };
            while Instant::now() < deadline && running(&mut c)? {
                std::thread::sleep(Duration::from_millis(50));
            }
            if running(&mut c)? {
                (self.on_event)(&LaunchEvent::NotStopped { unit: unit.clone() });
                let _ = c.kill();
                let _ = c.wait();
            }
        }
        Ok(())
    }
}

fn sleep_until(when: SystemTime) {
    if let Ok(d) = when.duration_since(SystemTime::now()) {
        std::thread::sleep(d);
    }
}

/// Every 0.5 s: a process that failed (and was not killed by a fault) is reported once; when all have
/// failed and no fault was injected, [`LaunchEvent::AllFailed`], and the watch ends.
fn watch(
    children: &Mutex<Vec<(String, Child)>>,
    killed: &[String],
    on_event: &(dyn Fn(&LaunchEvent) + Sync),
) {
    let mut told: Vec<String> = Vec::new();
    loop {
        std::thread::sleep(Duration::from_millis(500));
        let mut c = lock(children);
        let total = c.len();
        for (unit, child) in c.iter_mut() {
            if let Ok(Some(status)) = child.try_wait()
                && !status.success()
                && !told.contains(unit)
                && !killed.contains(unit)
            {
                on_event(&LaunchEvent::ExitedEarly { unit: unit.clone(), status });
                told.push(unit.clone());
            }
        }
        if killed.is_empty() && total > 0 && told.len() == total {
            on_event(&LaunchEvent::AllFailed);
            return;
        }
    }
}
