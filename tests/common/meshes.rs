//! Meshes generated for the tests (grids, tori, spheres) and a deterministic generator,
//! shared by the cluster tests (`tests/hierarchy/cluster_util.rs`) and the multiresolution
//! visibility tests.

use glam::Vec3;
use hofcr::error::Source;
use hofcr::mesh::{Material, Mesh, MeshParts};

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
