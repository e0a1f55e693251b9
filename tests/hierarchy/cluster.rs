//! The face cluster hierarchy's statements (issue 3): coverage, areas, boxes, projected-area
//! bounds and estimate, calipers, planarity, scale invariance, determinism, robustness.

use super::cluster_util::*;
use glam::{DVec3, Vec3};
use hofcr::cluster::{
    ClusterHierarchy, ClusterId, ClusterWeights, P2, build_scene, convex_hull, min_area_rect,
    rect_along,
};
use hofcr::error::Source;
use hofcr::mesh::{Instance, Material, Mesh, MeshParts, Model, Rgb, Scene, Similarity};
use proptest::prelude::*;
use std::sync::Arc;

fn build(m: &Mesh) -> ClusterHierarchy {
    ClusterHierarchy::build(m, &ClusterWeights::default()).expect("valid meshes build")
}

/// The exact unoccluded projected area Σ_k A_k max(0, n_k·ω) of a cluster's faces.
fn true_projected(h: &ClusterHierarchy, id: ClusterId, w: DVec3) -> f64 {
    h.face_range(id)
        .map(|pos| h.face_area_vector(pos).dot(w).max(0.0))
        .sum()
}

/// Points of the unit sphere, nearly uniform (Fibonacci lattice), each of weight 4π/n.
fn fibonacci(n: usize) -> Vec<DVec3> {
    let g = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = g * i as f64;
            DVec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

#[test]
fn invariants_on_generated_meshes() {
    for m in [
        grid(30, 0.0),
        torus(60, 30, 0.1),
        sphere(20, 40),
        soup(300, 7),
    ] {
        let h = build(&m);
        check_invariants(&m, &h);
        // Balanced enough for O(N log N) queries: depth within a few log2 N.
        let lg = (m.triangle_count() as f64).log2();
        assert!(
            f64::from(h.depth()) <= 4.0 * lg,
            "depth {} for {} faces",
            h.depth(),
            m.triangle_count()
        );
    }
}

/// The depth term keeps trees within 3 log₂ N where the greedy order fed small neighbours
/// one by one into big clusters: a UV sphere (slivers at its poles; 9 800 faces, 111 levels
/// without the term, 26 with it) and the bumpy sphere of `builtin:bumpy-sphere` (21 314
/// faces in its scene, 58 levels without, 35 with).
#[test]
fn depth_stays_within_three_balanced_trees() {
    let uv = sphere(50, 100);
    let h = build(&uv);
    let bound = 3.0 * (uv.triangle_count() as f64).log2();
    assert!(
        f64::from(h.depth()) <= bound,
        "UV sphere: depth {}",
        h.depth()
    );
    let scene = hofcr::mesh::load_scene("builtin:bumpy-sphere").unwrap();
    let (_, stats) = build_scene(&scene, &[], &ClusterWeights::default(), &mut |_, _| {}).unwrap();
    let bound = 3.0 * (stats.triangles as f64).log2();
    assert!(
        f64::from(stats.depth) <= bound,
        "bumpy sphere: depth {} for {} faces",
        stats.depth,
        stats.triangles
    );
}

#[test]
fn single_triangle_mesh() {
    let m = mesh("one", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
    let h = build(&m);
    assert_eq!(h.len(), 1);
    assert!(h.is_leaf(h.root()));
    assert_eq!(h.children(h.root()), None);
    check_invariants(&m, &h);
    let p = h.projected(h.root());
    assert!((p.estimate(DVec3::Z) - 0.5).abs() < 1e-12);
    assert_eq!(p.estimate(-DVec3::Z), 0.0);
}

#[test]
fn non_manifold_fan_inconsistent_winding_and_duplicates() {
    // 60 triangles sharing the edge (0, 1), every other one wound backwards, plus a
    // duplicated face and a separate piece.
    let mut p = vec![Vec3::ZERO, Vec3::X];
    let mut t = Vec::new();
    for k in 0..60u32 {
        let a = k as f32 / 60.0 * std::f32::consts::TAU;
        p.push(Vec3::new(0.5, a.cos(), a.sin()));
        let v = 2 + k;
        t.push(if k % 2 == 0 { [0, 1, v] } else { [1, 0, v] });
    }
    t.push([0, 1, 2]);
    let base = p.len() as u32;
    p.extend([
        Vec3::new(5.0, 0.0, 0.0),
        Vec3::new(6.0, 0.0, 0.0),
        Vec3::new(5.0, 1.0, 0.0),
    ]);
    t.push([base, base + 1, base + 2]);
    let m = mesh("fan", p, t);
    let h = build(&m);
    check_invariants(&m, &h);
}

#[test]
fn flipped_grid_half_builds() {
    let g = grid(20, 0.0);
    let tris: Vec<[u32; 3]> = g
        .triangles()
        .iter()
        .enumerate()
        .map(|(i, &[a, b, c])| if i % 3 == 0 { [a, c, b] } else { [a, b, c] })
        .collect();
    let m = mesh("flipped", g.positions().to_vec(), tris);
    check_invariants(&m, &build(&m));
}

#[test]
fn flat_grid_clusters_have_zero_planarity_error() {
    let m = grid(24, 0.0);
    let h = build(&m);
    for i in 0..h.len() as u32 {
        let id = ClusterId(i);
        assert_eq!(h.planarity(id), 0.0, "cluster {i}");
        let p = h.projected(id);
        assert!((p.normal_area() - p.area).abs() <= 1e-6 * p.area);
        assert_eq!(
            p.blend(),
            0.0,
            "planar clusters use the exact projected area"
        );
    }
}

#[test]
fn sphere_blend_is_two_thirds() {
    // A closed sphere: A_n = 0, D± = A/4 on every axis, so c = A / (3A/2) = 2/3, which
    // makes a sphere π/6 opaque in its box (`docs/MATH.md` "Visibility").
    let m = sphere(60, 120);
    let h = build(&m);
    let p = h.projected(h.root());
    assert!(p.normal_area() < 1e-4 * p.area);
    assert!((p.blend() - 2.0 / 3.0).abs() < 0.01, "c = {}", p.blend());
}

/// Â integrates to π A, and Â_ext with F_ii to π A (1 − F_ii), both between the bounds, for
/// every F_ii between 0 and ⌈F_ii⌉ = 1 − A_n/A (where Â_ext is the lower bound).
#[test]
fn estimate_integrates_to_pi_area_and_stays_between_bounds() {
    let m = torus(50, 24, 0.15);
    let h = build(&m);
    let dirs = fibonacci(40_000);
    let wgt = 4.0 * std::f64::consts::PI / dirs.len() as f64;
    for i in (0..h.internal_count() as u32).step_by(17).chain([0]) {
        let id = ClusterId(i);
        let p = h.projected(id);
        let upper_f = 1.0 - p.normal_area() / p.area;
        for (k, f) in [None, Some(0.0), Some(0.5 * upper_f), Some(upper_f)]
            .into_iter()
            .enumerate()
        {
            let mut integral = 0.0;
            for &w in &dirs {
                let est = f.map_or_else(|| p.estimate(w), |f| p.external_estimate(w, f));
                let (lo, hi) = (p.lower(w), p.upper(w));
                assert!(lo <= est + 1e-12 * p.area && est <= hi + 1e-12 * p.area);
                if k == 3 {
                    assert!((est - lo).abs() <= 1e-9 * p.area, "cluster {i}");
                }
                integral += est * wgt;
            }
            let expect = std::f64::consts::PI * p.area * (1.0 - f.unwrap_or(0.0));
            assert!(
                (integral - expect).abs() < 2e-3 * std::f64::consts::PI * p.area,
                "cluster {i}, F {f:?}: {integral} vs {expect}"
            );
        }
    }
}

#[test]
fn scale_by_powers_of_two_is_bitwise_the_same() {
    let m = torus(40, 20, 0.1);
    let base = build(&m);
    let tree = ClusterHierarchy::merge_tree(&m, &ClusterWeights::default(), &mut |_, _| {}, false)
        .unwrap()
        .0;
    for k in [-10i32, 13] {
        let s = 2f32.powi(k);
        let ms = scaled(&m, s);
        let h = build(&ms);
        let ts =
            ClusterHierarchy::merge_tree(&ms, &ClusterWeights::default(), &mut |_, _| {}, false)
                .unwrap()
                .0;
        assert_eq!(ts, tree, "merge tree differs at scale 2^{k}");
        assert_eq!(h.faces(), base.faces());
        let a2 = f64::from(s) * f64::from(s);
        for i in 0..h.len() as u32 {
            let id = ClusterId(i);
            assert_eq!(h.children(id), base.children(id));
            assert_eq!(h.area(id), base.area(id) * a2, "area of {i} at 2^{k}");
            assert_eq!(h.area_normal(id), base.area_normal(id) * a2);
            let (o, ob) = (h.obb(id), base.obb(id));
            assert_eq!(o.axes, ob.axes, "frame of {i} at 2^{k}");
        }
    }
}

/// Scales that are not powers of two round the positions differently; equal merge costs
/// (the regular grids of the Cornell box) must still tie, so the merge tree is the same
/// (issue 20 item 7: before the keys were quantised, six of the box's eight models scaled by
/// 1 000 got another tree). Quantised keys make a flip unlikely, not impossible: a cost
/// within rounding of a quantum's edge still lands on either side (the 1 600-triangle
/// `torus(40, 20, 0.1)` scaled by 1 000 still gets another tree).
#[test]
fn scale_by_1e_3_1e3_and_1e4_gives_the_same_merge_tree() {
    let cornell = hofcr::mesh::load_scene("builtin:cornell").unwrap();
    let meshes: Vec<Mesh> = cornell.models.iter().map(|m| (*m.mesh).clone()).collect();
    let tree = |m: &Mesh| {
        ClusterHierarchy::merge_tree(m, &ClusterWeights::default(), &mut |_, _| {}, false)
            .unwrap()
            .0
    };
    for m in &meshes {
        let base = tree(m);
        for s in [1e-3f32, 1e3, 1e4] {
            assert_eq!(tree(&scaled(m, s)), base, "{} at scale {s}", m.name());
        }
    }
}

#[test]
fn deterministic_across_runs_and_thread_counts() {
    let m = torus(50, 20, 0.1);
    let a = build(&m);
    let b = build(&m);
    assert_eq!(a, b);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = pool.install(|| build(&m));
    assert_eq!(a, c);
}

#[test]
fn all_three_weights_matter() {
    let m = torus(60, 24, 0.2);
    let tree = |w: ClusterWeights| {
        ClusterHierarchy::merge_tree(&m, &w, &mut |_, _| {}, false)
            .unwrap()
            .0
    };
    let d = ClusterWeights::default();
    let base = tree(d);
    for w in [
        ClusterWeights {
            planarity: 0.0,
            ..d
        },
        ClusterWeights {
            orientation: 0.0,
            ..d
        },
        ClusterWeights { shape: 0.0, ..d },
    ] {
        assert_ne!(tree(w), base, "{w:?} gives the default hierarchy");
    }
}

#[test]
fn weights_parse_and_reject() {
    let w: ClusterWeights = "1, 2.5,0".parse().unwrap();
    assert_eq!((w.planarity, w.orientation, w.shape), (1.0, 2.5, 0.0));
    for bad in ["1,2", "1,2,3,4", "a,1,1", "-1,1,1", "0,0,0", "inf,1,1", ""] {
        let e = bad.parse::<ClusterWeights>().unwrap_err().to_string();
        // The library names the setting; the binary shows it as `--cluster-weights`.
        assert!(e.contains("cluster_weights"), "{bad}: {e}");
    }
}

#[test]
fn materials_with_vertex_colours() {
    let g = grid(6, 0.0);
    let nv = g.vertex_count();
    let colours: Vec<Rgb> = (0..nv)
        .map(|v| Rgb([v as f32 / nv as f32 * 0.9, 0.5, 0.25]))
        .collect();
    let ntri = g.triangle_count();
    let lamp = Material {
        name: "lamp".into(),
        reflectance: Rgb::splat(0.1),
        emittance: Rgb([5.0, 4.0, 3.0]),
    };
    let m = Mesh::new(
        &Source("coloured".into()),
        MeshParts {
            name: "c".into(),
            positions: g.positions().to_vec(),
            triangles: g.triangles().to_vec(),
            triangle_materials: (0..ntri as u32).map(|t| u32::from(t % 5 == 0)).collect(),
            materials: vec![Material::default_grey(), lamp],
            vertex_reflectance: Some(colours.clone()),
        },
    )
    .unwrap();
    let h = build(&m);
    for i in 0..h.len() as u32 {
        let id = ClusterId(i);
        let b = h.materials(id);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        let (mut sum, mut esum, mut area) = (0.0f64, 0.0f64, 0.0f64);
        let (mut emin, mut emax) = (f32::INFINITY, f32::NEG_INFINITY);
        for pos in h.face_range(id) {
            let t = h.faces()[pos] as usize;
            let a = m.area(t);
            let c = m.triangles()[t].map(|v| colours[v as usize].0[0]);
            lo = lo.min(c[0]).min(c[1]).min(c[2]);
            hi = hi.max(c[0]).max(c[1]).max(c[2]);
            sum += a * f64::from(c[0] + c[1] + c[2]) / 3.0;
            let e = m.material_of(t).emittance.0[0];
            emin = emin.min(e);
            emax = emax.max(e);
            esum += a * f64::from(e);
            area += a;
        }
        assert_eq!(b.reflectance_min.0[0], lo);
        assert_eq!(b.reflectance_max.0[0], hi);
        assert!((f64::from(b.reflectance_mean.0[0]) - sum / area).abs() < 1e-5);
        assert_eq!((b.emittance_min.0[0], b.emittance_max.0[0]), (emin, emax));
        assert!((f64::from(b.emittance_mean.0[0]) - esum / area).abs() < 1e-4);
        assert_eq!(b.reflectance_min.0[1], 0.5);
    }
}

#[test]
fn scene_builds_every_model_once_with_stats() {
    let a = Arc::new(torus(30, 12, 0.1));
    let b = Arc::new(grid(10, 0.0));
    let mut scene = Scene {
        name: "test".into(),
        ..Scene::default()
    };
    for m in [&a, &b] {
        scene.add_model(Model {
            mesh: m.clone(),
            source: Source("gen".into()),
            source_vertices: None,
        });
    }
    for (i, model) in [0u32, 0, 1].iter().enumerate() {
        scene.instances.push(Instance {
            name: format!("i{i}"),
            model: *model,
            transform: Similarity::IDENTITY,
            material_override: None,
            block: 0,
        });
    }
    let mut calls = Vec::new();
    let (hs, stats) = build_scene(&scene, &[], &ClusterWeights::default(), &mut |d, t| {
        calls.push((d, t))
    })
    .unwrap();
    assert_eq!(hs.len(), 2);
    let tris = a.triangle_count() + b.triangle_count();
    assert_eq!(stats.triangles, tris);
    assert_eq!(stats.clusters, 2 * tris - 2);
    assert_eq!(stats.model_bytes, hs[0].model_bytes() + hs[1].model_bytes());
    assert_eq!(stats.depth, hs[0].depth().max(hs[1].depth()));
    assert!(
        stats.bytes_per_triangle <= 238.0,
        "{}",
        stats.bytes_per_triangle
    );
    assert!(calls.windows(2).all(|w| w[0].0 <= w[1].0 && w[1].1 == tris));
    assert_eq!(calls.last(), Some(&(tris, tris)));
    let json = serde_json::to_value(&stats).unwrap();
    let mut keys: Vec<&String> = json.as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "bytes_per_triangle",
            "clusters",
            "depth",
            "model_bytes",
            "seconds",
            "triangles"
        ]
    );
}

fn brute_min_rect(hull: &[P2]) -> f64 {
    // Every hull edge direction, each with the naive O(h) bounding rectangle.
    let m = hull.len();
    (0..m)
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % m]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
            rect_along(hull, [d[0] / l, d[1] / l]).area()
        })
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn calipers_match_brute_force(pts in prop::collection::vec((-10.0f64..10.0, -3.0f64..3.0), 3..80), angle in 0.0f64..3.2) {
        let (c, s) = (angle.cos(), angle.sin());
        let mut p: Vec<P2> = pts.iter().map(|&(x, y)| [c * x - s * y, s * x + c * y]).collect();
        let all = p.clone();
        let hull = convex_hull(&mut p);
        prop_assume!(hull.len() >= 3);
        let r = min_area_rect(&hull);
        let aabb = rect_along(&all, [1.0, 0.0]).area();
        prop_assert!(r.area() <= aabb * (1.0 + 1e-12));
        let brute = brute_min_rect(&hull);
        prop_assert!((r.area() - brute).abs() <= 1e-9 * brute.max(1e-12), "{} vs {}", r.area(), brute);
        // No rotation of the rectangle does better (sampled angles).
        for k in 0..720 {
            let a = k as f64 / 720.0 * std::f64::consts::FRAC_PI_2;
            prop_assert!(r.area() <= rect_along(&hull, [a.cos(), a.sin()]).area() * (1.0 + 1e-9));
        }
        // Every point lies in the rectangle.
        let v = [-r.u[1], r.u[0]];
        for q in &all {
            let (a, b) = (q[0] * r.u[0] + q[1] * r.u[1], q[0] * v[0] + q[1] * v[1]);
            let tol = 1e-9 * 20.0;
            prop_assert!(a >= r.u_range[0] - tol && a <= r.u_range[1] + tol);
            prop_assert!(b >= r.v_range[0] - tol && b <= r.v_range[1] + tol);
        }
    }

    #[test]
    fn any_accepted_mesh_builds(nv in 3usize..12, tris in prop::collection::vec((0u32..12, 0u32..12, 0u32..12), 1..60), seed in any::<u64>(), scale in -20i32..20) {
        // Few vertices and many triangles: non-manifold edges, duplicated and oppositely
        // wound faces, coincident vertices, pieces; whatever Mesh::new accepts must build.
        let mut r = super::cluster_util::Rng::new(seed);
        let s = 2f32.powi(scale);
        let mut p: Vec<Vec3> = (0..nv).map(|_| Vec3::new(r.f32(), r.f32(), r.f32()) * s).collect();
        p[nv - 1] = p[0];
        let t: Vec<[u32; 3]> = tris.iter().map(|&(a, b, c)| [a % nv as u32, b % nv as u32, c % nv as u32]).collect();
        let parts = MeshParts {
            name: "random".into(),
            triangle_materials: vec![0; t.len()],
            positions: p,
            triangles: t,
            materials: vec![Material::default_grey()],
            vertex_reflectance: None,
        };
        if let Ok(m) = Mesh::new(&Source("random".into()), parts) {
            let h = build(&m);
            check_invariants(&m, &h);
        }
    }

    #[test]
    fn soups_build_with_invariants(n in 1usize..120, seed in any::<u64>()) {
        let m = soup(n, seed);
        let h = build(&m);
        check_invariants(&m, &h);
    }

    #[test]
    fn projected_area_bounds_hold(pick in any::<u32>(), seed in any::<u64>(), bump in 0.0f32..0.4) {
        // Random clusters of a bumpy closed torus, random directions: the unoccluded
        // projected area Σ A_k max(0, n_k·ω) lies between (3.2) and (3.3).
        let m = torus(24, 12, bump);
        let h = build(&m);
        let id = ClusterId(pick % h.len() as u32);
        let p = h.projected(id);
        let mut r = super::cluster_util::Rng::new(seed);
        for _ in 0..64 {
            let w = DVec3::new(f64::from(r.f32()) - 0.5, f64::from(r.f32()) - 0.5, f64::from(r.f32()) - 0.5);
            prop_assume!(w.length() > 1e-3);
            let w = w.normalize();
            let t = true_projected(&h, id, w);
            let tol = 1e-5 * p.area;
            prop_assert!(p.lower(w) <= t + tol, "lower {} > true {t}", p.lower(w));
            prop_assert!(t <= p.upper(w) + tol, "true {t} > upper {}", p.upper(w));
            let e = p.estimate(w);
            prop_assert!(p.lower(w) <= e + tol && e <= p.upper(w) + tol);
        }
    }
}

#[test]
fn instances_transform_boxes_and_projected_areas() {
    use glam::Quat;
    let m = torus(30, 12, 0.1);
    let h = build(&m);
    let sim = Similarity::new(
        Quat::from_rotation_y(0.7) * Quat::from_rotation_z(0.3),
        2.5,
        Vec3::new(1.0, -2.0, 0.5),
    )
    .unwrap();
    // The placed mesh's own projected areas and vertices agree with the transformed queries.
    for i in (0..h.len() as u32).step_by(7) {
        let id = ClusterId(i);
        let b = h.obb(id).transformed(&sim);
        let p = h.projected(id).transformed(&sim);
        for pos in h.face_range(id) {
            for v in h.triangles()[pos] {
                let q = sim.point(h.vertices()[v as usize]);
                assert!(b.contains(q, 1e-5 * b.diagonal()));
            }
        }
        let w = DVec3::new(0.3, -0.5, 0.8).normalize();
        let t: f64 = h
            .face_range(id)
            .map(|pos| {
                let a = h.face_area_vector(pos);
                (sim.rotation().as_dquat() * a * sim.area_factor())
                    .dot(w)
                    .max(0.0)
            })
            .sum();
        let tol = 1e-5 * p.area;
        assert!(p.lower(w) <= t + tol && t <= p.upper(w) + tol);
        assert!((p.area - h.area(id) * sim.area_factor()).abs() <= 1e-9 * p.area);
    }
}
