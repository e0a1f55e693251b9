//! Meshes generated for the cluster tests (grids, tori, spheres, soups) and loaders of the
//! shared scans. The generators the multiresolution visibility tests share live in
//! `tests/common/meshes.rs` and are re-exported here.
#![allow(dead_code)]

pub use crate::common::meshes::{Rng, grid, mesh, sphere, torus};
pub use crate::common::shared_mesh;
use glam::Vec3;
use hofcr::mesh::Mesh;

/// A torus of about `n` triangles (bumpy, closed).
pub fn torus_of(n: usize) -> Mesh {
    let nu = ((n as f64 / 2.0 / 0.35).sqrt()).max(3.0) as usize;
    let nv = (n / 2 / nu).max(3);
    torus(nu, nv, 0.1)
}

/// `n` independent random triangles in the unit cube (n disconnected pieces).
pub fn soup(n: usize, seed: u64) -> Mesh {
    let mut r = Rng::new(seed);
    let mut p = Vec::with_capacity(3 * n);
    for _ in 0..3 * n {
        p.push(Vec3::new(r.f32(), r.f32(), r.f32()));
    }
    let t = (0..n as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    mesh("soup", p, t)
}

/// `m` with its positions multiplied by `s` (the shared helper).
pub use crate::common::scaled_mesh as scaled;

/// Reads a shared scan with the project's PLY reader.
pub fn read_scan(path: &std::path::Path) -> Mesh {
    hofcr::mesh::read_ply(path)
        .expect("the shared scans are valid")
        .0
}

use hofcr::cluster::{ClusterHierarchy, ClusterId};

/// Checks the structural statements of the issue on `h` built from `m`: leaves cover every
/// triangle exactly once, children's ranges partition their parent's, areas add up, every
/// vertex of a cluster lies in its box, A_n ≤ A. Returns the number of clusters checked.
pub fn check_invariants(m: &Mesh, h: &ClusterHierarchy) -> usize {
    let n = m.triangle_count();
    assert_eq!(h.triangle_count(), n);
    assert_eq!(h.len(), 2 * n - 1);
    let mut seen = vec![false; n];
    for &t in h.faces() {
        assert!(!seen[t as usize], "triangle {t} appears twice");
        seen[t as usize] = true;
    }
    assert!(seen.iter().all(|&s| s), "a triangle is missing");
    let root = h.root();
    assert_eq!(h.parent(root), None);
    assert_eq!(h.face_range(root), 0..n);
    let total = m.total_area();
    assert!(
        (h.area(root) - total).abs() <= 1e-5 * total,
        "{} vs {total}",
        h.area(root)
    );
    for i in 0..h.len() as u32 {
        let id = ClusterId(i);
        let r = h.face_range(id);
        assert!(!r.is_empty());
        if let Some([a, b]) = h.children(id) {
            assert_eq!(h.parent(a), Some(id));
            assert_eq!(h.parent(b), Some(id));
            let (ra, rb) = (h.face_range(a), h.face_range(b));
            assert_eq!(ra.start, r.start);
            assert_eq!(ra.end, rb.start);
            assert_eq!(rb.end, r.end);
            let s = h.area(a) + h.area(b);
            assert!(
                (h.area(id) - s).abs() <= 1e-5 * s,
                "areas do not add up at {i}"
            );
        } else {
            assert!(h.is_leaf(id));
            assert_eq!(r.len(), 1);
            let t = h.faces()[r.start] as usize;
            assert!((h.area(id) - m.area(t)).abs() <= 1e-12 * m.area(t));
        }
        let a = h.area(id);
        assert!(h.normal_area(id) <= a * (1.0 + 1e-5), "A_n > A at {i}");
        let b = h.obb(id);
        let tol = 1e-5 * b.diagonal().max(1e-30);
        for pos in r {
            for v in h.triangles()[pos] {
                let p = h.vertices()[v as usize];
                assert!(
                    b.contains(p, tol),
                    "vertex {v} outside the box of cluster {i}: {:?}",
                    b.local(p)
                );
            }
        }
    }
    h.len()
}
