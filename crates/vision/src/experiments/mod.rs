//! VISION.md's evaluation protocols, each named for what it evaluates: [`recognition::T1`] (object
//! recognition from layered models), [`illumination::T2`] (colour models under changing light) and
//! [`tracking::T3`] (corners, tracking and keypoints against OpenCV). Each returns the experiment table
//! (`hri_report::ExperimentOutput`) and a summary struct.

pub mod illumination;
pub mod recognition;
pub mod tracking;
