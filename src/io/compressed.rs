//! Compact binary files for large states (checkpoints): CBOR, compressed with zstd, followed by a
//! checksum of the compressed bytes.
//!
//! CBOR keeps the serde layout of the JSON form (maps, flattened fields, options) and stores every
//! f64 exactly (as the shortest of f16, f32 or f64 that holds it, infinities included), so a state read
//! back is bit for bit the one written. For the 2,000-tube main job it is 16 MB, a seventh of the
//! 114 MB of pretty JSON it replaces: small enough to keep a long run's checkpoint in a repository.
//!
//! The checksum is a zstd skippable frame after the record's frame (zstd tools pass over it): a tag
//! and the CRC-32 of the record's frame. A bit flipped anywhere in the file, a cut or bytes appended
//! make it unreadable. Files written before the checksum end with the record's frame: they are read
//! unchecked (what they hold is still checked by their readers).

use super::{OutputError, write_atomic};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

/// zstd level: 3 is zstd's default, fast enough to write a 2,000-tube checkpoint in about a second.
const ZSTD_LEVEL: i32 = 3;

/// The first four bytes of every zstd frame, to tell a compressed file from a JSON one.
const ZSTD_MAGIC: [u8; 4] = [0x28, 0xb5, 0x2f, 0xfd];

/// The checksum's frame: a zstd skippable frame (magic 0x184D2A5C, little-endian), the length of
/// what follows, the tag, then the CRC-32 (little-endian) of the record's frame.
const CHECKSUM_HEAD: [u8; 24] = *b"\x5c\x2a\x4d\x18\x14\x00\x00\x00shellcrush-crc32";

/// A writer that keeps the CRC-32 of what passes through it.
struct Summing<W> {
    inner: W,
    crc: crc32fast::Hasher,
}

impl<W: Write> Write for Summing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `value` as zstd-compressed CBOR and its checksum to `path` atomically (temporary file, then
/// rename).
pub fn write_compressed_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    write_atomic(path, |f| {
        let summing = Summing {
            inner: BufWriter::new(f),
            crc: crc32fast::Hasher::new(),
        };
        let mut z = zstd::Encoder::new(summing, ZSTD_LEVEL)?;
        ciborium::into_writer(value, &mut z).map_err(std::io::Error::other)?;
        let Summing { mut inner, crc } = z.finish()?;
        inner.write_all(&CHECKSUM_HEAD)?;
        inner.write_all(&crc.finalize().to_le_bytes())?;
        inner.flush()?;
        inner.into_inner().map_err(|e| e.into_error())?.sync_all()
    })
}

/// The record's frame of a compressed file's `bytes`, its checksum verified when it has one.
fn checked_frame(bytes: &[u8]) -> Result<&[u8], String> {
    const CORRUPT: &str =
        "the file is cut or corrupt: restore it from a copy, or run without --resume";
    let frame = zstd::zstd_safe::find_frame_compressed_size(bytes)
        .map_err(|_| format!("its compressed record does not end: {CORRUPT}"))?;
    let (record, sum) = bytes.split_at(frame);
    if sum.is_empty() {
        // Written before checksums.
        return Ok(record);
    }
    let Some(stored) = sum
        .strip_prefix(&CHECKSUM_HEAD[..])
        .and_then(|crc| <[u8; 4]>::try_from(crc).ok())
    else {
        return Err(format!(
            "the {} bytes after its compressed record are not its checksum: {CORRUPT}",
            sum.len()
        ));
    };
    if u32::from_le_bytes(stored) != crc32fast::hash(record) {
        return Err(format!(
            "its checksum does not match its content: {CORRUPT}"
        ));
    }
    Ok(record)
}

/// Reads a file written by [`write_compressed_atomic`] (or without the checksum, as earlier versions
/// wrote it), or, when it does not start as a zstd frame does and is not named `.zst`, the same value
/// as JSON (the form earlier versions wrote). The error says what failed.
pub fn read_compressed_or_json<T: DeserializeOwned>(path: &Path) -> Result<T, String> {
    let mut bytes = Vec::new();
    super::open_input(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read it: {e}"))?;
    if bytes.starts_with(&ZSTD_MAGIC) {
        let mut z =
            zstd::Decoder::with_buffer(checked_frame(&bytes)?).map_err(|e| format!("zstd: {e}"))?;
        let value = ciborium::from_reader(&mut z)
            .map_err(|e| format!("not a whole CBOR record ({e}): the file is cut or corrupt"))?;
        match z.read(&mut [0; 1]) {
            Ok(0) => Ok(value),
            _ => Err("more data after its CBOR record: the file is corrupt".into()),
        }
    } else if path.extension().is_some_and(|x| x == "zst") {
        Err("not a zstd file: it is cut or corrupt".into())
    } else {
        serde_json::from_slice(&bytes).map_err(|e| format!("{e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// The checksum frame's length: its head and the CRC.
    const CHECKSUM_LEN: usize = CHECKSUM_HEAD.len() + 4;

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

    #[test]
    fn a_flipped_bit_a_cut_or_an_appended_byte_is_refused_and_a_file_without_checksum_is_read() {
        let dir = std::env::temp_dir().join(format!("sc-checksum-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.cbor.zst");
        write_compressed_atomic(&path, &record()).unwrap();
        let good = std::fs::read(&path).unwrap();
        let read = |bytes: &[u8]| {
            std::fs::write(&path, bytes).unwrap();
            read_compressed_or_json::<Record>(&path)
        };
        for bit in 0..good.len() * 8 {
            let mut bad = good.clone();
            bad[bit / 8] ^= 1 << (bit % 8);
            assert!(read(&bad).is_err(), "bit {bit} flipped: read");
        }
        let unchecked = &good[..good.len() - CHECKSUM_LEN];
        for len in (0..good.len()).filter(|&len| len != unchecked.len()) {
            assert!(read(&good[..len]).is_err(), "cut to {len} bytes: read");
        }
        let mut longer = good.clone();
        longer.push(0);
        assert!(read(&longer).is_err(), "a byte appended: read");
        // The file as versions before the checksum wrote it.
        assert_eq!(read(unchecked).unwrap(), record());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
