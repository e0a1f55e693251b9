//! [`scene_geometry_hash`]: the identity of a scene's placed geometry, which a `.irrmap`
//! records so that `hofcr render` refuses a scene whose geometry differs.

use crate::mesh::Scene;

/// FNV-1a 64-bit offset basis.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a 64-bit prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 (Fowler–Noll–Vo, variant 1a) of a byte stream, fed in pieces.
#[derive(Clone, Copy, Debug)]
struct Fnv64(u64);

impl Fnv64 {
    fn new() -> Self {
        Fnv64(FNV_OFFSET)
    }

    fn bytes(&mut self, data: &[u8]) {
        for &b in data {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(FNV_PRIME);
        }
    }

    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }

    fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }
}

/// The identity of a scene's placed geometry, a 64-bit FNV-1a hash, stable across runs,
/// builds and platforms (it depends only on the bit patterns below, little-endian).
///
/// Per model, in order: a hash of the ASCII tag `hofcr-model-v1`, the vertex count (`u64`),
/// every position's x, y, z (`f32` bits), the triangle count (`u64`) and every triangle's
/// three vertex indices (`u32`). The scene's hash covers the tag `hofcr-scene-v1`, the
/// instance count (`u64`), and per instance in order its model's hash (`u64`), its triangle
/// count (`u64`) and its transform: rotation quaternion x, y, z, w, scale, translation x, y,
/// z (`f32` bits). Materials, names, the camera and the warnings are **not** included: the
/// map's element domains and face tables depend only on the geometry, and `render` is
/// refused only when that differs; a map re-rendered with changed materials
/// shows b = e + ρ·E with the new e and ρ.
pub fn scene_geometry_hash(scene: &Scene) -> u64 {
    let model_hashes: Vec<u64> = scene
        .models
        .iter()
        .map(|m| {
            let mut h = Fnv64::new();
            h.bytes(b"hofcr-model-v1");
            let mesh = &m.mesh;
            h.u64(mesh.positions().len() as u64);
            for p in mesh.positions() {
                for c in p.to_array() {
                    h.f32(c);
                }
            }
            h.u64(mesh.triangles().len() as u64);
            for t in mesh.triangles() {
                for &v in t {
                    h.u32(v);
                }
            }
            h.0
        })
        .collect();
    let mut h = Fnv64::new();
    h.bytes(b"hofcr-scene-v1");
    h.u64(scene.instances.len() as u64);
    for inst in &scene.instances {
        let model = model_hashes.get(inst.model as usize).copied().unwrap_or(0);
        h.u64(model);
        h.u64(scene.model_of(inst).mesh.triangle_count() as u64);
        let t = &inst.transform;
        for c in t.rotation().to_array() {
            h.f32(c);
        }
        h.f32(t.scale());
        for c in t.translation().to_array() {
            h.f32(c);
        }
    }
    h.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        let hash = |b: &[u8]| {
            let mut h = Fnv64::new();
            h.bytes(b);
            h.0
        };
        assert_eq!(hash(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(hash(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(hash(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn geometry_hash_ignores_materials_but_not_geometry() {
        let a = crate::mesh::load_scene("builtin:plates").unwrap();
        let mut b = a.clone();
        b.instances[0].material_override = Some(crate::mesh::Material::default_grey());
        assert_eq!(scene_geometry_hash(&a), scene_geometry_hash(&b));
        let c = crate::mesh::load_scene("builtin:furnace").unwrap();
        assert_ne!(scene_geometry_hash(&a), scene_geometry_hash(&c));
        let mut d = a.clone();
        d.instances[0].transform =
            crate::mesh::Similarity::new(glam::Quat::IDENTITY, 2.0, glam::Vec3::ZERO).unwrap();
        assert_ne!(scene_geometry_hash(&a), scene_geometry_hash(&d));
    }
}
