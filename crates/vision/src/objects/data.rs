//! The datasets object models learn from: `labels.csv` (`path,label,split`) and its images.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One labelled image of a `labels.csv` dataset (`path,label,split,...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledImage {
    /// The file.
    pub path: PathBuf,
    /// Its class.
    pub label: String,
    /// Its split (`train`, `val`, ...).
    pub split: String,
}

/// Reads `labels.csv` in `dir`; errors name the line.
pub fn read_labels(dir: &Path) -> Result<Vec<LabelledImage>> {
    let csv = dir.join("labels.csv");
    let text = std::fs::read_to_string(&csv).map_err(|e| Error::Io { path: csv.clone(), source: e })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').map(str::trim).collect();
    let col = |n: &str| {
        header.iter().position(|c| *c == n).ok_or_else(|| Error::Data {
            path: csv.clone(),
            line: 1,
            message: format!("no `{n}` column; expected path,label,split"),
        })
    };
    let (cp, cl, cs) = (col("path")?, col("label")?, col("split")?);
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() <= cp.max(cl).max(cs) {
            return Err(Error::Data {
                path: csv.clone(),
                line: i + 2,
                message: format!("{} fields, expected {}", f.len(), header.len()),
            });
        }
        out.push(LabelledImage {
            path: dir.join(f[cp].trim()),
            label: f[cl].trim().into(),
            split: f[cs].trim().into(),
        });
    }
    Ok(out)
}
