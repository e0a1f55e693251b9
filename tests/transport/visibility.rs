//! Exact visibility against brute force over all triangles: any-hit occlusion, closest hit
//! and nearest surface point on random queries; exclusions and face keys; no self-hits
//! from 1 mm to 10 km scenes.

use glam::{DVec3, Quat, Vec3};
use hofcr::error::Source;
use hofcr::mesh::{
    Instance, Material, Mesh, MeshParts, Model, Scene, Similarity, VertexBlock, load_scene,
    sculpture_surface,
};
use hofcr::reference::{SplitMix64, surface_probes};
use hofcr::visibility::{
    ExactVisibility, Exclusion, ExclusionItem, RayCounters, SEGMENT_EPSILON, Visibility,
};
use proptest::prelude::*;
use std::sync::Arc;

/// A scene of one model placed by the given transforms (one output block each).
fn scene_of(parts: MeshParts, transforms: &[Similarity]) -> Scene {
    let mesh = Mesh::new(&Source("test".into()), parts).unwrap();
    let mut scene = Scene::default();
    let vc = mesh.vertex_count() as u32;
    let m = scene.add_model(Model {
        mesh: Arc::new(mesh),
        source: Source("test".into()),
        source_vertices: None,
    });
    for (i, t) in transforms.iter().enumerate() {
        scene.blocks.push(VertexBlock {
            name: format!("i{i}"),
            source: Source("test".into()),
            vertex_count: vc,
            unused: Vec::new(),
        });
        scene.instances.push(Instance {
            name: format!("i{i}"),
            model: m,
            transform: *t,
            material_override: None,
            block: i as u32,
        });
    }
    scene
}

/// All placed triangles in f64, in (instance, face) order.
fn world_triangles(scene: &Scene) -> Vec<(u32, u32, [DVec3; 3])> {
    let mut out = Vec::new();
    for (i, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.model_of(inst).mesh;
        for f in 0..mesh.triangle_count() {
            let c = mesh.corners(f).map(|p| inst.transform.point(p).as_dvec3());
            out.push((i as u32, f as u32, c));
        }
    }
    out
}

/// Brute-force segment–triangle test in f64 with a margin: Some(true) clearly crossing,
/// Some(false) clearly not, None when within `margin` of an edge or an end.
fn crosses(o: DVec3, d: DVec3, c: &[DVec3; 3], margin: f64) -> Option<bool> {
    let e1 = c[1] - c[0];
    let e2 = c[2] - c[0];
    let n = e1.cross(e2);
    let denom = n.dot(d);
    let scale = n.length() * d.length();
    if denom.abs() <= 1e-9 * scale {
        // Parallel: only coplanar segments could touch; call it ambiguous if near the plane.
        return if (n.dot(o - c[0])).abs() <= margin * n.length() * (1.0 + d.length()) {
            None
        } else {
            Some(false)
        };
    }
    let t = n.dot(c[0] - o) / denom;
    let p = o + t * d;
    // Barycentrics by areas.
    let area = n.length();
    let w1 = (p - c[0]).cross(c[2] - c[0]).dot(n) / (area * area);
    let w2 = (c[1] - c[0]).cross(p - c[0]).dot(n) / (area * area);
    let w0 = 1.0 - w1 - w2;
    let inside = w0.min(w1).min(w2);
    let t_in = t.min(1.0 - t);
    if inside > margin && t_in > margin {
        Some(true)
    } else if inside < -margin || t_in < -margin {
        Some(false)
    } else {
        None
    }
}

fn sculpture_scene(n: usize) -> Scene {
    scene_of(
        sculpture_surface(n),
        &[
            Similarity::IDENTITY,
            Similarity::new(
                Quat::from_rotation_z(0.7) * Quat::from_rotation_x(0.3),
                0.6,
                Vec3::new(0.9, 0.2, 0.1),
            )
            .unwrap(),
        ],
    )
}

fn random_point(rng: &mut SplitMix64, lo: Vec3, hi: Vec3) -> Vec3 {
    let u = Vec3::new(
        rng.next_f64() as f32,
        rng.next_f64() as f32,
        rng.next_f64() as f32,
    );
    lo + u * (hi - lo)
}

/// What each property test starts from: the two-instance sculpture, its BVH, the brute-force
/// triangle list, a generator and counters.
struct Fixture {
    scene: Scene,
    vis: ExactVisibility,
    tris: Vec<(u32, u32, [DVec3; 3])>,
    rng: SplitMix64,
    rc: RayCounters,
}

fn fixture(seed: u64, stream: u64) -> Fixture {
    let scene = sculpture_scene(600);
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let tris = world_triangles(&scene);
    Fixture {
        scene,
        vis,
        tris,
        rng: SplitMix64::for_point(seed, stream, 0),
        rc: RayCounters::default(),
    }
}

proptest! {
    // A fixed seed: the same cases every run (the suite is deterministic); 48 cases × 30–40
    // queries each.
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Any-hit occlusion agrees with brute force wherever brute force is unambiguous.
    #[test]
    fn occlusion_matches_brute_force(seed in any::<u64>()) {
        let Fixture { scene, vis, tris, mut rng, mut rc } = fixture(seed, 9);
        let b = scene.bounds();
        let (lo, hi) = (b.min - 0.2, b.max + 0.2);
        for _ in 0..40 {
            let x = random_point(&mut rng, lo, hi);
            let y = random_point(&mut rng, lo, hi);
            let (o, d) = (x.as_dvec3(), (y - x).as_dvec3());
            let verdicts: Vec<Option<bool>> = tris.iter().map(|t| crosses(o, d, &t.2, 1e-4)).collect();
            let got = vis.occluded(x, y, &Exclusion::NONE, &mut rc);
            if verdicts.contains(&Some(true)) {
                prop_assert!(got, "missed an occluder on {x} -> {y}");
            } else if verdicts.iter().all(|v| *v == Some(false)) {
                prop_assert!(!got, "phantom occluder on {x} -> {y}");
            }
            prop_assert_eq!(vis.transmittance(x, y, &Exclusion::NONE, &mut rc), if got { 0.0 } else { 1.0 });
        }
        prop_assert!(rc.rays == 80 && rc.node_tests > 0);
    }

    /// The closest hit is brute force's nearest crossing.
    #[test]
    fn closest_hit_matches_brute_force(seed in any::<u64>()) {
        let Fixture { scene, vis, tris, mut rng, mut rc } = fixture(seed, 10);
        let b = scene.bounds();
        for _ in 0..40 {
            let x = random_point(&mut rng, b.min - 0.3, b.max + 0.3);
            let y = random_point(&mut rng, b.min, b.max);
            let dir = (y - x) * 3.0;
            let (o, d) = (x.as_dvec3(), dir.as_dvec3());
            // Brute force over t in (0, ∞): scale the direction so the segment is long.
            let far = d * 1e3;
            let mut best: Option<(f64, u32, u32)> = None;
            let mut ambiguous = false;
            for (i, f, c) in &tris {
                match crosses(o, far, c, 1e-5) {
                    Some(true) => {
                        let n = (c[1] - c[0]).cross(c[2] - c[0]);
                        let t = n.dot(c[0] - o) / n.dot(d);
                        if best.is_none_or(|b| t < b.0) {
                            best = Some((t, *i, *f));
                        }
                    }
                    None => ambiguous = true,
                    Some(false) => {}
                }
            }
            if ambiguous {
                continue;
            }
            let hit = vis.closest_hit(x, dir, f32::INFINITY, &Exclusion::NONE, &mut rc);
            match (best, hit) {
                (None, None) => {}
                (Some((t, i, f)), Some(h)) => {
                    prop_assert!((f64::from(h.t) - t).abs() <= 1e-4 * t.max(1.0), "t {} vs {t}", h.t);
                    prop_assert!((h.instance, h.face) == (i, f) || (f64::from(h.t) - t).abs() <= 1e-6 * t.max(1.0));
                    let s: f32 = h.barycentrics.iter().sum();
                    prop_assert!((s - 1.0).abs() < 1e-5 && h.barycentrics.iter().all(|w| (0.0..=1.0).contains(w)));
                }
                (b, h) => prop_assert!(false, "brute force {b:?}, BVH {h:?}"),
            }
        }
    }

    /// The nearest surface point is brute force's, with ties to the lowest (instance, face).
    #[test]
    fn nearest_point_matches_brute_force(seed in any::<u64>()) {
        let Fixture { scene, vis, tris, mut rng, mut rc } = fixture(seed, 11);
        let b = scene.bounds();
        for _ in 0..30 {
            let p = random_point(&mut rng, b.min - 0.5, b.max + 0.5);
            let pd = p.as_dvec3();
            let mut d: Vec<(f64, u32, u32)> = tris
                .iter()
                .map(|(i, f, c)| (point_triangle_distance(pd, c), *i, *f))
                .collect();
            d.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
            let got = vis.nearest_point(p, &mut rc).unwrap();
            // Within the tie slack (1e-6 relative plus 1e-7 of the scene diagonal).
            prop_assert!((got.distance - d[0].0).abs() <= 1e-6 * d[0].0 + 1e-6, "{got:?} vs {:?} at {p}", &d[..3]);
            prop_assert!((got.point.as_dvec3() - pd).length() - got.distance <= 1e-5);
            if d[1].0 > d[0].0 * (1.0 + 1e-4) + 1e-6 {
                prop_assert_eq!((got.instance, got.face), (d[0].1, d[0].2));
            }
        }
    }
}

/// Point–triangle distance in f64 by a different route than the library's: the projection
/// when it falls inside, else the nearest of the three edge segments.
fn point_triangle_distance(p: DVec3, c: &[DVec3; 3]) -> f64 {
    let n = (c[1] - c[0]).cross(c[2] - c[0]);
    let nn = n.dot(n);
    let q = p - n * (n.dot(p - c[0]) / nn);
    let inside = (0..3).all(|k| (c[(k + 1) % 3] - c[k]).cross(q - c[k]).dot(n) >= 0.0);
    if inside {
        return (p - q).length();
    }
    (0..3)
        .map(|k| {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            let t = ((p - a).dot(b - a) / (b - a).dot(b - a)).clamp(0.0, 1.0);
            (p - (a + t * (b - a))).length()
        })
        .fold(f64::INFINITY, f64::min)
}

fn two_parallel_squares() -> MeshParts {
    // Square A at z = 0 and square B at z = 1, two triangles each.
    let p = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    let t = vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]];
    MeshParts {
        name: "squares".into(),
        triangle_materials: vec![0; 4],
        positions: p,
        triangles: t,
        materials: vec![Material::default_grey()],
        vertex_reflectance: None,
    }
}

#[test]
fn exclusion_and_face_keys() {
    let shifted = Similarity::new(Quat::IDENTITY, 1.0, Vec3::new(0.0, 0.0, 2.0)).unwrap();
    let scene = scene_of(two_parallel_squares(), &[Similarity::IDENTITY, shifted]);
    let mut rc = RayCounters::default();
    let (x, y) = (Vec3::new(0.3, 0.6, -0.5), Vec3::new(0.3, 0.6, 3.5));
    // Faces crossed: instance 0 faces 1 (z = 0) and 3 (z = 1); instance 1 faces 1 and 3.
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let dynvis: &dyn Visibility = &vis;
    assert_eq!(dynvis.transmittance(x, y, &Exclusion::NONE, &mut rc), 0.0);
    let own = |i: u32, keys: std::ops::Range<u32>| ExclusionItem { instance: i, keys };
    assert!(vis.occluded(x, y, &Exclusion::two(own(0, 0..4), own(1, 1..2)), &mut rc));
    assert!(!vis.occluded(x, y, &Exclusion::two(own(0, 0..4), own(1, 1..4)), &mut rc));
    // Face keys reorder which range names which face: key of face f = 3 − f.
    let keys = vec![vec![3, 2, 1, 0]];
    let vis = ExactVisibility::build(&scene, Some(&keys)).unwrap();
    // Faces 1 and 3 of instance 0 have keys 2 and 0.
    let blocked = |e: &Exclusion, rc: &mut RayCounters| vis.occluded(x, y, e, rc);
    assert!(blocked(
        &Exclusion::two(own(0, 0..1), own(1, 0..4)),
        &mut rc
    ));
    assert!(!blocked(
        &Exclusion::two(own(0, 0..3), own(1, 0..4)),
        &mut rc
    ));
    // Bad key tables are errors, not panics.
    assert!(ExactVisibility::build(&scene, Some(&[vec![0, 1]])).is_err());
    assert!(ExactVisibility::build(&scene, Some(&[])).is_err());
    // The hit's side and barycentrics: from below, instance 0's square A (facing +z) is
    // met from the back.
    let h = vis
        .closest_hit(x, y - x, 1.0, &Exclusion::NONE, &mut rc)
        .unwrap();
    assert_eq!((h.instance, h.face), (0, 1));
    assert!(!h.front);
    assert!((h.t - 0.125).abs() < 1e-6);
}

#[test]
fn segments_are_open_and_end_points_on_surfaces_do_not_block() {
    let scene = scene_of(two_parallel_squares(), &[Similarity::IDENTITY]);
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let mut rc = RayCounters::default();
    // From a point on square A to a point on square B: nothing in between.
    let (x, y) = (Vec3::new(0.3, 0.3, 0.0), Vec3::new(0.7, 0.2, 1.0));
    assert!(!vis.occluded(x, y, &Exclusion::NONE, &mut rc));
    // A segment ending just short of a surface is not blocked by it.
    let short = Vec3::new(0.5, 0.5, 1.0 - 4.0 * SEGMENT_EPSILON);
    assert!(!vis.occluded(Vec3::new(0.5, 0.5, 0.5), short, &Exclusion::NONE, &mut rc));
    // Degenerate and non-finite queries do not panic and block nothing.
    assert!(!vis.occluded(x, x, &Exclusion::NONE, &mut rc));
    assert!(
        vis.closest_hit(x, Vec3::ZERO, 1.0, &Exclusion::NONE, &mut rc)
            .is_none()
    );
    assert!(
        vis.closest_hit(Vec3::NAN, Vec3::Z, 1.0, &Exclusion::NONE, &mut rc)
            .is_none()
    );
    assert!(vis.nearest_point(Vec3::NAN, &mut rc).is_none());
    // An empty scene blocks nothing.
    let empty = ExactVisibility::build(&Scene::default(), None).unwrap();
    assert!(!empty.occluded(x, y, &Exclusion::NONE, &mut rc));
    assert!(empty.nearest_point(x, &mut rc).is_none());
}

#[test]
fn nearest_point_ties_go_to_the_lowest_index() {
    // Two coincident copies: every query ties; instance 0 wins. On the shared diagonal of
    // square A, face 0 wins over face 1.
    let scene = scene_of(
        two_parallel_squares(),
        &[Similarity::IDENTITY, Similarity::IDENTITY],
    );
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let mut rc = RayCounters::default();
    let np = vis
        .nearest_point(Vec3::new(0.4, 0.4, -0.3), &mut rc)
        .unwrap();
    assert_eq!((np.instance, np.face), (0, 0));
    assert!((np.distance - 0.3).abs() < 1e-6);
    let np = vis
        .nearest_point(Vec3::new(0.2, 0.7, 0.1), &mut rc)
        .unwrap();
    assert_eq!((np.instance, np.face), (0, 1));
}

/// Rays leaving a surface point (through `offset_origin`) into its front hemisphere never
/// hit their own triangle, with no exclusion and however grazing, at 1 mm, 1 m and 10 km scales.
#[test]
fn no_self_hits_at_any_scale() {
    for scale in [1e-3f32, 1.0, 1e4] {
        let t =
            Similarity::new(Quat::from_rotation_y(0.4), scale, Vec3::splat(3.0 * scale)).unwrap();
        let scene = scene_of(sculpture_surface(3000), &[t]);
        let vis = ExactVisibility::build(&scene, None).unwrap();
        let mut rng = SplitMix64::for_point(1, 12, 0);
        let mut rc = RayCounters::default();
        let mut self_hits = 0;
        let mut rays = 0;
        for p in surface_probes(&scene, 3000, 5) {
            let np = vis.nearest_point(p.position, &mut rc).unwrap();
            let n = p.normal;
            // A direction in the front hemisphere, half of them grazing.
            let mut d = random_point(&mut rng, Vec3::splat(-1.0), Vec3::ONE);
            if d.dot(n) < 0.0 {
                d -= 2.0 * d.dot(n) * n;
            }
            let d = d.normalize_or(n);
            let d = if rays % 2 == 0 {
                d
            } else {
                (d - 0.999 * d.dot(n) * n).normalize_or(n)
            };
            if d.dot(n) <= 0.0 {
                continue;
            }
            rays += 1;
            let o = vis.offset_origin(np.point, n);
            assert!((o - np.point).length() < 1e-5 * scale);
            if let Some(h) = vis.closest_hit(o, d, f32::INFINITY, &Exclusion::NONE, &mut rc) {
                if (h.instance, h.face) == (np.instance, np.face) {
                    self_hits += 1;
                }
                assert!(h.t.is_finite() && h.t > 0.0);
            }
        }
        assert!(rays > 2000);
        assert_eq!(
            self_hits, 0,
            "scale {scale}: {self_hits} self-hits in {rays} rays"
        );
    }
}

/// Power-of-two scales are exact in floating point, so every answer is the same.
#[test]
fn answers_do_not_depend_on_a_power_of_two_scale() {
    let base = load_scene("builtin:sculpture:2000").unwrap();
    let answers = |s: f32| {
        let mut scene = base.clone();
        for inst in &mut scene.instances {
            inst.transform = Similarity::new(Quat::IDENTITY, s, Vec3::ZERO).unwrap();
        }
        let vis = ExactVisibility::build(&scene, None).unwrap();
        let mut rng = SplitMix64::for_point(3, 13, 0);
        let b = base.bounds();
        let mut rc = RayCounters::default();
        (0..500)
            .map(|_| {
                let x = random_point(&mut rng, b.min, b.max) * s;
                let y = random_point(&mut rng, b.min, b.max) * s;
                vis.occluded(x, y, &Exclusion::NONE, &mut rc)
            })
            .collect::<Vec<bool>>()
    };
    let unit = answers(1.0);
    assert!(unit.iter().any(|&b| b) && unit.iter().any(|&b| !b));
    assert_eq!(unit, answers(1.0 / 1024.0));
    assert_eq!(unit, answers(8192.0));
}

#[test]
fn build_is_deterministic_across_thread_counts() {
    let scene = load_scene("builtin:sculpture:40000").unwrap();
    let probe = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let vis = ExactVisibility::build(&scene, None).unwrap();
            let mut rc = RayCounters::default();
            let mut rng = SplitMix64::for_point(4, 14, 0);
            let b = scene.bounds();
            let hits: Vec<Option<(u32, u32)>> = (0..300)
                .map(|_| {
                    let x = random_point(&mut rng, b.min, b.max);
                    let d = random_point(&mut rng, Vec3::splat(-1.0), Vec3::ONE);
                    vis.closest_hit(x, d, f32::INFINITY, &Exclusion::NONE, &mut rc)
                        .map(|h| (h.instance, h.face))
                })
                .collect();
            (vis.node_count(), vis.depth(), rc, hits)
        })
    };
    assert_eq!(probe(1), probe(2));
}
