//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/pomdp-models` beside the checkout (CI has it there).
pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/pomdp-models")
}

pub fn model_path(name: &str) -> PathBuf {
    models_dir().join(name)
}
