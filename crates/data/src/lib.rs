//! Where the project's data is.
//!
//! The tests, benchmarks and evaluations read real files: `.pomdp` models and SARSOP's policies, ROS maps,
//! photographs and video frames. One function decides where they are, [`root`]:
//! - the folder named by the environment variable `HRI_DATA` ([`ENV`]) when it is set, for example the full
//!   corpus beside a checkout (the project's `shared` folder: `HRI_DATA=<that folder>`);
//! - otherwise the repository's own `testdata/` ([`TESTDATA`]), the small set a fresh clone carries (each
//!   folder with a `SOURCES.md`: origin and licence).
//!
//! Both have the same layout (`pomdp-models/`, `maps/`, `vision-data/`), so any command or test runs on
//! either. [`path`] resolves a file under the root and says what to do when it is not there; [`test_file`]
//! is its form for tests, which fail with that message instead of skipping. [`testdata_file`] reads the
//! repository's own fixtures, which the corpus does not hold.
//!
//! ```
//! let tiger = hri_data::path("pomdp-models/tiger.95.POMDP")?;
//! assert!(tiger.ends_with("pomdp-models/tiger.95.POMDP"));
//! # Ok::<(), hri_data::Error>(())
//! ```

use std::path::{Path, PathBuf};

/// The environment variable that names another data folder.
pub const ENV: &str = "HRI_DATA";

/// The repository's test data, where this crate was built from.
pub const TESTDATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../testdata");

/// A file that is not in the data folder.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file is missing.
    #[error(
        "`{rel}` is not in the data folder {} ({}); {}",
        root.display(),
        if *from_env { "from HRI_DATA" } else { "the repository's testdata/, HRI_DATA unset" },
        if *from_env {
            "point HRI_DATA at a folder that holds it (the full corpus has pomdp-models/, maps/, vision-data/), or unset it"
        } else {
            "a full clone of the repository has it; for the full corpus set HRI_DATA to its folder"
        }
    )]
    Missing {
        /// The path asked for, relative to the root.
        rel: String,
        /// The root it was looked for in.
        root: PathBuf,
        /// Whether the root came from `HRI_DATA`.
        from_env: bool,
    },
}

/// The data folder: `HRI_DATA` when set and not empty, else the repository's `testdata/`. A relative
/// `HRI_DATA` is taken from the current folder, which for `cargo test` is each crate's folder: give an
/// absolute path (`HRI_DATA=/path/to/corpus`).
pub fn root() -> PathBuf {
    match std::env::var_os(ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => normalise(Path::new(TESTDATA)),
    }
}

/// Whether the data folder is the repository's own test data (`HRI_DATA` unset).
pub fn is_testdata() -> bool {
    std::env::var_os(ENV).is_none_or(|d| d.is_empty())
}

/// `rel` under the data folder, if it is there (a file or a folder).
pub fn path(rel: &str) -> Result<PathBuf, Error> {
    find(root(), rel, !is_testdata())
}

/// `rel` under `root` if it is there; else what is missing, and where it was looked for.
fn find(root: PathBuf, rel: &str, from_env: bool) -> Result<PathBuf, Error> {
    let p = root.join(rel);
    if p.exists() { Ok(p) } else { Err(Error::Missing { rel: rel.to_string(), root, from_env }) }
}

/// [`path`] for tests: a test that needs a file that is not there fails and says which and what to do,
/// never skips.
#[allow(clippy::panic)] // For tests only: the failure message is the point.
pub fn test_file(rel: &str) -> PathBuf {
    path(rel).unwrap_or_else(|e| panic!("{e}"))
}

/// A fixture of the repository's own `testdata/`, whatever `HRI_DATA` says: files that check code against
/// another tool (pomdp-solve's example models), not part of the corpus. For tests: panics with what to do.
#[allow(clippy::panic)] // For tests only: the failure message is the point.
pub fn testdata_file(rel: &str) -> PathBuf {
    find(normalise(Path::new(TESTDATA)), rel, false).unwrap_or_else(|e| panic!("{e}"))
}

/// `p` without `.` and `..` steps where they can be folded (`a/b/../c` is `a/c`), so that paths print
/// plainly; no file system access.
fn normalise(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out.iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parent_steps_fold() {
        assert_eq!(normalise(Path::new("/a/b/../../c/./d")), PathBuf::from("/c/d"));
        assert_eq!(normalise(Path::new("../x/../y")), PathBuf::from("../y"));
    }

    #[test]
    fn a_missing_file_says_where_it_was_looked_for_and_what_to_do() {
        let e = Error::Missing { rel: "x/y.pomdp".into(), root: PathBuf::from("/d"), from_env: false };
        let text = e.to_string();
        assert!(text.contains("`x/y.pomdp`") && text.contains("/d") && text.contains("HRI_DATA"), "{text}");
    }
}
