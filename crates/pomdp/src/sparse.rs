//! Compressed sparse rows, the storage of transition and observation tables.

use serde::Serialize;

/// A row-major sparse matrix of probabilities (CSR): row `r` holds the pairs `(column, value)` with columns
/// strictly increasing and values non-zero.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SparseRows {
    n_cols: usize,
    ptr: Vec<usize>,
    idx: Vec<u32>,
    val: Vec<f64>,
}

/// One row of a [`SparseRows`]: parallel slices of column indices and values.
#[derive(Clone, Copy, Debug)]
pub struct RowView<'a> {
    /// Column indices, increasing.
    pub idx: &'a [u32],
    /// Values, one per index.
    pub val: &'a [f64],
}

impl<'a> RowView<'a> {
    /// The pairs `(column, value)` of the row.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + 'a {
        self.idx.iter().map(|&i| i as usize).zip(self.val.iter().copied())
    }

    /// The value at `col` (0 when absent).
    pub fn get(&self, col: usize) -> f64 {
        match self.idx.binary_search(&(col as u32)) {
            Ok(k) => self.val[k],
            Err(_) => 0.0,
        }
    }

    /// The sum of the row's values.
    pub fn sum(&self) -> f64 {
        self.val.iter().sum()
    }

    /// Number of stored entries.
    pub fn len(&self) -> usize {
        self.idx.len()
    }

    /// True when the row has no entry.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }

    /// Draws a column with probability proportional to its value, from a uniform number `u` in `[0, 1)`.
    /// Rows that sum to slightly less than 1 give their last column for the remainder. `None` for an empty row.
    pub fn sample_with(&self, u: f64) -> Option<usize> {
        let target = u * self.sum();
        let mut acc = 0.0;
        for (&i, &v) in self.idx.iter().zip(self.val) {
            acc += v;
            if target < acc {
                return Some(i as usize);
            }
        }
        self.idx.last().map(|&i| i as usize)
    }
}

impl SparseRows {
    /// Builds from rows of `(column, value)` pairs; each row must be sorted by column without duplicates and
    /// hold no zero (the builders in this crate guarantee it).
    pub(crate) fn from_sorted_rows<I, R>(n_cols: usize, rows: I) -> Self
    where
        I: IntoIterator<Item = R>,
        R: IntoIterator<Item = (u32, f64)>,
    {
        let mut ptr = vec![0];
        let mut idx = Vec::new();
        let mut val = Vec::new();
        for row in rows {
            for (c, v) in row {
                idx.push(c);
                val.push(v);
            }
            ptr.push(idx.len());
        }
        SparseRows { n_cols, ptr, idx, val }
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.ptr.len() - 1
    }

    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// Row `r`. Panics if `r >= n_rows()`; callers index with validated state numbers.
    #[inline]
    pub fn row(&self, r: usize) -> RowView<'_> {
        let (a, b) = (self.ptr[r], self.ptr[r + 1]);
        RowView { idx: &self.idx[a..b], val: &self.val[a..b] }
    }

    /// Bytes used by the storage (for memory reports).
    pub fn heap_bytes(&self) -> usize {
        self.ptr.len() * std::mem::size_of::<usize>() + self.idx.len() * 4 + self.val.len() * 8
    }
}
