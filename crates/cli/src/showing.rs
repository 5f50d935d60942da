//! `hri run --human web`: the person shows the robot the target from the web page before the search.
//!
//! The page asks "show the robot the lamp"; when the person presses "show it" the target crosses the
//! camera's view (in the simulation the simulated body pushes it, where [`hri_sim::teaching`] finds free
//! floor; on a real robot the person moves it) and the robot learns it from its motion
//! ([`hri_runtime::perception::teach()`]). The page then shows the camera's last frame with the pixels the
//! robot took for the target tinted and outlined, and asks "is this the lamp?". "No" and the person shows
//! it again at the next place ([`hri_sim::teaching::TeachingParams::place`]); "yes" and the search starts
//! with what was learned there. Every showing and answer goes to `summary.json` (`teaching.shown`).

use std::time::Duration;

use anyhow::{Result, bail};
use hri_bus::Record;
use hri_bus::msg::{HumanQuery, Message, Time};
use hri_runtime::MissionParams;
use hri_runtime::nodes::{OpenQuestion, SharedDesk};
use hri_runtime::perception::{Taught, teach};
use hri_sim::World;
use hri_sim::camera::OBJECT;
use serde::Serialize;
use serde_json::json;

use crate::web::{WebView, lock};

/// The showings' question ids: the planner numbers its questions from 1, a team's robot `k` from
/// `k << 32`; these stay below 2^53, where the page's JavaScript numbers are exact.
const SHOWING_IDS: u64 = 1 << 50;
/// Showings the person may reject before the run gives up.
pub const SHOWINGS: usize = 4;
/// The subjects of the two questions of a showing (the page draws the learned image with the second).
pub const SHOW: &str = "teach: show";
/// See [`SHOW`].
pub const CONFIRM: &str = "teach: confirm";

/// One showing and what the person said of it.
#[derive(Clone, Debug, Serialize)]
pub struct Showing {
    /// Where it was shown (the teaching's `place`).
    pub place: usize,
    /// Pixels the robot took for the target.
    pub mask_pixels: u32,
    /// Their overlap with the renderer's label of the target (a score the person never sees).
    pub mask_iou: Option<f64>,
    /// "Is this the target?": yes.
    pub confirmed: bool,
}

/// The person shows the robot the target until they say it learned the right thing: `params.teach`'s
/// place is then that showing's; the showings in order.
pub fn shown_on_the_page(
    world: &World,
    params: &mut MissionParams,
    seed: u64,
    desk: &SharedDesk,
    view: &WebView,
) -> Result<Vec<Showing>> {
    let class = params.planner.target.clone();
    let mut shown = Vec::new();
    crate::run_cmd::say(format_args!(
        "the robot waits for you to show it the {class}: press “show it” at http://{}",
        view.addr
    ));
    for place in 0..SHOWINGS {
        let id = SHOWING_IDS + 2 * place as u64;
        let again = if place == 0 { "" } else { " again, somewhere else" };
        let text = format!(
            "Show the robot the {class}{again}: it crosses the camera's view in front of the robot, and the robot learns it from its motion."
        );
        ask(desk, view, OpenQuestion::new(id, &text, SHOW, &["show it"], 0.0, f64::MAX));
        wait(desk, view, id);
        params.teach.pass.place = place;
        let taught = teach(world, &params.vision_params.camera, &params.teach, seed)?;
        let r = &taught.report;
        view.show_teaching(
            json!({"place": place, "class": class, "mask_pixels": r.mask_pixels, "height_m": r.height_m,
                "radius_m": r.radius_m, "distance_m": r.distance_m}),
            crate::web::png(outlined(&taught))?,
        );
        let text = format!(
            "Is this the {class}? The robot took the outlined pixels for it ({:.2} m tall, {:.1} m away).",
            r.height_m, r.distance_m
        );
        ask(desk, view, OpenQuestion::new(id + 1, &text, CONFIRM, &["yes", "no"], 0.0, f64::MAX));
        let confirmed = wait(desk, view, id + 1) == Some(0);
        crate::run_cmd::say(format_args!(
            "showing {}: the robot learned {} pixels as the {class}; you say {}",
            place + 1,
            r.mask_pixels,
            if confirmed { "that is it" } else { "that is not it" }
        ));
        shown.push(Showing { place, mask_pixels: r.mask_pixels, mask_iou: r.mask_iou, confirmed });
        if confirmed {
            return Ok(shown);
        }
    }
    bail!(
        "you said {SHOWINGS} times that what the robot learned is not the {class}: nothing to search for. Start it in more open space, or teach it with --teach labelled-view"
    )
}

/// Puts `q` on the desk and in the page's list of questions asked.
fn ask(desk: &SharedDesk, view: &WebView, q: OpenQuestion) {
    let query = HumanQuery {
        id: q.id,
        text: q.text.clone(),
        subject: q.subject.clone(),
        choices: q.choices.clone(),
        timeout_s: f64::MAX,
    };
    lock(desk).ask(q);
    view.see_before_run(&record("human/query", Message::HumanQuery(query)));
}

/// Waits for the person's answer to question `id`: its choice.
fn wait(desk: &SharedDesk, view: &WebView, id: u64) -> Option<usize> {
    loop {
        let answers = lock(desk).take_answers();
        if let Some(a) = answers.into_iter().find(|a| a.id == id) {
            view.see_before_run(&record("human/answer", Message::HumanAnswer(a.clone())));
            return a.choice;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn record(topic: &str, msg: Message) -> Record {
    Record { t: Time::from_secs(0.0), seq: 0, node: "human".into(), topic: topic.into(), msg }
}

/// The showing's last frame with the learned pixels tinted orange and their border drawn.
fn outlined(taught: &Taught) -> image::DynamicImage {
    let (w, h) = (taught.view.width, taught.view.height);
    let mine = |x: usize, y: usize| taught.labels.get(y * w + x) == Some(&OBJECT);
    let img = image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (x as usize, y as usize);
        let p = taught.view.pixels.get(y * w + x).copied().unwrap_or([0; 3]);
        if !mine(x, y) {
            return image::Rgb(p);
        }
        let border = x == 0
            || y == 0
            || x + 1 == w
            || y + 1 == h
            || !(mine(x - 1, y) && mine(x + 1, y) && mine(x, y - 1) && mine(x, y + 1));
        let orange = [245u8, 158, 11];
        image::Rgb(if border {
            orange
        } else {
            std::array::from_fn(|c| ((u16::from(p[c]) * 3 + u16::from(orange[c]) * 2) / 5) as u8)
        })
    });
    image::DynamicImage::ImageRgb8(img)
}
