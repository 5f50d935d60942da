//! Message rate and latency, DDS on loopback against the in-process bus, for the payloads that matter: a
//! `VPack`, a 640x480 RGB image and a 100x100 occupancy grid ([`bench_payloads`]). Each is a ping-pong:
//! one side publishes, the other echoes on a second topic, the first waits for the echo before the next
//! ping; latency is half the median round trip, the rate is round trips per second with one message in
//! flight. Then a one-way stream ([`stream_inprocess`], [`stream_dds`]): messages per second a subscriber
//! receives with up to a window of them sent and not yet received, and how many arrived (on DDS with the
//! topic's ROS 2 QoS: a best-effort image or a keep-last-1 map may lose some). The DDS pair is two
//! participants in one process (one clock, so no clock skew in the figures).

use std::time::{Duration, Instant};

use hri_bus::msg::{Detection, ImageMsg, MapMsg, Message, Roi, Time, VPack};
use hri_bus::{Context, Executor, ExecutorParams, Interface, Node};
use hri_nav::Pose2;

use crate::dds::{Dds, DdsParams};
use crate::{Error, Result};

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    /// The payload ("v_pack", "camera/image 640x480", "map 100x100").
    pub payload: String,
    /// Bytes of its CDR encoding.
    pub bytes: usize,
    /// "in-process" or "DDS loopback".
    pub bus: &'static str,
    /// Round trips done.
    pub round_trips: usize,
    /// Half the median round trip, microseconds.
    pub latency_us: f64,
    /// Round trips per second with one in flight.
    pub rate_per_s: f64,
}

/// The three payloads, with the topic they travel on.
pub fn bench_payloads() -> Vec<(&'static str, &'static str, Message)> {
    let vpack = Message::VPack(VPack {
        image_id: 1,
        capture_id: 2,
        detections: vec![
            Detection { class: "blue box".into(), distance: 1.5, bearing: 0.2, probability: 0.9 };
            3
        ],
        rois: vec![Roi { x: 10, y: 20, w: 30, h: 40 }; 3],
    });
    let image = Message::Image(ImageMsg {
        id: 1,
        capture_id: 1,
        yaw_offset: 0.0,
        width: 640,
        height: 480,
        rgb: (0..640 * 480 * 3).map(|i| (i % 251) as u8).collect(),
    });
    let grid = Message::Map(MapMsg {
        width: 100,
        height: 100,
        resolution: 0.05,
        origin: Pose2::default(),
        data: (0..10_000).map(|i| if i % 7 == 0 { 100 } else { 0 }).collect(),
    });
    vec![
        ("v_pack", "v_pack", vpack),
        ("camera/image 640x480", "camera/image", image),
        ("map 100x100", "map", grid),
    ]
}

/// Pings and echoes on the in-process bus.
struct Pinger {
    ping: String,
    msg: Message,
    left: usize,
    sent: Option<Instant>,
    trips: std::rc::Rc<std::cell::RefCell<Vec<Duration>>>,
}

impl Node for Pinger {
    fn name(&self) -> &str {
        "pinger"
    }
    fn interface(&self) -> Interface {
        Interface {
            subscribes: vec![format!("pong/{}", self.ping)],
            publishes: vec![format!("ping/{}", self.ping)],
            period: None,
        }
    }
    fn on_start(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        self.sent = Some(Instant::now());
        Ok(ctx.publish(&format!("ping/{}", self.ping), self.msg.clone())?)
    }
    fn on_message(&mut self, ctx: &mut Context, _topic: &str, _msg: &Message) -> hri_bus::HandlerResult {
        if let Some(t) = self.sent.take() {
            self.trips.borrow_mut().push(t.elapsed());
        }
        self.left = self.left.saturating_sub(1);
        if self.left > 0 {
            self.sent = Some(Instant::now());
            ctx.publish(&format!("ping/{}", self.ping), self.msg.clone())?;
        }
        Ok(())
    }
}

struct Echo(String);

impl Node for Echo {
    fn name(&self) -> &str {
        "echo"
    }
    fn interface(&self) -> Interface {
        Interface {
            subscribes: vec![format!("ping/{}", self.0)],
            publishes: vec![format!("pong/{}", self.0)],
            period: None,
        }
    }
    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> hri_bus::HandlerResult {
        Ok(ctx.publish(&format!("pong/{}", self.0), msg.clone())?)
    }
}

fn row(
    payload: &str,
    bytes: usize,
    bus: &'static str,
    mut trips: Vec<Duration>,
    total: Duration,
) -> BenchRow {
    trips.sort();
    let median = trips.get(trips.len() / 2).copied().unwrap_or_default();
    BenchRow {
        payload: payload.to_string(),
        bytes,
        bus,
        round_trips: trips.len(),
        latency_us: median.as_secs_f64() * 1e6 / 2.0,
        rate_per_s: trips.len() as f64 / total.as_secs_f64().max(1e-9),
    }
}

/// The in-process row for one payload: `n` round trips.
pub fn bench_inprocess(payload: &str, topic: &str, msg: &Message, n: usize) -> Result<BenchRow> {
    let bytes = crate::encode(topic, msg, Time::ZERO)?.len();
    let trips = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let pinger =
        Pinger { ping: topic.to_string(), msg: msg.clone(), left: n, sent: None, trips: trips.clone() };
    let start = Instant::now();
    let mut ex = Executor::new(ExecutorParams::default()).map_err(|e| Error::Dds(e.to_string()))?;
    ex.add(Box::new(pinger)).map_err(|e| Error::Dds(e.to_string()))?;
    ex.add(Box::new(Echo(topic.to_string()))).map_err(|e| Error::Dds(e.to_string()))?;
    ex.run(Time::from_secs(1e6), None).map_err(|e| Error::Dds(e.to_string()))?;
    let trips = trips.borrow().clone();
    Ok(row(payload, bytes, "in-process", trips, start.elapsed()))
}

/// The DDS row for one payload: `n` round trips between two participants in `domain`, each ping given up
/// after `timeout`.
pub fn bench_dds(
    payload: &str,
    topic: &str,
    msg: &Message,
    n: usize,
    domain: u16,
    timeout: Duration,
) -> Result<BenchRow> {
    let bytes = crate::encode(topic, msg, Time::ZERO)?.len();
    let params = DdsParams::loopback(domain);
    let (ping, pong) = (format!("ping/{topic}"), format!("pong/{topic}"));
    let mut a = Dds::new(&params)?;
    a.advertise(&ping)?;
    a.subscribe(&pong)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let echo = {
        let (ping, pong, stop) = (ping.clone(), pong.clone(), stop.clone());
        let mut b = Dds::new(&params)?;
        b.subscribe(&ping)?;
        b.advertise(&pong)?;
        std::thread::spawn(move || -> Result<()> {
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                for m in b.take(&ping)? {
                    b.publish(&pong, &m?, Time::ZERO)?;
                }
                std::thread::sleep(Duration::from_micros(20));
            }
            Ok(())
        })
    };
    // Wait for discovery: ping until the first echo comes back.
    let found = Instant::now();
    loop {
        a.publish(&ping, msg, Time::ZERO)?;
        std::thread::sleep(Duration::from_millis(20));
        if !a.take(&pong)?.is_empty() {
            break;
        }
        if found.elapsed() > Duration::from_secs(20) {
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            return Err(Error::Dds("the echo participant was not discovered in 20 s".into()));
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    let _ = a.take(&pong)?;
    let mut trips = Vec::with_capacity(n);
    let start = Instant::now();
    for _ in 0..n {
        let t = Instant::now();
        a.publish(&ping, msg, Time::ZERO)?;
        loop {
            if !a.take(&pong)?.is_empty() {
                trips.push(t.elapsed());
                break;
            }
            if t.elapsed() > timeout {
                break;
            }
            std::hint::spin_loop();
        }
    }
    let total = start.elapsed();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    echo.join().map_err(|_| Error::Dds("the echo thread panicked".into()))??;
    Ok(row(payload, bytes, "DDS loopback", trips, total))
}

/// One row of the streaming table: messages sent one way with up to `window` unacknowledged.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamRow {
    /// The payload.
    pub payload: String,
    /// Bytes of its CDR encoding.
    pub bytes: usize,
    /// "in-process" or "DDS loopback".
    pub bus: &'static str,
    /// Messages sent.
    pub sent: usize,
    /// Messages received.
    pub received: usize,
    /// Messages received per second, first send to last receipt.
    pub rate_per_s: f64,
    /// Payload megabytes received per second.
    pub mb_per_s: f64,
}

fn stream_row(
    payload: &str,
    bytes: usize,
    bus: &'static str,
    sent: usize,
    received: usize,
    t: Duration,
) -> StreamRow {
    let secs = t.as_secs_f64().max(1e-9);
    StreamRow {
        payload: payload.to_string(),
        bytes,
        bus,
        sent,
        received,
        rate_per_s: received as f64 / secs,
        mb_per_s: (received * bytes) as f64 / secs / 1e6,
    }
}

/// Sends `n` copies of a message, at most `window` of them not yet acknowledged by [`Counter`].
struct Streamer {
    topic: String,
    msg: Message,
    n: usize,
    window: usize,
    sent: usize,
}

impl Streamer {
    fn send(&mut self, ctx: &mut Context) -> hri_bus::Result<()> {
        self.sent += 1;
        ctx.publish(&format!("stream/{}", self.topic), self.msg.clone())
    }
}

impl Node for Streamer {
    fn name(&self) -> &str {
        "streamer"
    }
    fn interface(&self) -> Interface {
        Interface {
            subscribes: vec!["ack/camera/capture".into()],
            publishes: vec![format!("stream/{}", self.topic)],
            period: None,
        }
    }
    fn on_start(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        while self.sent < self.window.min(self.n) {
            self.send(ctx)?;
        }
        Ok(())
    }
    fn on_message(&mut self, ctx: &mut Context, _: &str, _: &Message) -> hri_bus::HandlerResult {
        if self.sent < self.n { Ok(self.send(ctx)?) } else { Ok(()) }
    }
}

/// Counts what [`Streamer`] sends and acknowledges each.
struct Counter(String, std::rc::Rc<std::cell::Cell<usize>>);

impl Node for Counter {
    fn name(&self) -> &str {
        "counter"
    }
    fn interface(&self) -> Interface {
        Interface {
            subscribes: vec![format!("stream/{}", self.0)],
            publishes: vec!["ack/camera/capture".into()],
            period: None,
        }
    }
    fn on_message(&mut self, ctx: &mut Context, _: &str, _: &Message) -> hri_bus::HandlerResult {
        self.1.set(self.1.get() + 1);
        Ok(ctx.publish(
            "ack/camera/capture",
            Message::Capture(hri_bus::msg::Capture::turn(self.1.get() as u64, 1)),
        )?)
    }
}

/// The in-process streaming row: `n` messages, at most `window` unacknowledged, as [`stream_dds`] sends
/// them.
pub fn stream_inprocess(
    payload: &str,
    topic: &str,
    msg: &Message,
    n: usize,
    window: usize,
) -> Result<StreamRow> {
    let bytes = crate::encode(topic, msg, Time::ZERO)?.len();
    let count = std::rc::Rc::new(std::cell::Cell::new(0));
    let mut ex = Executor::new(ExecutorParams::default()).map_err(|e| Error::Dds(e.to_string()))?;
    let streamer = Streamer { topic: topic.to_string(), msg: msg.clone(), n, window: window.max(1), sent: 0 };
    ex.add(Box::new(streamer)).map_err(|e| Error::Dds(e.to_string()))?;
    ex.add(Box::new(Counter(topic.to_string(), count.clone()))).map_err(|e| Error::Dds(e.to_string()))?;
    let start = Instant::now();
    ex.run(Time::from_secs(1e6), None).map_err(|e| Error::Dds(e.to_string()))?;
    Ok(stream_row(payload, bytes, "in-process", n, count.get(), start.elapsed()))
}

/// The DDS streaming row: `n` messages from one participant to another in `domain` with the topic's QoS,
/// at most `window` sent and not yet received (a sender waits up to 100 ms for the window to open, then
/// sends anyway: on a best-effort topic a lost sample must not stall the stream).
pub fn stream_dds(
    payload: &str,
    topic: &str,
    msg: &Message,
    n: usize,
    window: usize,
    domain: u16,
) -> Result<StreamRow> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let encoded = crate::encode(topic, msg, Time::ZERO)?;
    let bytes = encoded.len();
    let window = window.max(1);
    let params = DdsParams::loopback(domain);
    let data = format!("stream/{topic}");
    let mut a = Dds::new(&params)?;
    a.advertise(&data)?;
    let received = Arc::new(AtomicUsize::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let last = Arc::new(std::sync::Mutex::new(None::<Instant>));
    // Stops the reading thread however this function returns (an error from a write included).
    struct StopOnDrop(Arc<AtomicBool>);
    impl Drop for StopOnDrop {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Relaxed);
        }
    }
    let _stop = StopOnDrop(stop.clone());
    let reader = {
        let (data, received, stop, last) = (data.clone(), received.clone(), stop.clone(), last.clone());
        let mut b = Dds::new(&params)?;
        b.subscribe(&data)?;
        std::thread::spawn(move || -> Result<()> {
            while !stop.load(Ordering::Relaxed) {
                let k = b.take_bytes(&data)?.len();
                if k > 0 {
                    received.fetch_add(k, Ordering::Relaxed);
                    if let Ok(mut l) = last.lock() {
                        *l = Some(Instant::now());
                    }
                } else {
                    std::thread::sleep(Duration::from_micros(20));
                }
            }
            Ok(())
        })
    };
    // Wait for discovery: send until something arrives, then let the stragglers in before counting.
    let found = Instant::now();
    while received.load(Ordering::Relaxed) == 0 {
        a.publish_bytes(&data, encoded.clone())?;
        std::thread::sleep(Duration::from_millis(20));
        if found.elapsed() > Duration::from_secs(20) {
            return Err(Error::Dds("the reading participant was not discovered in 20 s".into()));
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    let base = received.load(Ordering::Relaxed);
    let start = Instant::now();
    for sent in 1..=n {
        let wait = Instant::now();
        while sent > window + received.load(Ordering::Relaxed) - base
            && wait.elapsed() < Duration::from_millis(100)
        {
            std::hint::spin_loop();
        }
        a.publish_bytes(&data, encoded.clone())?;
    }
    // Stragglers: wait until nothing more arrives for 200 ms.
    let mut seen = received.load(Ordering::Relaxed);
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let now = received.load(Ordering::Relaxed);
        if now == seen {
            break;
        }
        seen = now;
    }
    stop.store(true, Ordering::Relaxed);
    reader.join().map_err(|_| Error::Dds("the reading thread panicked".into()))??;
    // Late discovery-phase samples could count too; the row says what arrived, even above `n`.
    let got = received.load(Ordering::Relaxed) - base;
    let end = last.lock().ok().and_then(|l| *l).unwrap_or(start);
    Ok(stream_row(payload, bytes, "DDS loopback", n, got, end.saturating_duration_since(start)))
}
