//! The robot's perception, as library code: what `vs_vision` does with an image, usable without the bus.
//!
//! - [`ImageAnalyser`] learns the colour models from a labelled view of the target
//!   ([`ImageAnalyser::learn`]), measures its visual operators and solves the IL/LL policies
//!   ([`ImageAnalyser::calibrate`], [`roi_analysis`]), analyses a frame ([`ImageAnalyser::analyse_frame`]:
//!   the ROIs, what the policies ran, the detection) and locates a detection ([`ImageAnalyser::locate`]).
//!   The vision node wraps it with the light watch; the HL sensor measurement runs it on rendered captures.
//! - [`teach`](mod@teach) is how the person shows the robot the target: by moving it through the view (the robot
//!   learns it from the motion) or, for comparison, with a labelled view.
//! - [`appearance`] learns the target's layered object models from the teaching frames; four of their
//!   components are LL operators.
//! - [`novelty`] finds the regions of an image that no colour model explains: what `vs_vision` watches
//!   to learn a new object when it moves.
//! - [`scene_sensor`] measures the HL sensor model through the analyser.
//! - [`best_detection`] and [`seen_at`] read a capture's detections as the planner does.
//!
//! The data flow: `camera/image` → [`ImageAnalyser::analyse_frame`] (look-up table → target-coloured blobs
//! grown into ROIs by the target's learned size →
//! IL policy over the blobs, LL policy over the operators → the declared ROI → [`ImageAnalyser::locate`]) →
//! a `v_pack` detection → the planner's scene observation.

mod analyser;
pub mod appearance;
pub mod novelty;
pub mod roi_analysis;
pub mod scene_sensor;
pub mod teach;

pub use analyser::{
    ImageAnalyser, ImageAnalysis, LightAdaptationMethod, MatchedTarget, Revised, RevisionParams,
    VisionParams, best_detection, place_of, seen_at,
};
pub use novelty::{NovelRegion, WatchParams};
pub use roi_analysis::{RoiSource, TargetShape};
pub use scene_sensor::{SceneSensorCalibration, SceneSensorParams, measure_scene_sensor};
pub use teach::{Taught, TeachMethod, TeachParams, ThingSize, teach};
