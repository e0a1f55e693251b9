//! Input: the mesh loaders and writers, mesh validation, glTF scenes, the built-in scenes,
//! the `.hfc` model file and the fuzzers' regression inputs (`cargo test --test input`).

mod common;

/// One module per former test file, in `tests/input/`.
mod input {
    mod builtin_scenes;
    mod fuzz_regressions;
    mod gltf_scenes;
    mod hfc;
    mod mesh_loaders;
    mod mesh_roundtrip;
    mod mesh_validation;
}
