//! The transport kernel (report §3.2): the transport vector m(x, y) and the exact irradiance
//! vector of a uniformly emitting polygon (Lambert's formula in vector form), which handles
//! near and touching pairs where cubature of the 1/r² kernel fails.

use glam::DVec3;
use std::f64::consts::PI;

/// The transport vector without visibility, m(x, y) = max(0, −r·n_y) r / (π ‖r‖⁴) with
/// r = y − x (report §3.2): n_x·m is the point-to-point form factor kernel
/// cos θ_x cos θ_y / (π ‖r‖²). Zero when y is behind its own surface as seen from x, or when
/// r = 0 (never NaN).
pub fn transport_vector(x: DVec3, y: DVec3, n_y: DVec3) -> DVec3 {
    let r = y - x;
    let r2 = r.length_squared();
    let c = -r.dot(n_y);
    if c <= 0.0 || r2 == 0.0 || !r2.is_finite() {
        return DVec3::ZERO;
    }
    r * (c / (PI * r2 * r2))
}

/// The cluster form of the kernel, with the emitter's projected area towards the receiver
/// folded in (`docs/MATH.md` "Clusters as emitters and receivers"): P r̂ / (π ‖r‖²), where
/// `projected_area` is the emitter's projected area in the direction −r̂ (from the emitter
/// towards x) for the part of the emitter a cubature node stands for. Zero for r = 0.
pub fn cluster_kernel(x: DVec3, y: DVec3, projected_area: f64) -> DVec3 {
    let r = y - x;
    let r2 = r.length_squared();
    if r2 == 0.0 || !r2.is_finite() || projected_area <= 0.0 {
        return DVec3::ZERO;
    }
    r * (projected_area / (PI * r2 * r2.sqrt()))
}

/// Newell's normal of a polygon: Σ p_i × p_{i+1}, twice its area along the normal its
/// counter-clockwise winding faces (robust for any planar polygon).
pub(crate) fn newell_normal(polygon: &[DVec3]) -> DVec3 {
    polygon
        .iter()
        .zip(polygon.iter().cycle().skip(1))
        .fold(DVec3::ZERO, |s, (a, b)| s + a.cross(*b))
}

/// The irradiance vector at `x` due to a planar polygon of unit radiosity emitting from its
/// front (the side its counter-clockwise winding faces), by Lambert's formula in vector form:
/// E(x) = (1/2π) Σ_i γ_i (R_i × R_{i+1}) / |R_i × R_{i+1}| with R_i = p_i − x and γ_i the
/// angle between R_i and R_{i+1}, oriented so that E points from x towards the polygon
/// (n_x·E is Lambert's point-to-polygon form factor). Zero when x is behind or in the
/// polygon's plane; edges through x contribute nothing (finite everywhere, never NaN).
pub fn polygon_irradiance_vector(x: DVec3, polygon: &[DVec3]) -> DVec3 {
    let n = polygon.len();
    if n < 3 {
        return DVec3::ZERO;
    }
    let height = (polygon[0] - x).dot(newell_normal(polygon));
    // x must be in front: the front normal points towards x, so (p − x)·n < 0.
    if height.is_nan() || height >= 0.0 {
        return DVec3::ZERO;
    }
    let mut e = DVec3::ZERO;
    for i in 0..n {
        let a = polygon[i] - x;
        let b = polygon[(i + 1) % n] - x;
        let c = a.cross(b);
        let cl = c.length();
        let (al, bl) = (a.length(), b.length());
        if cl <= 1e-300 || al == 0.0 || bl == 0.0 {
            continue;
        }
        let gamma = cl.atan2(a.dot(b));
        e += c * (gamma / cl);
    }
    // With counter-clockwise winding seen from the front, Σ γ (R_i × R_{i+1}) points away
    // from the polygon; the irradiance vector points towards it.
    -e / (2.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square_facing_down(h: f64) -> Vec<DVec3> {
        // Front faces −z: counter-clockwise seen from below.
        vec![
            DVec3::new(0.0, 0.0, h),
            DVec3::new(0.0, 1.0, h),
            DVec3::new(1.0, 1.0, h),
            DVec3::new(1.0, 0.0, h),
        ]
    }

    #[test]
    fn lambert_vector_gives_the_closed_forms() {
        let sq = unit_square_facing_down(1.0);
        // Point under a corner at height 1: F = 0.138532 (`docs/VALIDATION.md`).
        let e = polygon_irradiance_vector(DVec3::ZERO, &sq);
        assert!((e.z - 0.138_532).abs() < 1e-6, "{e}");
        // Under the centre: 0.239456.
        let sq_c: Vec<DVec3> = sq.iter().map(|p| *p - DVec3::new(0.5, 0.5, 0.0)).collect();
        let e = polygon_irradiance_vector(DVec3::ZERO, &sq_c);
        assert!((e.z - 0.239_456).abs() < 1e-6, "{e}");
        assert!(e.x.abs() < 1e-12 && e.y.abs() < 1e-12);
        // Behind the emitter: nothing.
        assert_eq!(
            polygon_irradiance_vector(DVec3::new(0.5, 0.5, 2.0), &sq),
            DVec3::ZERO
        );
        // In its plane, on an edge and at a corner: finite.
        for p in [
            DVec3::new(0.5, 0.0, 1.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.5, 0.0, 1.0 - 1e-12),
        ] {
            assert!(polygon_irradiance_vector(p, &sq).is_finite());
        }
    }

    #[test]
    fn transport_vector_matches_the_lambert_vector_by_cubature() {
        let sq = unit_square_facing_down(1.0);
        let x = DVec3::new(0.3, 0.2, 0.0);
        let n = 64;
        let mut e = DVec3::ZERO;
        for j in 0..n {
            for i in 0..n {
                let y = DVec3::new(
                    (i as f64 + 0.5) / n as f64,
                    (j as f64 + 0.5) / n as f64,
                    1.0,
                );
                e += transport_vector(x, y, -DVec3::Z) / (n * n) as f64;
            }
        }
        let exact = polygon_irradiance_vector(x, &sq);
        assert!(
            (e - exact).length() < 1e-4 * exact.length(),
            "{e} vs {exact}"
        );
        assert_eq!(transport_vector(x, x, DVec3::Z), DVec3::ZERO);
        assert_eq!(cluster_kernel(x, x, 1.0), DVec3::ZERO);
    }
}
