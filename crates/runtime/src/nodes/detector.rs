use hri_nav::{Cell, Pose2};
use hri_search::{SceneMap, SensorModel};
use hri_sim::World;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::Result;
use hri_bus::msg::{Detection, Message, Time, VPack};
use hri_bus::{Context, HandlerResult, Interface, Node};

/// `vs_detector`: stands in for the camera and the vision when scenes are analysed with the HL sensor
/// model: on `camera/capture` it draws what the analysis from the robot's true scene cell finds (the target
/// with the model's detection probability by distance when it is in view, else a false positive in view
/// with the model's rate) and publishes it as a `v_pack` detection (distance and bearing from the robot)
/// after the analysis time.
pub struct DetectorModel {
    world: World,
    sensor: SensorModel,
    block: usize,
    scene: Option<SceneMap>,
    truth: Pose2,
    analysis: Time,
    rng: Xoshiro256PlusPlus,
}

impl DetectorModel {
    /// The model over scene cells of `block` map cells; each analysis takes `analysis_seconds`.
    pub fn new(
        world: World,
        sensor: SensorModel,
        block: usize,
        analysis_seconds: f64,
        seed: u64,
    ) -> Result<Self> {
        sensor.check()?;
        Ok(DetectorModel {
            truth: world.start,
            world,
            sensor,
            block,
            scene: None,
            analysis: Time::from_secs(analysis_seconds),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        })
    }
}

impl Node for DetectorModel {
    fn name(&self) -> &str {
        "vs_detector"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["camera/capture", "base_pose_ground_truth", "map"], &["v_pack"], None)
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        match msg {
            Message::Map(m) => {
                self.scene = Some(SceneMap::from_map(&m.to_grid()?, self.block, self.sensor.clone())?)
            }
            Message::Pose(p) => self.truth = *p,
            Message::Capture(c) => {
                let Some(scene) = &self.scene else { return Ok(()) };
                let map = &self.world.map;
                let to_scene = |x: f64, y: f64| {
                    map.world_to_cell(x, y).and_then(|c| {
                        scene.grid().checked_cell((c.x / self.block) as i64, (c.y / self.block) as i64)
                    })
                };
                let (tx, ty) = self.world.objects[self.world.target].position_at(ctx.now().secs());
                let (Some(look), Some(target)) = (to_scene(self.truth.x, self.truth.y), to_scene(tx, ty))
                else {
                    return Ok(());
                };
                let view = scene.view(look);
                let ti = scene.grid().index(target) as u32;
                let p = if view.contains(&ti) { self.sensor.detection_at(look, target) } else { 0.0 };
                // The HL model's analysis names a scene cell; the detection points at its centre.
                let seen: Option<(f64, f64, Cell)> = if self.rng.random::<f64>() < p {
                    let (x, y) = scene.grid().cell_center(target);
                    Some((x, y, target))
                } else if !view.is_empty() && self.rng.random::<f64>() < self.sensor.false_positive {
                    let c = scene.grid().cell(view[self.rng.random_range(0..view.len())] as usize);
                    let (x, y) = scene.grid().cell_center(c);
                    Some((x, y, c))
                } else {
                    None
                };
                let detections = seen
                    .map(|(x, y, c)| {
                        let (dx, dy) = (x - self.truth.x, y - self.truth.y);
                        Detection {
                            class: self.world.target_object().class.clone(),
                            distance: dx.hypot(dy),
                            bearing: hri_nav::wrap_angle(dy.atan2(dx) - self.truth.yaw),
                            probability: self.sensor.detection_at(look, c),
                        }
                    })
                    .into_iter()
                    .collect();
                let pack = VPack { image_id: 0, capture_id: c.id, detections, rois: Vec::new() };
                ctx.publish_after(self.analysis, "v_pack", Message::VPack(pack))?;
            }
            _ => {}
        }
        Ok(())
    }
}
