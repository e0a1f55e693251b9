//! Meshes generated for the cluster tests (grids, tori, spheres, soups) and loaders of the
//! shared scans.
#![allow(dead_code)]

use glam::Vec3;
use hofcr::error::Source;
use hofcr::mesh::{Material, Mesh, MeshParts, Rgb};

/// A mesh of `positions` and `triangles` with one grey material.
pub fn mesh(name: &str, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    Mesh::new(
        &Source(name.into()),
        MeshParts {
            name: name.into(),
            triangle_materials: vec![0; triangles.len()],
            positions,
            triangles,
            materials: vec![Material::default_grey()],
            vertex_reflectance: None,
        },
    )
    .expect("generated meshes are valid")
}

/// The index triangles of an nu × nv quad lattice, wrapping in u and/or v.
fn lattice(nu: usize, nv: usize, wrap_u: bool, wrap_v: bool) -> Vec<[u32; 3]> {
    let (pu, pv) = (
        if wrap_u { nu } else { nu + 1 },
        if wrap_v { nv } else { nv + 1 },
    );
    let id = |i: usize, j: usize| ((i % pu) * pv + (j % pv)) as u32;
    let mut t = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    t
}

/// A flat n × n grid of unit squares in the plane z = `z`, 2n² triangles.
pub fn grid(n: usize, z: f32) -> Mesh {
    let p = (0..=n)
        .flat_map(|i| (0..=n).map(move |j| Vec3::new(i as f32, j as f32, z)))
        .collect();
    mesh("grid", p, lattice(n, n, false, false))
}

/// A torus with radii 1 and 0.35 and a bumpy tube (amplitude `bump`), 2 nu nv triangles.
pub fn torus(nu: usize, nv: usize, bump: f32) -> Mesh {
    let mut p = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = i as f32 / nu as f32 * std::f32::consts::TAU;
        for j in 0..nv {
            let v = j as f32 / nv as f32 * std::f32::consts::TAU;
            let r = 0.35 * (1.0 + bump * (5.0 * u).sin() * (3.0 * v).sin());
            p.push(Vec3::new(
                (1.0 + r * v.cos()) * u.cos(),
                (1.0 + r * v.cos()) * u.sin(),
                r * v.sin(),
            ));
        }
    }
    mesh("torus", p, lattice(nu, nv, true, true))
}

/// A torus of about `n` triangles (bumpy, closed).
pub fn torus_of(n: usize) -> Mesh {
    let nu = ((n as f64 / 2.0 / 0.35).sqrt()).max(3.0) as usize;
    let nv = (n / 2 / nu).max(3);
    torus(nu, nv, 0.1)
}

/// A unit sphere as a latitude–longitude mesh (poles as fans), closed.
pub fn sphere(nlat: usize, nlon: usize) -> Mesh {
    let mut p = vec![Vec3::Z, -Vec3::Z];
    for i in 1..nlat {
        let th = i as f32 / nlat as f32 * std::f32::consts::PI;
        for j in 0..nlon {
            let ph = j as f32 / nlon as f32 * std::f32::consts::TAU;
            p.push(Vec3::new(
                th.sin() * ph.cos(),
                th.sin() * ph.sin(),
                th.cos(),
            ));
        }
    }
    let ring = |i: usize, j: usize| (2 + (i - 1) * nlon + j % nlon) as u32;
    let mut t = Vec::new();
    for j in 0..nlon {
        t.push([0, ring(1, j), ring(1, j + 1)]);
        t.push([1, ring(nlat - 1, j + 1), ring(nlat - 1, j)]);
    }
    for i in 1..nlat - 1 {
        for j in 0..nlon {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i + 1, j),
                ring(i + 1, j + 1),
                ring(i, j + 1),
            );
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    mesh("sphere", p, t)
}

/// A deterministic generator: the project's SplitMix64 (from `reference`).
pub struct Rng(hofcr::reference::SplitMix64);

impl Rng {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(hofcr::reference::SplitMix64::for_point(seed, 0, 0))
    }
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.0.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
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

/// A copy of `m` with every position multiplied by `s`.
pub fn scaled(m: &Mesh, s: f32) -> Mesh {
    let parts = MeshParts {
        name: m.name().into(),
        positions: m.positions().iter().map(|p| *p * s).collect(),
        triangles: m.triangles().to_vec(),
        triangle_materials: m.triangle_materials().to_vec(),
        materials: m.materials().to_vec(),
        vertex_reflectance: m.vertex_reflectance().map(<[Rgb]>::to_vec),
    };
    Mesh::new(&Source("scaled".into()), parts).expect("a scaled valid mesh is valid")
}

/// The path of a shared scan, or `None` (with the reason printed) when it is absent.
pub fn shared_data(file: &str) -> Option<std::path::PathBuf> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(file);
    if p.exists() {
        Some(p)
    } else {
        println!("skipped: {} is absent", p.display());
        None
    }
}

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
