//! A glTF scene: the input as a `.glb` (when it starts with the `glTF` magic) or as
//! `.gltf` JSON. External buffer files are refused (no folder is given), so buffers come
//! from the GLB's binary chunk or base64 `data:` URIs; the node tree, transforms,
//! accessors, materials and camera are read in full.
#![no_main]

use hofcr::error::Source;
use hofcr::mesh::parse_gltf_scene;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_gltf_scene(&Source("fuzz.glb".into()), data, None);
});
