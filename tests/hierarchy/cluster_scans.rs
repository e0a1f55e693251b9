//! The hierarchy on the shared scans (`../shared/data`; each test skips with a message when
//! its file is absent).

use super::cluster_util::*;
use hofcr::cluster::{ClusterHierarchy, ClusterId, ClusterWeights};

fn build_scan(file: &str) -> Option<(hofcr::mesh::Mesh, ClusterHierarchy)> {
    let m = read_scan(&shared_mesh(file)?);
    let h = ClusterHierarchy::build(&m, &ClusterWeights::default()).expect("scans build");
    Some((m, h))
}

#[test]
fn small_bunnies_keep_the_invariants() {
    for f in ["bunny_small.ply", "bunny_res4.ply"] {
        if let Some((m, h)) = build_scan(f) {
            check_invariants(&m, &h);
        }
    }
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q) as usize]
}

/// Clusters 3 to 5 levels above the Venus leaves (8 to 32 faces) are nearly planar. The
/// measures: A_n / A = |Σ A_k n_k| / Σ A_k (1 for a plane; cos θ for a crease of angle 2θ),
/// and the RMS distance of the face corners to their best-fit plane relative to the
/// cluster's size √A (0 for a plane).
#[test]
fn venus_low_clusters_are_nearly_planar() {
    let Some((_, h)) = build_scan("venus.ply") else {
        return;
    };
    let mut flat = Vec::new();
    let mut rms = Vec::new();
    for i in 0..h.internal_count() as u32 {
        let id = ClusterId(i);
        let n = h.face_range(id).len();
        if (8..=32).contains(&n) {
            flat.push(h.normal_area(id) / h.area(id));
            rms.push(h.planarity(id).sqrt());
        }
    }
    assert!(flat.len() > 1000, "{} clusters of 8-32 faces", flat.len());
    let (f50, f10) = (percentile(&mut flat, 0.5), percentile(&mut flat, 0.1));
    let (r50, r90) = (percentile(&mut rms, 0.5), percentile(&mut rms, 0.9));
    println!(
        "venus, {} clusters of 8-32 faces: A_n/A median {f50:.4}, 10th percentile {f10:.4}; RMS/√A median {r50:.4}, 90th percentile {r90:.4}",
        flat.len()
    );
    assert!(f50 >= 0.99 && f10 >= 0.95);
    assert!(r50 <= 0.02 && r90 <= 0.05);
}

#[test]
fn venus_invariants() {
    let Some((m, h)) = build_scan("venus.ply") else {
        return;
    };
    assert_eq!(h.triangle_count(), 100_000);
    check_invariants(&m, &h);
    println!(
        "venus: depth {}, {:.1} bytes/triangle",
        h.depth(),
        h.model_bytes() as f64 / 1e5
    );
}

/// Random clusters and random directions of a real scan: the unoccluded projected area
/// Σ_k A_k max(0, n_k·ω) lies between the bounds (3.2) and (3.3), and so does the
/// energy-preserving estimate, whose integral over the sphere is π A.
#[test]
fn bunny_projected_area_bounds_and_estimate() {
    let Some((_, h)) = build_scan("bunny_small.ply") else {
        return;
    };
    let mut r = Rng::new(0x5eed);
    let dirs: Vec<glam::DVec3> = (0..20_000)
        .map(|i| {
            // Fibonacci lattice: nearly uniform, weight 4π / n each.
            let z = 1.0 - (2 * i + 1) as f64 / 20_000.0;
            let a = std::f64::consts::PI * (3.0 - 5f64.sqrt()) * i as f64;
            let s = (1.0 - z * z).sqrt();
            glam::DVec3::new(s * a.cos(), s * a.sin(), z)
        })
        .collect();
    for _ in 0..40 {
        let id = ClusterId((r.next() % h.len() as u64) as u32);
        let p = h.projected(id);
        let tol = 1e-5 * p.area;
        let mut integral = 0.0;
        for (k, &w) in dirs.iter().enumerate() {
            let e = p.estimate(w);
            integral += e * 4.0 * std::f64::consts::PI / dirs.len() as f64;
            if k % 50 == 0 {
                let t: f64 = h
                    .face_range(id)
                    .map(|pos| h.face_area_vector(pos).dot(w).max(0.0))
                    .sum();
                assert!(
                    p.lower(w) <= t + tol && t <= p.upper(w) + tol,
                    "cluster {id:?}"
                );
                assert!(p.lower(w) <= e + tol && e <= p.upper(w) + tol);
            }
        }
        let expect = std::f64::consts::PI * p.area;
        assert!(
            (integral - expect).abs() < 3e-3 * expect,
            "{integral} vs {expect}"
        );
    }
}

/// Tree depth within 3 log₂ N on the scans (the depth term, `docs/MATH.md` "Cluster balance
/// and depth"): the Nefertiti was 54 levels deep for 70 000 faces (bound 48.3), now 40.
#[test]
fn scans_stay_within_three_balanced_trees() {
    for f in ["nefertiti.ply", "bunny.ply"] {
        if let Some((m, h)) = build_scan(f) {
            let bound = 3.0 * (m.triangle_count() as f64).log2();
            assert!(f64::from(h.depth()) <= bound, "{f}: depth {}", h.depth());
        }
    }
}

/// The same on the 871K-triangle dragon, whose 150 loose pieces the proximity phase joins:
/// 84 levels before the depth term reached it (bound 59.2), 54 with it.
#[test]
#[ignore = "slow in the test profile: 871K triangles (run with --release -- --ignored)"]
fn the_dragon_stays_within_three_balanced_trees() {
    if let Some((m, h)) = build_scan("dragon.ply") {
        let bound = 3.0 * (m.triangle_count() as f64).log2();
        assert!(f64::from(h.depth()) <= bound, "depth {}", h.depth());
    }
}
