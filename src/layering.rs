//! The layering of `docs/ARCHITECTURE.md`, checked: every `crate::…` path in the code of
//! `src/**/*.rs` (not in comments, strings or `#[cfg(test)]` modules) names a module at or
//! below its own layer, so that data flows one way and no module imports one above it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The layers, lowest first; a module may import its own layer's leaf modules only where
/// the layer says so (the leaves), else only lower layers. `display` and `reference` share
/// a layer and may not import each other.
const LAYERS: &[&[&str]] = &[
    &[
        "error",
        "output",
        "storage",
        "heap",
        "prefetch",
        "rgb",
        "sampling",
        "container",
    ],
    &["mesh"],
    &["cluster"],
    &["model"],
    &["basis"],
    &["visibility"],
    &["transport"],
    &["oracle"],
    &["solver"],
    &["solution"],
    &["final_gather"],
    &["display", "reference"],
    &["bake"],
];

/// The layer of a top-level module (None for the crate root and unknown modules).
fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The top-level module a file of `src/` belongs to: its first path component (the file
/// stem for a top-level file); "bin" for the binaries, "lib" for the crate root.
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap_or(file);
    let first = rel
        .components()
        .next()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .unwrap_or_default();
    first.strip_suffix(".rs").unwrap_or(&first).to_string()
}

/// `text` without comments, string and char literals, and `#[cfg(test)]` items (a module
/// block or a single item), so only the code that is compiled into the library remains.
fn code_of(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('x' or '\n'); lifetimes ('a) have no closing quote there.
            i += 2;
            while i < b.len() && b[i] != b'\'' {
                i += 1;
            }
            i += 1;
        } else if b[i..].starts_with(b"#[cfg(test)]") {
            i = skip_item(b, i + "#[cfg(test)]".len());
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// The index after the item that starts at `i`: through its `;` or its balanced `{…}`.
fn skip_item(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && b[i] != b'{' && b[i] != b';' {
        i += 1;
    }
    if i < b.len() && b[i] == b';' {
        return i + 1;
    }
    let mut depth = 0;
    while i < b.len() {
        match b[i] {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    return i + 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    i
}

/// The top-level modules `code` names by `crate::name` or `use crate::{name, …}`.
fn imports(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    for (at, _) in code.match_indices("crate::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        let rest = code[at + "crate::".len()..].trim_start();
        if let Some(group) = rest.strip_prefix('{') {
            // The top-level names of the group, at brace depth 0.
            let mut depth = 0;
            let mut start = true;
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && !c.is_whitespace() => {
                        start = false;
                        let name = ident(&group[k..]);
                        if !name.is_empty() {
                            out.insert(name);
                        }
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident(rest);
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// The imports of `module`'s `code` that go against the layering, as messages.
fn violations(module: &str, code: &str) -> Vec<String> {
    let Some(own) = layer(module) else {
        return Vec::new();
    };
    imports(code)
        .into_iter()
        .filter(|name| name != module)
        .filter_map(|name| match layer(&name) {
            // Leaves may use each other; every other layer only what lies below it.
            Some(l) if l < own || (l == 0 && own == 0) => None,
            Some(_) => Some(format!(
                "{module} imports crate::{name}, which is not below it"
            )),
            None => None,
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_import_points_down_the_pipeline() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    assert!(
        files.len() > 50,
        "found only {} files under src",
        files.len()
    );
    let mut all = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for v in violations(&module_of(&src, f), &code_of(&text)) {
            all.push(format!("{}: {v}", f.display()));
        }
    }
    assert!(all.is_empty(), "layering violations:\n{}", all.join("\n"));
}

#[test]
fn the_check_sees_a_back_arrow_and_ignores_comments_and_tests() {
    // A reintroduced `use crate::display` in the solver fails.
    let code = code_of("use crate::display::IrradianceMap;\nfn f() {}\n");
    assert_eq!(violations("solver", &code).len(), 1);
    let grouped = code_of("use crate::{basis::Basis, solution::{IrradianceMap, Probe}};\n");
    assert_eq!(
        violations("solver", &grouped),
        ["solver imports crate::solution, which is not below it"]
    );
    // Siblings do not import each other.
    assert_eq!(
        violations("reference", &code_of("use crate::display::render;")).len(),
        1
    );
    // Downward imports, comments, strings and test modules are fine.
    let fine = code_of(
        "use crate::mesh::Scene; // crate::display\n/// [`crate::display::Image`]\n\
         const S: &str = \"crate::display\";\n#[cfg(test)]\nmod tests { use crate::display::render; }\n",
    );
    assert!(violations("solver", &fine).is_empty());
    assert_eq!(
        module_of(Path::new("src"), Path::new("src/solver/element/data.rs")),
        "solver"
    );
    assert_eq!(module_of(Path::new("src"), Path::new("src/rgb.rs")), "rgb");
}
