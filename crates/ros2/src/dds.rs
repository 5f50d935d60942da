//! The runtime's topics on DDS (pure-Rust `rustdds`, no ROS installation): [`Dds`] holds one participant
//! with a writer or reader per topic, carrying the CDR bytes of [`crate::encode`] untouched (a raw-payload
//! adapter, so what goes on the wire is exactly what the interoperability test checked against Cyclone),
//! with the topic's ROS 2 QoS, and announces the runtime nodes it carries on `ros_discovery_info`
//! ([`Dds::announce`]) so that ROS 2 tools list them. [`DdsBridge`] is a runtime node that mirrors bus
//! topics to DDS and brings DDS topics onto the bus.

use std::collections::BTreeMap;
use std::net::{IpAddr, Ipv4Addr};

use hri_bus::msg::{Durability as RtDurability, Message, Reliability as RtReliability, Time};
use hri_bus::{Context, Interface, Node};
use rustdds::bytes::Bytes;
use rustdds::no_key::{
    DataReader, DataWriter, Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter,
};
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, RepresentationIdentifier,
    TopicKind,
};

use crate::{Error, Result, ros_topic, types};

/// A CDR payload with its encapsulation header, as [`crate::encode`] makes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload(pub Vec<u8>);

/// Passes payloads through: `rustdds` writes the encapsulation header itself, so the body goes as it is,
/// and a received body gets its header back for [`crate::decode`].
pub struct RawCdr;

/// The error of the raw adapter (a payload shorter than its header).
#[derive(Debug, thiserror::Error)]
#[error("a CDR payload of {0} bytes has no encapsulation header")]
pub struct RawError(usize);

impl SerializerAdapter<Payload> for RawCdr {
    type Error = RawError;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &Payload) -> std::result::Result<Bytes, RawError> {
        value.0.get(4..).map(Bytes::copy_from_slice).ok_or(RawError(value.0.len()))
    }
}

impl DeserializerAdapter<Payload> for RawCdr {
    type Error = RawError;
    type Decoded = Payload;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE]
    }
    fn transform_decoded(decoded: Payload) -> Payload {
        decoded
    }
}

/// The decoder of [`RawCdr`].
#[derive(Clone, Copy, Debug)]
pub struct RawDecoder;

impl<'de> Decode<'de, Payload> for RawDecoder {
    type Error = RawError;
    fn decode_bytes(
        self,
        input: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> std::result::Result<Payload, RawError> {
        let mut bytes = encoding.to_bytes().to_vec();
        bytes.extend([0, 0]);
        bytes.extend_from_slice(input);
        Ok(Payload(bytes))
    }
}

impl DefaultDecoder<Payload> for RawCdr {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

/// Which network interfaces a participant talks on.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum DdsNetwork {
    /// 127.0.0.1 only: the default, and the tests' setting (ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`).
    #[default]
    Loopback,
    /// The interfaces with these addresses: discovery by multicast on them, data by unicast to what is
    /// discovered (the brain on a laptop, the body on the robot).
    Interfaces(Vec<IpAddr>),
    /// Every interface (`ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`).
    All,
}

impl DdsNetwork {
    /// The network a command asked for: `interface` (`--dds-interface`: an interface's name or an IP
    /// address) or, without it, ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE` as `env` gives it (`LOCALHOST`, the
    /// default, `SUBNET` or `SYSTEM_DEFAULT`: every interface). `ROS_STATIC_PEERS` is refused: rustdds keeps
    /// no list of static peers.
    pub fn choose(interface: Option<&str>, env: impl Fn(&str) -> Option<String>) -> Result<DdsNetwork> {
        let param = |message: String| Error::Param { field: "dds_interface", message };
        if let Some(name) = interface {
            if let Ok(ip) = name.parse::<IpAddr>() {
                return Ok(DdsNetwork::Interfaces(vec![ip]));
            }
            let all = netdev::get_interfaces();
            let Some(found) = all.iter().find(|i| i.name == name) else {
                let names: Vec<&str> = all.iter().map(|i| i.name.as_str()).collect();
                return Err(param(format!(
                    "no network interface `{name}` here; there are {}",
                    names.join(", ")
                )));
            };
            let ips: Vec<IpAddr> = found.ipv4.iter().map(|n| IpAddr::V4(n.addr())).collect();
            if ips.is_empty() {
                return Err(param(format!(
                    "the interface `{name}` has no IPv4 address; give it one, or name another"
                )));
            }
            return Ok(DdsNetwork::Interfaces(ips));
        }
        if env("ROS_STATIC_PEERS").is_some_and(|p| !p.trim().is_empty()) {
            return Err(param(
                "ROS_STATIC_PEERS is set, but our DDS (rustdds) keeps no list of static peers: unset it and put \
                 both sides on one network with --dds-interface NAME (discovery by multicast there)"
                    .into(),
            ));
        }
        match env("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref().map(str::trim) {
            None | Some("") | Some("LOCALHOST") => Ok(DdsNetwork::Loopback),
            Some("SUBNET") | Some("SYSTEM_DEFAULT") => Ok(DdsNetwork::All),
            Some(other) => Err(param(format!(
                "ROS_AUTOMATIC_DISCOVERY_RANGE={other}: use LOCALHOST (the default), SUBNET or SYSTEM_DEFAULT"
            ))),
        }
    }
}

/// ROS 2 name remappings, as `--ros-args -r FROM:=TO` gives a ROS 2 node: each topic or action named
/// `FROM` is used as `TO` instead. Names are taken in the root namespace, with or without their leading
/// `/` (`camera/image_raw` and `/camera/image_raw` are one name); a rule applies to the whole name, not to
/// a part of it (`camera:=cam` leaves `camera/image_raw` as it is), as in ROS 2.
///
/// ```
/// use hri_ros2::dds::Remap;
/// let r = Remap::parse(&["/camera/image_raw:=/oakd/rgb/image_raw".to_string()]).unwrap();
/// assert_eq!(r.name("camera/image_raw"), "oakd/rgb/image_raw");
/// assert_eq!(r.name("/odom"), "odom");
/// assert!(Remap::parse(&["odom".to_string()]).is_err());
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Remap {
    /// From each name (without its leading `/`) to its replacement.
    rules: BTreeMap<String, String>,
}

impl Remap {
    /// The rules `FROM:=TO`; an error names the rule that is not one, or a name that is not a ROS 2 name
    /// (letters, digits, `_` and `/`: private `~` names and node-specific `node:` rules are not taken).
    pub fn parse(rules: &[String]) -> Result<Remap> {
        let mut out = BTreeMap::new();
        for rule in rules {
            let bad = |why: String| Error::Param { field: "remap", message: format!("`{rule}`: {why}") };
            let Some((from, to)) = rule.split_once(":=") else {
                return Err(bad(
                    "a remapping is FROM:=TO, as in `camera/image_raw:=/oakd/rgb/image_raw`".into()
                ));
            };
            for name in [from, to] {
                if crate::nav2::check_ros_name("remap", name).is_err() {
                    return Err(bad(format!(
                        "`{name}` is not a ROS 2 name: letters, digits, `_` and `/` (private `~` names and \
                         node-specific rules are not taken)"
                    )));
                }
            }
            let (from, to) = (from.trim_matches('/'), to.trim_matches('/'));
            if from.is_empty() || to.is_empty() {
                return Err(bad("`/` alone is not a topic or action name".into()));
            }
            if let Some(before) = out.insert(from.to_string(), to.to_string())
                && before != to
            {
                return Err(bad(format!("`{from}` is remapped twice (to `{before}` and to `{to}`)")));
            }
        }
        Ok(Remap { rules: out })
    }

    /// No rules.
    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// The name used for `name` (a topic or an action, with or without its leading `/`), without the
    /// leading `/`.
    pub fn name(&self, name: &str) -> String {
        let bare = name.trim_start_matches('/');
        self.rules.get(bare).cloned().unwrap_or_else(|| bare.to_string())
    }

    /// The DDS topic name used for `dds_name` (`rt/` or another ROS 2 prefix and a name).
    fn dds_name(&self, dds_name: &str) -> String {
        match dds_name.split_once('/') {
            Some((prefix, name)) if !self.rules.is_empty() => format!("{prefix}/{}", self.name(name)),
            _ => dds_name.to_string(),
        }
    }

    /// The rules as `FROM:=TO`, each name with its leading `/`, for messages.
    pub fn rules(&self) -> Vec<String> {
        self.rules.iter().map(|(f, t)| format!("/{f}:=/{t}")).collect()
    }
}

/// Where a participant talks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DdsParams {
    /// The DDS domain (ROS 2's `ROS_DOMAIN_ID`; ports 7400 + 250·domain).
    pub domain: u16,
    /// Its network interfaces.
    pub network: DdsNetwork,
    /// The names its topics and actions go under.
    pub remap: Remap,
}

impl DdsParams {
    /// Domain `domain` on loopback only.
    pub fn loopback(domain: u16) -> DdsParams {
        DdsParams { domain, network: DdsNetwork::Loopback, remap: Remap::default() }
    }

    /// A participant where these parameters say.
    pub(crate) fn participant(&self) -> Result<DomainParticipant> {
        let b = DomainParticipantBuilder::new(self.domain);
        let b = match &self.network {
            DdsNetwork::Loopback => b.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]),
            DdsNetwork::Interfaces(ips) => b.with_only_networks(ips.clone()),
            DdsNetwork::All => b,
        };
        b.build().map_err(|e| dds_err("creating the DDS participant", e))
    }
}

fn dds_err(what: &str, e: impl std::fmt::Debug) -> Error {
    Error::Dds(format!("{what}: {e:?}"))
}

/// The QoS ROS 2 gives a runtime topic.
fn qos_of(topic: &str) -> Result<QosPolicies> {
    Ok(dds_qos(ros_topic(topic)?.qos))
}

/// A runtime QoS as DDS policies.
fn dds_qos(q: hri_bus::msg::Qos) -> QosPolicies {
    let reliability = match q.reliability {
        RtReliability::Reliable => {
            Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(0) }
        }
        RtReliability::BestEffort => Reliability::BestEffort,
    };
    let durability = match q.durability {
        RtDurability::Volatile => Durability::Volatile,
        RtDurability::TransientLocal => Durability::TransientLocal,
    };
    QosPolicyBuilder::new()
        .reliability(reliability)
        .durability(durability)
        .history(History::KeepLast { depth: q.depth as i32 })
        .build()
}

/// A runtime node as ROS 2 tools see it: its name (`robot2/vs_planner` is node `vs_planner` in namespace
/// `/robot2`) and the runtime topics it publishes and subscribes to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosNode {
    /// The runtime node's name, a namespace prefix included.
    pub name: String,
    /// Topics it publishes.
    pub publishes: Vec<String>,
    /// Topics it subscribes to.
    pub subscribes: Vec<String>,
}

impl RosNode {
    /// A node named `name` with a runtime node's interface.
    pub fn new(name: &str, interface: &Interface) -> RosNode {
        RosNode {
            name: name.to_string(),
            publishes: interface.publishes.clone(),
            subscribes: interface.subscribes.clone(),
        }
    }

    /// (namespace, name) as ROS 2 writes them: `("/robot2", "vs_planner")`, `("/", "amcl")`. Characters a
    /// ROS name may not hold become `_`.
    pub fn ros_name(&self) -> (String, String) {
        let clean = |s: &str| -> String {
            s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect()
        };
        match self.name.rsplit_once('/') {
            Some((ns, name)) => {
                let ns: Vec<String> = ns.split('/').filter(|p| !p.is_empty()).map(clean).collect();
                (format!("/{}", ns.join("/")), clean(name))
            }
            None => ("/".to_string(), clean(&self.name)),
        }
    }
}

/// Ids of the goals a bridge brings in from a bare pose topic (`goal_pose`): from here up (planners number
/// theirs from 1, a team's robot k from k·2^32).
pub const BRIDGED_GOAL_IDS: u64 = 1 << 62;

/// The DDS topic where ROS 2 participants say which nodes they host (no `rt/` prefix).
pub const ROS_DISCOVERY_INFO: &str = "ros_discovery_info";
/// Its type.
pub const PARTICIPANT_ENTITIES_INFO: &str = "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_";

/// One DDS participant with a writer or a reader per runtime topic.
pub struct Dds {
    participant: DomainParticipant,
    publisher: rustdds::Publisher,
    subscriber: rustdds::Subscriber,
    writers: BTreeMap<String, DataWriter<Payload, RawCdr>>,
    readers: BTreeMap<String, DataReader<Payload, RawCdr>>,
    /// The `ros_discovery_info` writer and the nodes it announces, once [`Dds::announce`] was called.
    graph: Option<(DataWriter<Payload, RawCdr>, Vec<RosNode>)>,
    remap: Remap,
}

impl Dds {
    /// A participant in `params.domain`.
    pub fn new(params: &DdsParams) -> Result<Dds> {
        let participant = params.participant()?;
        let qos = QosPolicyBuilder::new().build();
        let publisher = participant.create_publisher(&qos).map_err(|e| dds_err("creating a publisher", e))?;
        let subscriber =
            participant.create_subscriber(&qos).map_err(|e| dds_err("creating a subscriber", e))?;
        Ok(Dds {
            participant,
            publisher,
            subscriber,
            writers: BTreeMap::new(),
            readers: BTreeMap::new(),
            graph: None,
            remap: params.remap.clone(),
        })
    }

    /// Tells ROS 2 which nodes this participant hosts, as an rmw implementation does on
    /// `ros_discovery_info` (reliable, transient local, keep last 1): each node with the GUIDs of the
    /// writers of the topics it publishes and the readers of the topics it subscribes to. The GUIDs go as
    /// the 16-byte `rmw_dds_common/Gid` of ROS 2 Iron and later (checked against rclpy 9.1.2 on Fast DDS);
    /// Humble's 24-byte Gid is not written. Without this, ROS 2
    /// tools list our topics but no node (`ros2 node list` is empty, a publisher's node is unknown).
    /// Announced again whenever a writer or reader is added.
    pub fn announce(&mut self, nodes: Vec<RosNode>) -> Result<()> {
        if self.graph.is_none() {
            let qos = QosPolicyBuilder::new()
                .reliability(Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(0) })
                .durability(Durability::TransientLocal)
                .history(History::KeepLast { depth: 1 })
                .build();
            let topic = self
                .participant
                .create_topic(
                    ROS_DISCOVERY_INFO.to_string(),
                    PARTICIPANT_ENTITIES_INFO.to_string(),
                    &qos,
                    TopicKind::NoKey,
                )
                .map_err(|e| dds_err("creating topic ros_discovery_info", e))?;
            let w = self
                .publisher
                .create_datawriter_no_key::<Payload, RawCdr>(&topic, Some(qos))
                .map_err(|e| dds_err("creating the ros_discovery_info writer", e))?;
            self.graph = Some((w, nodes));
        } else if let Some((_, known)) = &mut self.graph {
            *known = nodes;
        }
        self.publish_graph()
    }

    /// The `ros_discovery_info` sample for the announced nodes.
    pub fn participant_info(&self) -> types::ParticipantEntitiesInfo {
        let gid = |g: rustdds::GUID| types::Gid { data: g.to_bytes() };
        let nodes = self.graph.as_ref().map(|(_, n)| n.as_slice()).unwrap_or_default();
        let node_entities_info_seq = nodes
            .iter()
            .map(|n| {
                let (node_namespace, node_name) = n.ros_name();
                let writer_gid_seq = n
                    .publishes
                    .iter()
                    .filter_map(|t| self.writers.get(t))
                    .map(|w| gid(rustdds::RTPSEntity::guid(w)))
                    .collect();
                let reader_gid_seq = n
                    .subscribes
                    .iter()
                    .filter_map(|t| self.readers.get(t))
                    .map(|r| gid(rustdds::RTPSEntity::guid(r)))
                    .collect();
                types::NodeEntitiesInfo { node_namespace, node_name, reader_gid_seq, writer_gid_seq }
            })
            .collect();
        types::ParticipantEntitiesInfo {
            gid: gid(rustdds::RTPSEntity::guid(&self.participant)),
            node_entities_info_seq,
        }
    }

    fn publish_graph(&self) -> Result<()> {
        let Some((w, _)) = &self.graph else { return Ok(()) };
        let bytes = cdr::serialize::<_, _, cdr::CdrLe>(&self.participant_info(), cdr::Infinite)
            .map_err(|e| dds_err("encoding ros_discovery_info", e))?;
        w.write(Payload(bytes), None).map_err(|e| dds_err("writing ros_discovery_info", e))
    }

    fn topic(&self, topic: &str) -> Result<(rustdds::Topic, QosPolicies)> {
        let t = ros_topic(topic)?;
        let qos = qos_of(topic)?;
        let name = self.remap.dds_name(&t.dds_name);
        let dds = self
            .participant
            .create_topic(name.clone(), t.type_name.to_string(), &qos, TopicKind::NoKey)
            .map_err(|e| dds_err(&format!("creating topic {name}"), e))?;
        Ok((dds, qos))
    }

    /// A DDS topic of our own choosing: its name (with the `rt/` prefix), its ROS 2 type name and QoS.
    fn named_topic(
        &self,
        dds_name: &str,
        type_name: &str,
        qos: hri_bus::msg::Qos,
    ) -> Result<(rustdds::Topic, QosPolicies)> {
        let q = dds_qos(qos);
        let dds_name = self.remap.dds_name(dds_name);
        let t = self
            .participant
            .create_topic(dds_name.clone(), type_name.to_string(), &q, TopicKind::NoKey)
            .map_err(|e| dds_err(&format!("creating topic {dds_name}"), e))?;
        Ok((t, q))
    }

    /// Starts writing a DDS topic of our own choosing under the key `key` (idempotent): `dds_name` with the
    /// `rt/` prefix, its ROS 2 type name and QoS. How a robot's standard topics (`rt/camera/image_raw`,
    /// `rt/tf_static`) go out under their conventional names; [`Dds::publish_bytes`] with `key` writes.
    pub fn advertise_as(
        &mut self,
        key: &str,
        dds_name: &str,
        type_name: &str,
        qos: hri_bus::msg::Qos,
    ) -> Result<()> {
        if self.writers.contains_key(key) {
            return Ok(());
        }
        let (t, q) = self.named_topic(dds_name, type_name, qos)?;
        let w = self
            .publisher
            .create_datawriter_no_key::<Payload, RawCdr>(&t, Some(q))
            .map_err(|e| dds_err(&format!("creating a writer for {dds_name}"), e))?;
        self.writers.insert(key.to_string(), w);
        self.publish_graph()
    }

    /// Starts reading a DDS topic of our own choosing under the key `key` (idempotent), as
    /// [`Dds::advertise_as`] writes one; [`Dds::take_bytes`] with `key` reads.
    pub fn subscribe_as(
        &mut self,
        key: &str,
        dds_name: &str,
        type_name: &str,
        qos: hri_bus::msg::Qos,
    ) -> Result<()> {
        if self.readers.contains_key(key) {
            return Ok(());
        }
        let (t, q) = self.named_topic(dds_name, type_name, qos)?;
        let r = self
            .subscriber
            .create_datareader_no_key::<Payload, RawCdr>(&t, Some(q))
            .map_err(|e| dds_err(&format!("creating a reader for {dds_name}"), e))?;
        self.readers.insert(key.to_string(), r);
        self.publish_graph()
    }

    /// Starts writing `topic` (idempotent).
    pub fn advertise(&mut self, topic: &str) -> Result<()> {
        if !self.writers.contains_key(topic) {
            let (t, qos) = self.topic(topic)?;
            let w = self
                .publisher
                .create_datawriter_no_key::<Payload, RawCdr>(&t, Some(qos))
                .map_err(|e| dds_err(&format!("creating a writer for {topic}"), e))?;
            self.writers.insert(topic.to_string(), w);
            self.publish_graph()?;
        }
        Ok(())
    }

    /// Starts reading `topic` (idempotent).
    pub fn subscribe(&mut self, topic: &str) -> Result<()> {
        if !self.readers.contains_key(topic) {
            let (t, qos) = self.topic(topic)?;
            let r = self
                .subscriber
                .create_datareader_no_key::<Payload, RawCdr>(&t, Some(qos))
                .map_err(|e| dds_err(&format!("creating a reader for {topic}"), e))?;
            self.readers.insert(topic.to_string(), r);
            self.publish_graph()?;
        }
        Ok(())
    }

    /// Publishes `msg` on `topic` (advertising it first if needed), stamped `t`.
    pub fn publish(&mut self, topic: &str, msg: &Message, t: Time) -> Result<()> {
        self.publish_bytes(topic, crate::encode(topic, msg, t)?)
    }

    /// Publishes CDR bytes (from [`crate::encode`]) on `topic`.
    pub fn publish_bytes(&mut self, topic: &str, bytes: Vec<u8>) -> Result<()> {
        self.advertise(topic)?;
        let w = self.writers.get(topic).ok_or_else(|| dds_err("writer", topic))?;
        w.write(Payload(bytes), None).map_err(|e| dds_err(&format!("writing {topic}"), e))
    }

    /// The CDR payloads that arrived on `topic` since the last call (subscribing first if needed).
    pub fn take_bytes(&mut self, topic: &str) -> Result<Vec<Vec<u8>>> {
        self.subscribe(topic)?;
        let r = self.readers.get_mut(topic).ok_or_else(|| dds_err("reader", topic))?;
        let mut out = Vec::new();
        while let Some(s) = r.take_next_sample().map_err(|e| dds_err(&format!("reading {topic}"), e))? {
            out.push(s.into_value().0);
        }
        Ok(out)
    }

    /// The messages that arrived on `topic` since the last call (subscribing first if needed); samples that
    /// do not decode are returned as errors in place.
    pub fn take(&mut self, topic: &str) -> Result<Vec<Result<Message>>> {
        Ok(self.take_bytes(topic)?.iter().map(|b| crate::decode(topic, b)).collect())
    }
}

/// A runtime node that mirrors `outgoing` bus topics to DDS and, every tick, brings what arrived on the
/// `incoming` DDS topics onto the bus.
pub struct DdsBridge {
    dds: Dds,
    outgoing: Vec<String>,
    incoming: Vec<String>,
    /// DDS topics brought onto the bus under another name (`goal_pose` as `navigation_goals`).
    renamed: Vec<(String, String)>,
    /// Goals brought in so far: a goal's id on the bus is [`BRIDGED_GOAL_IDS`] + this count.
    goals_in: u64,
    period: Time,
    stop_on: Vec<String>,
    loss: Option<(String, f64, u64)>,
    dropped: u64,
    failing: Vec<String>,
    /// Payloads this bridge sent (their echoes from DDS are not brought back).
    sent: std::collections::VecDeque<(String, u64)>,
    /// Messages this bridge brought onto the bus (they are not sent out again).
    injected: std::collections::VecDeque<(String, u64)>,
    /// With [`DdsBridge::with_displays`]: the display topics made from what goes out.
    displays: Option<crate::Displays>,
}

fn digest(bytes: &[u8]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

/// Remembers `key`, keeping the last 1024.
fn remember(ring: &mut std::collections::VecDeque<(String, u64)>, key: (String, u64)) {
    if ring.len() >= 1024 {
        ring.pop_front();
    }
    ring.push_back(key);
}

/// Forgets `key` if remembered; says whether it was.
fn forget(ring: &mut std::collections::VecDeque<(String, u64)>, key: &(String, u64)) -> bool {
    ring.iter().position(|k| k == key).and_then(|i| ring.remove(i)).is_some()
}

impl DdsBridge {
    /// A bridge with its own participant. A topic both outgoing and incoming (a team's `belief`) may bring
    /// the bridge's own samples back; the nodes that use such topics ignore their own messages.
    pub fn new(params: &DdsParams, outgoing: &[&str], incoming: &[&str], period: Time) -> Result<DdsBridge> {
        let mut dds = Dds::new(params)?;
        for t in outgoing {
            dds.advertise(t)?;
        }
        for t in incoming {
            dds.subscribe(t)?;
        }
        Ok(DdsBridge {
            dds,
            outgoing: outgoing.iter().map(|s| s.to_string()).collect(),
            incoming: incoming.iter().map(|s| s.to_string()).collect(),
            renamed: Vec::new(),
            goals_in: 0,
            period,
            stop_on: Vec::new(),
            loss: None,
            dropped: 0,
            failing: Vec::new(),
            sent: Default::default(),
            injected: Default::default(),
            displays: None,
        })
    }

    /// Also publishes the display topics ([`crate::display`]) made from what goes out: each `belief` as
    /// an `nav_msgs/OccupancyGrid` on `belief_grid`, each `v_pack`'s detections as markers on
    /// `detection_markers` (in their namespaces), for RViz and Foxglove. `scene_block`: map cells per scene
    /// cell (the planner's).
    pub fn with_displays(mut self, scene_block: usize) -> Result<DdsBridge> {
        self.displays = Some(crate::Displays::new(scene_block)?);
        Ok(self)
    }

    /// Drops each outgoing message on topics ending with `suffix` with probability `p` (seeded): injected
    /// message loss, as on a bad radio link.
    pub fn with_loss(mut self, suffix: &str, p: f64, seed: u64) -> DdsBridge {
        self.loss = Some((suffix.to_string(), p.clamp(0.0, 1.0), seed));
        self
    }

    /// Brings what arrives on DDS topic `dds_topic` onto the bus as `bus_topic` (same message kind): how
    /// a goal a ROS 2 user sets in RViz (`goal_pose`, a `geometry_msgs/PoseStamped`) reaches the robot's
    /// `navigation_goals`.
    pub fn bringing_in_as(mut self, dds_topic: &str, bus_topic: &str) -> Result<DdsBridge> {
        let (a, b) = (hri_bus::msg::topic_spec(dds_topic), hri_bus::msg::topic_spec(bus_topic));
        match (a, b) {
            (Ok(a), Ok(b)) if a.kind == b.kind => {}
            _ => {
                return Err(Error::Value {
                    topic: dds_topic.to_string(),
                    message: format!("cannot bring it in as `{bus_topic}`: not the same kind of message"),
                });
            }
        }
        // ROS 2 tools should see who reads it: the announced nodes that take `bus_topic`.
        if let Some((_, nodes)) = &mut self.dds.graph {
            for n in nodes.iter_mut().filter(|n| n.subscribes.iter().any(|t| t == bus_topic)) {
                n.subscribes.push(dds_topic.to_string());
            }
        }
        self.dds.subscribe(dds_topic)?;
        self.dds.publish_graph()?;
        self.renamed.push((dds_topic.to_string(), bus_topic.to_string()));
        Ok(self)
    }

    /// Announces `nodes` to ROS 2 ([`Dds::announce`]), so that `ros2 node list` shows them and each of
    /// their topics' publishers and subscribers is attributed to its node.
    pub fn announcing(mut self, nodes: Vec<RosNode>) -> Result<DdsBridge> {
        self.dds.announce(nodes)?;
        Ok(self)
    }

    /// Ends the run when a message arrives from DDS on `topic` (passed onto the bus first when `topic` is
    /// incoming; only watched when the bridge also sends it, as a planner's bridge does with
    /// `planner/status`): how a node in its own process learns that the mission is over.
    pub fn stopping_on(mut self, topic: &str) -> Result<DdsBridge> {
        self.dds.subscribe(topic)?;
        self.stop_on.push(topic.to_string());
        Ok(self)
    }
}

impl Node for DdsBridge {
    fn name(&self) -> &str {
        "ros2_bridge"
    }

    fn interface(&self) -> Interface {
        Interface {
            subscribes: self.outgoing.clone(),
            publishes: self
                .incoming
                .iter()
                .chain(self.renamed.iter().map(|(_, bus)| bus))
                .cloned()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect(),
            period: Some(self.period),
        }
    }

    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> hri_bus::HandlerResult {
        if let Some((suffix, p, seed)) = &mut self.loss
            && topic.ends_with(suffix.as_str())
        {
            // A splitmix64 draw per message: deterministic for the seed, no RNG crate needed here.
            *seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = *seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            if ((z >> 11) as f64 / (1u64 << 53) as f64) < *p {
                self.dropped += 1;
                return Ok(());
            }
        }
        // What the bridge itself brought in (a shared topic both ways) does not go out again.
        if forget(&mut self.injected, &(topic.to_string(), digest(format!("{msg:?}").as_bytes()))) {
            return Ok(());
        }
        let bytes = crate::encode(topic, msg, ctx.now()).map_err(bridge_err)?;
        remember(&mut self.sent, (topic.to_string(), digest(&bytes)));
        let display = self.displays.as_mut().map(|d| d.of(topic, msg, ctx.now())).transpose();
        if let Some(d) = display.map_err(bridge_err)?.flatten()
            && let Err(e) = self.dds.publish_bytes(&d.topic, d.bytes)
            && !self.failing.contains(&d.topic)
        {
            ctx.log(format!("could not send on {} ({e}); dropping what cannot be sent", d.topic));
            self.failing.push(d.topic);
        }
        // A reader that went away (a killed process) can make a reliable write block until DDS declares it
        // lost: the sample is dropped, said once per topic, and the bridge goes on.
        if let Err(e) = self.dds.publish_bytes(topic, bytes)
            && !self.failing.iter().any(|t| t == topic)
        {
            self.failing.push(topic.to_string());
            let what = e.to_string();
            ctx.log(format!(
                "could not send on {topic} ({}); dropping what cannot be sent",
                what.split(':').take(3).collect::<Vec<_>>().join(":")
            ));
        }
        Ok(())
    }

    fn on_stop(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        if self.dropped > 0 {
            ctx.log(format!("dropped {} outgoing messages (injected loss)", self.dropped));
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        for topic in self.stop_on.iter().filter(|t| !self.incoming.contains(t)).cloned().collect::<Vec<_>>() {
            let samples = self.dds.take_bytes(&topic).map_err(bridge_err)?;
            let sent = &mut self.sent;
            if samples
                .iter()
                .any(|b| !forget(sent, &(topic.clone(), digest(b))) && crate::decode(&topic, b).is_ok())
            {
                ctx.stop(format!("{topic} arrived from DDS"));
            }
        }
        for (dds_topic, bus_topic) in self.renamed.clone() {
            for bytes in self.dds.take_bytes(&dds_topic).map_err(bridge_err)? {
                match crate::decode(&dds_topic, &bytes) {
                    Ok(mut m) => {
                        // A bare pose carries no id: the bridge numbers the goals it brings in, in a range
                        // no node uses (a stamp-derived id can repeat, e.g. `ros2 topic pub`'s zero stamp).
                        if let Message::Goal(g) = &mut m {
                            g.id = BRIDGED_GOAL_IDS + self.goals_in;
                            self.goals_in += 1;
                        }
                        remember(
                            &mut self.injected,
                            (bus_topic.clone(), digest(format!("{m:?}").as_bytes())),
                        );
                        ctx.publish(&bus_topic, m)?;
                    }
                    Err(e) => ctx.log(format!("dropped a sample on {dds_topic}: {e}")),
                }
            }
        }
        for topic in self.incoming.clone() {
            for bytes in self.dds.take_bytes(&topic).map_err(bridge_err)? {
                // Our own samples, delivered back by DDS: already on our bus.
                if forget(&mut self.sent, &(topic.clone(), digest(&bytes))) {
                    continue;
                }
                let m = crate::decode(&topic, &bytes);
                if let Ok(msg) = &m {
                    remember(&mut self.injected, (topic.clone(), digest(format!("{msg:?}").as_bytes())));
                }
                match m {
                    Ok(m) => {
                        ctx.publish(&topic, m)?;
                        if self.stop_on.contains(&topic) {
                            ctx.stop(format!("{topic} arrived from DDS"));
                        }
                    }
                    Err(e) => ctx.log(format!("dropped a sample on {topic}: {e}")),
                }
            }
        }
        Ok(())
    }
}

fn bridge_err(e: Error) -> hri_bus::Error {
    hri_bus::Error::Param { field: "ros2_bridge", message: e.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_network_comes_from_the_interface_flag_or_ros_2_s_variables() {
        let none = |_: &str| None;
        assert_eq!(DdsNetwork::choose(None, none).unwrap(), DdsNetwork::Loopback);
        let ip: IpAddr = "10.77.0.1".parse().unwrap();
        assert_eq!(DdsNetwork::choose(Some("10.77.0.1"), none).unwrap(), DdsNetwork::Interfaces(vec![ip]));
        let lo = DdsNetwork::choose(Some("lo"), none).unwrap();
        assert_eq!(lo, DdsNetwork::Interfaces(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]));
        let e = DdsNetwork::choose(Some("no-such-if"), none).unwrap_err().to_string();
        assert!(e.contains("no network interface `no-such-if`") && e.contains("lo"), "{e}");
        let range =
            |v: &'static str| move |k: &str| (k == "ROS_AUTOMATIC_DISCOVERY_RANGE").then(|| v.to_string());
        assert_eq!(DdsNetwork::choose(None, range("LOCALHOST")).unwrap(), DdsNetwork::Loopback);
        assert_eq!(DdsNetwork::choose(None, range("SUBNET")).unwrap(), DdsNetwork::All);
        assert!(
            DdsNetwork::choose(None, range("OFF"))
                .unwrap_err()
                .to_string()
                .contains("LOCALHOST (the default)")
        );
        let peers = |k: &str| (k == "ROS_STATIC_PEERS").then(|| "192.168.1.5".to_string());
        assert!(DdsNetwork::choose(None, peers).unwrap_err().to_string().contains("--dds-interface"));
        // The flag wins over the variables.
        assert_eq!(DdsNetwork::choose(Some("10.77.0.1"), peers).unwrap(), DdsNetwork::Interfaces(vec![ip]));
    }

    #[test]
    fn node_names_split_into_a_ros_namespace_and_a_clean_name() {
        let name = |n: &str| RosNode { name: n.into(), ..RosNode::default() }.ros_name();
        assert_eq!(name("amcl"), ("/".into(), "amcl".into()));
        assert_eq!(name("robot2/vs_planner"), ("/robot2".into(), "vs_planner".into()));
        assert_eq!(name("a/b/c-d"), ("/a/b".into(), "c_d".into()));
        assert_eq!(name("/x"), ("/".into(), "x".into()));
    }

    #[test]
    fn the_announced_graph_lists_each_nodes_writers_and_readers_by_guid() {
        let mut dds = Dds::new(&DdsParams::loopback(41)).unwrap();
        dds.advertise("cmd_vel").unwrap();
        dds.subscribe("scan").unwrap();
        let iface = Interface {
            publishes: vec!["cmd_vel".into(), "internal".into()],
            subscribes: vec!["scan".into()],
            period: None,
        };
        dds.announce(vec![
            RosNode::new("robot1/move_base", &iface),
            RosNode::new("idle", &Interface::default()),
        ])
        .unwrap();
        let info = dds.participant_info();
        let guid = |g: rustdds::GUID| types::Gid { data: g.to_bytes() };
        assert_eq!(info.gid, guid(rustdds::RTPSEntity::guid(&dds.participant)));
        let [mb, idle] = info.node_entities_info_seq.as_slice() else { panic!("{info:?}") };
        assert_eq!((mb.node_namespace.as_str(), mb.node_name.as_str()), ("/robot1", "move_base"));
        assert_eq!(mb.writer_gid_seq, vec![guid(rustdds::RTPSEntity::guid(&dds.writers["cmd_vel"]))]);
        assert_eq!(mb.reader_gid_seq, vec![guid(rustdds::RTPSEntity::guid(&dds.readers["scan"]))]);
        assert!(idle.writer_gid_seq.is_empty() && idle.reader_gid_seq.is_empty());
        // Every writer's GUID shares the participant's prefix, as DDS requires.
        assert_eq!(mb.writer_gid_seq[0].data[..12], info.gid.data[..12]);
    }
}
