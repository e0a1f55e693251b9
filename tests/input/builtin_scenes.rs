//! The built-in scenes of `docs/VALIDATION.md` "Scenes": counts, areas, closure, emitted power, and the
//! sculpture sampling one fixed surface at any size.

use hofcr::error::Source;
use hofcr::mesh::{Mesh, load_scene, sculpture_surface};
use std::collections::BTreeMap;

/// Directed-edge counts: a closed, consistently wound mesh has every undirected edge twice,
/// once in each direction.
fn assert_closed_and_consistent(m: &Mesh) {
    let mut edges: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    for t in m.triangles() {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &edges {
        assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
        assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} is a boundary");
    }
}

fn signed_volume(m: &Mesh) -> f64 {
    (0..m.triangle_count())
        .map(|t| {
            let [a, b, c] = m.corners(t).map(|p| p.as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[test]
fn furnace_is_a_closed_inward_unit_box() {
    let s = load_scene("builtin:furnace").unwrap();
    assert_eq!(s.instances.len(), 1, "one top-level element");
    let m = &s.models[0].mesh;
    assert_eq!(m.triangle_count(), 192);
    assert_closed_and_consistent(m);
    assert!((s.total_area() - 6.0).abs() < 1e-9);
    // Faces point inward: the signed volume is negative.
    assert!((signed_volume(m) + 1.0).abs() < 1e-9);
    assert_eq!(s.emitted_power(), [6.0; 3].map(|v: f64| v));
    assert!(s.warnings.is_empty());
}

#[test]
fn plates_are_two_unit_squares_facing_each_other() {
    let s = load_scene("builtin:plates").unwrap();
    assert_eq!(s.instances.len(), 2);
    assert!((s.total_area() - 2.0).abs() < 1e-9);
    let rx = s.world_area_vector(&s.instances[0], 0);
    let em = s.world_area_vector(&s.instances[1], 0);
    assert!(rx.z > 0.0 && em.z < 0.0);
    let p = s.emitted_power();
    assert!((p[0] - 1.0).abs() < 1e-9);
    assert_eq!(s.max_reflectance(), 0.0);
}

#[test]
fn cornell_box_has_the_published_geometry() {
    let s = load_scene("builtin:cornell").unwrap();
    assert_eq!(s.instances.len(), 8);
    assert_eq!(s.triangle_count(), 5 * 512 + 2 * 5 * 128 + 32);
    // The light: 130 mm × 105 mm, emitting π (17, 12, 4).
    let a = 0.130 * 0.105;
    let p = s.emitted_power();
    let pi = std::f64::consts::PI;
    for (c, l) in [17.0, 12.0, 4.0].iter().enumerate() {
        assert!((p[c] - a * pi * l).abs() < 1e-5, "{p:?}");
    }
    let b = s.bounds();
    assert!((b.max.x - 0.556).abs() < 1e-6 && (b.max.y - 0.5488).abs() < 1e-6);
    assert!((b.max.z - 0.5592).abs() < 1e-6);
    // Every room face looks into the box; every block face looks out of its block.
    let inside = glam::DVec3::new(0.278, 0.274, 0.280);
    for inst in &s.instances[..5] {
        let m = &s.model_of(inst).mesh;
        for t in 0..m.triangle_count() {
            let c = m
                .corners(t)
                .iter()
                .fold(glam::DVec3::ZERO, |a, p| a + p.as_dvec3())
                / 3.0;
            assert!(
                m.area_vector(t).dot(inside - c) > 0.0,
                "{} faces out",
                inst.name
            );
        }
    }
    for inst in &s.instances[5..7] {
        assert!(signed_volume(&s.model_of(inst).mesh) > 0.0, "{}", inst.name);
    }
    let light = &s.instances[7];
    assert!(
        s.world_area_vector(light, 0).y < 0.0,
        "the light faces down"
    );
}

#[test]
fn sculpture_room_counts_and_power() {
    let s = load_scene("builtin:sculpture").unwrap();
    assert_eq!(s.instances.len(), 5, "sculpture, three walls, light");
    let k = (100_000f64 / 12.0).sqrt().round() as usize;
    assert_eq!(s.triangle_count(), 12 * k * k + 3 * 512 + 32);
    assert!((s.emitted_power()[0] - 14.4).abs() < 1e-4);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn sculpture_samples_one_fixed_surface() {
    let src = Source("builtin:sculpture".into());
    let small = Mesh::new(&src, sculpture_surface(20_000)).unwrap();
    let large = Mesh::new(&src, sculpture_surface(120_000)).unwrap();
    assert_closed_and_consistent(&small);
    assert_closed_and_consistent(&large);
    assert!(signed_volume(&small) > 0.0, "wound outward");
    let (a, b) = (small.bounds(), large.bounds());
    let size = a.diagonal();
    assert!(
        (a.min - b.min).abs().max_element() < 0.01 * size,
        "{a:?} vs {b:?}"
    );
    assert!(
        (a.max - b.max).abs().max_element() < 0.01 * size,
        "{a:?} vs {b:?}"
    );
    let (sa, la) = (small.total_area(), large.total_area());
    assert!((sa - la).abs() < 0.01 * la, "areas {sa} vs {la}");
    // It rests above the room's floor.
    assert!(b.min.z > -0.55 && a.min.z > -0.55);
}

#[test]
fn sculpture_has_concavities() {
    // Concave somewhere: a vertex lies inside the plane of an adjacent face's neighbour —
    // measured simply: the mesh is not convex (some vertex is in front of some face plane).
    let m = Mesh::new(&Source("s".into()), sculpture_surface(3_000)).unwrap();
    let p = m.positions();
    let mut in_front = 0usize;
    for t in (0..m.triangle_count()).step_by(7) {
        let n = m.area_vector(t);
        let c = m.corners(t)[0].as_dvec3();
        in_front += p
            .iter()
            .filter(|q| (q.as_dvec3() - c).dot(n) > 1e-6)
            .count();
    }
    assert!(in_front > 1000, "{in_front}");
}
