//! The binary container of hofcr's two file formats (`.hfc` model files, `.irrmap` maps):
//! an 8-byte magic, a `u32` format version, the format's own body, and a trailing `u32`
//! CRC-32 (IEEE, as zlib) of every byte before it. Every number is little-endian.
//!
//! A format names itself with a [`Format`]; its writer appends fields with [`Encoder`] (in
//! memory) or streams them through [`ChecksumWriter`], its reader checks the opening with
//! [`Format::check_opening`], the trailer with [`Format::check_checksum`] and reads fields
//! with [`Decoder`]. The byte layouts are in `docs/FORMATS.md`.

use glam::DVec3;
use std::io::Write;

/// Bytes of the trailing CRC-32.
pub const CHECKSUM_BYTES: usize = 4;

/// One of hofcr's binary formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Format {
    /// The first eight bytes of every file.
    pub magic: [u8; 8],
    /// The version this build writes and reads.
    pub version: u32,
    /// What the file is called in messages (`.hfc model file`).
    pub noun: &'static str,
    /// Its extension with the dot (`.hfc`).
    pub extension: &'static str,
    /// What to do with a file of an older version (one clause).
    pub older: &'static str,
}

impl Format {
    /// Checks that `data` starts with the magic and this build's version and holds at
    /// least `header_bytes`; returns the message of the first failure.
    pub fn check_opening(&self, data: &[u8], header_bytes: usize) -> Result<(), String> {
        let len = data.len();
        let truncated = || format!("truncated: {len} bytes, the header needs {header_bytes}");
        if len < self.magic.len() && self.magic.starts_with(data) {
            return Err(truncated());
        }
        if len < self.magic.len() || data[..self.magic.len()] != self.magic {
            return Err(format!(
                "not a {} (bad magic: expected {})",
                self.noun,
                String::from_utf8_lossy(&self.magic)
            ));
        }
        if len < 12 {
            return Err(truncated());
        }
        let version = Decoder::at(data, 8).u32();
        if version < self.version {
            return Err(format!(
                "{} version {version} is older than this build's version {}: {}",
                self.extension, self.version, self.older
            ));
        }
        if version != self.version {
            return Err(format!(
                "unknown {} version {version} (this build reads version {})",
                self.extension, self.version
            ));
        }
        if len < header_bytes {
            return Err(truncated());
        }
        Ok(())
    }

    /// Checks the trailing CRC-32 of `data` (the whole file, at least
    /// [`CHECKSUM_BYTES`] long).
    pub fn check_checksum(&self, data: &[u8]) -> Result<(), String> {
        let Some(body_len) = data.len().checked_sub(CHECKSUM_BYTES) else {
            return Err(format!(
                "truncated: {} bytes, no room for the checksum",
                data.len()
            ));
        };
        let stored = Decoder::at(data, body_len).u32();
        let computed = crc32fast::hash(&data[..body_len]);
        if stored != computed {
            return Err(format!(
                "checksum mismatch (stored CRC-32 {stored:08x}, computed {computed:08x}): the file \
                 is corrupt"
            ));
        }
        Ok(())
    }

    /// An encoder that has written the magic and the version.
    pub fn encoder(&self, capacity: usize) -> Encoder {
        let mut e = Encoder(Vec::with_capacity(capacity));
        e.bytes(&self.magic);
        e.u32(self.version);
        e
    }
}

/// Little-endian fields appended to a byte buffer (a header, or a whole small file).
#[derive(Clone, Debug, Default)]
pub struct Encoder(pub Vec<u8>);

impl Encoder {
    /// Raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.0.extend_from_slice(b);
    }
    /// A `u8`.
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    /// A `u16`.
    pub fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    /// A `u32`.
    pub fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    /// A `u64`.
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    /// An `f32` (its bit pattern).
    pub fn f32(&mut self, v: f32) {
        self.bytes(&v.to_le_bytes());
    }
    /// An `f64` (its bit pattern).
    pub fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    /// Three `f64`.
    pub fn dvec3(&mut self, v: DVec3) {
        for c in v.to_array() {
            self.f64(c);
        }
    }

    /// The bytes with the CRC-32 of all of them appended: a whole file.
    pub fn finish(mut self) -> Vec<u8> {
        let crc = crc32fast::hash(&self.0);
        self.u32(crc);
        self.0
    }
}

/// A writer that streams a file, feeding the CRC-32 and counting bytes; [`finish`] writes
/// the trailer.
///
/// [`finish`]: ChecksumWriter::finish
pub struct ChecksumWriter<'a> {
    out: &'a mut dyn Write,
    crc: crc32fast::Hasher,
    written: usize,
}

impl<'a> ChecksumWriter<'a> {
    /// A writer into `out`, at offset 0.
    pub fn new(out: &'a mut dyn Write) -> Self {
        ChecksumWriter {
            out,
            crc: crc32fast::Hasher::new(),
            written: 0,
        }
    }

    /// Writes `b`.
    pub fn put(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.crc.update(b);
        self.written += b.len();
        self.out.write_all(b)
    }

    /// Writes zeros up to `offset` (nothing when already there).
    pub fn pad_to(&mut self, offset: usize) -> std::io::Result<()> {
        const ZEROS: [u8; 64] = [0; 64];
        while self.written < offset {
            let n = (offset - self.written).min(ZEROS.len());
            self.put(&ZEROS[..n])?;
        }
        Ok(())
    }

    /// Writes the CRC-32 of everything written so far.
    pub fn finish(self) -> std::io::Result<()> {
        let crc = self.crc.finalize();
        self.out.write_all(&crc.to_le_bytes())
    }
}

/// Little-endian fields read from a byte slice whose length the caller checked: a read past
/// the end gives zeros, never a panic.
#[derive(Clone, Copy, Debug)]
pub struct Decoder<'a> {
    data: &'a [u8],
    /// The offset of the next field.
    pub pos: usize,
}

impl<'a> Decoder<'a> {
    /// A decoder at offset `pos` of `data`.
    pub fn at(data: &'a [u8], pos: usize) -> Self {
        Decoder { data, pos }
    }

    /// The next `N` bytes.
    pub fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut b = [0u8; N];
        if let Some(s) = self.data.get(self.pos..self.pos + N) {
            b.copy_from_slice(s);
        }
        self.pos += N;
        b
    }
    /// A `u8`.
    pub fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    /// A `u16`.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    /// A `u32`.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    /// A `u64`.
    pub fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    /// An `f32`.
    pub fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    /// An `f64`.
    pub fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    /// Three `f64`.
    pub fn dvec3(&mut self) -> DVec3 {
        DVec3::new(self.f64(), self.f64(), self.f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEST: Format = Format {
        magic: *b"HOFCRTST",
        version: 3,
        noun: "test file",
        extension: ".tst",
        older: "write it again",
    };

    #[test]
    fn a_finished_file_checks_and_a_flipped_bit_does_not() {
        let mut e = TEST.encoder(0);
        e.u64(42);
        e.dvec3(DVec3::new(1.0, -2.0, 0.5));
        let mut file = e.finish();
        assert_eq!(TEST.check_opening(&file, 12), Ok(()));
        assert_eq!(TEST.check_checksum(&file), Ok(()));
        let mut d = Decoder::at(&file, 12);
        assert_eq!(d.u64(), 42);
        assert_eq!(d.dvec3(), DVec3::new(1.0, -2.0, 0.5));
        file[13] ^= 1;
        assert!(
            TEST.check_checksum(&file)
                .unwrap_err()
                .contains("checksum mismatch")
        );
    }

    #[test]
    fn the_opening_names_what_is_wrong() {
        assert!(
            TEST.check_opening(b"HOFC", 12)
                .unwrap_err()
                .contains("truncated")
        );
        assert!(
            TEST.check_opening(b"NOTAFILE....", 12)
                .unwrap_err()
                .contains("bad magic")
        );
        let mut old = TEST.encoder(0);
        old.0[8] = 2;
        assert!(
            TEST.check_opening(&old.0, 12)
                .unwrap_err()
                .contains("older")
        );
        let mut new = TEST.encoder(0);
        new.0[8] = 9;
        assert!(
            TEST.check_opening(&new.0, 12)
                .unwrap_err()
                .contains("unknown .tst version 9")
        );
    }

    #[test]
    fn the_stream_writer_matches_the_encoder() {
        let mut e = TEST.encoder(0);
        e.bytes(&[7; 5]);
        e.bytes(&[0; 3]);
        let whole = e.finish();
        let mut out = Vec::new();
        let mut w = ChecksumWriter::new(&mut out);
        w.put(&TEST.magic).unwrap();
        w.put(&3u32.to_le_bytes()).unwrap();
        w.put(&[7; 5]).unwrap();
        w.pad_to(20).unwrap();
        w.finish().unwrap();
        assert_eq!(out, whole);
    }
}
