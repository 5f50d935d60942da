//! # hri-vision: bootstrap visual learning
//!
//! The colour layer: [`ColourSpace`]s (sRGB, HSV, Lab, chromaticity), per-label colour models ([`Gmm`]
//! fitted by EM with full covariances, or a 3-D [`Histogram`]) chosen with their number of components by a
//! bootstrap test ([`choose_model`]), a pixel → label [`LookupTable`], and illuminations ([`Illumination`],
//! [`IlluminationSet`]): change detection by the distance of a frame's chromaticity distribution to each
//! known light against the distances expected under it, and adaptation of the colour models to a new light
//! from the objects still recognised ([`adapt`]), or by finding the objects again as regions of the new frame
//! ([`adapt_by_matching`]).
//!
//! Candidates from motion ([`motion`]): Shi-Tomasi corners ([`good_features`]), pyramidal Lucas-Kanade
//! ([`track`]) and clusters of tracks by relative velocity ([`moving_clusters`]). Keypoints with binary
//! descriptors ([`orb`]: [`Orb`], [`match_descriptors`], [`Homography`]). Graph-based segments
//! ([`felzenszwalb`]). Layered object models merging keypoint, layout, colour and segment evidence
//! ([`ObjectModels`]).
//!
//! VISION.md's protocols, in [`experiments`]: [`experiments::recognition::T1`] (object recognition),
//! [`experiments::illumination::T2`] (colour and illumination), [`experiments::tracking::T3`] (tracking and keypoints against OpenCV); [`mod@bench`] times our steps against the Python
//! references side by side.
//!
//! ```
//! use hri_vision::{ColourSpace, LabelModels, LookupTable, ModelKind, Selection};
//!
//! // Two labels: reddish and bluish pixels.
//! let red: Vec<[u8; 3]> = (0..50).map(|i| [200 + (i % 20) as u8, 30, 40]).collect();
//! let blue: Vec<[u8; 3]> = (0..50).map(|i| [20, 40 + (i % 9) as u8, 190]).collect();
//! let models = LabelModels::fit(
//!     ColourSpace::Chromaticity,
//!     &[(1, red), (2, blue)],
//!     &Selection::Fixed(ModelKind::Gmm { k: 1 }),
//! )?;
//! assert_eq!(models.classify([210, 35, 35]).0, 1);
//! let lut = LookupTable::build(&models, 5)?;
//! assert_eq!(lut.label([25, 45, 200]), 2);
//! # Ok::<(), hri_vision::Error>(())
//! ```

pub mod bench;
pub mod bootstrap;
pub mod colour;
pub mod data;
pub mod error;
pub mod experiments;
pub mod gmm;
pub mod grey;
pub mod histogram;
pub mod illumination;
pub mod matching;
pub mod model;
pub mod motion;
pub mod objects;
pub mod orb;
pub mod segment;

pub use colour::ColourSpace;
pub use data::{Columns, Frame, LabelMap, MlsDataset, Tile};
pub use error::{Error, Result};
pub use gmm::{Gaussian, Gmm, GmmParams};
pub use grey::Grey;
pub use histogram::{Distance, Histogram};
pub use illumination::{
    AdaptParams, Adaptation, ColourMap, DetectorParams, Illumination, IlluminationSet, Judgement, adapt,
};
pub use matching::{
    CandidateRegion, KnownRegions, MatchDiagnostics, MatchParams, RegionMatch, adapt_by_matching,
};
pub use model::{
    CandidateScore, ChoiceParams, ColourModel, LabelModels, LookupTable, ModelChoice, ModelKind, Selection,
    choose_model,
};
pub use motion::{
    ClusterParams, CornerParams, LkParams, MovingCluster, Pyramid, Tracked, good_features, moving_clusters,
    track, track_pyramids,
};
pub use objects::{ObjectModels, Recognition};
pub use orb::{Homography, Keypoint, Orb, OrbParams, match_descriptors};
pub use segment::{Blob, SegmentParams, Segmentation, adjusted_rand_index, blobs, felzenszwalb};
