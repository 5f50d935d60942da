//! Where a command's data comes from: `--data DIR` / `--models DIR`, else `hri_data::root()` (`HRI_DATA`, else
//! the repository's `testdata/`).

use std::path::{Path, PathBuf};

/// The data root a command uses: `given`, else `hri_data::root()`; says which on stderr when it is the small
/// test set, so that nobody mistakes its figures for the full corpus's.
pub fn root(given: Option<&Path>) -> PathBuf {
    match given {
        Some(p) => p.to_path_buf(),
        None => {
            let root = hri_data::root();
            if hri_data::is_testdata() {
                eprintln!(
                    "data: {} (the repository's small test set; for the full corpus pass --data DIR or set HRI_DATA)",
                    root.display()
                );
            }
            root
        }
    }
}
