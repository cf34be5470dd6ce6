//! Typed rows of the CSV series: one struct per file, written and read by the same type.
//!
//! Every column is a number and written in full precision (`{:e}`, the bytes every output has always
//! had); a row is read back by its header names, so a file with columns added later still reads.
//! Counts and the phase index are stored as the numbers the file holds (f64).

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// A row type of a CSV series: its columns, in file order, are its field names.
pub trait Row: Serialize + DeserializeOwned {
    /// Header of the file.
    const COLUMNS: &'static [&'static str];

    /// The row's numbers in column order.
    fn values(&self) -> Vec<f64>;

    /// The row of numbers in column order (as many as [`Row::COLUMNS`]).
    fn from_values(values: &[f64]) -> Self;
}

/// Every row of the series `path`, by column name; the error says what is wrong (the bad row, a
/// missing column), for the caller to name the file.
pub fn read_rows<R: Row>(path: &Path) -> Result<Vec<R>, String> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| format!("cannot read it: {e}"))?;
    reader
        .deserialize()
        .enumerate()
        .map(|(k, r)| r.map_err(|e| format!("row {}: {e}", k + 2)))
        .collect()
}

/// Declares a row struct of f64 fields with its [`Row`] implementation, the fields listed once.
macro_rules! csv_row {
    ($(#[$meta:meta])* $name:ident { $($(#[$fmeta:meta])* $field:ident,)+ }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name {
            $($(#[$fmeta])* pub $field: f64,)+
        }

        impl Row for $name {
            const COLUMNS: &'static [&'static str] = &[$(stringify!($field)),+];

            fn values(&self) -> Vec<f64> {
                vec![$(self.$field),+]
            }

            fn from_values(values: &[f64]) -> Self {
                assert_eq!(values.len(), Self::COLUMNS.len(), "{}: one number per column", stringify!($name));
                let mut v = values.iter().copied();
                Self { $($field: v.next().unwrap(),)+ }
            }
        }
    };
}

csv_row! {
    /// A row of oedometer.csv, written at every output step (docs/outputs.md gives each column's
    /// definition).
    OedometerRow {
        /// Simulated time, s.
        time_s,
        /// Axial strain ln(H0/H), positive in compression; negative in the seat's rows.
        strain_axial,
        /// Top plate force over the cell section, Pa.
        stress_top_pa,
        /// Bottom force over the cell section, Pa.
        stress_bottom_pa,
        /// Breakage ratio b: primarily broken tubes / all tubes.
        breakage_ratio,
        /// Void ratio e.
        void_ratio,
        /// Modified void ratio e*.
        modified_void_ratio,
        /// Broken interfaces so far.
        broken_interfaces,
        /// Holding interfaces / all.
        bonded_fraction,
        /// 2 x (pairs of different tubes in contact) / tubes.
        coordination,
        /// Dimensionless inertial number |v_plate|/H d sqrt(rho/sigma_top).
        inertial_number,
        /// The paper's |v_plate|/H sqrt(m/sigma_top), m^(1/2).
        inertial_number_paper,
        /// Kinetic energy, J.
        kinetic_energy_j,
        /// Plate velocity, m/s (negative: down).
        plate_velocity_m_s,
        /// Programme phase index (0 for the seat's rows).
        phase,
        /// Engine step.
        step,
    }
}

csv_row! {
    /// A row of a single-shell test's series (urc.csv, shear.csv).
    SingleShellRow {
        /// Simulated time, s.
        time_s,
        /// Displacement of the driven side, m.
        displacement_m,
        /// Force on the driven side, N.
        force_top_n,
        /// Force on the fixed side, N.
        force_bottom_n,
        /// Interfaces broken so far.
        broken_interfaces,
        /// Kinetic energy, J.
        kinetic_energy_j,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::CsvSeries;

    #[test]
    fn a_row_written_is_read_back_by_the_same_type_with_its_header() {
        let dir = std::env::temp_dir().join(format!("sc-rows-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("oedometer.csv");
        let values: Vec<f64> = (0..OedometerRow::COLUMNS.len())
            .map(|k| 1.0 / (k as f64 + 3.0) - 0.1)
            .collect();
        let row = OedometerRow::from_values(&values);
        assert_eq!(row.values(), values);
        assert_eq!((row.time_s, row.step), (values[0], values[15]));
        let mut csv = CsvSeries::create(&path, OedometerRow::COLUMNS).unwrap();
        csv.row(&row.values()).unwrap();
        csv.row(&OedometerRow { phase: 2.0, ..row }.values())
            .unwrap();
        drop(csv);
        // The header is the serde field names, in order.
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row).unwrap();
        let serde_header = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().next(), serde_header.lines().next());
        let back: Vec<OedometerRow> = read_rows(&path).unwrap();
        assert_eq!(back, [row, OedometerRow { phase: 2.0, ..row }]);
        // A missing column or a bad number is an error naming the file and row.
        std::fs::write(&path, "time_s,strain_axial\n1e0,2e0\n").unwrap();
        let e = read_rows::<OedometerRow>(&path).unwrap_err();
        assert!(e.contains("row 2") && e.contains("stress_top_pa"), "{e}");
        let (header, rows) = text.split_once('\n').unwrap();
        std::fs::write(&path, format!("{header}\nx{rows}")).unwrap();
        let e = read_rows::<OedometerRow>(&path).unwrap_err();
        assert!(e.contains("row 2"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
