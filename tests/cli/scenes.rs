//! Scene files baked from outside: the CSV's `object` column on TOML scenes (named objects,
//! an instanced mesh).

use crate::common;

use common::{hofcr, stderr, write};

/// Bakes `scene` to a CSV with the dense solver (exact, quick on a few triangles) and
/// returns the CSV's text.
fn bake_csv(scene: &std::path::Path, csv: &std::path::Path) -> String {
    let o = hofcr(&[
        "bake",
        scene.to_str().unwrap(),
        "--solver",
        "dense",
        "--visibility",
        "exact",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(csv).unwrap()
}

/// A TOML scene of a named floor, a mesh placed twice without names and a light: each row
/// names its object, the two instances are told apart, and (object, vertex) is unique.
#[test]
fn toml_rows_name_their_objects_and_instances() {
    let _heap = super::examples::heap_shared();
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "statue.obj",
        "v 0 0 0.1\nv 0.2 0 0.1\nv 0 0.2 0.1\nv 9 9 9\nf 1 2 3\n",
    );
    let toml = write(
        dir.path(),
        "room.toml",
        "[[object]]\nname = \"floor\"\n\
         rectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 2 }\n\n\
         [[object]]\nmesh = \"statue.obj\"\n\n\
         [[object]]\nmesh = \"statue.obj\"\ntranslate = [0.5, 0, 0]\n\n\
         [[light]]\nname = \"lamp, north\"\ncorner = [-0.25, -0.25, 1]\n\
         edge_u = [0, 0.5, 0]\nedge_v = [0.5, 0, 0]\nemittance = [5, 5, 5]\n",
    );
    let text = bake_csv(&toml, &dir.path().join("room.csv"));
    assert!(text.lines().next().unwrap().ends_with(",rad_b,object"));
    let rows = common::vertex_csv_rows(&text);
    let objects: Vec<&str> = rows.iter().map(|r| r.1.as_deref().unwrap()).collect();
    let expect: Vec<&str> = [
        ("floor", 9),
        ("statue#1", 4),
        ("statue#2", 4),
        ("lamp, north", 4),
    ]
    .iter()
    .flat_map(|&(n, k)| std::iter::repeat_n(n, k))
    .collect();
    assert_eq!(objects, expect);
    // The vertex column restarts per object; (object, vertex) does not repeat.
    let keys: std::collections::BTreeSet<(&str, u64)> = rows
        .iter()
        .zip(&objects)
        .map(|(r, o)| (*o, r.0[0] as u64))
        .collect();
    assert_eq!(keys.len(), rows.len());
    // The instances' rows differ by their translation; vertex 3 is unused in both.
    let statue: Vec<&Vec<f64>> = rows[9..17].iter().map(|r| &r.0).collect();
    assert_eq!(statue[0][1..4], [0.0, 0.0, 0.1]);
    assert_eq!(statue[4][1..4], [0.5, 0.0, 0.1]);
    assert_eq!(statue[3][1..4], [9.0, 9.0, 9.0]);
    assert!(statue[0][7] > 0.0, "the statue is lit: {:?}", statue[0]);
    // The comma in the light's name is quoted.
    assert!(text.ends_with(",\"lamp, north\"\n"), "{text}");
}
