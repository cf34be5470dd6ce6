//! Outputs: CSV time series, JSON summaries and compressed binary checkpoints, written so that a killed run keeps what it wrote.

use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Error writing an output file, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct OutputError {
    path: PathBuf,
    source: std::io::Error,
}

impl OutputError {
    /// The error `source` on `path`.
    pub fn new(path: &Path, source: std::io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            source,
        }
    }
}

fn wrap(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError {
        path: path.to_path_buf(),
        source,
    }
}

/// Creates the output directory.
pub fn ensure_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(wrap(dir))
}

/// Opens an input file, refused unless it is a regular file: a FIFO would block and a device such as
/// /dev/zero would be read without end.
pub fn open_input(path: &Path) -> std::io::Result<File> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a directory, a device or a pipe)",
        ));
    }
    File::open(path)
}

/// The text of an input file (see [`open_input`]).
pub fn read_input_text(path: &Path) -> std::io::Result<String> {
    let mut text = String::new();
    std::io::Read::read_to_string(&mut open_input(path)?, &mut text)?;
    Ok(text)
}

/// Creates the output directory and checks that files can be written in it, before a run spends any
/// time: the error names the directory.
pub fn check_output_dir(dir: &Path) -> Result<(), OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::new(
            dir,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "it exists and is not a directory: give --out a directory",
            ),
        ));
    }
    ensure_dir(dir)?;
    let probe = dir.join(".shellcrush-write-check");
    File::create(&probe)
        .and_then(|mut f| f.write_all(b"ok"))
        .map_err(|e| OutputError::new(dir, e))?;
    std::fs::remove_file(&probe).map_err(wrap(&probe))
}

/// [`check_output_dir`] for a run of `command`, refused when the directory's run.json records a run
/// of another command: writing there would replace that run's record and summary, and a resume would
/// take its files for this command's.
pub fn check_run_dir(dir: &Path, command: &str) -> Result<(), String> {
    let record = dir.join("run.json");
    if record.is_file() {
        let recorded = std::fs::read_to_string(&record)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("command")?.as_str().map(str::to_owned));
        match recorded {
            Some(c) if c == command => {}
            Some(c) => {
                return Err(format!(
                    "{} holds a `{c}` run (its run.json): give `{command}` another --out",
                    dir.display()
                ));
            }
            None => {
                return Err(format!(
                    "{}: run.json there is not a run record: give `{command}` another --out",
                    dir.display()
                ));
            }
        }
    }
    check_output_dir(dir).map_err(|e| e.to_string())
}

/// A CSV time series with a fixed header; every row is flushed, so an interrupted run keeps its rows.
pub struct CsvSeries {
    path: PathBuf,
    writer: csv::Writer<BufWriter<File>>,
    /// Columns of the file: a series resumed from an earlier version's file keeps its fewer columns.
    width: usize,
}

impl CsvSeries {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, OutputError> {
        only_a_file(path).map_err(wrap(path))?;
        let file = File::create(path).map_err(wrap(path))?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        writer.write_record(header).map_err(|e| OutputError {
            path: path.to_path_buf(),
            source: e.into(),
        })?;
        // A checkpoint taken before the first row records the file's length: the header must be in it.
        writer.flush().map_err(wrap(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            width: header.len(),
        })
    }

    /// Appends one row of numbers (full precision; as many as the file has columns) and flushes it.
    pub fn row(&mut self, values: &[f64]) -> Result<(), OutputError> {
        let rec: Vec<String> = values[..self.width.min(values.len())]
            .iter()
            .map(|v| format!("{v:e}"))
            .collect();
        let path = &self.path;
        self.writer.write_record(&rec).map_err(|e| OutputError {
            path: path.clone(),
            source: e.into(),
        })?;
        self.writer.flush().map_err(wrap(path))
    }
}

/// Writes `value` as pretty JSON to `path` atomically (temporary file, then rename).
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    write_atomic(path, |f| {
        // Streamed: a checkpoint of 2,000 broken tubes would be a gigabyte as one string.
        let mut w = BufWriter::new(f);
        serde_json::to_writer_pretty(&mut w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    })
}

/// Writes `text` to `path` atomically (temporary file, then rename).
pub fn write_text_atomic(path: &Path, text: &str) -> Result<(), OutputError> {
    write_atomic(path, |mut f| {
        f.write_all(text.as_bytes())?;
        f.sync_all()
    })
}

/// Refuses an output path that exists and is not a regular file: a rename over a device, a pipe or a
/// symbolic link would replace it (as root, /dev/null), and a pipe would block the run.
fn only_a_file(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if !meta.is_file() => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a directory, a device, a pipe or a symbolic link): writing would replace it; give the path of a file",
        )),
        _ => Ok(()),
    }
}

/// Writes `path` through `PATH.tmp` and a rename, so that `path` is always whole. On failure (a full
/// disk) the temporary file is removed and the error names `path`, the file that could not be written.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(File) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    only_a_file(path).map_err(|e| OutputError::new(path, e))?;
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    let written = File::create(&tmp)
        .and_then(write)
        .and_then(|()| std::fs::rename(&tmp, path));
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        OutputError::new(path, e)
    })
}

pub mod sample;
pub use sample::{CellGeometry, Sample};

impl CsvSeries {
    /// Reopens an existing series to continue it: the file is cut to `bytes` (its length when the
    /// checkpoint was written) and rows are appended after it. Its header must be `columns`, or their
    /// first ones: a series begun by an earlier version, before later columns were appended, goes on
    /// with its own columns (a run is resumed whatever version began it, and its file stays one table).
    pub fn resume(path: &Path, bytes: u64, columns: &[&str]) -> Result<Self, OutputError> {
        let mut header = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(File::open(path).map_err(wrap(path))?),
            &mut header,
        )
        .map_err(wrap(path))?;
        let header = header.trim_end();
        let width = header.split(',').count();
        if width > columns.len() || header != columns[..width].join(",") {
            return Err(OutputError::new(
                path,
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "its columns ({header}) are not this version's ({}): the run was written by another version; start it again",
                        columns.join(",")
                    ),
                ),
            ));
        }
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(wrap(path))?;
        file.set_len(bytes).map_err(wrap(path))?;
        let mut file = file;
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0)).map_err(wrap(path))?;
        let writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(BufWriter::new(file));
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            width,
        })
    }

    /// Bytes written so far (every row is flushed).
    pub fn bytes(&self) -> Result<u64, OutputError> {
        std::fs::metadata(&self.path)
            .map(|m| m.len())
            .map_err(wrap(&self.path))
    }
}

pub mod compressed;
pub use compressed::{read_compressed_or_json, write_compressed_atomic};
pub mod recorder;
pub use recorder::{Cadence, Periodic, Recorder, Snapshots};
pub mod rows;
pub use rows::{
    GradingRow, LinkStrengthRow, OedometerRow, OrientationRow, PredictionRow, Row,
    RunPredictionRow, SingleShellRow, csv_text, read_rows,
};
pub mod table;
pub use table::Table;
pub mod run_record;
pub mod status;
pub mod vtk;
pub use status::StatusLine;

#[cfg(test)]
mod tests {
    use super::*;

    /// A series begun before later columns were appended goes on with its own columns; one whose
    /// columns differ otherwise is refused.
    #[test]
    fn a_series_resumed_by_a_version_with_appended_columns_keeps_its_own() {
        let dir = std::env::temp_dir().join(format!("shellcrush-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("series.csv");
        let mut old = CsvSeries::create(&path, &["a", "b"]).unwrap();
        old.row(&[1.0, 2.0]).unwrap();
        let bytes = old.bytes().unwrap();
        old.row(&[9.0, 9.0]).unwrap();
        drop(old);
        let mut resumed = CsvSeries::resume(&path, bytes, &["a", "b", "c"]).unwrap();
        resumed.row(&[3.0, 4.0, 5.0]).unwrap();
        drop(resumed);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "a,b\n1e0,2e0\n3e0,4e0\n"
        );
        for other in [&["a", "c", "b"][..], &["a"]] {
            let e = CsvSeries::resume(&path, bytes, other)
                .err()
                .expect("refused");
            assert!(e.to_string().contains("another version"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
