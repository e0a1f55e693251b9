//! `.irrmap` vector irradiance maps. The target writes the FNV-1a 64 checksum of everything
//! before the last eight bytes into them, so that mutated files get past the checksum to the
//! record checks (the checksum refusal itself is covered by the integration tests).
#![no_main]

use hofcr::display::parse_irrmap;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn fnv1a64(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    let n = bytes.len();
    if n >= 8 {
        let sum = fnv1a64(&bytes[..n - 8]);
        bytes[n - 8..].copy_from_slice(&sum.to_le_bytes());
    }
    let _ = parse_irrmap(Path::new("fuzz.irrmap"), &bytes);
});
