//! `.irrmap` vector irradiance maps. The target writes the CRC-32 (IEEE) of everything
//! before the last four bytes into them, so that mutated files get past the checksum to the
//! record checks (the checksum refusal itself is covered by the integration tests).
#![no_main]

use hofcr::solution::parse_irrmap;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    let n = bytes.len();
    if n >= 4 {
        let crc = crc32fast::hash(&bytes[..n - 4]);
        bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }
    let _ = parse_irrmap(Path::new("fuzz.irrmap"), &bytes);
});
