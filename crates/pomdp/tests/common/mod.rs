//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The models folder of the data root (`testdata/pomdp-models`, or `$HRI_DATA/pomdp-models`).
pub fn models_dir() -> PathBuf {
    hri_data::test_file("pomdp-models")
}

/// A file of the models folder; a test that needs one that is not there fails and says what to do.
pub fn model_path(name: &str) -> PathBuf {
    hri_data::test_file(&format!("pomdp-models/{name}"))
}
