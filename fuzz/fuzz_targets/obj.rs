//! OBJ text, and the MTL text every `mtllib` line loads: the input up to its first NUL byte
//! is the OBJ (decoded lossily, as `read_obj` does), the rest the MTL.
#![no_main]

use hofcr::error::Source;
use hofcr::mesh::{parse_mtl, parse_obj};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let text = String::from_utf8_lossy(obj);
    let mtl_source = Source("fuzz.mtl".into());
    let _ = parse_obj(&Source("fuzz.obj".into()), &text, |_name| {
        parse_mtl(&mtl_source, mtl)
    });
});
