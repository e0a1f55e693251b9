//! TOML scene text (UTF-8, as `read_toml_scene` requires). Mesh paths resolve against a
//! folder that does not exist, so `mesh = "..."` objects fail to load (an error, exercised);
//! rectangles, lights, transforms, materials and the camera are built in full.
#![no_main]

use hofcr::error::Source;
use hofcr::mesh::parse_toml_scene;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = parse_toml_scene(
            &Source("fuzz.toml".into()),
            text,
            Path::new("/nonexistent/hofcr-fuzz"),
        );
    }
});
