//! A CSV file of numbers read whole, its columns by name: what figures and batch summaries read when
//! they pick a few columns of a series by name, including files of other versions or programs. Code
//! that computes with a file this crate writes reads it as its typed row ([`super::rows`]).

use std::path::{Path, PathBuf};

/// Columns of a CSV file of numbers.
pub struct Table {
    path: PathBuf,
    headers: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `path`; every cell must be a number.
    pub fn read(path: &Path) -> Result<Self, String> {
        let mut rd = csv::Reader::from_reader(
            super::open_input(path).map_err(|e| format!("{}: {e}", path.display()))?,
        );
        let headers = rd
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(String::from)
            .collect();
        let mut rows = Vec::new();
        for (k, rec) in rd.records().enumerate() {
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            let row = rec
                .iter()
                .map(|v| v.parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|_| format!("{}: row {}: not a number", path.display(), k + 2))?;
            rows.push(row);
        }
        Ok(Self {
            path: path.to_path_buf(),
            headers,
            rows,
        })
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, String> {
        let k = self
            .headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{}: no column {name}", self.path.display()))?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Points (x, y) of two columns, x scaled by `sx` and y by `sy`.
    pub fn points(&self, x: &str, y: &str, sx: f64, sy: f64) -> Result<Vec<(f64, f64)>, String> {
        Ok(self
            .column(x)?
            .into_iter()
            .zip(self.column(y)?)
            .map(|(a, b)| (a * sx, b * sy))
            .collect())
    }
}
