//! [`cluster_self_transfer`]: the self-transfer factor F_CC of every cluster of a hierarchy,
//! estimated by rays between its own faces (`docs/MATH.md` "Self-transfer by rays"). Compute
//! it once per model; the solver reads F_CC for the clusters it makes elements of.

use super::counters::RayCounters;
use super::exact::ExactVisibility;
use super::exclusion::Exclusion;
use crate::cluster::{ClusterHierarchy, ClusterId};
use crate::error::Result;
use glam::Vec3;
use rayon::prelude::*;

/// The R2 sequence's steps (Roberts 2018): 1/φ₂ and 1/φ₂², φ₂ the plastic number.
const R2: [f64; 2] = [0.754_877_666_246_692_7, 0.569_840_290_998_053_3];

/// Faces per parallel task (the result does not depend on it).
const CHUNK: usize = 1024;

/// A 32-bit integer hash (the finaliser of MurmurHash3) scaled to [0, 1).
fn unit_hash(mut x: u32) -> f64 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x85eb_ca6b);
    x ^= x >> 13;
    x = x.wrapping_mul(0xc2b2_ae35);
    x ^= x >> 16;
    f64::from(x) / 4_294_967_296.0
}

/// F_CC for every cluster id of `h` (internal clusters first, then the one-face leaves, as
/// [`ClusterHierarchy`] numbers them; 0 for a leaf): the fraction of the light its faces send
/// out (Lambertian, uniform over each face) that first meets a face of the same cluster from
/// the front. Each face casts `rays_per_face` rays (stratified points and cosine-distributed
/// directions from an R2 sequence offset per face); a ray from face f that first meets face
/// g counts, with weight A_f / rays, for every cluster holding both (the ancestors of their
/// lowest common cluster); other geometry of the scene is not in the test. Deterministic
/// and independent of the thread count.
///
/// Errors only where the triangles cannot be put in a BVH (more than 2³² − 2).
pub fn cluster_self_transfer(h: &ClusterHierarchy, rays_per_face: u32) -> Result<Vec<f32>> {
    let n = h.triangle_count();
    let clusters = h.len();
    let mut out = vec![0.0f32; clusters];
    if n < 2 || rays_per_face == 0 {
        return Ok(out);
    }
    let corners: Vec<[Vec3; 3]> = h
        .triangles()
        .iter()
        .map(|t| t.map(|v| h.vertices()[v as usize]))
        .collect();
    let vis = ExactVisibility::from_triangles(&corners)?;
    let k = rays_per_face;
    // Per face, the clusters its returning rays count for (their lowest common cluster) and
    // the weight, in face order: summed in that order below, whatever the threads did.
    let hits: Vec<Vec<(u32, f64)>> = (0..n)
        .collect::<Vec<_>>()
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut counters = RayCounters::default();
            let mut found = Vec::new();
            for &p in chunk {
                let [a, b, c] = corners[p];
                let cross = (b - a).cross(c - a);
                let area = 0.5 * f64::from(cross.length());
                let normal = cross.normalize_or_zero();
                if area == 0.0 || normal == Vec3::ZERO {
                    continue;
                }
                let (t1, t2) = normal.any_orthonormal_pair();
                let offset = [unit_hash(p as u32), unit_hash(p as u32 ^ 0x5bd1_e995)];
                let place = [
                    unit_hash(p as u32 ^ 0x27d4_eb2f),
                    unit_hash(p as u32 ^ 0x1656_67b1),
                ];
                let exclude = Exclusion::triangle(0, p as u32);
                for j in 0..k {
                    let step = |o: f64, r: f64| (o + f64::from(j) * r).fract();
                    let (u1, u2) = (step(offset[0], R2[0]), step(offset[1], R2[1]));
                    let (u3, u4) = (step(place[0], R2[1]), step(place[1], R2[0]));
                    let r = u1.sqrt();
                    let phi = std::f64::consts::TAU * u2;
                    let dir = (t1 * (r * phi.cos()) as f32
                        + t2 * (r * phi.sin()) as f32
                        + normal * (1.0 - u1).max(0.0).sqrt() as f32)
                        .normalize_or_zero();
                    let s = u3.sqrt();
                    let x =
                        a * (1.0 - s) as f32 + b * (s * (1.0 - u4)) as f32 + c * (s * u4) as f32;
                    let origin = vis.offset_origin(x, normal);
                    let Some(hit) = vis.closest_hit(origin, dir, f32::MAX, &exclude, &mut counters)
                    else {
                        continue;
                    };
                    if !hit.front {
                        continue;
                    }
                    let q = hit.face as usize;
                    let mut id = h.leaf(p);
                    while !h.face_range(id).contains(&q) {
                        match h.parent(id) {
                            Some(up) => id = up,
                            None => break,
                        }
                    }
                    found.push((id.0, area / f64::from(k)));
                }
            }
            found
        })
        .collect();
    // Σ over the rays counted at each lowest common cluster, then up the tree: a cluster
    // holds the returns of every cluster below it.
    let mut returned = vec![0.0f64; clusters];
    for (id, w) in hits.iter().flatten() {
        returned[*id as usize] += w;
    }
    let mut order = Vec::with_capacity(clusters);
    let mut stack: Vec<ClusterId> = h.roots().to_vec();
    while let Some(id) = stack.pop() {
        order.push(id);
        stack.extend(h.children(id).into_iter().flatten());
    }
    for &id in order.iter().rev() {
        if let Some(parent) = h.parent(id) {
            returned[parent.0 as usize] += returned[id.0 as usize];
        }
    }
    for &id in &order {
        let area = h.area(id);
        if !h.is_leaf(id) && area > 0.0 {
            out[id.0 as usize] = (returned[id.0 as usize] / area).clamp(0.0, 1.0) as f32;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cluster::ClusterWeights;
    use crate::error::Source;
    use crate::mesh::{Material, Mesh, MeshParts};

    /// A closed axis-aligned cube seen from inside (faces pointing in): every ray returns,
    /// F = 1 at the root; from outside (a convex block) none does, F = 0.
    fn cube(inward: bool) -> Mesh {
        let v: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        // Outward-facing quads, counter-clockwise seen from outside.
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut tris = Vec::new();
        for q in quads {
            let (a, b) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
            for t in [a, b] {
                tris.push(if inward { [t[0], t[2], t[1]] } else { t });
            }
        }
        let parts = MeshParts {
            positions: v,
            triangle_materials: vec![0; tris.len()],
            triangles: tris,
            materials: vec![Material::default_grey()],
            ..MeshParts::default()
        };
        Mesh::new(&Source("cube".into()), parts).unwrap()
    }

    #[test]
    fn a_closed_room_returns_everything_and_a_block_nothing() {
        for (inward, want) in [(true, 1.0f32), (false, 0.0)] {
            let h = ClusterHierarchy::build(&cube(inward), &ClusterWeights::default()).unwrap();
            let f = cluster_self_transfer(&h, 16).unwrap();
            let root = f[h.root().0 as usize];
            assert!((root - want).abs() < 1e-6, "inward {inward}: F = {root}");
            assert!(f.iter().all(|x| (0.0..=1.0).contains(x)));
        }
    }

    #[test]
    fn the_estimate_does_not_depend_on_the_threads() {
        let h = ClusterHierarchy::build(&cube(true), &ClusterWeights::default()).unwrap();
        let a = cluster_self_transfer(&h, 8).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let b = pool.install(|| cluster_self_transfer(&h, 8).unwrap());
        assert_eq!(a, b);
    }
}
