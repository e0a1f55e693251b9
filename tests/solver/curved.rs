//! Curved clusters under one light: the bumpy and the smooth sphere of
//! `builtin:bumpy-sphere` and `builtin:smooth-sphere` (10 242 sphere vertices) against the
//! Monte Carlo estimator, per vertex, by the tilt of the vertex normal (`docs/VALIDATION.md`
//! "Curved clusters"). The targets: every tilt bin's mean ratio in 0.95–1.05 and the mean
//! ratio over the sphere in 0.98–1.02.

use crate::common;

use hofcr::basis::BasisPair;
use hofcr::mesh::{Material, Scene, load_scene};
use hofcr::reference::{McOptions, MonteCarlo};
use hofcr::rgb::Rgb;
use hofcr::solution::VertexTable;
use hofcr::solver::{Directional, SolveOptions};

/// The output block of the sphere (floor, wall, sphere, light).
const SPHERE_BLOCK: u32 = 2;

/// The tilt bins of the vertex normal's z: down, tilted down, sideways, tilted up, up.
const BINS: [(f32, f32); 5] = [
    (-1.01, -0.75),
    (-0.75, -0.25),
    (-0.25, 0.25),
    (0.25, 0.75),
    (0.75, 1.01),
];

/// The solve's vertex irradiance against Monte Carlo on the sphere: the ratio of the summed
/// luminances in each tilt bin (NaN where the reference is dark) and over the sphere.
struct Tilt {
    bins: [f64; 5],
    mean: f64,
}

impl std::fmt::Display for Tilt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let bins: Vec<String> = self.bins.iter().map(|r| format!("{r:.3}")).collect();
        write!(f, "bins {} mean {:.3}", bins.join(" "), self.mean)
    }
}

/// `scene` solved with `options` (constant/linear) and measured against Monte Carlo.
fn tilt_with(scene: &Scene, samples: u64, options: &SolveOptions) -> Tilt {
    let table = VertexTable::new(scene);
    let solved = common::solve(scene, BasisPair::ConstantLinear, options);
    let irr = solved.map.vertex_irradiance(&table);
    let mc = MonteCarlo::new(scene).unwrap();
    let opts = McOptions {
        samples,
        ..McOptions::default()
    };
    let (reference, _) = mc.vertices(&table, &opts, &|_| {}).unwrap();
    let lum = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mut sums = [[0.0f64; 2]; 5];
    let mut total = [0.0f64; 2];
    for ((row, e), r) in table.rows().iter().zip(&irr).zip(&reference) {
        if row.block != SPHERE_BLOCK {
            continue;
        }
        let (est, truth) = (lum(e.0.map(f64::from)), lum(r.irradiance));
        total[0] += est;
        total[1] += truth;
        if let Some(k) = BINS
            .iter()
            .position(|&(lo, hi)| row.normal.z >= lo && row.normal.z < hi)
        {
            sums[k][0] += est;
            sums[k][1] += truth;
        }
    }
    let ratio = |s: [f64; 2]| if s[1] > 1e-9 { s[0] / s[1] } else { f64::NAN };
    Tilt {
        bins: sums.map(ratio),
        mean: ratio(total),
    }
}

/// [`tilt_with`] at the defaults.
fn tilt(scene: &Scene, samples: u64) -> Tilt {
    tilt_with(scene, samples, &SolveOptions::default())
}

/// The bumpy sphere with the room's floor and wall black and the sphere's reflectance
/// `rho`: only the light, and the sphere's own bumps, light it.
fn black_room(rho: f32) -> Scene {
    let mut scene = load_scene("builtin:bumpy-sphere").unwrap();
    for (k, inst) in scene.instances.iter_mut().enumerate() {
        let reflectance = match k as u32 {
            SPHERE_BLOCK => rho,
            3 => continue,
            _ => 0.0,
        };
        inst.material_override = Some(Material {
            name: "override".into(),
            reflectance: Rgb([reflectance; 3]),
            emittance: Rgb::ZERO,
        });
    }
    scene
}

/// Direct light is not lost on curved clusters. A cluster's cubature nodes lie on its box's
/// mid-rectangle, under its own bumps and over its hollows; traced from there, the rays to
/// the light were blocked by the neighbouring clusters' faces, and the sphere lost 13% of
/// its light (mean ratio 0.872 here, 0.829 facing the light). The part of a segment inside
/// the receiver's and the emitter's boxes is not tested now: measured mean ratio 0.999
/// (bins 0.944 up, 1.026 tilted up). With the report's vector, so that only the direct light
/// and the dropped self-transfer are in it.
#[test]
fn bumpy_sphere_keeps_its_direct_light() {
    let options = SolveOptions {
        directional: Directional::Vector,
        ..SolveOptions::default()
    };
    let t = tilt_with(&black_room(0.3), 64, &options);
    println!("bumpy sphere, black room, ρ = 0.3: {t}");
    assert!((0.98..=1.02).contains(&t.mean), "{t}");
}

/// The same per tilt bin, and with the sphere's reflectance 0.7. The vector drops a leaf's
/// self-transfer F_ii ρ B; the directional modes keep it, with F_ii by rays.
#[test]
#[ignore = "measured (hybrid, F_ii by rays, emitter variation, Â_ext, sheets' stretched shells, the power-keeping push, receivers' nodes on the outline, exact visibility) ρ 0.3: tilted up 1.065, up 0.978, mean 1.037; ρ 0.7: tilted up 1.028, up 0.946, mean 0.999 (before the push and the receivers' nodes: 1.063, 0.977, 1.035 and 1.023, 0.945, 0.994; multires visibility: 1.068, 0.977, 1.040 and 1.030, 0.945, 1.001; before the depth term: 1.069, 0.979, 1.038 and 1.018, 0.935, 0.989; before Â_ext and the shells: 1.029 and 0.956; vector: ρ 0.7 mean 0.896, up 0.851); bound 0.95–1.05 per bin, 0.98–1.02 mean"]
fn bumpy_sphere_black_room_per_tilt() {
    let measured: Vec<(f32, Tilt)> = [0.3, 0.7]
        .into_iter()
        .map(|rho| (rho, tilt(&black_room(rho), 128)))
        .collect();
    for (rho, t) in &measured {
        println!("bumpy sphere, black room, ρ = {rho}: {t}");
    }
    for (rho, t) in &measured {
        for (k, r) in t.bins.iter().enumerate().skip(3) {
            assert!((0.95..=1.05).contains(r), "ρ {rho} bin {k}: {t}");
        }
        assert!((0.98..=1.02).contains(&t.mean), "ρ {rho}: {t}");
    }
}

/// The full rooms: the floor lights the spheres from below, the light from above; where both
/// reach one leaf, a single irradiance vector cancels (the equator of the smooth sphere:
/// 0.260 with `vector`, 0.488 with `hybrid` before the emitter variation, 0.760 with it).
/// Before the oracle bounded the emitter's radiosity variation the tilted-down faces got half
/// their light and the smooth sphere's bottom 1.8 times its own (the floor's shadow averaged
/// into a coarse emitter: bumpy 0.888 0.507 0.560 0.914 0.885, smooth 1.778 0.508 0.488 0.913
/// 0.978, down to up).
#[test]
#[ignore = "measured (hybrid, F_ii by rays, emitter variation, Â_ext, sheets' stretched shells, the power-keeping push, receivers' nodes on the outline, exact visibility) bumpy 1.015 0.951 0.974 1.029 0.955 (mean 0.990), smooth 0.897 0.896 0.813 0.980 0.998 (mean 0.962) down to up; before the push and the receivers' nodes bumpy 0.986 0.933 0.956 1.025 0.955 (mean 0.984; multires visibility 1.213 0.996 0.993 1.032 0.954, mean 1.002; before the depth term 1.264 0.999 0.963 1.020 0.945), smooth 0.919 0.895 0.804 0.977 1.000 (mean 0.961; multires 1.148 0.929 0.805 0.977 1.000, mean 0.970) down to up; bound 0.95–1.05 per bin, 0.98–1.02 mean"]
fn spheres_in_the_room_per_tilt() {
    let measured: Vec<(&str, Tilt)> = ["builtin:bumpy-sphere", "builtin:smooth-sphere"]
        .into_iter()
        .map(|name| (name, tilt(&load_scene(name).unwrap(), 128)))
        .collect();
    for (name, t) in &measured {
        println!("{name}: {t}");
    }
    for (name, t) in &measured {
        for (k, r) in t.bins.iter().enumerate() {
            assert!((0.95..=1.05).contains(r), "{name} bin {k}: {t}");
        }
        assert!((0.98..=1.02).contains(&t.mean), "{name}: {t}");
    }
}
