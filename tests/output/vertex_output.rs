//! The per-vertex table and the CSV files of `docs/CLI.md`.

use crate::common;

use common::write;
use hofcr::error::Source;
use hofcr::mesh::{Rgb, load_scene};
use hofcr::solution::{
    ExtraColumns, OBJECT_COLUMN, Probe, STANDARD_ERROR_COLUMNS, VERTEX_CSV_HEADER, VertexTable,
    csv_field, default_probes_out, parse_probes, read_probes, write_probe_csv, write_vertex_csv,
};

#[test]
fn rows_follow_file_order_per_instance_with_unused_vertices() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "quad.obj",
        "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\no a\nf 2 3 4\no b\nf 2 4 5\n",
    );
    let toml = write(
        dir.path(),
        "s.toml",
        "[[object]]\nmesh = \"quad.obj\"\n\n[[object]]\nmesh = \"quad.obj\"\ntranslate = [0, 0, 5]\n",
    );
    let scene = load_scene(toml.to_str().unwrap()).unwrap();
    let table = VertexTable::new(&scene);
    assert_eq!(table.len(), 10, "two blocks of five vertices");
    let idx: Vec<u32> = table.rows().iter().map(|r| r.index).collect();
    assert_eq!(idx, vec![0, 1, 2, 3, 4, 0, 1, 2, 3, 4]);
    let r0 = &table.rows()[0];
    assert!(r0.is_unused() && r0.position.to_array() == [9.0, 9.0, 9.0]);
    // Vertex 1 (0,0,0) is shared by both objects: both faces are adjacent.
    let r1 = &table.rows()[1];
    assert_eq!(table.faces_of(r1).len(), 2);
    assert!((r1.normal - glam::Vec3::Z).length() < 1e-6);
    assert_eq!(table.rows()[6].position.to_array(), [0.0, 0.0, 5.0]);
    assert_eq!(table.rows()[5].position.to_array(), [9.0, 9.0, 14.0]);
    // Grey default material.
    assert_eq!(r1.reflectance.0, [0.5; 3]);

    let csv = dir.path().join("out.csv");
    let irr: Vec<Rgb> = (0..table.len()).map(|i| Rgb::splat(i as f32)).collect();
    let se = vec![Rgb::splat(0.25); table.len()];
    write_vertex_csv(
        &csv,
        &table,
        &irr,
        Some(ExtraColumns {
            names: STANDARD_ERROR_COLUMNS,
            values: &se,
        }),
    )
    .unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        format!("{VERTEX_CSV_HEADER},irr_se_r,irr_se_g,irr_se_b,{OBJECT_COLUMN}")
    );
    assert_eq!(lines.len(), 11);
    // The two unnamed objects place the same file: both are `quad`, numbered.
    assert_eq!(lines[1], "0,9,9,9,0,0,0,0,0,0,0,0,0,0,0,0,quad#1");
    // Row 2: irr = 2, rad = 0 + 0.5 × 2 = 1.
    assert_eq!(lines[3], "2,1,0,0,0,0,1,2,2,2,1,1,1,0.25,0.25,0.25,quad#1");
    assert!(lines[6].starts_with("0,9,9,14,") && lines[6].ends_with(",quad#2"));
    // Without extra columns the object is still the last column.
    write_vertex_csv(&csv, &table, &irr, None).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with(&format!("{VERTEX_CSV_HEADER},{OBJECT_COLUMN}\n0,")));
    assert!(text.lines().nth(10).unwrap().ends_with(",4.5,quad#2"));
}

#[test]
fn object_names_are_unique_and_quoted_where_csv_needs_it() {
    assert_eq!(csv_field("statue#1"), "statue#1");
    assert_eq!(csv_field("a,b"), "\"a,b\"");
    assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "tri.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    // Names that repeat are numbered in file order; a number another object already has
    // as its own name is skipped; unique names stay as they are.
    let toml = write(
        dir.path(),
        "s.toml",
        "[[object]]\nname = \"a\"\nmesh = \"tri.obj\"\n\n\
         [[object]]\nname = \"a#1\"\nmesh = \"tri.obj\"\ntranslate = [0, 0, 1]\n\n\
         [[object]]\nname = \"a\"\nmesh = \"tri.obj\"\ntranslate = [0, 0, 2]\n\n\
         [[object]]\nname = \"wall, \\\"north\\\"\"\nmesh = \"tri.obj\"\ntranslate = [0, 0, 3]\n",
    );
    let scene = load_scene(toml.to_str().unwrap()).unwrap();
    let names: Vec<&str> = scene.blocks.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["a#2", "a#1", "a#3", "wall, \"north\""]);
    let table = VertexTable::new(&scene);
    let csv = dir.path().join("o.csv");
    write_vertex_csv(&csv, &table, &vec![Rgb::ZERO; table.len()], None).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = common::vertex_csv_rows(&text);
    let objects: Vec<&str> = rows.iter().map(|r| r.1.as_deref().unwrap()).collect();
    assert_eq!(objects[..4], ["a#2", "a#2", "a#2", "a#1"]);
    assert_eq!(objects[11], "wall, \"north\"");
    assert!(text.ends_with(",\"wall, \"\"north\"\"\"\n"), "{text}");
    assert!(rows.iter().all(|r| r.0.len() == 13));
}

#[test]
fn crease_vertices_average_face_normals_and_colours_come_from_vertices() {
    let s = load_scene("builtin:furnace").unwrap();
    let t = VertexTable::new(&s);
    // Corner (0,0,0) of the inward box: normal along (1,1,1)/√3.
    let corner = t
        .rows()
        .iter()
        .find(|r| r.position.length() < 1e-6)
        .unwrap();
    let expect = glam::Vec3::ONE.normalize();
    assert!(
        (corner.normal - expect).length() < 1e-5,
        "{}",
        corner.normal
    );
    assert_eq!(corner.emittance.0, [1.0; 3]);
    assert_eq!(
        corner.radiosity(Rgb::splat(2.0)).0,
        [2.0; 3],
        "b = e + ρE = 1 + 0.5·2"
    );

    let dir = tempfile::tempdir().unwrap();
    let ply = write(
        dir.path(),
        "c.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n",
    );
    let s = load_scene(ply.to_str().unwrap()).unwrap();
    let t = VertexTable::new(&s);
    assert_eq!(t.rows()[0].reflectance.0, [0.95, 0.0, 0.0]);
    assert_eq!(t.rows()[1].reflectance.0, [0.0, 0.95, 0.0]);
}

#[test]
fn probes_parse_and_write() {
    let src = Source("p.csv".into());
    let p = parse_probes(&src, "x,y,z,nx,ny,nz\n0,0,1,0,0,2\n\n1,2,3,1,0,0\n").unwrap();
    assert_eq!(p.len(), 2);
    assert_eq!(p[0].normal.to_array(), [0.0, 0.0, 1.0]);
    let e = parse_probes(&src, "x,y,z\n").unwrap_err().to_string();
    assert!(e.starts_with("p.csv:1:"), "{e}");
    let e = parse_probes(&src, "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0,0,zero,0,0,1\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("p.csv:3:") && e.contains("'zero'"), "{e}");
    let e = parse_probes(&src, "x,y,z,nx,ny,nz\n0,0,0,0,0,0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-zero"), "{e}");
    let e = parse_probes(&src, "x,y,z,nx,ny,nz\n0,0,0,1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("6 values"), "{e}");

    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "p.csv", "x,y,z,nx,ny,nz\n0.5,0.5,0,0,0,1\n");
    let probes = read_probes(&input).unwrap();
    let out = default_probes_out(&input);
    assert_eq!(out.file_name().unwrap(), "p.out.csv");
    let probe = Probe { ..probes[0] };
    write_probe_csv(&out, &[probe], &[Rgb([1.0, 2.0, 3.0])], None).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text,
        "probe,x,y,z,nx,ny,nz,irr_r,irr_g,irr_b\n0,0.5,0.5,0,0,0,1,1,2,3\n"
    );
    assert!(write_probe_csv(&out, &[probe], &[], None).is_err());
}
