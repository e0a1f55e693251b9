//! The inputs the fuzz targets of `fuzz/` (see `fuzz/README.md`) found, and the seeds they
//! start from, fed to the readers through the public API.
//!
//! Every file under `tests/data/fuzz/<target>/` must come back as `Ok` or `Err`, never a
//! panic; the known-bad ones listed in [`KNOWN_BAD`] must be an `Err` whose message names
//! the problem. The `.hfc` and `.irrmap` files there are stored as the readers see them,
//! after the fuzz target's fix-up of the length and checksum fields, so they are read from
//! disk with `read_hfc` and `read_irrmap`. Every seed of `fuzz/corpus/<target>/seed-*` must
//! read back `Ok`.

use hofcr::error::Source;
use hofcr::mesh::{parse_gltf_scene, parse_mtl, parse_obj, parse_toml_scene, read_ply};
use hofcr::model::read_hfc;
use hofcr::solution::read_irrmap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// The fuzz targets, in the order of `fuzz/README.md`.
const TARGETS: [&str; 6] = ["obj", "ply", "toml_scene", "hfc", "irrmap", "gltf_scene"];

/// Known-bad inputs: target, file name under `tests/data/fuzz/<target>/`, and a fragment
/// the error message must contain.
const KNOWN_BAD: &[(&str, &str, &str)] = &[
    // tobj 4.0 panicked on a colour with fewer than three values.
    (
        "obj",
        "mtl-short-colour-crash-3c65dcd7.obj",
        "Ke needs 3 values (r g b), got 1",
    ),
    ("obj", "mtl-short-colour-min.obj", "Ke needs 3 values"),
    // A row of no properties takes no bytes: the header's count alone would bound the loop.
    (
        "ply",
        "zero-property-element.ply",
        "the empty element has 4000000000 rows but no properties",
    ),
    // A node tree with a cycle would walk forever; counts and offsets whose byte ranges
    // overflow would index past the buffer (found writing the reader, not by the fuzzer).
    (
        "gltf_scene",
        "node-cycle.gltf",
        "node 'a' (node 0) is reached twice",
    ),
    (
        "gltf_scene",
        "index-count-overflow.gltf",
        "accessor 1 (indices): 4611686018427387903 elements",
    ),
    ("gltf_scene", "view-offset-overflow.gltf", "bufferView 0"),
    // gltf-json 1.4's validation indexed a primitive's POSITION accessor unchecked (found
    // by mutating the seeds: `accessors` misspelt).
    (
        "gltf_scene",
        "position-accessor-missing.gltf",
        "attributes.POSITION: accessor 0 does not exist (0 accessors)",
    ),
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Feeds `path` to the reader of `target` as its fuzz target does; the error message on
/// failure. `mesh_dir` is where a TOML scene's mesh paths resolve.
fn read(target: &str, path: &Path, mesh_dir: &Path) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the test input: {e}"))?;
    let source = Source::path(path);
    let r = match target {
        // The OBJ up to the first NUL byte, the MTL every mtllib loads after it.
        "obj" => {
            let (obj, mtl) = match bytes.iter().position(|&b| b == 0) {
                Some(i) => (&bytes[..i], &bytes[i + 1..]),
                None => (&bytes[..], &[][..]),
            };
            let text = String::from_utf8_lossy(obj);
            parse_obj(&source, &text, |_| parse_mtl(&source, mtl)).map(drop)
        }
        "ply" => read_ply(path).map(drop),
        "toml_scene" => match std::str::from_utf8(&bytes) {
            Ok(text) => parse_toml_scene(&source, text, mesh_dir).map(drop),
            Err(_) => return Err("not UTF-8".into()),
        },
        "hfc" => read_hfc(path).map(drop),
        "irrmap" => read_irrmap(path).map(drop),
        // As the fuzz target: no folder for external buffers.
        "gltf_scene" => parse_gltf_scene(&source, &bytes, None).map(drop),
        _ => unreachable!("unknown target {target}"),
    };
    r.map_err(|e| e.to_string())
}

/// The files of a folder, sorted (none when it does not exist).
fn files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.file_name()
                            .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn fuzz_inputs_give_a_result_never_a_panic() {
    let no_meshes = Path::new("/nonexistent/hofcr-fuzz");
    let mut failures = Vec::new();
    let mut seen = 0;
    for target in TARGETS {
        for path in files(&root().join("tests/data/fuzz").join(target), "") {
            seen += 1;
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let outcome = catch_unwind(AssertUnwindSafe(|| read(target, &path, no_meshes)));
            let expected = KNOWN_BAD
                .iter()
                .find(|(t, n, _)| *t == target && *n == name)
                .map(|(_, _, m)| *m);
            match (outcome, expected) {
                (Err(_), _) => failures.push(format!("{target}/{name}: panicked")),
                (Ok(Ok(())), Some(m)) => {
                    failures.push(format!("{target}/{name}: read Ok, expected an error '{m}'"))
                }
                (Ok(Err(e)), Some(m)) if !e.contains(m) => {
                    failures.push(format!("{target}/{name}: error '{e}' does not say '{m}'"))
                }
                _ => {}
            }
        }
    }
    for (t, n, _) in KNOWN_BAD {
        if !root().join("tests/data/fuzz").join(t).join(n).is_file() {
            failures.push(format!("{t}/{n}: listed in KNOWN_BAD but missing"));
        }
    }
    assert!(seen >= KNOWN_BAD.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fuzz_seeds_read_back() {
    let scenes = root().join("scenes");
    let mut failures = Vec::new();
    for target in TARGETS {
        let seeds = files(&root().join("fuzz/corpus").join(target), "seed-");
        assert!(!seeds.is_empty(), "no seeds for {target}");
        for path in seeds {
            if let Err(e) = read(target, &path, &scenes) {
                failures.push(format!("{}: {e}", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
