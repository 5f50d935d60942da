//! Where a command's data comes from: `--data DIR` / `--models DIR`, else `hri_data::root()` (`HRI_DATA`, else
//! the repository's `testdata/`).

use std::path::{Path, PathBuf};

/// [`root`] for the vision commands: a `--data` that is a dataset folder (it holds `labels.csv` or
/// `illuminations.csv`, not `vision-data/`) is refused with what to pass instead, since `--data` named the
/// dataset folder before it named the data root.
pub fn vision_root(given: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(p) = given
        && !p.join("vision-data").is_dir()
        && (p.join("labels.csv").is_file() || p.join("illuminations.csv").is_file())
    {
        anyhow::bail!(
            "--data {}: that is a dataset folder; --data takes the data root (the folder that holds vision-data/), \
             --dataset takes a dataset folder itself",
            p.display()
        );
    }
    Ok(root(given))
}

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
