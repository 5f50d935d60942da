use hri_nav::{OccupancyGrid, Twist};
use hri_sim::camera::{Camera, render};
use hri_sim::{Body, BodyParams, DoorEvent, World};

use super::localiser::CYCLE;
use crate::Result;
use hri_bus::msg::{DoorMsg, ImageMsg, Message, Odometry, Time};
use hri_bus::{Context, HandlerResult, Interface, Node};

/// `sim`: the world and the robot's body in it — the base driver (integrates `cmd_vel`, publishes `odom`
/// and, for evaluation, `base_pose_ground_truth`), the laser (`scan` every 0.4 s), the camera (renders
/// `camera/image` on `camera/capture`: stills turning on the spot, or a clip in one direction; lit by the room's light at the time, objects where they are at the
/// time; objects block the body and the laser) and the doors (closed or opened on the world's schedule, announced on `world/doors`).
pub struct Simulator {
    world: World,
    /// Walls and doors as they are now (what the camera draws walls from).
    map: OccupancyGrid,
    /// `map` with the objects' footprints: what the body bumps into and the laser sees.
    solid: OccupancyGrid,
    body: Body,
    cmd: Twist,
    camera: Option<Camera>,
    capture_seconds: f64,
    doors: Vec<DoorEvent>,
    ticks: u64,
    images: u64,
    seed: u64,
    owns_doors: bool,
}

impl Simulator {
    /// The world with the robot at its start. With `camera`, captures render images (`capture_seconds` for
    /// a whole capture); without, the camera is off (the HL detector model stands in for vision).
    pub fn new(
        world: World,
        body: BodyParams,
        camera: Option<Camera>,
        capture_seconds: f64,
        seed: u64,
    ) -> Result<Simulator> {
        let body = Body::new(world.start, body, seed)?;
        let doors = world.doors.clone();
        let mut sim = Simulator {
            map: world.map.clone(),
            solid: world.map.clone(),
            world,
            body,
            cmd: Twist::default(),
            camera,
            capture_seconds,
            doors,
            ticks: 0,
            images: 0,
            seed,
            owns_doors: true,
        };
        sim.stamp_objects(0.0);
        Ok(sim)
    }

    /// The body starts at `start` instead of the world's start (another robot of a team).
    pub fn starting_at(mut self, start: hri_nav::Pose2) -> Result<Simulator> {
        self.body = Body::new(start, self.body.params().clone(), self.seed)?;
        Ok(self)
    }

    /// The body of a second robot in the same world: the doors are another simulator's (this one follows
    /// `world/doors` instead of the schedule and does not take door requests).
    pub fn following_doors(mut self) -> Simulator {
        self.owns_doors = false;
        self.doors.clear();
        self
    }

    fn set_door(&mut self, door: &str, closed: bool) -> Result<()> {
        if closed {
            self.world.layout.close_door(&mut self.map, door)?;
        } else {
            self.world.layout.open_door(&mut self.map, door)?;
        }
        Ok(())
    }

    /// `solid` from `map` and the objects where they are at `t` (cells whose centre is within an
    /// object's radius).
    fn stamp_objects(&mut self, t: f64) {
        self.solid = self.map.clone();
        for o in self.world.objects_at(t) {
            let r = o.radius;
            let (Some(lo), Some(hi)) =
                (self.map.world_to_cell(o.x - r, o.y - r), self.map.world_to_cell(o.x + r, o.y + r))
            else {
                continue;
            };
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let c = hri_nav::Cell::new(x, y);
                    let (cx, cy) = self.map.cell_center(c);
                    if (cx - o.x).hypot(cy - o.y) <= r {
                        self.solid.set(c, hri_nav::OCCUPIED);
                    }
                }
            }
        }
    }
}

impl Node for Simulator {
    fn name(&self) -> &str {
        "sim"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            &[
                "cmd_vel",
                "camera/capture",
                if self.owns_doors { "world/door_commands" } else { "world/doors" },
            ],
            &["odom", "scan", "base_pose_ground_truth", "camera/image", "world/doors"],
            Some(CYCLE),
        )
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        Ok(ctx.publish("base_pose_ground_truth", Message::Pose(self.body.truth))?)
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        match msg {
            Message::Twist(t) => self.cmd = *t,
            // Someone opened or closed a door: it happens at the next cycle.
            Message::Door(d) if self.owns_doors => {
                let at_s = ctx.now().secs();
                self.doors.insert(0, DoorEvent { door: d.door.clone(), at_s, closes: d.closed });
            }
            Message::Door(d) => {
                self.set_door(&d.door, d.closed)?;
                self.stamp_objects(ctx.now().secs());
            }
            Message::Capture(c) => {
                let Some(cam) = &self.camera else { return Ok(()) };
                let t = ctx.now().secs();
                let light = self.world.light_at(self.body.truth.x, self.body.truth.y, t);
                let n = c.views.max(1);
                // A clip's later images show the objects where they will be then (the body holds still
                // while it is taken: the asker does not move on before it has the images).
                let frames = c.frames.clamp(1, 32);
                let interval = if c.interval_s.is_finite() { c.interval_s.clamp(0.0, 5.0) } else { 0.0 };
                for j in 0..frames {
                    let later = interval * f64::from(j);
                    let objects = self.world.objects_at(t + later);
                    for k in 0..n {
                        let offset = c.yaw_offset + std::f64::consts::TAU * f64::from(k) / f64::from(n);
                        let pose = hri_nav::Pose2 { yaw: self.body.truth.yaw + offset, ..self.body.truth };
                        self.images += 1;
                        let (frame, _) =
                            render(&self.map, cam, pose, &objects, light, self.seed ^ (self.images << 20));
                        let msg = Message::Image(ImageMsg {
                            id: self.images,
                            capture_id: c.id,
                            yaw_offset: offset,
                            width: frame.width as u32,
                            height: frame.height as u32,
                            rgb: frame.pixels.iter().flatten().copied().collect(),
                        });
                        let delay =
                            Time::from_secs(later + self.capture_seconds * f64::from(k) / f64::from(n));
                        ctx.publish_after(delay, "camera/image", msg)?;
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        let t = ctx.now().secs();
        let mut changed = self.world.objects.iter().any(|o| !o.path.is_empty() && o.speed > 0.0);
        while self.doors.first().is_some_and(|d| d.at_s <= t) {
            changed = true;
            let d = self.doors.remove(0);
            self.set_door(&d.door, d.closes)?;
            ctx.log(format!("{} {}", d.door, if d.closes { "closes" } else { "opens" }));
            ctx.publish("world/doors", Message::Door(DoorMsg { door: d.door, closed: d.closes }))?;
        }
        if changed {
            self.stamp_objects(t);
        }
        self.body.step(&self.solid, self.cmd, CYCLE.secs());
        // The laser every fourth cycle, before the odometry of the same instant.
        if self.ticks.is_multiple_of(4) {
            ctx.publish("scan", Message::Scan(self.body.scan(&self.solid)))?;
        }
        self.ticks += 1;
        ctx.publish("odom", Message::Odometry(Odometry { pose: self.body.odom, twist: self.cmd }))?;
        Ok(ctx.publish("base_pose_ground_truth", Message::Pose(self.body.truth))?)
    }
}
