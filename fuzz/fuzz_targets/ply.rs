//! PLY data (ASCII or binary), through the reader `read_ply` uses.
#![no_main]

use hofcr::error::Source;
use hofcr::mesh::parse_ply;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_ply(&Source("fuzz.ply".into()), data);
});
