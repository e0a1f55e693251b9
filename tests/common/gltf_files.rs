//! glTF 2.0 files written by hand for the tests, as Blender's exporter lays them out: one
//! buffer (a GLB's BIN chunk, or a base64 `data:` URI in a `.gltf`), a float VEC3 POSITION
//! and uint indices per primitive, nodes with TRS transforms.

use serde_json::{Value, json};
use std::path::Path;

/// A glTF document under construction: the JSON's arrays and the one buffer.
#[derive(Default)]
pub struct GltfBuilder {
    /// The binary buffer.
    pub bin: Vec<u8>,
    /// `bufferViews`.
    pub views: Vec<Value>,
    /// `accessors`.
    pub accessors: Vec<Value>,
    /// `meshes`.
    pub meshes: Vec<Value>,
    /// `materials`.
    pub materials: Vec<Value>,
    /// `nodes`.
    pub nodes: Vec<Value>,
    /// `cameras`.
    pub cameras: Vec<Value>,
    /// The default scene's root nodes (every node added by [`GltfBuilder::node`] unless
    /// given otherwise).
    pub roots: Vec<usize>,
    /// `extensionsUsed`.
    pub extensions_used: Vec<String>,
}

impl GltfBuilder {
    /// Appends `bytes` as a buffer view (4-byte aligned) and returns its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views
            .push(json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() }));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// A float VEC3 accessor of `values` and its index.
    pub fn vec3(&mut self, values: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let view = self.view(&bytes);
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in values {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let mut acc = json!({ "bufferView": view, "componentType": 5126, "count": values.len(), "type": "VEC3" });
        // glTF requires POSITION's bounds (f32::min and max pass over a NaN).
        if !values.is_empty() {
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// A uint SCALAR accessor of `indices` and its index.
    pub fn indices(&mut self, indices: &[u32]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessors.push(json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }));
        self.accessors.len() - 1
    }

    /// A material: base colour RGB, emissive factor and, when given, the emissive strength
    /// (`KHR_materials_emissive_strength`).
    pub fn material(
        &mut self,
        name: &str,
        base: [f32; 3],
        emissive: [f32; 3],
        strength: Option<f32>,
    ) -> usize {
        let mut m = json!({
            "name": name,
            "pbrMetallicRoughness": { "baseColorFactor": [base[0], base[1], base[2], 1.0], "metallicFactor": 0.0 },
            "emissiveFactor": emissive,
            "doubleSided": false,
        });
        if let Some(s) = strength {
            m["extensions"] =
                json!({ "KHR_materials_emissive_strength": { "emissiveStrength": s } });
            let ext = "KHR_materials_emissive_strength".to_string();
            if !self.extensions_used.contains(&ext) {
                self.extensions_used.push(ext);
            }
        }
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// A mesh of one triangle primitive and its index.
    pub fn mesh(
        &mut self,
        name: &str,
        positions: &[[f32; 3]],
        triangles: &[[u32; 3]],
        material: Option<usize>,
    ) -> usize {
        let pos = self.vec3(positions);
        let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
        let idx = self.indices(&flat);
        let mut prim = json!({ "attributes": { "POSITION": pos }, "indices": idx, "mode": 4 });
        if let Some(m) = material {
            prim["material"] = json!(m);
        }
        self.meshes
            .push(json!({ "name": name, "primitives": [prim] }));
        self.meshes.len() - 1
    }

    /// Adds a node (its JSON as given) as a root of the scene and returns its index.
    pub fn node(&mut self, node: Value) -> usize {
        self.nodes.push(node);
        self.roots.push(self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// Adds a node that is not a root (a child, referred to by another node).
    pub fn child(&mut self, node: Value) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    /// The JSON document; `uri` is the buffer's URI (None: the GLB's BIN chunk).
    pub fn json(&self, uri: Option<String>) -> Value {
        let mut buffer = json!({ "byteLength": self.bin.len() });
        if let Some(u) = uri {
            buffer["uri"] = json!(u);
        }
        let mut doc = json!({
            "asset": { "version": "2.0", "generator": "hofcr tests" },
            "scene": 0,
            "scenes": [{ "name": "Scene", "nodes": self.roots }],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [buffer],
        });
        if !self.cameras.is_empty() {
            doc["cameras"] = json!(self.cameras);
        }
        if !self.extensions_used.is_empty() {
            doc["extensionsUsed"] = json!(self.extensions_used);
        }
        doc
    }

    /// Writes a `.gltf` with the buffer embedded as a base64 `data:` URI.
    pub fn write_gltf(&self, path: &Path) {
        let uri = format!("data:application/octet-stream;base64,{}", base64(&self.bin));
        std::fs::write(
            path,
            serde_json::to_vec_pretty(&self.json(Some(uri))).unwrap(),
        )
        .unwrap();
    }

    /// Writes a `.glb`.
    pub fn write_glb(&self, path: &Path) {
        std::fs::write(path, glb(&self.json(None), &self.bin)).unwrap();
    }
}

/// A GLB container of `json` and `bin`.
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    for v in [2u32, total as u32, j.len() as u32, 0x4E4F_534A] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&j);
    for v in [b.len() as u32, 0x004E_4942] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&b);
    out
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A node's TRS JSON: `name`, `mesh`, rotation quaternion [x, y, z, w], uniform scale and
/// translation (fields at their defaults are left out, as Blender does).
pub fn trs_node(
    name: &str,
    mesh: usize,
    rotation: [f32; 4],
    scale: f32,
    translation: [f32; 3],
) -> Value {
    let mut n = json!({ "name": name, "mesh": mesh });
    if rotation != [0.0, 0.0, 0.0, 1.0] {
        n["rotation"] = json!(rotation);
    }
    if scale != 1.0 {
        n["scale"] = json!([scale, scale, scale]);
    }
    if translation != [0.0; 3] {
        n["translation"] = json!(translation);
    }
    n
}
