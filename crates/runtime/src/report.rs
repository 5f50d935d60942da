//! The report folder of a mission: `summary.json`, `events.jsonl`, the node graph
//! (`graph.dot`, `graph.svg`) and `map.png`, the map with the final belief, the path, the detections, the
//! target and the declared cell.

use std::path::Path;

use hri_bus::msg::Message;
use hri_sim::World;

use crate::mission::{MissionOutcome, MissionParams};
use crate::{Error, Result};

fn io_error(path: &Path, source: impl Into<std::io::Error>) -> Error {
    Error::Io { path: path.to_path_buf(), source: source.into() }
}

/// Writes the report of `o`, the mission run in `world` (called `world_name`, built with `seed`) with
/// `params`, into `dir` (which must exist); returns the summary (`summary.json`'s object).
pub fn write_report(
    dir: &Path,
    world_name: &str,
    seed: u64,
    world: &World,
    params: &MissionParams,
    o: &MissionOutcome,
) -> Result<serde_json::Value> {
    let r = &o.report;
    let write = |name: &str, text: &str| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| io_error(&path, e))
    };
    let events: String =
        r.events.iter().filter_map(|e| serde_json::to_string(e).ok()).map(|l| l + "\n").collect();
    write("events.jsonl", &events)?;
    let summary = serde_json::json!({
        "found": r.found, "correct": r.correct, "sim_time_s": r.seconds, "distance_m": r.distance_m,
        "questions": r.questions, "moves_said": r.moves_said, "events": r.events.len(),
        "world": world_name, "seed": seed, "target": params.planner.target,
        "target_room": world.target_room(r.seconds), "declared": r.declared, "declared_point": r.declared_point.map(|(p, _)| p),
        "declared_error_m": r.declared_point.map(|(_, e)| e), "target_scene_cell": r.target_scene_cell,
        "analyses": r.analyses, "goals": r.goals, "max_localisation_error_m": r.max_localisation_error_m,
        "reason": r.reason, "messages": o.recording.records.len(), "hl_policy": params.planner.hl_policy.name(),
        "person_reliability": r.person, "teaching": r.teaching, "operators": r.operators,
        "models_revised": {
            "threshold": r.learning.threshold, "count": r.learning.revisions.len(),
            "revisions": r.learning.revisions, "declined": r.learning.declined,
        },
        "light_adaptations": r.learning.lights,
        "candidates": r.learning.candidates,
        "computing": o.computing,
        "params": params,
    });
    let pretty =
        serde_json::to_string_pretty(&summary).map_err(|e| io_error(&dir.join("summary.json"), e))?;
    write("summary.json", &pretty)?;
    write("graph.dot", &o.graph.to_dot())?;
    write("graph.svg", &o.graph.to_svg())?;
    draw_map(&dir.join("map.png"), world, params.planner.scene_block, o)?;
    Ok(summary)
}

/// The map (doors as at the end) with the final belief as a red heat map over scene cells, the robot's true path in blue, the
/// detections as orange dots, the target as a green square and the declared cell outlined in black.
pub fn draw_map(path: &Path, world: &World, block: usize, o: &MissionOutcome) -> Result<()> {
    // The map as it was at the end: doors closed by then drawn closed.
    let mut map = world.map.clone();
    let mut closed: Vec<&str> = Vec::new();
    for d in world.doors.iter().filter(|d| d.at_s <= o.report.seconds) {
        closed.retain(|c| *c != d.door);
        if d.closes {
            closed.push(&d.door);
        }
    }
    for d in closed {
        world.layout.close_door(&mut map, d)?;
    }
    let map = &map;
    let s = 3u32; // pixels per map cell
    let (w, h) = (map.width() as u32, map.height() as u32);
    let mut img = image::RgbImage::new(w * s, h * s);
    let max_p = o.report.belief.as_ref().map_or(1.0, |(_, p)| p.iter().cloned().fold(1e-12, f64::max));
    for y in 0..h {
        for x in 0..w {
            let c = hri_nav::Cell::new(x as usize, y as usize);
            let mut rgb = if map.is_free(c) { [245.0, 245.0, 245.0] } else { [60.0, 60.0, 60.0] };
            if let Some((bw, probs)) = &o.report.belief {
                let i = (y as usize / block) * bw + x as usize / block;
                let p = probs.get(i).copied().unwrap_or(0.0) / max_p;
                if map.is_free(c) {
                    rgb = [rgb[0], rgb[1] * (1.0 - 0.8 * p), rgb[2] * (1.0 - 0.8 * p)];
                }
            }
            let px = image::Rgb(rgb.map(|v| v.clamp(0.0, 255.0) as u8));
            for dy in 0..s {
                for dx in 0..s {
                    img.put_pixel(x * s + dx, (h - 1 - y) * s + dy, px);
                }
            }
        }
    }
    let to_px = |x: f64, y: f64| -> Option<(i64, i64)> {
        let c = map.world_to_cell(x, y)?;
        Some((c.x as i64 * s as i64 + 1, (h as i64 - 1 - c.y as i64) * s as i64 + 1))
    };
    let dot = |img: &mut image::RgbImage, (cx, cy): (i64, i64), r: i64, rgb: [u8; 3]| {
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (cx + dx, cy + dy);
                if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
                    img.put_pixel(x as u32, y as u32, image::Rgb(rgb));
                }
            }
        }
    };
    for p in &o.report.path {
        if let Some(q) = to_px(p.x, p.y) {
            dot(&mut img, q, 1, [30, 80, 220]);
        }
    }
    // Detections: where the planner's pose and the v_pack put them.
    let mut pose = world.start;
    for rec in &o.recording.records {
        match &rec.msg {
            Message::PoseEstimate(e) => pose = e.pose,
            Message::VPack(v) => {
                for d in &v.detections {
                    let a = pose.yaw + d.bearing;
                    if let Some(q) = to_px(pose.x + d.distance * a.cos(), pose.y + d.distance * a.sin()) {
                        dot(&mut img, q, 3, [240, 140, 0]);
                    }
                }
            }
            _ => {}
        }
    }
    let t = world.objects[world.target].position_at(o.report.seconds);
    if let Some(q) = to_px(t.0, t.1) {
        dot(&mut img, q, 4, [20, 160, 40]);
    }
    if let Some((c, _)) = o.report.declared {
        let (x0, y1) = ((c.x * block) as u32 * s, (h - (c.y * block) as u32) * s);
        let side = block as u32 * s;
        for k in 0..side {
            for (x, y) in [
                (x0 + k, y1.saturating_sub(side)),
                (x0 + k, y1.saturating_sub(1)),
                (x0, y1.saturating_sub(side) + k),
                (x0 + side - 1, y1.saturating_sub(side) + k),
            ] {
                if x < img.width() && y < img.height() {
                    img.put_pixel(x, y, image::Rgb([0, 0, 0]));
                }
            }
        }
    }
    img.save(path).map_err(|e| io_error(path, std::io::Error::other(e)))
}
