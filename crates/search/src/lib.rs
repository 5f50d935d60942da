//! # hri-search: hierarchical POMDP planning for visual search
//!
//! The planner that decides where the robot looks (DESIGN.md, "Hierarchical planning").
//!
//! - High level (HL): the target's grid cell. [`GridBelief`] over the free cells of a scene grid
//!   ([`SceneMap`]: a coarse [`hri_nav::OccupancyGrid`] with each cell's field of view), updated by Bayes' rule
//!   from scene analyses whose detection and false-positive rates depend on distance, field of view and
//!   occlusion ([`SensorModel`]). Scene policies ([`ScenePolicy`]): [`MostLikely`], [`GreedyInfoGain`],
//!   [`ExactScenePolicy`] (the small-grid POMDP solved with `hri-pomdp`'s SARSOP) and
//!   [`ConvolutionalPolicy`], whose [`PolicyKernel`] is learned from the exact solution of a 5x5 region and
//!   applies to any map, re-weighted by reachability and travel cost.
//! - Experiments ([`experiments`]) reproduce the published results and write CSV tables.
//!
//! ```
//! use hri_nav::{Cell, DistanceField, OccupancyGrid};
//! use hri_search::{GreedyInfoGain, GridBelief, SceneContext, SceneMap, SceneObservation, ScenePolicy, SensorModel};
//!
//! let scene = SceneMap::new(OccupancyGrid::free(9, 9, 1.0)?, SensorModel::default())?;
//! let mut belief = GridBelief::uniform(scene.grid())?;
//! let robot = Cell::new(0, 0);
//! let distances = DistanceField::new(scene.grid(), robot);
//! let mut policy = GreedyInfoGain::default();
//! let look = policy.choose(&SceneContext { scene: &scene, belief: &belief, distances: &distances }).unwrap();
//! belief.update(scene.grid(), scene.sensor(), look, SceneObservation::Nothing)?;
//! assert!(belief.prob(look) < 1.0 / 81.0);
//! # Ok::<(), hri_search::Error>(())
//! ```

pub mod belief;
pub mod error;
pub mod exact;
pub mod experiments;
pub mod image;
pub mod joint;
pub mod kernel;
pub mod policy;
pub mod roi;
pub mod scene;
pub mod sensor;
pub mod team;

pub use belief::GridBelief;
pub use error::{Error, Result};
pub use exact::{ExactScenePolicy, ScenePomdp, SceneProblem};
pub use image::{ImageAction, ImagePolicy, ImagePomdp, MAX_ONCE_ROIS};
pub use joint::{JointAction, JointPolicy, JointPomdp};
pub use kernel::{FitMethod, KernelFitInfo, KernelFitParams, KernelRegion, LearnedKernel, RegionKernel};
pub use policy::{
    ConvolutionalPolicy, GreedyInfoGain, MostLikely, PolicyKernel, SceneContext, ScenePolicy, TravelWeighting,
};
pub use roi::{DecisionRewards, Operator, OperatorModels, RoiPolicy, RoiPolicyStats, RoiPomdp};
pub use scene::SceneMap;
pub use sensor::{Likelihood, SceneObservation, SensorModel};
pub use team::{BeliefExchange, EvidenceMessage};
