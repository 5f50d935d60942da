//! What the planner learns from the vision: a capture's analysis at a viewpoint, and the forward views
//! taken while driving.

use hri_bus::Context;
use hri_bus::msg::VPack;
use hri_nav::{Cell, Pose2};
use hri_search::SceneObservation;

use super::{Planner, State};
use crate::Result;
use crate::perception::{best_detection, seen_at};

impl Planner {
    pub(super) fn analyse(&mut self, ctx: &mut Context, look: Cell, packs: &[VPack]) -> Result<()> {
        let (Some(scene), Some(pose)) = (&self.scene, self.pose.pose()) else { return Ok(()) };
        let view = scene.view(look).to_vec();
        let point = best_detection(packs.iter().flat_map(|p| &p.detections), &self.params.target)
            .map(|d| seen_at(pose, d));
        let mut far = None;
        let obs = match point.and_then(|(x, y)| self.to_scene(x, y).map(|c| (c, x, y))) {
            Some((c, x, y)) if view.contains(&(scene.grid().index(c) as u32)) => {
                self.detections.push((c, x, y));
                SceneObservation::Detected(c)
            }
            // Seen beyond the modelled view: nothing in the view, and evidence for where it was seen.
            Some((c, x, y)) if self.params.far_detection_ratio > 1.0 => {
                self.detections.push((c, x, y));
                far = Some((
                    c,
                    scene.sensor().far_detection(scene.grid(), c, self.params.far_detection_ratio)?,
                ));
                SceneObservation::Nothing
            }
            _ => SceneObservation::Nothing,
        };
        if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
            ex.observe(scene.grid(), scene.sensor(), look, &view, obs)?;
            if let Some((_, l)) = &far {
                ex.observe_likelihood(l);
            }
        }
        // The belief, and alone the evidence without the answers (a team's is in its exchange).
        let sensed = if self.team.is_none() { self.sensed.as_mut() } else { None };
        for b in self.belief.iter_mut().chain(sensed) {
            b.update_with_view(scene.grid(), scene.sensor(), look, &view, obs)?;
            if let Some((c, l)) = &far {
                b.update_with_likelihood(l, || format!("a detection in ({}, {}) beyond the view", c.x, c.y))?;
            }
        }
        self.analyses += 1;
        let Some(belief) = &self.belief else { return Ok(()) };
        let what = match (obs, far) {
            (SceneObservation::Detected(c), _) => format!("a detection in ({}, {})", c.x, c.y),
            (_, Some((c, _))) => format!("nothing in view, a detection farther in ({}, {})", c.x, c.y),
            _ => "nothing".to_string(),
        };
        ctx.log(format!("analyses the scene: {what}; best cell now {:.3}", belief.best().1));
        self.settle(ctx)?;
        self.publish_belief(ctx)
    }

    /// A forward view taken while driving: the target seen in it raises the cells around where it was seen
    /// (as a detection beyond the view does); when the most likely cell changes, the robot re-plans now.
    /// `pose`: where the robot was when it asked for the view (it has driven on since).
    pub(super) fn glanced(&mut self, ctx: &mut Context, pack: &VPack, pose: Pose2) -> Result<()> {
        let Some(scene) = &self.scene else { return Ok(()) };
        if self.params.far_detection_ratio <= 1.0 {
            return Ok(());
        }
        let Some(d) = best_detection(&pack.detections, &self.params.target) else { return Ok(()) };
        let (x, y) = seen_at(pose, d);
        let Some(c) = self.to_scene(x, y) else { return Ok(()) };
        let l = scene.sensor().far_detection(scene.grid(), c, self.params.far_detection_ratio)?;
        if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
            ex.observe_likelihood(&l);
        }
        let Some(before) = self.belief.as_ref().map(|b| b.best().0) else { return Ok(()) };
        let sensed = if self.team.is_none() { self.sensed.as_mut() } else { None };
        for b in self.belief.iter_mut().chain(sensed) {
            b.update_with_likelihood(&l, || format!("the target seen while moving, in ({}, {})", c.x, c.y))?;
        }
        self.settle(ctx)?;
        // Not kept for the declared point: a glance sees from afar and on the move, and the analyses that
        // follow place the target better.
        let Some((after, p)) = self.belief.as_ref().map(|b| b.best()) else { return Ok(()) };
        ctx.log(format!(
            "sees the {} while moving, around ({x:.1}, {y:.1}) in scene cell ({}, {}); best cell now {p:.3}",
            self.params.target, c.x, c.y
        ));
        self.publish_belief(ctx)?;
        if after != before && matches!(self.state, State::Navigating { .. }) {
            ctx.log("re-plans: the most likely cell changed");
            self.state = State::Idle;
        }
        Ok(())
    }
}
