//! Compact binary files for large states (checkpoints): CBOR, compressed with zstd.
//!
//! CBOR keeps the serde layout of the JSON form (maps, flattened fields, options) and stores every
//! f64 exactly (as the shortest of f16, f32 or f64 that holds it, infinities included), so a state read
//! back is bit for bit the one written. For the 2,000-tube main job it is 16 MB, a seventh of the
//! 114 MB of pretty JSON it replaces: small enough to keep a long run's checkpoint in a repository.

use super::{OutputError, write_atomic};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// zstd level: 3 is zstd's default, fast enough to write a 2,000-tube checkpoint in about a second.
const ZSTD_LEVEL: i32 = 3;

/// The first four bytes of every zstd frame, to tell a compressed file from a JSON one.
const ZSTD_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];

/// Writes `value` as zstd-compressed CBOR to `path` atomically (temporary file, then rename).
pub fn write_compressed_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    write_atomic(path, |f| {
        let mut z = zstd::Encoder::new(BufWriter::new(f), ZSTD_LEVEL)?;
        ciborium::into_writer(value, &mut z).map_err(std::io::Error::other)?;
        let mut w = z.finish()?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()
    })
}

/// Reads a file written by [`write_compressed_atomic`], or, when it does not start as a zstd frame
/// does and is not named `.zst`, the same value as JSON (the form earlier versions wrote). The error
/// says what failed.
pub fn read_compressed_or_json<T: DeserializeOwned>(path: &Path) -> Result<T, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read it: {e}"))?;
    let mut reader = BufReader::new(file);
    let head =
        std::io::BufRead::fill_buf(&mut reader).map_err(|e| format!("cannot read it: {e}"))?;
    if head.starts_with(&ZSTD_MAGIC) {
        let z = zstd::Decoder::with_buffer(reader).map_err(|e| format!("zstd: {e}"))?;
        ciborium::from_reader(z)
            .map_err(|e| format!("not a whole CBOR record ({e}): the file is cut or corrupt"))
    } else if path.extension().is_some_and(|x| x == "zst") {
        Err("not a zstd file: it is cut or corrupt".into())
    } else {
        serde_json::from_reader(reader).map_err(|e| format!("{e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Inner {
        phase: usize,
        speed: f64,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Record {
        #[serde(flatten)]
        inner: Inner,
        values: Vec<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        height: Option<f64>,
    }

    fn record() -> Record {
        Record {
            inner: Inner {
                phase: 2,
                speed: 0.05,
            },
            // Numbers CBOR may shorten (0.5, 1e-300 cannot), an infinity, a subnormal, -0.
            values: vec![0.5, 1.0 / 3.0, 1e-300, f64::INFINITY, 5e-324, -0.0, 3.93e-7],
            height: None,
        }
    }

    #[test]
    fn a_record_comes_back_bit_for_bit_from_the_compressed_file() {
        let dir = std::env::temp_dir().join(format!("sc-compressed-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.bin");
        let r = record();
        write_compressed_atomic(&path, &r).unwrap();
        assert_eq!(std::fs::read(&path).unwrap()[..4], ZSTD_MAGIC);
        let back: Record = read_compressed_or_json(&path).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.values), bits(&r.values));
        assert_eq!(back, r);
        // JSON (the earlier form) is read too.
        let json = dir.join("r.json");
        let r2 = Record {
            values: vec![0.1, 2.5e-9],
            height: Some(0.15),
            ..record()
        };
        std::fs::write(&json, serde_json::to_string(&r2).unwrap()).unwrap();
        assert_eq!(read_compressed_or_json::<Record>(&json).unwrap(), r2);
        // A cut file is an error, not a short record.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert!(read_compressed_or_json::<Record>(&path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
