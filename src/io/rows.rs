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

    /// The row of numbers in column order (as many as [`Row::COLUMNS`], or fewer: the columns a row
    /// written before later ones were appended lacks are NaN).
    fn from_values(values: &[f64]) -> Self;
}

/// Every row of the series `path`, by column name; the error says what is wrong (the bad row, a
/// missing column), for the caller to name the file.
pub fn read_rows<R: Row>(path: &Path) -> Result<Vec<R>, String> {
    let mut reader = csv::Reader::from_reader(
        super::open_input(path).map_err(|e| format!("cannot read it: {e}"))?,
    );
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
                assert!(values.len() <= Self::COLUMNS.len(), "{}: one number per column", stringify!($name));
                let mut v = values.iter().copied();
                Self { $($field: v.next().unwrap_or(f64::NAN),)+ }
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
        /// b by the second definition: tubes with a whole generator of their wall cracked / all tubes
        /// (NaN in files written before it was a column).
        #[serde(default = "missing")]
        breakage_ratio_opened,
        /// e* with b by the second definition.
        #[serde(default = "missing")]
        modified_void_ratio_opened,
    }
}

/// A column that a file written before the column existed lacks.
fn missing() -> f64 {
    f64::NAN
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

csv_row! {
    /// A row of link_strengths.csv: the thresholds drawn for one link, written at the start of an
    /// oedometer run.
    LinkStrengthRow {
        /// Index of the link's tube (its first sector's body index over the sectors per tube).
        tube,
        /// Index of the link's interface (glued pair of sectors) in the sample; its 4 links share it.
        interface,
        /// Normal (mode I) strength f_I*, N.
        strength_normal_n,
        /// Tangential (mode II) strength f_II*, N.
        strength_tangential_n,
    }
}

csv_row! {
    /// A row of gsd_<stress>MPa.csv: one sieve of the fragments' grading at a stress level.
    GradingRow {
        /// Mesh size, m (every fragment size and every experimental sieve).
        sieve_m,
        /// Mass fraction of fragments strictly smaller than the mesh (the band's lower, "retained"
        /// edge), 0..1.
        passing_min,
        /// Mass fraction of fragments not larger than the mesh (the band's upper, "passes" edge), 0..1.
        passing_max,
        /// 1 at an experimental sieve (3.15, 5, 12.5, 16 mm), 0 elsewhere.
        experimental_sieve,
    }
}

csv_row! {
    /// A row of orientation_<stress>MPa.csv: one bin of the pdf of |cos alpha| (alpha: the angle
    /// between an intact tube's axis and the vertical) at a stress level.
    OrientationRow {
        /// Centre of the bin of |cos alpha| (dimensionless, 0..1).
        abs_cos_alpha,
        /// Probability density in the bin (dimensionless; 1 everywhere for random axes).
        density,
        /// Intact tubes counted (the same in every row).
        intact_tubes,
    }
}

csv_row! {
    /// A row of the analytic prediction written without a run (`shellcrush predict --e0`, to
    /// `--out` or standard output): the model at one strain.
    PredictionRow {
        /// Natural axial strain ln(H0/H).
        strain_axial,
        /// Breakage ratio b of the model's line.
        breakage_ratio,
        /// Void ratio e.
        void_ratio,
        /// Modified void ratio e*.
        modified_void_ratio,
    }
}

csv_row! {
    /// A row of a run's prediction.csv (`shellcrush predict --run`): the model at one of the run's
    /// strains with the run's line of b, the model with the paper's b = 2 strain, and the simulated e*.
    RunPredictionRow {
        /// Natural axial strain ln(H0/H) of the run's row.
        strain_axial,
        /// Breakage ratio b of the run's line (fitted or given slope).
        breakage_ratio,
        /// Void ratio e of the model.
        void_ratio,
        /// Modified void ratio e* of the model.
        modified_void_ratio,
        /// Breakage ratio of the paper's line b = 2 strain (Eq. 18).
        breakage_ratio_paper,
        /// Modified void ratio e* of the model with the paper's line.
        modified_void_ratio_paper,
        /// The run's simulated e* at this strain.
        simulated_modified_void_ratio,
    }
}

/// The whole text of a series of `rows`, header first: the bytes [`crate::io::CsvSeries`] writes for
/// them (numbers in `{:e}`), for a file written at once or to standard output.
pub fn csv_text<R: Row>(rows: &[R]) -> String {
    let mut text = R::COLUMNS.join(",");
    text.push('\n');
    for r in rows {
        let values: Vec<String> = r.values().iter().map(|v| format!("{v:e}")).collect();
        text += &values.join(",");
        text.push('\n');
    }
    text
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

    /// Rows of `R` with distinct numbers in every cell (fractions, a tiny and a large one).
    fn sample_rows<R: Row>() -> Vec<R> {
        (0..3)
            .map(|r| {
                let values: Vec<f64> = (0..R::COLUMNS.len())
                    .map(|k| match (r, k) {
                        (1, 0) => 1e-300,
                        (2, 0) => 6.02e23,
                        _ => (k as f64 + 1.0) / (r as f64 + 3.0) - 0.25,
                    })
                    .collect();
                R::from_values(&values)
            })
            .collect()
    }

    /// Writes `rows` to `file` as the protocols do (a CsvSeries with the type's columns), checks the
    /// header against today's `header` and reads them back; returns the file's text.
    fn written_and_read_back<R: Row + PartialEq + std::fmt::Debug>(
        file: &str,
        header: &str,
        rows: &[R],
    ) -> String {
        let dir = std::env::temp_dir().join(format!("sc-rows-{file}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(file);
        let mut csv = CsvSeries::create(&path, R::COLUMNS).unwrap();
        for r in rows {
            csv.row(&r.values()).unwrap();
        }
        drop(csv);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text.lines().next(),
            Some(header),
            "{file}: the columns of today"
        );
        assert_eq!(read_rows::<R>(&path).unwrap(), rows, "{file} read back");
        // The text of a file written at once is the bytes of the series.
        assert_eq!(csv_text(rows), text, "{file}: csv_text");
        std::fs::remove_dir_all(&dir).unwrap();
        text
    }

    #[test]
    fn link_strengths_rows_are_read_back_with_their_header() {
        let rows = sample_rows::<LinkStrengthRow>();
        let text = written_and_read_back(
            "link_strengths.csv",
            "tube,interface,strength_normal_n,strength_tangential_n",
            &rows,
        );
        // The bytes of the numbers as written before the row type: `{:e}` in column order.
        let r = rows[0];
        let line = format!(
            "{:e},{:e},{:e},{:e}",
            r.tube, r.interface, r.strength_normal_n, r.strength_tangential_n
        );
        assert_eq!(text.lines().nth(1), Some(line.as_str()));
    }

    #[test]
    fn grading_rows_are_read_back_with_their_header() {
        let rows = sample_rows::<GradingRow>();
        let text = written_and_read_back(
            "gsd_0.14MPa.csv",
            "sieve_m,passing_min,passing_max,experimental_sieve",
            &rows,
        );
        let r = rows[2];
        let line = format!(
            "{:e},{:e},{:e},{:e}",
            r.sieve_m, r.passing_min, r.passing_max, r.experimental_sieve
        );
        assert_eq!(text.lines().nth(3), Some(line.as_str()));
    }

    #[test]
    fn orientation_rows_are_read_back_with_their_header() {
        let rows = sample_rows::<OrientationRow>();
        let text = written_and_read_back(
            "orientation_0.14MPa.csv",
            "abs_cos_alpha,density,intact_tubes",
            &rows,
        );
        let r = rows[1];
        let line = format!("{:e},{:e},{:e}", r.abs_cos_alpha, r.density, r.intact_tubes);
        assert_eq!(text.lines().nth(2), Some(line.as_str()));
    }

    #[test]
    fn prediction_rows_give_the_bytes_of_the_hand_written_files() {
        // `predict --e0`: the header and lines predict.rs formatted by hand before the row type.
        let rows = sample_rows::<PredictionRow>();
        let header = "strain_axial,breakage_ratio,void_ratio,modified_void_ratio";
        let mut old = format!("{header}\n");
        for p in &rows {
            old += &format!(
                "{:e},{:e},{:e},{:e}\n",
                p.strain_axial, p.breakage_ratio, p.void_ratio, p.modified_void_ratio
            );
        }
        assert_eq!(csv_text(&rows), old);
        assert_eq!(written_and_read_back("prediction.csv", header, &rows), old);
        // `predict --run`: the same four columns, then the paper's model and the simulated e*.
        let rows = sample_rows::<RunPredictionRow>();
        let mut old = format!(
            "{header},breakage_ratio_paper,modified_void_ratio_paper,simulated_modified_void_ratio\n"
        );
        for p in &rows {
            old += &format!(
                "{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
                p.strain_axial,
                p.breakage_ratio,
                p.void_ratio,
                p.modified_void_ratio,
                p.breakage_ratio_paper,
                p.modified_void_ratio_paper,
                p.simulated_modified_void_ratio
            );
        }
        assert_eq!(csv_text(&rows), old);
        let header = old.lines().next().unwrap();
        assert_eq!(written_and_read_back("prediction.csv", header, &rows), old);
        // A run's prediction reads as the model's four columns too (the plots read either).
        let dir = std::env::temp_dir().join(format!("sc-rows-prediction-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("prediction.csv");
        std::fs::write(&path, &old).unwrap();
        let four: Vec<PredictionRow> = read_rows(&path).unwrap();
        assert_eq!(four[1].modified_void_ratio, rows[1].modified_void_ratio);
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            csv_text::<PredictionRow>(&[]),
            "strain_axial,breakage_ratio,void_ratio,modified_void_ratio\n"
        );
    }
}
