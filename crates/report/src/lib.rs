//! # hri-report: the experiments' result tables
//!
//! Every engine's experiments (POMDP planning, visual search, feedback learning, vision) report in
//! DESIGN.md's long form: one [`Row`] per series and x (`series,x,mean,ci_low,ci_high,n`, 95% intervals),
//! gathered with the configuration that produced them in an [`ExperimentOutput`], which writes
//! `results.csv` and `config.json`. [`MeanCi`] is the mean and Student's t interval behind each row.
//! This crate sits at the bottom of the workspace so that an engine reports without depending on another.
//!
//! ```
//! use hri_report::{ExperimentOutput, Row};
//!
//! let out = ExperimentOutput {
//!     name: "demo".into(),
//!     rows: vec![Row::of("greedy", 1.0, &[3.0, 4.0, 5.0])],
//!     config: serde_json::json!({ "trials": 3 }),
//!     notes: Vec::new(),
//!     group_column: None,
//! };
//! assert!(out.csv().starts_with("series,x,mean,ci_low,ci_high,n\ngreedy,1,4,"));
//! ```

pub mod stats;
mod table;

pub use stats::{MeanCi, argmax, softmax, t_quantile_975};
pub use table::{ExperimentOutput, Progress, Row};

/// Everything that can fail in `hri-report`: writing a table.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be written.
    #[error("cannot write {}: {source}; check that the folder is writable", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
