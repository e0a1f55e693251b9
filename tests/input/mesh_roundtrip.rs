//! A random valid mesh written as OBJ and as PLY by our own writers loads back identical.

use glam::Vec3;
use hofcr::error::Source;
use hofcr::mesh::{
    Material, Mesh, MeshParts, PlyEncoding, Rgb, read_obj, read_ply, write_obj, write_ply,
};
use proptest::prelude::*;

fn mesh_strategy() -> impl Strategy<Value = MeshParts> {
    (4usize..40, 1usize..4).prop_flat_map(|(nv, nm)| {
        let positions = prop::collection::vec(
            prop::array::uniform3(-1000.0f32..1000.0).prop_map(Vec3::from),
            nv,
        );
        let tris = prop::collection::vec((0..nv as u32, 0..nv as u32, 0..nv as u32), nm..3 * nv);
        let mats = prop::collection::vec(
            (
                prop::array::uniform3(0.0f32..0.999),
                prop::array::uniform3(0.0f32..100.0),
            ),
            nm,
        );
        (positions, tris, mats).prop_map(move |(positions, tris, mats)| {
            // A ring of triangles uses every vertex; random ones with distinct corners follow.
            let n = nv as u32;
            let mut triangles: Vec<[u32; 3]> =
                (0..n).map(|i| [i, (i + 1) % n, (i + 2) % n]).collect();
            triangles.extend(
                tris.iter()
                    .filter(|&&(a, b, c)| a != b && b != c && a != c)
                    .map(|&(a, b, c)| [a, b, c]),
            );
            MeshParts {
                name: "random".into(),
                triangle_materials: (0..triangles.len()).map(|i| (i % nm) as u32).collect(),
                positions,
                triangles,
                materials: mats
                    .iter()
                    .enumerate()
                    .map(|(i, (r, e))| Material {
                        name: format!("m{i}"),
                        reflectance: Rgb(*r),
                        emittance: Rgb(*e),
                    })
                    .collect(),
                vertex_reflectance: None,
            }
        })
    })
}

/// Keeps only meshes whose every vertex and material is used and none of whose triangles
/// is degenerate, so that the files describe exactly the same mesh.
fn valid(parts: MeshParts) -> Option<Mesh> {
    let m = Mesh::new(&Source("gen".into()), parts).ok()?;
    let mut used = vec![false; m.vertex_count()];
    for &v in m.triangles().iter().flatten() {
        used[v as usize] = true;
    }
    let mats_used = (0..m.materials().len() as u32).all(|k| m.triangle_materials().contains(&k));
    (m.degenerate_dropped() == 0 && used.iter().all(|&u| u) && mats_used).then_some(m)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn obj_round_trip(parts in mesh_strategy()) {
        let mesh = valid(parts);
        prop_assume!(mesh.is_some());
        let mesh = mesh.unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.obj");
        write_obj(&p, &mesh).unwrap();
        let back = read_obj(&p).unwrap();
        prop_assert_eq!(back.objects.len(), 1);
        let (m, map) = &back.objects[0];
        prop_assert_eq!(m, &mesh);
        prop_assert_eq!(map.clone(), (0..mesh.vertex_count() as u32).collect::<Vec<_>>());
    }

    #[test]
    fn ply_round_trip(parts in mesh_strategy(), enc in 0usize..3) {
        let mesh = valid(parts);
        prop_assume!(mesh.is_some());
        let mesh = mesh.unwrap();
        let encoding = [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian][enc];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.ply");
        write_ply(&p, &mesh, encoding).unwrap();
        let (m, _) = read_ply(&p).unwrap();
        prop_assert_eq!(m.positions(), mesh.positions());
        prop_assert_eq!(m.triangles(), mesh.triangles());
    }
}
