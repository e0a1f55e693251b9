//! `.hfc` model files. A mutated file would almost never pass the length and CRC-32 checks,
//! so when the input is long enough to hold them the target first writes the input's real
//! length into the header (bytes 16..24) and the CRC-32 of everything before the last four
//! bytes into them: the structural and content checks after the CRC are what gets fuzzed.
//! (The length and CRC refusals are covered by the unit and integration tests.)
#![no_main]

use hofcr::model::parse_hfc;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// Header and section table (96 + 14 × 24 bytes) and the CRC.
const MIN_FIXABLE: usize = 96 + 14 * 24 + 4;

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    let n = bytes.len();
    if n >= MIN_FIXABLE {
        bytes[16..24].copy_from_slice(&(n as u64).to_le_bytes());
        let crc = crc32fast::hash(&bytes[..n - 4]);
        bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }
    let _ = parse_hfc(Path::new("fuzz.hfc"), &bytes);
});
