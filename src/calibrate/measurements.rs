//! The measured single-shell tests: one row per shell tested in uniaxial radial compression.

use std::path::Path;

/// Fewest shells a Weibull fit is run on: with fewer, m is not determined to better than a factor 2.
pub const MIN_SHELLS: usize = 5;

/// URC results of real shells, read from a CSV file.
#[derive(Clone, Debug, PartialEq)]
pub struct UrcMeasurements {
    /// Peak force F_I of each shell, N.
    pub peak_force_n: Vec<f64>,
    /// Diametral displacement at the peak of each shell, m (when the file has the column).
    pub displacement_at_peak_m: Option<Vec<f64>>,
}

impl UrcMeasurements {
    /// Reads the CSV: a header row with `peak_force_n` and optionally `displacement_at_peak_m` (other
    /// columns, such as a shell id, are kept out of the fit); lines starting with `#` are comments. Every
    /// value must be a positive number; at least [`MIN_SHELLS`] rows.
    pub fn read(path: &Path) -> Result<Self, String> {
        let name = path.display();
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(
                crate::io::open_input(path).map_err(|e| format!("cannot read {name}: {e}"))?,
            );
        let header = reader
            .headers()
            .map_err(|e| format!("{name}: {e}"))?
            .clone();
        let column = |c: &str| header.iter().position(|h| h == c);
        let force = column("peak_force_n").ok_or_else(|| {
            format!(
                "{name}: no column peak_force_n (the header has: {}); name the peak forces peak_force_n, in N",
                header.iter().collect::<Vec<_>>().join(", ")
            )
        })?;
        let displacement = column("displacement_at_peak_m");
        let mut forces = Vec::new();
        let mut displacements = Vec::new();
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format!("{name}: {e}"))?;
            let line = record.position().map_or(0, |p| p.line());
            let value = |col: usize, what: &str, unit: &str| -> Result<f64, String> {
                let text = record.get(col).unwrap_or("");
                let v: f64 = text.parse().map_err(|_| {
                    format!(
                        "{name}:{line}: shell {}: {what} = \"{text}\" is not a number ({unit})",
                        row + 1
                    )
                })?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(format!(
                        "{name}:{line}: shell {}: {what} = {} must be a positive number ({unit})",
                        row + 1,
                        crate::config::shown(v)
                    ));
                }
                Ok(v)
            };
            forces.push(value(force, "peak_force_n", "N")?);
            if let Some(c) = displacement {
                displacements.push(value(c, "displacement_at_peak_m", "m")?);
            }
        }
        if forces.len() < MIN_SHELLS {
            return Err(format!(
                "{name}: {} shell(s); a Weibull fit needs at least {MIN_SHELLS}",
                forces.len()
            ));
        }
        Ok(Self {
            peak_force_n: forces,
            displacement_at_peak_m: displacement.map(|_| displacements),
        })
    }

    /// Mean of the peak forces, N.
    pub fn mean_force(&self) -> f64 {
        mean(&self.peak_force_n)
    }

    /// Mean displacement at peak, m.
    pub fn mean_displacement(&self) -> Option<f64> {
        self.displacement_at_peak_m.as_deref().map(mean)
    }
}

/// Arithmetic mean.
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (n - 1).
pub fn std_dev(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<UrcMeasurements, String> {
        let dir = std::env::temp_dir().join(format!("shellcrush-meas-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(format!("m{}.csv", text.len()));
        std::fs::write(&p, text).unwrap();
        UrcMeasurements::read(&p)
    }

    #[test]
    fn reads_forces_and_displacements_with_comments() {
        let m = read("# synthetic\nshell,peak_force_n,displacement_at_peak_m\n1,100,1e-4\n2,110,2e-4\n3,120,1e-4\n4,130,2e-4\n5,140,1e-4\n").unwrap();
        assert_eq!(m.peak_force_n, vec![100.0, 110.0, 120.0, 130.0, 140.0]);
        assert_eq!(m.mean_force(), 120.0);
        assert!((m.mean_displacement().unwrap() - 1.4e-4).abs() < 1e-18);
        assert!((std_dev(&m.peak_force_n) - 250f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_row_or_column() {
        let e = read("force\n1\n2\n3\n4\n5\n").unwrap_err();
        assert!(
            e.contains("no column peak_force_n") && e.contains("force"),
            "{e}"
        );
        let e = read("peak_force_n\n1\n2\n-3\n4\n5\n").unwrap_err();
        assert!(e.contains(":4: shell 3") && e.contains("positive"), "{e}");
        let e = read("peak_force_n\n1\n2\nabc\n4\n5\n").unwrap_err();
        assert!(e.contains("shell 3") && e.contains("not a number"), "{e}");
        let e = read("peak_force_n\n1\n2\n3\n4\n").unwrap_err();
        assert!(e.contains("4 shell(s)") && e.contains("at least 5"), "{e}");
        let e = read("peak_force_n,displacement_at_peak_m\n1,1e-4\n2,\n3,1e-4\n4,1e-4\n5,1e-4\n")
            .unwrap_err();
        assert!(e.contains("shell 2: displacement_at_peak_m"), "{e}");
    }
}
