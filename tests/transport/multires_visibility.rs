//! Multiresolution visibility (`docs/MATH.md` "Visibility"): convergence to exact visibility as
//! κ → 0, the π/6 opacity of a sphere's cluster, two-sided opacity, self-shadowing of a
//! statue, and the dense solver with multires against exact visibility.

use crate::common;

use crate::common::meshes::{Rng, grid, mesh, sphere, torus};
use glam::{Quat, Vec3};
use hofcr::basis::BasisPair;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, build_scene};
use hofcr::error::Source;
use hofcr::mesh::{Instance, Material, Mesh, Model, Rgb, Scene, Similarity, VertexBlock};
use hofcr::reference::{relative_surface_error, surface_probes};
use hofcr::solver::SolveOptions;
use hofcr::visibility::{
    ExactVisibility, Exclusion, ExclusionItem, MultiresVisibility, NodeSpacing, RayCounters,
    Visibility,
};
use std::sync::Arc;

/// A scene of the given meshes, each placed once by its similarity, with an optional
/// material override.
fn scene_of(parts: Vec<(Mesh, Similarity, Option<Material>)>) -> Scene {
    let mut scene = Scene::default();
    for (i, (m, t, mat)) in parts.into_iter().enumerate() {
        let source = Source(format!("part{i}"));
        let vertex_count = m.vertex_count() as u32;
        let model = scene.add_model(Model {
            mesh: Arc::new(m),
            source: source.clone(),
            source_vertices: None,
        });
        scene.instances.push(Instance {
            name: format!("part{i}"),
            model,
            transform: t,
            material_override: mat,
            block: i as u32,
        });
        scene.blocks.push(VertexBlock {
            name: source.to_string(),
            source,
            vertex_count,
            unused: Vec::new(),
        });
    }
    scene
}

fn sim(rotation: Quat, scale: f32, translation: Vec3) -> Similarity {
    Similarity::new(rotation, scale, translation).unwrap()
}

/// A unit plate at height z made of an n × n grid, facing +z (`up`) or −z.
fn plate(n: usize, z: f32, up: bool) -> (Mesh, Similarity) {
    let s = 1.0 / n as f32;
    if up {
        (grid(n, 0.0), sim(Quat::IDENTITY, s, Vec3::new(0.0, 0.0, z)))
    } else {
        let r = Quat::from_rotation_x(std::f32::consts::PI);
        (grid(n, 0.0), sim(r, s, Vec3::new(0.0, 1.0, z)))
    }
}

/// An n × n grid in the unit square at z = 0 with every other cell (checkerboard) removed.
fn perforated(n: usize) -> Mesh {
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let p = (0..=n)
        .flat_map(|i| (0..=n).map(move |j| Vec3::new(i as f32, j as f32, 0.0) / n as f32))
        .collect();
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if (i + j) % 2 == 0 {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    mesh("perforated", p, t)
}

fn hierarchies(scene: &Scene) -> Vec<ClusterHierarchy> {
    build_scene(scene, &[], &ClusterWeights::default(), &mut |_, _| {})
        .unwrap()
        .0
}

/// Segments from random points of the plate at z = 0 to random points of the plate at z = 1.
fn plate_segments(count: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut r = Rng::new(seed);
    (0..count)
        .map(|_| {
            (
                Vec3::new(r.f32(), r.f32(), 0.0),
                Vec3::new(r.f32(), r.f32(), 1.0),
            )
        })
        .collect()
}

/// Mean |τ_multires − τ_exact| over the segments for each κ, and the mean exact τ. The
/// end plates (instances 0 and 1) are excluded, as a transfer between them would.
fn errors_by_kappa(scene: &Scene, kappas: &[f32], spacing: f32) -> (Vec<f64>, f64) {
    let exact = ExactVisibility::build(scene, None).unwrap();
    let segs = plate_segments(4000, 11);
    let ex = Exclusion::two(
        ExclusionItem {
            instance: 0,
            keys: 0..u32::MAX,
        },
        ExclusionItem {
            instance: 1,
            keys: 0..u32::MAX,
        },
    );
    let mut rc = RayCounters::default();
    let reference: Vec<f32> = segs
        .iter()
        .map(|&(x, y)| exact.transmittance(x, y, &ex, &mut rc))
        .collect();
    let mean_exact = reference.iter().map(|&t| f64::from(t)).sum::<f64>() / segs.len() as f64;
    let h = hierarchies(scene);
    let errs = kappas
        .iter()
        .map(|&k| {
            let mv = MultiresVisibility::new(scene, h.clone(), None, k)
                .unwrap()
                .with_spacing(NodeSpacing::Absolute(spacing));
            segs.iter()
                .zip(&reference)
                .map(|(&(x, y), &r)| f64::from((mv.transmittance(x, y, &ex, &mut rc) - r).abs()))
                .sum::<f64>()
                / segs.len() as f64
        })
        .collect();
    (errs, mean_exact)
}

const KAPPAS: [f32; 5] = [1.0, 0.25, 0.05, 0.01, 0.0];

/// The error falls as κ → 0 and vanishes at κ = 0 (leaf-exact); the configuration must be
/// partly occluded for the comparison to mean anything.
fn check_convergence(name: &str, scene: &Scene) {
    let (errs, mean_exact) = errors_by_kappa(scene, &KAPPAS, 1.0);
    eprintln!("{name}: mean exact τ {mean_exact:.4}, mean |error| by κ {KAPPAS:?}: {errs:?}");
    assert!(
        mean_exact > 0.1 && mean_exact < 0.9,
        "{name}: not partly occluded"
    );
    assert!(errs[0] > 0.01, "{name}: κ = 1 is already exact: {errs:?}");
    for w in errs.windows(2) {
        assert!(w[1] <= w[0], "{name}: error grew as κ fell: {errs:?}");
    }
    assert!(errs[2] < 0.5 * errs[0], "{name}: {errs:?}");
    assert!(errs[4] < 1e-3, "{name}: κ = 0 is not exact: {errs:?}");
}

#[test]
fn plate_between_two_plates_converges_to_exact() {
    // A disc of diameter 0.6 cut from a 32 × 32 grid at mid-height, off centre (a
    // rectangular plate fills its cluster boxes exactly and would be exact at any κ).
    let g = grid(32, 0.0);
    let inside = |t: &[u32; 3]| {
        let c = t.iter().map(|&v| g.positions()[v as usize]).sum::<Vec3>() / 3.0;
        (c - Vec3::new(16.0, 16.0, 0.0)).length() < 16.0
    };
    let disc_tris = g.triangles().iter().copied().filter(inside).collect();
    let disc = mesh("disc", g.positions().to_vec(), disc_tris);
    let occ = sim(Quat::IDENTITY, 0.6 / 32.0, Vec3::new(0.1, 0.3, 0.5));
    check_convergence("plate", &between_plates(disc, occ));
}

/// The occluder placed by `t` between a receiver plate at z = 0 and an emitter at z = 1.
fn between_plates(occluder: Mesh, t: Similarity) -> Scene {
    let (r, rt) = plate(4, 0.0, true);
    let (e, et) = plate(4, 1.0, false);
    scene_of(vec![(r, rt, None), (e, et, None), (occluder, t, None)])
}

#[test]
fn perforated_plate_converges_to_exact() {
    let occ = sim(Quat::IDENTITY, 1.0, Vec3::new(0.0, 0.0, 0.5));
    check_convergence("perforated", &between_plates(perforated(24), occ));
}

#[test]
fn sphere_between_two_plates_converges_to_exact() {
    let occ = sim(Quat::IDENTITY, 0.3, Vec3::new(0.5, 0.5, 0.5));
    check_convergence("sphere", &between_plates(sphere(30, 60), occ));
}

#[test]
fn a_spheres_cluster_is_pi_over_six_opaque_from_both_sides() {
    let m = sphere(36, 72);
    assert!(m.triangle_count() > 5000);
    let h = ClusterHierarchy::build(&m, &ClusterWeights::default()).unwrap();
    let mut r = Rng::new(5);
    let target = std::f32::consts::PI / 6.0;
    let (mut lo, mut hi) = (1.0f32, 0.0f32);
    for _ in 0..200 {
        let d = Vec3::new(r.f32() - 0.5, r.f32() - 0.5, r.f32() - 0.5).normalize();
        let a = MultiresVisibility::opacity(&h, h.root(), d);
        let b = MultiresVisibility::opacity(&h, h.root(), -d);
        assert_eq!(a, b, "two-sided");
        assert!((a - target).abs() < 0.02 * target, "{a} vs π/6 along {d}");
        (lo, hi) = (lo.min(a), hi.max(a));
    }
    eprintln!("sphere root opacity over 200 directions: {lo:.4} to {hi:.4} (π/6 = {target:.4})");
    // The same through a query: with a huge κ the root is the stop, from either end.
    let scene = scene_of(vec![(
        m,
        sim(Quat::IDENTITY, 2.0, Vec3::new(1.0, 2.0, 3.0)),
        None,
    )]);
    let mv = MultiresVisibility::new(&scene, hierarchies(&scene), None, 1e6).unwrap();
    let mut rc = RayCounters::default();
    let (x, y) = (Vec3::new(-40.0, 2.1, 3.2), Vec3::new(40.0, 1.9, 2.7));
    let t1 = mv.transmittance(x, y, &Exclusion::NONE, &mut rc);
    let t2 = mv.transmittance(y, x, &Exclusion::NONE, &mut rc);
    assert!((t1 - (1.0 - target)).abs() < 0.02, "τ = {t1}");
    assert_eq!(t1, t2);
    assert_eq!(rc.rays, 2);
    assert_eq!(rc.triangle_tests, 0, "the root stop tests no triangle");
}

#[test]
fn a_sparse_cluster_is_less_opaque_and_an_open_one_two_sided() {
    // 40 small triangles scattered in a unit cube.
    let mut r = Rng::new(9);
    let mut p = Vec::new();
    for _ in 0..40 {
        let c = Vec3::new(r.f32(), r.f32(), r.f32());
        p.extend([
            c,
            c + Vec3::new(0.05, 0.0, 0.0),
            c + Vec3::new(0.0, 0.05, 0.01),
        ]);
    }
    let t = (0..40u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let sparse = mesh("sparse", p, t);
    let h = ClusterHierarchy::build(&sparse, &ClusterWeights::default()).unwrap();
    // An open hemisphere (a bowl): Â(r̂) ≠ Â(−r̂), but the opacity is the same.
    let full = sphere(20, 40);
    let bowl_tris: Vec<[u32; 3]> = (0..full.triangle_count())
        .map(|f| full.triangles()[f])
        .filter(|t| t.iter().any(|&v| full.positions()[v as usize].z < -1e-3))
        .collect();
    let bowl = mesh("bowl", full.positions().to_vec(), bowl_tris);
    let hb = ClusterHierarchy::build(&bowl, &ClusterWeights::default()).unwrap();
    for _ in 0..100 {
        let d = Vec3::new(r.f32() - 0.5, r.f32() - 0.5, r.f32() - 0.5).normalize();
        let a = MultiresVisibility::opacity(&h, h.root(), d);
        assert!(a < 0.1, "sparse opacity {a}");
        assert_eq!(a, MultiresVisibility::opacity(&h, h.root(), -d));
        let b = MultiresVisibility::opacity(&hb, hb.root(), d);
        assert!(b > 0.2 && b <= 1.0, "bowl opacity {b}");
        assert_eq!(b, MultiresVisibility::opacity(&hb, hb.root(), -d));
    }
}

#[test]
fn a_concave_model_shadows_itself() {
    // A torus (concave: many chords between its own points cross it), 4 096 triangles.
    let scene = scene_of(vec![(torus(64, 32, 0.0), Similarity::IDENTITY, None)]);
    let exact = ExactVisibility::build(&scene, None).unwrap();
    let h = hierarchies(&scene);
    let probes = surface_probes(&scene, 2000, 3);
    // The default rule, and a coarse one whose stops are clusters of many triangles.
    for (spacing, max_blocked, min_open) in [(0.05, 0.1, 0.9), (0.5, 0.5, 0.5)] {
        let mv = MultiresVisibility::new(&scene, h.clone(), None, 1.0)
            .unwrap()
            .with_spacing(NodeSpacing::Relative(spacing));
        let (bt, ot, blocked, open) = self_shadowing(&exact, &mv, &probes);
        eprintln!(
            "self-shadowing (h = {spacing} |x − y|): {blocked} blocked (mean multires τ {bt:.4}), \
             {open} open ({ot:.4})"
        );
        assert!(blocked > 100 && open > 100, "{blocked} / {open}");
        assert!(bt < max_blocked, "blocked segments pass with mean τ {bt}");
        assert!(ot > min_open, "open segments pass with mean τ {ot}");
    }
}

/// Mean multires τ over the chords between pairs of probes that exact visibility finds
/// blocked and open, with the two counts.
fn self_shadowing(
    exact: &ExactVisibility,
    mv: &MultiresVisibility,
    probes: &[hofcr::solution::Probe],
) -> (f64, f64, usize, usize) {
    let mut rc = RayCounters::default();
    let (mut blocked, mut blocked_tau, mut open, mut open_tau) = (0usize, 0.0f64, 0usize, 0.0f64);
    for pair in probes.chunks(2) {
        let ends = pair.iter().map(|p| {
            let n = exact.nearest_point(p.position, &mut rc).unwrap();
            (n.point, n.instance, n.face)
        });
        let [(x, ix, fx), (y, iy, fy)]: [_; 2] = ends.collect::<Vec<_>>().try_into().unwrap();
        // The transfer's own triangles are excluded, as the solver does; the model's root
        // and every other ancestor must still be descended into.
        let ex = Exclusion::two(
            ExclusionItem {
                instance: ix,
                keys: fx..fx + 1,
            },
            ExclusionItem {
                instance: iy,
                keys: fy..fy + 1,
            },
        );
        let t = f64::from(mv.transmittance(x, y, &ex, &mut rc));
        if exact.transmittance(x, y, &ex, &mut rc) == 0.0 {
            blocked += 1;
            blocked_tau += t;
        } else {
            open += 1;
            open_tau += t;
        }
    }
    (
        blocked_tau / blocked.max(1) as f64,
        open_tau / open.max(1) as f64,
        blocked,
        open,
    )
}

#[test]
fn dense_solver_with_multires_is_within_two_percent_of_exact() {
    let grey = |r: f32| Material {
        name: "grey".into(),
        reflectance: Rgb::splat(r),
        emittance: Rgb::ZERO,
    };
    let light = Material {
        name: "light".into(),
        reflectance: Rgb::ZERO,
        emittance: Rgb::splat(1.0),
    };
    let (r, rt) = plate(8, 0.0, true);
    let (e, et) = plate(2, 1.0, false);
    let occ = sim(Quat::IDENTITY, 0.2, Vec3::new(0.5, 0.5, 0.4));
    let scene = scene_of(vec![
        (r, rt, Some(grey(0.5))),
        (e, et, Some(light)),
        (sphere(11, 20), occ, Some(grey(0.5))),
    ]);
    let opts = SolveOptions {
        max_elements: Some(1024),
        ..SolveOptions::default()
    };
    let exact = ExactVisibility::build(&scene, None).unwrap();
    let pair = BasisPair::default();
    let (map_e, stats_e) = common::dense(&scene, pair, &opts, &exact);
    assert!(stats_e.converged);
    let probes = surface_probes(&scene, 3000, 17);
    let mut rc = RayCounters::default();
    let near: Vec<_> = probes
        .iter()
        .map(|p| exact.nearest_point(p.position, &mut rc).unwrap())
        .collect();
    let sample = |m: &hofcr::solution::IrradianceMap| -> Vec<[f64; 3]> {
        near.iter()
            .zip(&probes)
            .map(|(n, p)| {
                m.irradiance(n.instance, n.face, n.point.as_dvec3(), p.normal)
                    .0
                    .map(f64::from)
            })
            .collect()
    };
    let reference = sample(&map_e);
    let h = hierarchies(&scene);
    // The default rule, and coarser ones that stop at clusters of the sphere.
    for spacing in [0.05, 0.2] {
        let mv = MultiresVisibility::new(&scene, h.clone(), None, 1.0)
            .unwrap()
            .with_spacing(NodeSpacing::Relative(spacing));
        let (map_m, stats_m) = common::dense(&scene, pair, &opts, &mv);
        assert!(stats_m.converged);
        let err = relative_surface_error(&reference, &sample(&map_m)).unwrap();
        eprintln!(
            "dense (h = {spacing} |x − y|): surface error multires vs exact {err:.5}; \
             rays {} vs {}",
            stats_m.rays, stats_e.rays
        );
        assert!(err < 0.02, "surface error {err}");
    }
}

#[test]
fn placed_instances_at_kappa_zero_agree_with_exact() {
    // A rotated, scaled and moved torus: at κ = 0 every stop is a leaf triangle, tested in
    // model space against exact visibility's world-space triangles.
    let t = sim(
        Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
        3.5,
        Vec3::new(10.0, -4.0, 2.0),
    );
    let scene = scene_of(vec![(torus(48, 24, 0.1), t, None)]);
    let exact = ExactVisibility::build(&scene, None).unwrap();
    let mv = MultiresVisibility::new(&scene, hierarchies(&scene), None, 0.0).unwrap();
    let mut r = Rng::new(21);
    let mut pt = || Vec3::new(r.f32() - 0.5, r.f32() - 0.5, r.f32() - 0.5) * 12.0 + t.translation();
    let mut rc = RayCounters::default();
    let (mut blocked, mut differ) = (0, 0);
    for _ in 0..5000 {
        let (x, y) = (pt(), pt());
        let e = exact.transmittance(x, y, &Exclusion::NONE, &mut rc);
        let m = mv.transmittance(x, y, &Exclusion::NONE, &mut rc);
        blocked += usize::from(e == 0.0);
        differ += usize::from(e != m);
    }
    assert!(blocked > 500, "{blocked}");
    assert!(differ <= 2, "{differ} of 5000 differ");
}

#[test]
fn bad_inputs_are_refused() {
    let scene = between_plates(sphere(6, 8), Similarity::IDENTITY);
    let h = hierarchies(&scene);
    for k in [-1.0, f32::NAN, f32::INFINITY] {
        assert!(MultiresVisibility::new(&scene, h.clone(), None, k).is_err());
    }
    assert!(MultiresVisibility::new(&scene, h[..2].to_vec(), None, 1.0).is_err());
    let swapped = vec![h[2].clone(), h[1].clone(), h[0].clone()];
    assert!(MultiresVisibility::new(&scene, swapped, None, 1.0).is_err());
    let keys: Vec<Vec<u32>> = vec![vec![0; 3]; 3];
    assert!(MultiresVisibility::new(&scene, h, Some(&keys), 1.0).is_err());
}

#[test]
fn depth_first_keys_exclude_a_whole_cluster() {
    // Keys = depth-first face positions, as the hierarchical solvers will pass them: one key
    // range excludes exactly a cluster's faces in both modes.
    let scene = scene_of(vec![(torus(48, 24, 0.1), Similarity::IDENTITY, None)]);
    let h = hierarchies(&scene);
    let mut keys = vec![0u32; h[0].triangle_count()];
    for (pos, &f) in h[0].faces().iter().enumerate() {
        keys[f as usize] = pos as u32;
    }
    let keys = vec![keys];
    let exact = ExactVisibility::build(&scene, Some(&keys)).unwrap();
    // A cluster of a few hundred faces: the root's larger child, then its larger child.
    let mut c = h[0].root();
    while h[0].face_range(c).len() > 600 {
        let [a, b] = h[0].children(c).unwrap();
        c = if h[0].face_range(a).len() >= h[0].face_range(b).len() {
            a
        } else {
            b
        };
    }
    let range = h[0].face_range(c);
    let ex = Exclusion::one(0, range.start as u32..range.end as u32);
    let mv = MultiresVisibility::new(&scene, h, Some(&keys), 0.0).unwrap();
    let mut r = Rng::new(4);
    let mut pt = || Vec3::new(r.f32() - 0.5, r.f32() - 0.5, r.f32() - 0.5) * 3.0;
    let mut rc = RayCounters::default();
    let (mut opened, mut differ) = (0, 0);
    for _ in 0..5000 {
        let (x, y) = (pt(), pt());
        let e = exact.transmittance(x, y, &ex, &mut rc);
        let m = mv.transmittance(x, y, &ex, &mut rc);
        opened +=
            usize::from(e == 1.0 && exact.transmittance(x, y, &Exclusion::NONE, &mut rc) == 0.0);
        differ += usize::from(e != m);
    }
    assert!(opened > 20, "the exclusion opened only {opened} segments");
    assert!(differ <= 2, "{differ} of 5000 differ");
}
