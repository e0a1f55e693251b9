//! The built-in scenes of `docs/VALIDATION.md` "Scenes": `cornell`, `sculpture[:N]`,
//! `furnace`, `plates`, and the curved-cluster cases `bumpy-sphere[:N]` and
//! `smooth-sphere[:N]`. They need nothing outside the repository.

use super::material::{Material, Rgb};
use super::scene::{Camera, Model, Scene, Similarity};
use super::trimesh::{Mesh, MeshParts};
use super::{LoadedFile, place_file, unused_vertices};
use crate::error::{Error, Result, Source};
use glam::Vec3;
use std::sync::Arc;

/// The names `builtin:NAME` accepts.
pub const BUILTIN_NAMES: [&str; 6] = [
    "cornell",
    "sculpture",
    "furnace",
    "plates",
    "bumpy-sphere",
    "smooth-sphere",
];

/// The default triangle count of `builtin:bumpy-sphere` and `builtin:smooth-sphere` (an
/// icosphere subdivided five times).
pub const SPHERE_DEFAULT_TRIANGLES: usize = 20_480;

/// The default triangle count of `builtin:sculpture`.
pub const SCULPTURE_DEFAULT_TRIANGLES: usize = 100_000;

/// Builds `builtin:NAME[:TRIANGLES]` from the part after `builtin:`.
pub fn builtin_scene(spec: &str) -> Result<Scene> {
    let source = Source(format!("builtin:{spec}"));
    let (name, count) = match spec.split_once(':') {
        Some((n, c)) => {
            let c: usize = c
                .parse()
                .map_err(|_| Error::invalid(&source, format!("'{c}' is not a triangle count")))?;
            (n, Some(c))
        }
        None => (spec, None),
    };
    let counted = ["sculpture", "bumpy-sphere", "smooth-sphere"];
    if count.is_some() && !counted.contains(&name) {
        return Err(Error::invalid(
            &source,
            format!(
                "builtin:{name} takes no triangle count (builtin:sculpture:N, \
                 builtin:bumpy-sphere:N and builtin:smooth-sphere:N do)"
            ),
        ));
    }
    match name {
        "cornell" => cornell(),
        "sculpture" => {
            let n = count.unwrap_or(SCULPTURE_DEFAULT_TRIANGLES);
            if !(12..=50_000_000).contains(&n) {
                return Err(Error::invalid(
                    &source,
                    format!("triangle count {n} is outside 12..=50000000"),
                ));
            }
            sculpture_room(n)
        }
        "furnace" => furnace(),
        "plates" => plates(),
        "bumpy-sphere" | "smooth-sphere" => {
            let n = count.unwrap_or(SPHERE_DEFAULT_TRIANGLES);
            if !(20..=20 * 4usize.pow(10)).contains(&n) {
                return Err(Error::invalid(
                    &source,
                    format!("triangle count {n} is outside 20..={}", 20 * 4usize.pow(10)),
                ));
            }
            sphere_room(name == "bumpy-sphere", n)
        }
        _ => Err(Error::invalid(
            &source,
            format!(
                "unknown built-in scene '{name}' (available: {})",
                BUILTIN_NAMES.join(", ")
            ),
        )),
    }
}

fn material(name: &str, reflectance: [f32; 3], emittance: [f32; 3]) -> Material {
    Material {
        name: name.to_string(),
        reflectance: Rgb(reflectance),
        emittance: Rgb(emittance),
    }
}

/// Adds `parts` as one model placed once (its own output block) in `scene`.
fn add_part(scene: &mut Scene, scene_name: &str, parts: MeshParts) -> Result<()> {
    let source = Source(format!("builtin:{scene_name}/{}", parts.name));
    let name = parts.name.clone();
    let mesh = Mesh::new(&source, parts)?;
    let vertex_count = mesh.vertex_count() as u32;
    let unused = unused_vertices(&mesh);
    let model = scene.add_model(Model {
        mesh: Arc::new(mesh),
        source: source.clone(),
        source_vertices: None,
    });
    let file = LoadedFile {
        models: vec![model],
        vertex_count,
        unused,
        source,
    };
    place_file(scene, &file, Similarity::IDENTITY, None, &name);
    Ok(())
}

/// A grid over the quadrilateral p0 p1 p2 p3 (bilinear, so skewed quads work) with
/// `nu` × `nv` cells, two triangles each; the front faces (p1 − p0) × (p3 − p0).
fn quad_grid(name: &str, corners: [Vec3; 4], nu: u32, nv: u32, mat: Material) -> MeshParts {
    let [p0, p1, p2, p3] = corners;
    let mut positions = Vec::with_capacity(((nu + 1) * (nv + 1)) as usize);
    for j in 0..=nv {
        let v = j as f32 / nv as f32;
        for i in 0..=nu {
            let u = i as f32 / nu as f32;
            let a = p0.lerp(p1, u);
            let b = p3.lerp(p2, u);
            positions.push(a.lerp(b, v));
        }
    }
    let idx = |i: u32, j: u32| j * (nu + 1) + i;
    let mut triangles = Vec::with_capacity((2 * nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            triangles.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
            triangles.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    MeshParts {
        name: name.to_string(),
        triangle_materials: vec![0; triangles.len()],
        positions,
        triangles,
        materials: vec![mat],
        vertex_reflectance: None,
    }
}

/// A rectangle grid from a corner and two edges; the front faces edge_u × edge_v.
pub(crate) fn rectangle_grid(
    name: &str,
    corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    nu: u32,
    nv: u32,
    mat: Material,
) -> MeshParts {
    quad_grid(
        name,
        [
            corner,
            corner + edge_u,
            corner + edge_u + edge_v,
            corner + edge_v,
        ],
        nu,
        nv,
        mat,
    )
}

/// Orders a quad's corners so that (p1 − p0) × (p3 − p0) points towards `reference` (or
/// away from it when `outward`).
fn orient(mut q: [Vec3; 4], reference: Vec3, outward: bool) -> [Vec3; 4] {
    let n = (q[1] - q[0]).cross(q[3] - q[0]);
    let centre = 0.25 * (q[0] + q[1] + q[2] + q[3]);
    let towards = (reference - centre).dot(n) > 0.0;
    if towards == outward {
        q.swap(1, 3);
    }
    q
}

/// The Cornell box with its published geometry (Cornell Program of Computer Graphics,
/// millimetres converted to metres). The light is lowered 0.1 mm below the ceiling so the two
/// are not coplanar. Reflectances are the usual RGB fits of the measured spectra; the light's
/// emittance is π × the radiance (17, 12, 4) W/(m² sr) common in renderers' versions.
fn cornell() -> Result<Scene> {
    let mm = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * 1e-3;
    let white = material("white", [0.725, 0.71, 0.68], [0.0; 3]);
    let red = material("red", [0.63, 0.065, 0.05], [0.0; 3]);
    let green = material("green", [0.14, 0.45, 0.091], [0.0; 3]);
    let pi = std::f32::consts::PI;
    let light = material(
        "light",
        [0.78, 0.78, 0.78],
        [17.0 * pi, 12.0 * pi, 4.0 * pi],
    );
    let inside = mm(278.0, 274.4, 279.6);
    let mut scene = Scene::default();
    let room: [(&str, [Vec3; 4], &Material); 5] = [
        (
            "floor",
            [
                mm(552.8, 0.0, 0.0),
                mm(0.0, 0.0, 0.0),
                mm(0.0, 0.0, 559.2),
                mm(549.6, 0.0, 559.2),
            ],
            &white,
        ),
        (
            "ceiling",
            [
                mm(556.0, 548.8, 0.0),
                mm(556.0, 548.8, 559.2),
                mm(0.0, 548.8, 559.2),
                mm(0.0, 548.8, 0.0),
            ],
            &white,
        ),
        (
            "back",
            [
                mm(549.6, 0.0, 559.2),
                mm(0.0, 0.0, 559.2),
                mm(0.0, 548.8, 559.2),
                mm(556.0, 548.8, 559.2),
            ],
            &white,
        ),
        (
            "right",
            [
                mm(0.0, 0.0, 559.2),
                mm(0.0, 0.0, 0.0),
                mm(0.0, 548.8, 0.0),
                mm(0.0, 548.8, 559.2),
            ],
            &green,
        ),
        (
            "left",
            [
                mm(552.8, 0.0, 0.0),
                mm(549.6, 0.0, 559.2),
                mm(556.0, 548.8, 559.2),
                mm(556.0, 548.8, 0.0),
            ],
            &red,
        ),
    ];
    for (name, q, m) in room {
        scene_part_quad(&mut scene, name, orient(q, inside, false), 16, (*m).clone())?;
    }
    let blocks: [(&str, [[f32; 3]; 20]); 2] = [
        (
            "short_block",
            [
                [130.0, 165.0, 65.0],
                [82.0, 165.0, 225.0],
                [240.0, 165.0, 272.0],
                [290.0, 165.0, 114.0],
                [290.0, 0.0, 114.0],
                [290.0, 165.0, 114.0],
                [240.0, 165.0, 272.0],
                [240.0, 0.0, 272.0],
                [130.0, 0.0, 65.0],
                [130.0, 165.0, 65.0],
                [290.0, 165.0, 114.0],
                [290.0, 0.0, 114.0],
                [82.0, 0.0, 225.0],
                [82.0, 165.0, 225.0],
                [130.0, 165.0, 65.0],
                [130.0, 0.0, 65.0],
                [240.0, 0.0, 272.0],
                [240.0, 165.0, 272.0],
                [82.0, 165.0, 225.0],
                [82.0, 0.0, 225.0],
            ],
        ),
        (
            "tall_block",
            [
                [423.0, 330.0, 247.0],
                [265.0, 330.0, 296.0],
                [314.0, 330.0, 456.0],
                [472.0, 330.0, 406.0],
                [423.0, 0.0, 247.0],
                [423.0, 330.0, 247.0],
                [472.0, 330.0, 406.0],
                [472.0, 0.0, 406.0],
                [472.0, 0.0, 406.0],
                [472.0, 330.0, 406.0],
                [314.0, 330.0, 456.0],
                [314.0, 0.0, 456.0],
                [314.0, 0.0, 456.0],
                [314.0, 330.0, 456.0],
                [265.0, 330.0, 296.0],
                [265.0, 0.0, 296.0],
                [265.0, 0.0, 296.0],
                [265.0, 330.0, 296.0],
                [423.0, 330.0, 247.0],
                [423.0, 0.0, 247.0],
            ],
        ),
    ];
    for (name, pts) in blocks {
        let p: Vec<Vec3> = pts.iter().map(|&[x, y, z]| mm(x, y, z)).collect();
        let centre = p.iter().fold(Vec3::ZERO, |a, &b| a + b) / p.len() as f32;
        // One model per block: its five visible faces (the bottom rests on the floor).
        let mut parts = MeshParts {
            name: name.to_string(),
            materials: vec![white.clone()],
            ..MeshParts::default()
        };
        for f in 0..5 {
            let q = orient(
                [p[4 * f], p[4 * f + 1], p[4 * f + 2], p[4 * f + 3]],
                centre,
                true,
            );
            append(&mut parts, quad_grid(name, q, 8, 8, white.clone()));
        }
        add_part(&mut scene, "cornell", parts)?;
    }
    let light_quad = [
        mm(343.0, 548.7, 227.0),
        mm(343.0, 548.7, 332.0),
        mm(213.0, 548.7, 332.0),
        mm(213.0, 548.7, 227.0),
    ];
    scene_part_quad(
        &mut scene,
        "light",
        orient(light_quad, inside, false),
        4,
        light,
    )?;
    scene.camera = Some(Camera {
        eye: mm(278.0, 273.0, -800.0),
        at: mm(278.0, 273.0, 0.0),
        up: Vec3::Y,
        // 2 atan(12.5 / 35): the published 35 mm lens on a 25 mm film.
        fov_deg: 2.0 * (12.5f32 / 35.0).atan().to_degrees(),
    });
    Ok(scene)
}

fn scene_part_quad(scene: &mut Scene, name: &str, q: [Vec3; 4], n: u32, m: Material) -> Result<()> {
    add_part(scene, "cornell", quad_grid(name, q, n, n, m))
}

/// Appends `b` to `a` (same single material).
fn append(a: &mut MeshParts, b: MeshParts) {
    let off = a.positions.len() as u32;
    a.positions.extend(b.positions);
    a.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
    a.triangle_materials.extend(b.triangle_materials);
}

/// The surface of the cube [−1, 1]³ as one welded mesh with `k` × `k` cells per face (12 k²
/// triangles, 6 k² + 2 vertices), wound outward, each coordinate warped by tan(c π/4) so the
/// cells project to near-equal areas on the sphere. Every edge is shared by two triangles.
fn cube_lattice(k: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    // (origin, du, dv) in lattice units with du × dv = the outward normal.
    let faces: [([u32; 3], [i64; 3], [i64; 3]); 6] = [
        ([k, 0, 0], [0, 1, 0], [0, 0, 1]),
        ([0, 0, 0], [0, 0, 1], [0, 1, 0]),
        ([0, k, 0], [0, 0, 1], [1, 0, 0]),
        ([0, 0, 0], [1, 0, 0], [0, 0, 1]),
        ([0, 0, k], [1, 0, 0], [0, 1, 0]),
        ([0, 0, 0], [0, 1, 0], [1, 0, 0]),
    ];
    let side = u64::from(k) + 1;
    let key = |p: [i64; 3]| (p[0] as u64 * side + p[1] as u64) * side + p[2] as u64;
    let point = |f: usize, a: u32, b: u32| {
        let (o, du, dv) = faces[f];
        [0, 1, 2].map(|c| i64::from(o[c]) + i64::from(a) * du[c] + i64::from(b) * dv[c])
    };
    let mut keys: Vec<u64> = Vec::with_capacity(6 * (side * side) as usize);
    for f in 0..6 {
        for b in 0..=k {
            for a in 0..=k {
                keys.push(key(point(f, a, b)));
            }
        }
    }
    keys.sort_unstable();
    keys.dedup();
    let positions = keys
        .iter()
        .map(|&key| {
            let c = [key / (side * side), (key / side) % side, key % side];
            let w = |i: u64| {
                (((2 * i) as f64 / f64::from(k) - 1.0) * std::f64::consts::FRAC_PI_4).tan()
            };
            Vec3::new(w(c[0]) as f32, w(c[1]) as f32, w(c[2]) as f32)
        })
        .collect();
    // Every lattice point was inserted above, so the search always finds it.
    let index = |p: [i64; 3]| keys.binary_search(&key(p)).unwrap_or(0) as u32;
    let mut triangles = Vec::with_capacity(12 * (k * k) as usize);
    for f in 0..6 {
        for b in 0..k {
            for a in 0..k {
                let p00 = index(point(f, a, b));
                let p10 = index(point(f, a + 1, b));
                let p11 = index(point(f, a + 1, b + 1));
                let p01 = index(point(f, a, b + 1));
                triangles.push([p00, p10, p11]);
                triangles.push([p00, p11, p01]);
            }
        }
    }
    (positions, triangles)
}

/// The sculpture's radius in direction `d` (unit): a sphere of radius 0.5 with three knobs,
/// two pits (one deep and steep, facing +x, the camera side) and fine ridges — concavities and
/// self-shadowing at several scales. Fixed: every triangle count samples this same surface.
fn sculpture_radius(d: Vec3) -> f32 {
    // (centre direction, amplitude, width): exp(−(1 − d·c)/w) bumps.
    const BUMPS: [([f32; 3], f32, f32); 6] = [
        ([0.6, 0.5, 0.62], 0.38, 0.05),
        ([-0.3, 0.8, 0.25], 0.30, 0.04),
        ([0.2, -0.75, 0.45], 0.32, 0.06),
        ([0.95, 0.1, -0.2], -0.34, 0.02),
        ([0.3, 0.35, -0.85], -0.22, 0.05),
        ([-0.7, -0.3, 0.6], -0.18, 0.03),
    ];
    let mut r = 1.0;
    for (c, a, w) in BUMPS {
        let c = Vec3::from(c).normalize();
        r += a * ((d.dot(c) - 1.0) / w).exp();
    }
    r += 0.05 * (7.0 * d.x + 3.0).sin() * (7.0 * d.y).sin() * (7.0 * d.z + 1.0).sin();
    0.5 * r
}

/// The sculpture as mesh parts: `sculpture_radius` sampled on a warped cube lattice of
/// 12 k² triangles, k = round(√(N/12)) (so the count is the nearest such number to N). Closed
/// and wound outward; its base rests just above z = −0.55.
pub fn sculpture_surface(n: usize) -> MeshParts {
    let k = ((n as f64 / 12.0).sqrt().round() as u32).max(1);
    let (dirs, triangles) = cube_lattice(k);
    let positions = dirs
        .iter()
        .map(|&p| {
            let d = p.normalize();
            d * sculpture_radius(d)
        })
        .collect();
    MeshParts {
        name: "sculpture".to_string(),
        triangle_materials: vec![0; triangles.len()],
        positions,
        triangles,
        materials: vec![material("stone", [0.75, 0.73, 0.70], [0.0; 3])],
        vertex_reflectance: None,
    }
}

/// The floor height of the sculpture room (and of `scenes/venus-room.toml`).
pub const ROOM_FLOOR_Z: f32 = -0.55;

/// The three walls and the light of the sculpture room (`docs/VALIDATION.md` "Scenes"; the report's Fig. 4.1
/// set-up): a white floor, a red back wall facing +x, a blue side wall facing +y, a 0.6 m
/// square light at 1.4 m facing down, 40 W/m².
fn room_parts() -> Vec<MeshParts> {
    let z0 = ROOM_FLOOR_Z;
    let (x0, x1, y0, y1, z1) = (-1.0, 1.6, -1.0, 1.3, 1.6);
    vec![
        rectangle_grid(
            "floor",
            Vec3::new(x0, y0, z0),
            Vec3::new(x1 - x0, 0.0, 0.0),
            Vec3::new(0.0, y1 - y0, 0.0),
            16,
            16,
            material("floor", [0.7, 0.7, 0.68], [0.0; 3]),
        ),
        rectangle_grid(
            "back_wall",
            Vec3::new(x0, y0, z0),
            Vec3::new(0.0, y1 - y0, 0.0),
            Vec3::new(0.0, 0.0, z1 - z0),
            16,
            16,
            material("red", [0.7, 0.22, 0.18], [0.0; 3]),
        ),
        rectangle_grid(
            "side_wall",
            Vec3::new(x0, y0, z0),
            Vec3::new(0.0, 0.0, z1 - z0),
            Vec3::new(x1 - x0, 0.0, 0.0),
            16,
            16,
            material("blue", [0.2, 0.32, 0.7], [0.0; 3]),
        ),
        rectangle_grid(
            "light",
            Vec3::new(-0.1, -0.3, 1.4),
            Vec3::new(0.0, 0.6, 0.0),
            Vec3::new(0.6, 0.0, 0.0),
            4,
            4,
            material("light", [0.0; 3], [40.0; 3]),
        ),
    ]
}

fn sculpture_room(n: usize) -> Result<Scene> {
    let mut scene = Scene::default();
    add_part(&mut scene, "sculpture", sculpture_surface(n))?;
    for p in room_parts() {
        add_part(&mut scene, "sculpture", p)?;
    }
    scene.camera = Some(room_camera());
    Ok(scene)
}

/// The camera of the sculpture room.
pub(crate) fn room_camera() -> Camera {
    Camera {
        eye: Vec3::new(3.0, 1.4, 0.9),
        at: Vec3::new(-0.1, -0.1, 0.1),
        up: Vec3::Z,
        fov_deg: 45.0,
    }
}

/// A closed unit box, faces inward, every face e = 1 W/m² and ρ = 0.5: b = e/(1 − ρ) = 2
/// everywhere (`docs/VALIDATION.md`). One model (the furnace has one top-level element).
fn furnace() -> Result<Scene> {
    let (dirs, triangles) = cube_lattice(4);
    let positions = dirs.iter().map(|&p| 0.5 * (p + Vec3::ONE)).collect();
    // Inward: reverse the outward winding.
    let triangles: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let mut scene = Scene::default();
    add_part(
        &mut scene,
        "furnace",
        MeshParts {
            name: "box".to_string(),
            triangle_materials: vec![0; triangles.len()],
            positions,
            triangles,
            materials: vec![material("glow", [0.5; 3], [1.0; 3])],
            vertex_reflectance: None,
        },
    )?;
    scene.camera = Some(Camera {
        eye: Vec3::new(0.5, 0.05, 0.5),
        at: Vec3::new(0.5, 1.0, 0.5),
        up: Vec3::Z,
        fov_deg: 80.0,
    });
    Ok(scene)
}

/// Two parallel unit squares 1 m apart: the upper one emits 1 W/m² downwards with ρ = 0,
/// the lower one is black and faces up. Irradiance on the lower one is Lambert's formula.
fn plates() -> Result<Scene> {
    let mut scene = Scene::default();
    add_part(
        &mut scene,
        "plates",
        rectangle_grid(
            "receiver",
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            16,
            16,
            material("black", [0.0; 3], [0.0; 3]),
        ),
    )?;
    add_part(
        &mut scene,
        "plates",
        rectangle_grid(
            "emitter",
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::Y,
            Vec3::X,
            4,
            4,
            material("emitter", [0.0; 3], [1.0; 3]),
        ),
    )?;
    scene.camera = Some(Camera {
        eye: Vec3::new(2.5, -1.5, 0.5),
        at: Vec3::new(0.5, 0.5, 0.5),
        up: Vec3::Z,
        fov_deg: 40.0,
    });
    Ok(scene)
}

/// The radius of the bumpy sphere at polar angle θ and azimuth φ:
/// r = 0.5 (1 + 0.06 sin 7θ sin 9φ + 0.02 sin(41θ + 3φ) cos 37φ) (m).
pub fn bumpy_radius(theta: f64, phi: f64) -> f64 {
    0.5 * (1.0
        + 0.06 * (7.0 * theta).sin() * (9.0 * phi).sin()
        + 0.02 * (41.0 * theta + 3.0 * phi).sin() * (37.0 * phi).cos())
}

/// A unit icosphere subdivided `level` times (20·4^level triangles, counter-clockwise
/// around the outward normal).
fn icosphere(level: u32) -> (Vec<glam::DVec3>, Vec<[u32; 3]>) {
    use glam::DVec3;
    use std::collections::HashMap;
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(4 * f.len());
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<DVec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push((v[a as usize] + v[b as usize]).normalize());
                (v.len() - 1) as u32
            })
        };
        for [a, b, c] in f {
            let (ab, bc, ca) = (
                midpoint(a, b, &mut v),
                midpoint(b, c, &mut v),
                midpoint(c, a, &mut v),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

/// `builtin:bumpy-sphere[:N]` and `builtin:smooth-sphere[:N]`: a closed sphere of radius
/// 0.5 m (with the bumps of [`bumpy_radius`] when `bumpy`; ρ = 0.7) 5 cm above a 4 m square
/// floor (ρ = 0.6) beside one wall (ρ = 0.6), under one 0.6 m square light 2.5 m up
/// (40 W/m²): curved clusters lit from above and from below. N selects the icosphere level
/// whose 20·4^level triangles are nearest.
fn sphere_room(bumpy: bool, n: usize) -> Result<Scene> {
    let level = (0..=10u32)
        .min_by_key(|&l| (20usize * 4usize.pow(l)).abs_diff(n))
        .unwrap_or(5);
    let (unit, triangles) = icosphere(level);
    let centre = Vec3::new(0.0, 0.0, 0.55);
    let positions = unit
        .iter()
        .map(|p| {
            let r = if bumpy {
                bumpy_radius(p.z.clamp(-1.0, 1.0).acos(), p.y.atan2(p.x))
            } else {
                0.5
            };
            centre + (*p * r).as_vec3()
        })
        .collect();
    let name = if bumpy {
        "bumpy-sphere"
    } else {
        "smooth-sphere"
    };
    let mut scene = Scene::default();
    add_part(
        &mut scene,
        name,
        rectangle_grid(
            "floor",
            Vec3::new(-2.0, -2.0, 0.0),
            Vec3::X * 4.0,
            Vec3::Y * 4.0,
            16,
            16,
            material("floor", [0.6; 3], [0.0; 3]),
        ),
    )?;
    add_part(
        &mut scene,
        name,
        rectangle_grid(
            "wall",
            Vec3::new(-1.2, -2.0, 0.0),
            Vec3::Y * 4.0,
            Vec3::Z * 2.5,
            16,
            10,
            material("wall", [0.6; 3], [0.0; 3]),
        ),
    )?;
    add_part(
        &mut scene,
        name,
        MeshParts {
            name: "sphere".into(),
            triangle_materials: vec![0; triangles.len()],
            positions,
            triangles,
            materials: vec![material("sphere", [0.7; 3], [0.0; 3])],
            vertex_reflectance: None,
        },
    )?;
    add_part(
        &mut scene,
        name,
        rectangle_grid(
            "light",
            Vec3::new(-0.3, -0.3, 2.5),
            Vec3::Y * 0.6,
            Vec3::X * 0.6,
            1,
            1,
            material("light", [0.0; 3], [40.0; 3]),
        ),
    )?;
    scene.camera = Some(Camera {
        eye: Vec3::new(2.6, 1.2, 1.4),
        at: Vec3::new(0.0, 0.0, 0.6),
        up: Vec3::Z,
        fov_deg: 40.0,
    });
    Ok(scene)
}
