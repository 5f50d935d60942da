//! The result table: [`Row`]s and the [`ExperimentOutput`] that holds them.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::stats::MeanCi;
use crate::{Error, Result};

/// One row of a result table: a series at one x, the mean over `n` trials with its 95% interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Series name (for example `convolutional`).
    pub series: String,
    /// The x value.
    pub x: f64,
    /// Mean over the trials.
    pub mean: f64,
    /// Lower end of the 95% interval.
    pub ci_low: f64,
    /// Upper end.
    pub ci_high: f64,
    /// Number of trials.
    pub n: usize,
    /// The value of the output's group column (e.g. the team size), when it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<usize>,
}

impl Row {
    /// A row summarising a sample.
    pub fn of(series: impl Into<String>, x: f64, sample: &[f64]) -> Self {
        let m = MeanCi::of(sample);
        Row {
            series: series.into(),
            x,
            mean: m.mean,
            ci_low: m.ci_low,
            ci_high: m.ci_high,
            n: m.n,
            group: None,
        }
    }

    /// A single measurement (no interval: `ci_low = ci_high = value`, `n = 1`).
    pub fn point(series: impl Into<String>, x: f64, value: f64) -> Self {
        Row { series: series.into(), x, mean: value, ci_low: value, ci_high: value, n: 1, group: None }
    }

    /// The same row in a group.
    pub fn in_group(mut self, group: usize) -> Self {
        self.group = Some(group);
        self
    }
}

/// What an experiment produced.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ExperimentOutput {
    /// Experiment name.
    pub name: String,
    /// The table.
    pub rows: Vec<Row>,
    /// Every parameter used, so that the run can be repeated.
    pub config: serde_json::Value,
    /// Findings worth printing (fit quality, targets met or missed).
    pub notes: Vec<String>,
    /// Name of the extra CSV column holding [`Row::group`] (e.g. `robots`), if the rows are grouped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group_column: Option<String>,
}

impl ExperimentOutput {
    /// The rows of one series, in x order.
    pub fn series(&self, name: &str) -> Vec<&Row> {
        let mut rows: Vec<&Row> = self.rows.iter().filter(|r| r.series == name).collect();
        rows.sort_by(|a, b| a.x.total_cmp(&b.x));
        rows
    }

    /// The rows of one series in one group, in x order.
    pub fn series_in(&self, name: &str, group: usize) -> Vec<&Row> {
        self.series(name).into_iter().filter(|r| r.group == Some(group)).collect()
    }

    /// The CSV text (`series,x,mean,ci_low,ci_high,n`).
    pub fn csv(&self) -> String {
        let mut out = String::from("series,x,mean,ci_low,ci_high,n");
        if let Some(g) = &self.group_column {
            out.push(',');
            out.push_str(g);
        }
        out.push('\n');
        for r in &self.rows {
            out.push_str(&format!("{},{},{},{},{},{}", r.series, r.x, r.mean, r.ci_low, r.ci_high, r.n));
            if self.group_column.is_some() {
                out.push_str(&format!(",{}", r.group.map(|g| g.to_string()).unwrap_or_default()));
            }
            out.push('\n');
        }
        out
    }

    /// Writes `results.csv` and `config.json` into `dir` (created if needed).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Io { path: path.clone(), source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let csv = dir.join("results.csv");
        std::fs::File::create(&csv).and_then(|mut f| f.write_all(self.csv().as_bytes())).map_err(io(&csv))?;
        let config = dir.join("config.json");
        let text = serde_json::to_string_pretty(&self.config).unwrap_or_default();
        std::fs::write(&config, text + "\n").map_err(io(&config))?;
        Ok(())
    }
}

/// Progress of a long experiment: `(done, total)` trials.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);
