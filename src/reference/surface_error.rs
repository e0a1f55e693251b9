//! The surface error measure of `docs/VALIDATION.md`: area-weighted L2 of the Rec. 709 luminance over
//! probe points spread uniformly by area (fixed seed), relative to the mean reference
//! luminance.

use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::sampling::SplitMix64;
use crate::solution::Probe;
use crate::visibility::{ExactVisibility, Exclusion, RayCounters};

/// How near another surface may lie in front of a probe, as a fraction of the scene's
/// diagonal, before the probe counts as under it ([`uncovered_probes`]).
pub const COVERED_FRACTION: f64 = 1e-4;

/// The probes on a surface a display can show, in order, and how many were dropped: a probe
/// whose ray along its normal meets another surface within [`COVERED_FRACTION`] of the
/// scene's `diagonal` lies in a fold of a scan (on the Venus's cheek, a flipped triangle
/// 20 µm over the surface: the reference there is black, while every element of a hierarchy
/// spans the fold). Surfaces in contact or millimetres apart at room scale are kept.
pub fn uncovered_probes(
    probes: Vec<Probe>,
    vis: &ExactVisibility,
    diagonal: f64,
) -> (Vec<Probe>, usize) {
    let reach = (COVERED_FRACTION * diagonal) as f32;
    let mut counters = RayCounters::default();
    let before = probes.len();
    let kept: Vec<Probe> = probes
        .into_iter()
        .filter(|p| {
            let origin = vis.offset_origin(p.position, p.normal);
            vis.closest_hit(origin, p.normal, reach, &Exclusion::NONE, &mut counters)
                .is_none()
        })
        .collect();
    let dropped = before - kept.len();
    (kept, dropped)
}

/// Rec. 709 luminance Y = 0.2126 R + 0.7152 G + 0.0722 B.
pub fn luminance(c: &[f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// `count` probe points spread uniformly by area over every placed triangle of `scene`
/// (a triangle with probability A_t / A, then a uniform point on it), each with its
/// triangle's front normal. Deterministic for a given `seed`. Empty for an empty scene.
pub fn surface_probes(scene: &Scene, count: usize, seed: u64) -> Vec<Probe> {
    let mut tris = Vec::with_capacity(scene.triangle_count());
    let mut cdf = Vec::with_capacity(scene.triangle_count());
    let mut acc = 0.0f64;
    for inst in &scene.instances {
        let mesh = &scene.model_of(inst).mesh;
        for f in 0..mesh.triangle_count() {
            acc += scene.world_area_vector(inst, f).length();
            tris.push((inst, f));
            cdf.push(acc);
        }
    }
    if tris.is_empty() || !(acc > 0.0 && acc.is_finite()) {
        return Vec::new();
    }
    let mut rng = SplitMix64::for_point(seed, 2, 0);
    (0..count)
        .map(|_| {
            let u = rng.next_f64() * acc;
            let i = cdf.partition_point(|&c| c <= u).min(tris.len() - 1);
            let (inst, f) = tris[i];
            let mesh = &scene.model_of(inst).mesh;
            let c = mesh.corners(f).map(|p| inst.transform.point(p));
            let su = rng.next_f64().sqrt();
            let v = rng.next_f64();
            let (w1, w2) = ((v * su) as f32, ((1.0 - v) * su) as f32);
            Probe {
                position: c[0] + w1 * (c[1] - c[0]) + w2 * (c[2] - c[0]),
                normal: scene
                    .world_area_vector(inst, f)
                    .normalize_or_zero()
                    .as_vec3(),
            }
        })
        .collect()
}

/// `count` segments between random surface points ([`surface_probes`] of 2 `count` points,
/// `seed`), each end moved off its surface by [`ExactVisibility::offset_origin`]: the rays
/// the visibility benchmarks and `hofcr chart scaling` time.
pub fn surface_segments(
    scene: &Scene,
    exact: &ExactVisibility,
    count: usize,
    seed: u64,
) -> Vec<[glam::Vec3; 2]> {
    let probes = surface_probes(scene, 2 * count, seed);
    let lift = |p: &Probe| exact.offset_origin(p.position, p.normal);
    probes
        .chunks_exact(2)
        .map(|pair| [lift(&pair[0]), lift(&pair[1])])
        .collect()
}

/// The relative surface error of `estimate` against `reference` at probes spread uniformly
/// by area (so the plain mean over probes is the area-weighted mean):
///
/// err = √( mean_p (Y_est(p) − Y_ref(p))² ) / mean_p Y_ref(p),
///
/// Y the Rec. 709 luminance ([`luminance`]). Errors when the lengths differ, the lists are
/// empty, or the mean reference luminance is not positive.
pub fn relative_surface_error(reference: &[[f64; 3]], estimate: &[[f64; 3]]) -> Result<f64> {
    if reference.len() != estimate.len() || reference.is_empty() {
        return Err(Error::Option(format!(
            "surface error: {} reference values against {} estimates",
            reference.len(),
            estimate.len()
        )));
    }
    let n = reference.len() as f64;
    let mean_ref = reference.iter().map(luminance).sum::<f64>() / n;
    if !(mean_ref > 0.0 && mean_ref.is_finite()) {
        return Err(Error::Option(format!(
            "surface error: the mean reference luminance is {mean_ref}, not positive"
        )));
    }
    let sq = reference
        .iter()
        .zip(estimate)
        .map(|(r, e)| (luminance(e) - luminance(r)).powi(2))
        .sum::<f64>()
        / n;
    Ok(sq.sqrt() / mean_ref)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_is_relative_rms_of_luminance() {
        let r = [[1.0; 3], [3.0; 3]];
        let e = [[1.0; 3], [4.0; 3]];
        // mean Y_ref = 2, rms diff = √(1/2).
        let got = relative_surface_error(&r, &e).unwrap();
        assert!((got - (0.5f64).sqrt() / 2.0).abs() < 1e-12);
        assert!(relative_surface_error(&r, &e[..1]).is_err());
        assert!(relative_surface_error(&[[0.0; 3]], &[[1.0; 3]]).is_err());
    }

    #[test]
    fn probes_are_uniform_by_area_and_deterministic() {
        let scene = crate::mesh::load_scene("builtin:plates").unwrap();
        let a = surface_probes(&scene, 4000, 7);
        assert_eq!(a, surface_probes(&scene, 4000, 7));
        // Two unit squares: half the probes on each (binomial σ = √1000 ≈ 32).
        let upper = a.iter().filter(|p| p.position.z > 0.5).count();
        assert!((upper as i64 - 2000).abs() < 160, "{upper}");
        assert!(a.iter().all(|p| (p.normal.z.abs() - 1.0).abs() < 1e-6));
    }

    /// A probe under a flipped triangle 10 µm over a 1 m floor is dropped; one under a
    /// sheet 1 cm up, one beside the flap and one facing away from it are kept.
    #[test]
    fn probes_under_a_fold_are_dropped() {
        use glam::Vec3;
        let floor = [
            [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)],
            [Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        ];
        let flap = [
            Vec3::new(0.1, 0.1, 1e-5),
            Vec3::new(0.1, 0.3, 1e-5),
            Vec3::new(0.3, 0.1, 1e-5),
        ];
        let sheet = [
            Vec3::new(0.6, 0.6, 0.01),
            Vec3::new(0.9, 0.6, 0.01),
            Vec3::new(0.6, 0.9, 0.01),
        ];
        let vis = ExactVisibility::from_triangles(&[floor[0], floor[1], flap, sheet]).unwrap();
        let probe = |x: f32, y: f32, nz: f32| Probe {
            position: Vec3::new(x, y, 0.0),
            normal: Vec3::new(0.0, 0.0, nz),
        };
        let probes = vec![
            probe(0.15, 0.15, 1.0),
            probe(0.7, 0.7, 1.0),
            probe(0.5, 0.2, 1.0),
            probe(0.15, 0.15, -1.0),
        ];
        let (kept, dropped) = uncovered_probes(probes.clone(), &vis, 2f64.sqrt());
        assert_eq!(dropped, 1);
        assert_eq!(kept, probes[1..].to_vec());
    }
}
