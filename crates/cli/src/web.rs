//! The web view: `hri run --serve [ADDR]` (live) and `hri view DIR` (a finished run, with a time slider).
//!
//! Served by this binary (axum on a tokio runtime of its own thread; the page is embedded, no build step):
//! - `GET /`: the page (`assets/view.html`): the map with the HL belief as a heat map, each robot's pose,
//!   path and goal, the detections; the latest camera image with its ROIs and detections; the questions
//!   open now with their answers as buttons (`--human web`); the event log.
//! - `GET /api/state[?t=SECONDS]`: the state as JSON (`t`, `robots`, `questions`, `asked`, `events`,
//!   `image`, `verdict`; `t` picks the moment in a replay).
//! - `GET /api/info`: `{"mode": "live" | "replay", "end_s", "map": {...}, "answers": bool}`.
//! - `GET /api/map.png[?t=SECONDS]`, `GET /api/image.png[?t=SECONDS]`: the map as it is (one pixel per
//!   cell; doors change it) and the latest camera image.
//! - `GET /api/teaching.png`: what the robot learned when the person showed it the target (`--human web`:
//!   the camera's last frame of the showing, the learned pixels tinted and outlined); `state`'s `teaching`
//!   says which showing it is.
//! - `GET /api/stream`: server-sent events, one `state` event (the state's JSON) whenever it changed, at
//!   most five a second.
//! - `POST /api/answer` with `{"id": N, "answer": "yes" | 1 | "a purple bag"}` (a choice by name or by
//!   its number from 1, or words): 200 with the answer taken; 400 for a body that is not that JSON, 404
//!   for a question that is not open, 409 for one answered already or closed, 422 for an answer that is
//!   none of the choices; the desk is unchanged by a refused answer.
//!
//! The state is folded from the bus's records as they are published ([`ViewState::see`]); the
//! run's thread only locks it for that, so a page that never connects, or closes, costs the run nothing
//! more.

use std::collections::{BTreeMap, VecDeque};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use anyhow::{Context, Result};
use axum::Router;
use axum::body::Bytes;
use axum::extract::{Query, State};
use axum::http::{StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use hri_bus::msg::{ImageMsg, MapMsg, Message, VPack};
use hri_bus::{Record, Recording};
use hri_nav::Pose2;
use hri_runtime::nodes::{Refusal, SharedDesk};
use serde::Deserialize;
use serde_json::{Value, json};

const PAGE: &str = include_str!("../assets/view.html");
/// Events kept for the page.
const EVENTS: usize = 200;
/// Detections kept per robot.
const DETECTIONS: usize = 300;

/// One robot as the page draws it.
#[derive(Clone, Debug, Default)]
struct RobotView {
    pose: Option<Pose2>,
    estimate: Option<Pose2>,
    /// `tf` (map → odom) and `odom`, which give the estimate where no `amcl_pose` comes (the brain alone
    /// on a Nav2 robot, `hri robot --ros2`).
    tf_odom: (Option<Pose2>, Option<Pose2>),
    amcl: bool,
    path: Vec<[f64; 2]>,
    goal: Option<Pose2>,
    belief: Option<(usize, usize, Vec<f64>)>,
    detections: VecDeque<Value>,
}

/// What the page shows, folded from the run's records.
#[derive(Clone, Debug, Default)]
pub struct ViewState {
    t: f64,
    messages: u64,
    map: Option<MapMsg>,
    /// Maps seen (the map changes when a door opens or closes): the page reloads the map's image.
    maps: u64,
    robots: BTreeMap<String, RobotView>,
    image: Option<(String, ImageMsg)>,
    image_pack: Option<VPack>,
    events: VecDeque<Value>,
    asked: Vec<Value>,
    verdict: Option<Value>,
}

/// The namespace of a (maybe namespaced) topic whose last part is `leaf`: "" or "robot2/".
fn ns<'a>(topic: &'a str, leaf: &str) -> Option<&'a str> {
    topic.strip_suffix(leaf).filter(|p| p.is_empty() || p.ends_with('/'))
}

fn pose_json(p: &Pose2) -> Value {
    json!({"x": p.x, "y": p.y, "yaw": p.yaw})
}

impl ViewState {
    /// Takes `tf` or `odom` into the robot of namespace `n` (`set`), and its estimate from the two where
    /// no `amcl_pose` comes.
    fn localise(&mut self, n: Option<&str>, set: impl FnOnce(&mut RobotView)) {
        let Some(n) = n else { return };
        let robot = self.robots.entry(n.to_string()).or_default();
        set(robot);
        if let (false, (Some(tf), Some(odom))) = (robot.amcl, robot.tf_odom) {
            robot.estimate = Some(hri_bus::msg::localise(tf, odom));
        }
    }

    /// Takes in one record.
    pub fn see(&mut self, r: &Record) {
        self.t = self.t.max(r.t.secs());
        self.messages += 1;
        let topic = r.topic.as_str();
        match &r.msg {
            Message::Map(m) if topic == "map" => {
                self.map = Some(m.clone());
                self.maps += 1;
            }
            Message::Pose(p) => {
                if let Some(n) = ns(topic, "base_pose_ground_truth") {
                    let robot = self.robots.entry(n.to_string()).or_default();
                    robot.pose = Some(*p);
                    let far = robot.path.last().is_none_or(|q| (q[0] - p.x).hypot(q[1] - p.y) >= 0.25);
                    if far {
                        robot.path.push([p.x, p.y]);
                    }
                }
            }
            Message::PoseEstimate(e) => {
                if let Some(n) = ns(topic, "amcl_pose") {
                    let robot = self.robots.entry(n.to_string()).or_default();
                    robot.estimate = Some(e.pose);
                    robot.amcl = true;
                }
            }
            Message::Transform(t) => self.localise(ns(topic, "tf"), |r| r.tf_odom.0 = Some(*t)),
            Message::Odometry(o) => self.localise(ns(topic, "odom"), |r| r.tf_odom.1 = Some(o.pose)),
            Message::Goal(g) => {
                if let Some(n) = ns(topic, "move_base/goal") {
                    self.robots.entry(n.to_string()).or_default().goal = Some(g.pose);
                }
            }
            Message::Belief(b) if ns(topic, "belief").is_some() => {
                let n = hri_ros2::display::belief_namespace(topic, &b.sender);
                self.robots.entry(n).or_default().belief = Some((b.width, b.height, b.probs.clone()));
            }
            Message::Image(i) => {
                if let Some(n) = ns(topic, "camera/image") {
                    self.image = Some((n.to_string(), i.clone()));
                    self.image_pack = None;
                }
            }
            Message::VPack(v) => {
                if let Some(n) = ns(topic, "v_pack") {
                    let robot = self.robots.entry(n.to_string()).or_default();
                    if let Some(p) = robot.estimate.or(robot.pose) {
                        for d in &v.detections {
                            let a = p.yaw + d.bearing;
                            let (x, y) = (p.x + d.distance * a.cos(), p.y + d.distance * a.sin());
                            robot
                                .detections
                                .push_back(json!({"x": x, "y": y, "class": d.class, "p": d.probability}));
                            if robot.detections.len() > DETECTIONS {
                                robot.detections.pop_front();
                            }
                        }
                    }
                    if self.image.as_ref().is_some_and(|(m, i)| m == n && i.id == v.image_id) {
                        self.image_pack = Some(v.clone());
                    }
                }
            }
            Message::Log(l) => {
                self.events.push_back(json!({"t": r.t.secs(), "node": l.node, "text": l.text}));
                if self.events.len() > EVENTS {
                    self.events.pop_front();
                }
            }
            Message::HumanQuery(q) => {
                self.asked.push(json!({"id": q.id, "t": r.t.secs(), "text": q.text, "subject": q.subject,
                    "choices": q.choices, "answer": null, "until": r.t.secs() + q.timeout_s}));
                if self.asked.len() > 20 {
                    self.asked.remove(0);
                }
            }
            Message::HumanAnswer(a) => {
                if let Some(q) = self.asked.iter_mut().rev().find(|q| q["id"] == a.id) {
                    let said = match (&a.text, a.choice) {
                        (Some(t), _) => json!(t),
                        (None, Some(c)) => q["choices"].get(c).cloned().unwrap_or(json!(c)),
                        (None, None) => json!("(no answer)"),
                    };
                    q["answer"] = said;
                }
            }
            Message::Status(s) => {
                self.verdict = Some(
                    json!({"t": r.t.secs(), "declared": s.declared.map(|(c, p)| json!({"x": c.x, "y": c.y, "p": p})),
                    "point": s.point.map(|(x, y)| json!({"x": x, "y": y})), "reason": s.reason}),
                );
            }
            _ => {}
        }
    }

    /// The state as the page reads it; `open`: the questions waiting for the person at this interface.
    fn json(&self, open: Value) -> Value {
        let robots: Vec<Value> = self
            .robots
            .iter()
            .map(|(n, r)| {
                json!({
                    "name": if n.is_empty() { "robot".to_string() } else { n.trim_end_matches('/').to_string() },
                    "pose": r.pose.as_ref().map(pose_json),
                    "estimate": r.estimate.as_ref().map(pose_json),
                    "path": r.path,
                    "goal": r.goal.as_ref().map(pose_json),
                    "belief": r.belief.as_ref().map(|(w, h, p)| json!({"width": w, "height": h, "probs": p})),
                    "detections": r.detections,
                })
            })
            .collect();
        let image = self.image.as_ref().map(|(n, i)| {
            let pack = self.image_pack.as_ref();
            json!({
                "robot": n.trim_end_matches('/'),
                "id": i.id, "width": i.width, "height": i.height,
                "rois": pack.map(|v| v.rois.iter().map(|r| json!({"x": r.x, "y": r.y, "w": r.w, "h": r.h})).collect::<Vec<_>>()),
                "detections": pack.map(|v| v.detections.iter().map(|d| json!({"class": d.class, "p": d.probability, "distance": d.distance})).collect::<Vec<_>>()),
            })
        });
        // A question whose time ran out without an answer says so.
        let asked: Vec<Value> = self
            .asked
            .iter()
            .map(|q| {
                let mut q = q.clone();
                if q["answer"].is_null() && q["until"].as_f64().is_some_and(|u| u < self.t) {
                    q["answer"] = json!("(no answer in time)");
                }
                q
            })
            .collect();
        json!({
            "t": self.t, "messages": self.messages, "maps": self.maps, "robots": robots, "questions": open,
            "asked": asked, "events": self.events, "image": image, "verdict": self.verdict,
        })
    }

    fn map_json(&self) -> Value {
        self.map.as_ref().map_or(Value::Null, |m| {
            json!({"width": m.width, "height": m.height, "resolution": m.resolution,
                "origin": pose_json(&m.origin)})
        })
    }
}

/// The map, one pixel per cell (row 0 at the bottom, as in the map), free white, occupied black,
/// unknown grey.
fn map_png(m: &MapMsg) -> Result<Vec<u8>> {
    let mut img = image::GrayImage::new(m.width as u32, m.height as u32);
    for (i, &v) in m.data.iter().enumerate() {
        let (x, y) = ((i % m.width) as u32, (m.height - 1 - i / m.width) as u32);
        let g = if v < 0 { 200 } else { 255 - (f64::from(v.min(100)) * 2.55) as u8 };
        img.put_pixel(x, y, image::Luma([g]));
    }
    png(image::DynamicImage::ImageLuma8(img))
}

pub(crate) fn png(img: image::DynamicImage) -> Result<Vec<u8>> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)?;
    Ok(out.into_inner())
}

/// What the server and the run share.
struct Shared {
    view: Mutex<ViewState>,
    desk: Option<SharedDesk>,
    /// The latest showing of the target before the run (`--human web`): what the state says of it, and
    /// its image as PNG.
    teaching: Mutex<Option<(Value, Vec<u8>)>>,
    /// A finished run's recording (`hri view`).
    replay: Option<Recording>,
    changed: tokio::sync::watch::Sender<u64>,
}

/// A lock that a panicked holder did not poison for the rest (the data is as it was left).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Shared {
    /// The state at `t` (a replay) or now.
    fn state_at(&self, t: Option<f64>) -> ViewState {
        match (&self.replay, t) {
            (Some(rec), t) => {
                let end = t.unwrap_or(f64::INFINITY);
                let upto: Vec<&Record> = rec.records.iter().filter(|r| r.t.secs() <= end).collect();
                // Only the last image shows: the earlier ones' pixels are not copied on every request.
                let is_image = |r: &Record| matches!(r.msg, Message::Image(_));
                let last_image = upto.iter().rposition(|r| is_image(r));
                let mut v = ViewState::default();
                for (k, r) in upto.iter().enumerate() {
                    if !is_image(r) || Some(k) == last_image {
                        v.see(r);
                    }
                }
                v.messages = upto.len() as u64;
                v
            }
            (None, _) => lock(&self.view).clone(),
        }
    }

    /// The state's JSON at `t` (a replay) or now (serialised under the lock: the live state, with its
    /// latest image, is never copied).
    fn state_json(&self, t: Option<f64>) -> Value {
        // One lock at a time: the run's thread locks the desk and then the view.
        let open = self.open_questions();
        let mut v = match &self.replay {
            Some(_) => self.state_at(t).json(open),
            None => lock(&self.view).json(open),
        };
        v["teaching"] = lock(&self.teaching).as_ref().map_or(Value::Null, |(about, _)| about.clone());
        v
    }

    fn open_questions(&self) -> Value {
        self.desk.as_ref().map_or(json!([]), |d| json!(lock(d).open()))
    }
}

/// A running web view.
pub struct WebView {
    /// Where it listens.
    pub addr: SocketAddr,
    shared: Arc<Shared>,
}

impl WebView {
    /// Serves the live view of a run in `map` on `addr` (port 0: any free one); `desk`: where the page's
    /// answers go (`--human web`).
    pub fn live(addr: &str, map: MapMsg, desk: Option<SharedDesk>) -> Result<WebView> {
        let v = Self::start(addr, desk, None)?;
        lock(&v.shared.view).map = Some(map);
        Ok(v)
    }

    /// The live view a run's flags ask for: at `serve` (127.0.0.1:8080 when only `--human web` asks for
    /// it), with the questions of `desk`'s person when there is one; `None` when neither asks. Says where,
    /// prefixed by `who`.
    pub fn for_run(
        serve: Option<&str>,
        desk: Option<&SharedDesk>,
        map: &hri_nav::OccupancyGrid,
        who: &str,
    ) -> Result<Option<WebView>> {
        if serve.is_none() && desk.is_none() {
            return Ok(None);
        }
        let v = Self::live(serve.unwrap_or("127.0.0.1:8080"), MapMsg::from_grid(map), desk.cloned())?;
        crate::run_cmd::say(format_args!(
            "{who}the live view: http://{} ({})",
            v.addr,
            if desk.is_some() { "answer the robot's questions there" } else { "watch the run there" }
        ));
        Ok(Some(v))
    }

    /// Serves a finished run's recording with a time slider.
    pub fn replay(addr: &str, recording: Recording) -> Result<WebView> {
        Self::start(addr, None, Some(recording))
    }

    fn start(addr: &str, desk: Option<SharedDesk>, replay: Option<Recording>) -> Result<WebView> {
        let listener = std::net::TcpListener::bind(addr)
            .with_context(|| format!("serving the web view on {addr} (is another program using that port? --serve 127.0.0.1:0 takes any free one)"))?;
        listener.set_nonblocking(true)?;
        let local = listener.local_addr()?;
        let (changed, _) = tokio::sync::watch::channel(0);
        let mut view = ViewState::default();
        if let Some(rec) = &replay {
            // The map and the end for the page's first look.
            for r in &rec.records {
                view.see(r);
            }
        }
        let shared =
            Arc::new(Shared { view: Mutex::new(view), desk, teaching: Mutex::new(None), replay, changed });
        let app = router(shared.clone());
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
        std::thread::Builder::new().name("web-view".into()).spawn(move || {
            rt.block_on(async move {
                match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => {
                        if let Err(e) = axum::serve(l, app).await {
                            eprintln!("the web view stopped: {e}");
                        }
                    }
                    Err(e) => eprintln!("the web view could not listen: {e}"),
                }
            })
        })?;
        Ok(WebView { addr: local, shared })
    }

    /// Takes in one of the run's records.
    pub fn see(&self, r: &Record) {
        lock(&self.shared.view).see(r);
        self.changed();
    }

    /// Takes in a record of what happened before the run (the person showing the target), which the bus
    /// never carried: shown like the run's own, not counted among its messages.
    pub fn see_before_run(&self, r: &Record) {
        let mut v = lock(&self.shared.view);
        v.see(r);
        v.messages -= 1;
        drop(v);
        self.changed();
    }

    /// Shows what the robot learned from a showing of the target: `about` in the state's `teaching`, the
    /// image at `/api/teaching.png`.
    pub fn show_teaching(&self, about: Value, png: Vec<u8>) {
        *lock(&self.shared.teaching) = Some((about, png));
        self.changed();
    }

    /// Tells the pages that the state changed (a question put on the desk).
    pub fn changed(&self) {
        self.shared.changed.send_modify(|v| *v += 1);
    }
}

#[derive(Deserialize)]
struct At {
    t: Option<f64>,
}

fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/api/info", get(info))
        .route("/api/state", get(state))
        .route("/api/map.png", get(map_image))
        .route("/api/image.png", get(camera_image))
        .route("/api/teaching.png", get(teaching_image))
        .route("/api/stream", get(stream))
        .route("/api/answer", post(answer))
        .with_state(shared)
}

fn problem(status: StatusCode, message: impl Into<String>) -> Response {
    (status, axum::Json(json!({"error": message.into()}))).into_response()
}

async fn info(State(s): State<Arc<Shared>>) -> Response {
    let v = lock(&s.view);
    axum::Json(json!({
        "mode": if s.replay.is_some() { "replay" } else { "live" },
        "end_s": v.t, "map": v.map_json(), "answers": s.desk.is_some(),
    }))
    .into_response()
}

async fn state(State(s): State<Arc<Shared>>, Query(at): Query<At>) -> Response {
    axum::Json(s.state_json(at.t)).into_response()
}

async fn teaching_image(State(s): State<Arc<Shared>>) -> Response {
    match lock(&s.teaching).as_ref() {
        Some((_, png)) => ([(header::CONTENT_TYPE, "image/png")], png.clone()).into_response(),
        None => problem(StatusCode::NOT_FOUND, "the robot has not been shown the target from this page"),
    }
}

async fn map_image(State(s): State<Arc<Shared>>, Query(at): Query<At>) -> Response {
    let map = match (&s.replay, at.t) {
        (Some(_), Some(_)) => s.state_at(at.t).map,
        _ => lock(&s.view).map.clone(),
    };
    match map.map(|m| map_png(&m)) {
        Some(Ok(bytes)) => ([(header::CONTENT_TYPE, "image/png")], bytes).into_response(),
        Some(Err(e)) => problem(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
        None => problem(StatusCode::NOT_FOUND, "no map yet: map_server publishes it at the start"),
    }
}

async fn camera_image(State(s): State<Arc<Shared>>, Query(at): Query<At>) -> Response {
    let image = match (&s.replay, at.t) {
        (Some(_), _) => s.state_at(at.t).image,
        (None, _) => lock(&s.view).image.clone(),
    };
    let Some((_, i)) = image else {
        return problem(StatusCode::NOT_FOUND, "no camera image yet");
    };
    match image::RgbImage::from_raw(i.width, i.height, i.rgb) {
        Some(img) => match png(image::DynamicImage::ImageRgb8(img)) {
            Ok(bytes) => ([(header::CONTENT_TYPE, "image/png")], bytes).into_response(),
            Err(e) => problem(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
        },
        None => problem(StatusCode::NOT_FOUND, "the latest image has no pixels in this recording"),
    }
}

async fn stream(
    State(s): State<Arc<Shared>>,
) -> Sse<impl futures_util::Stream<Item = Result<Event, std::convert::Infallible>>> {
    let rx = s.changed.subscribe();
    let events = futures_util::stream::unfold((s, rx, true), |(s, mut rx, first)| async move {
        if !first {
            rx.changed().await.ok()?;
            tokio::time::sleep(std::time::Duration::from_millis(200)).await;
        }
        rx.borrow_and_update();
        let data = s.state_json(None).to_string();
        Some((Ok(Event::default().event("state").data(data)), (s, rx, false)))
    });
    Sse::new(events).keep_alive(KeepAlive::default())
}

#[derive(Deserialize)]
struct AnswerBody {
    id: u64,
    answer: Value,
}

async fn answer(State(s): State<Arc<Shared>>, body: Bytes) -> Response {
    let Some(desk) = &s.desk else {
        return problem(
            StatusCode::CONFLICT,
            "this run's questions are answered by a simulated person; start it with --human web to answer here",
        );
    };
    let body: AnswerBody = match serde_json::from_slice(&body) {
        Ok(b) => b,
        Err(e) => {
            return problem(
                StatusCode::BAD_REQUEST,
                format!("{e}; expected {{\"id\": N, \"answer\": \"yes\" | 1 | \"words\"}}"),
            );
        }
    };
    let text = match &body.answer {
        Value::String(t) => t.clone(),
        Value::Number(n) => n.to_string(),
        other => {
            return problem(
                StatusCode::BAD_REQUEST,
                format!("answer {other}: expected a string or a number"),
            );
        }
    };
    let mut d = lock(desk);
    match d.answer(body.id, &text) {
        Ok(()) => {
            drop(d);
            s.changed.send_modify(|v| *v += 1);
            axum::Json(json!({"ok": true, "id": body.id, "answer": text})).into_response()
        }
        Err(r) => {
            let status = match r {
                Refusal::NoSuchQuestion { .. } => StatusCode::NOT_FOUND,
                Refusal::AlreadyAnswered { .. } | Refusal::TooLate { .. } => StatusCode::CONFLICT,
                Refusal::NotAChoice { .. } | Refusal::Empty { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            };
            problem(status, r.to_string())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_bus::msg::{BeliefMsg, HumanAnswer, HumanQuery, Time};

    fn record(t: f64, topic: &str, msg: Message) -> Record {
        Record { t: Time::from_secs(t), seq: 0, node: "test".into(), topic: topic.into(), msg }
    }

    #[test]
    fn a_teams_robots_each_have_their_pose_and_belief_and_the_questions_their_answers() {
        let mut v = ViewState::default();
        let belief = |sender: &str| {
            Message::Belief(BeliefMsg {
                sender: sender.into(),
                seq: 1,
                width: 1,
                height: 2,
                probs: vec![0.4, 0.6],
                index: 1,
                evidence: vec![],
                position: None,
            })
        };
        v.see(&record(
            1.0,
            "robot1/base_pose_ground_truth",
            Message::Pose(Pose2 { x: 1.0, y: 2.0, yaw: 0.0 }),
        ));
        v.see(&record(
            1.5,
            "robot2/base_pose_ground_truth",
            Message::Pose(Pose2 { x: 3.0, y: 2.0, yaw: 0.0 }),
        ));
        // A team's beliefs share one topic: each goes to its sender.
        v.see(&record(2.0, "belief", belief("robot2")));
        let q = HumanQuery {
            id: 7,
            text: "Is it in room 2?".into(),
            subject: "room 2".into(),
            choices: vec!["yes".into(), "no".into()],
            timeout_s: 30.0,
        };
        v.see(&record(2.0, "human/query", Message::HumanQuery(q.clone())));
        v.see(&record(5.0, "human/answer", Message::HumanAnswer(HumanAnswer::choice(7, Some(1)))));
        v.see(&record(6.0, "human/query", Message::HumanQuery(HumanQuery { id: 8, ..q })));
        v.see(&record(
            40.0,
            "robot1/base_pose_ground_truth",
            Message::Pose(Pose2 { x: 1.0, y: 2.1, yaw: 0.0 }),
        ));
        let s = v.json(json!([]));
        let robots = s["robots"].as_array().unwrap();
        assert_eq!(robots.len(), 2, "{s}");
        assert_eq!(
            (robots[0]["name"].as_str(), robots[1]["name"].as_str()),
            (Some("robot1"), Some("robot2"))
        );
        assert!(robots[0]["belief"].is_null() && robots[1]["belief"]["probs"][1] == 0.6, "{s}");
        // A move under 0.25 m adds no point to the path.
        assert_eq!(robots[0]["path"].as_array().unwrap().len(), 1, "{s}");
        assert_eq!(s["asked"][0]["answer"], "no", "{s}");
        assert_eq!(s["asked"][1]["answer"], "(no answer in time)", "{s}");
    }
}
