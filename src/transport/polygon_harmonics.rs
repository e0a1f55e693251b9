//! [`polygon_harmonics`]: the harmonics of the radiance a uniform planar polygon sends to a
//! point, for receivers too near the polygon for its cubature nodes (`docs/MATH.md`
//! "Directional irradiance").

use super::kernel::newell_normal;
use crate::basis::harmonics::{C1, C2, C20, SH_COUNT, Y00};
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// (1/π) ∫ Y_lm(ω) dω over the directions from `x` to the planar `polygon` (corners
/// counter-clockwise seen from its emitting front, convex): the harmonic coefficients L_lm at
/// x of a polygon of unit radiosity, exactly, from its solid angle Ω (l = 0), its first moment
/// ∫ ω dω = −½ Σ_i γ_i m_i (l = 1: Lambert's vector, [`super::polygon_irradiance_vector`]
/// times π) and its second moment T = ∫ ω ωᵀ dω = ⅓ [Ω I − Σ_i sym(m_i g_iᵀ)] (l = 2; the
/// divergence theorem on the sphere, as Arvo 1995 "Applications of irradiance tensors"),
/// m_i the unit normal of edge i's great circle, γ_i its arc, g_i = â_i sin γ_i +
/// b̂′_i (1 − cos γ_i) the integral of ω along it. Zero when x is behind or in the plane.
pub fn polygon_harmonics(x: DVec3, polygon: &[DVec3]) -> [f64; SH_COUNT] {
    let mut out = [0.0; SH_COUNT];
    let n = polygon.len();
    if n < 3 {
        return out;
    }
    let height = (polygon[0] - x).dot(newell_normal(polygon));
    if height.is_nan() || height >= 0.0 {
        return out;
    }
    let rel: Vec<DVec3> = polygon.iter().map(|p| *p - x).collect();
    // Ω: the fan's signed solid angles (Van Oosterom and Strackee 1983).
    let mut omega = 0.0;
    for i in 1..n - 1 {
        omega += signed_solid_angle(rel[0], rel[i], rel[i + 1]);
    }
    let omega = omega.abs();
    let mut first = DVec3::ZERO;
    let mut t = DMat3::from_diagonal(DVec3::splat(omega));
    for i in 0..n {
        let (a, b) = (rel[i], rel[(i + 1) % n]);
        let c = a.cross(b);
        let (cl, al, bl) = (c.length(), a.length(), b.length());
        if cl <= 1e-300 || al == 0.0 || bl == 0.0 {
            continue;
        }
        let m = c / cl;
        let gamma = cl.atan2(a.dot(b));
        first -= 0.5 * gamma * m;
        let ah = a / al;
        let bp = (b / bl - ah * ah.dot(b / bl)).normalize_or_zero();
        let g = ah * gamma.sin() + bp * (1.0 - gamma.cos());
        let sym = 0.5 * DMat3::from_cols(m * g.x + g * m.x, m * g.y + g * m.y, m * g.z + g * m.z);
        t -= sym;
    }
    let t = t * (1.0 / 3.0);
    out[0] = Y00 * omega;
    out[1] = C1 * first.y;
    out[2] = C1 * first.z;
    out[3] = C1 * first.x;
    out[4] = C2 * t.x_axis.y;
    out[5] = C2 * t.y_axis.z;
    out[6] = C20 * (3.0 * t.z_axis.z - omega);
    out[7] = C2 * t.x_axis.z;
    out[8] = 0.5 * C2 * (t.x_axis.x - t.y_axis.y);
    out.map(|v| v / PI)
}

/// The signed solid angle of the triangle (a, b, c) seen from the origin (Van Oosterom and
/// Strackee 1983): tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|).
fn signed_solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::harmonics::sh9;
    use crate::transport::polygon_irradiance_vector;

    /// A large square just above which the point sits sees almost a hemisphere of uniform
    /// radiance: L_00 → 2π Y00 / π = 2 Y00, and the l = 1 band is c₁ times the exact vector.
    #[test]
    fn the_bands_match_the_exact_vector_and_the_hemisphere() {
        let s = 100.0;
        let square = [
            DVec3::new(-s, -s, 0.0),
            DVec3::new(s, -s, 0.0),
            DVec3::new(s, s, 0.0),
            DVec3::new(-s, s, 0.0),
        ];
        for h in [0.01, 0.5, 30.0] {
            let x = DVec3::new(0.3, -0.2, h);
            let sh = polygon_harmonics(x, &square);
            let v = polygon_irradiance_vector(x, &square);
            for (k, m) in [(1, v.y), (2, v.z), (3, v.x)] {
                assert!((sh[k] - C1 * m).abs() < 1e-9, "h {h}: {sh:?} {v:?}");
            }
            if h < 1.0 {
                assert!((sh[0] - 2.0 * Y00).abs() < 0.02 * Y00, "h {h}: {}", sh[0]);
            }
        }
        // Just above it: the l = 2 band of a uniform hemisphere is 0.
        let sh = polygon_harmonics(DVec3::new(0.3, -0.2, 0.01), &square);
        assert!(sh[4..].iter().all(|v| v.abs() < 1e-3), "{sh:?}");
        // Behind the emitting side: nothing.
        let sh = polygon_harmonics(DVec3::new(0.0, 0.0, -1.0), &square);
        assert!(sh.iter().all(|&v| v == 0.0));
    }

    /// Against a brute-force integral over a fine grid of the polygon
    /// (dω = cos θ_y dA / r²), at a near point off-centre: every band.
    #[test]
    fn every_band_matches_a_brute_force_integral() {
        let square = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let x = DVec3::new(0.2, 0.7, 0.15);
        let n = 1000;
        let mut brute = [0.0f64; SH_COUNT];
        let da = 1.0 / (n * n) as f64;
        for i in 0..n {
            for j in 0..n {
                let y = DVec3::new(
                    (i as f64 + 0.5) / n as f64,
                    (j as f64 + 0.5) / n as f64,
                    0.0,
                );
                let r = y - x;
                let l = r.length();
                let w = (x.z / l) * da / (l * l) / PI;
                for (b, s) in brute.iter_mut().zip(sh9(r / l)) {
                    *b += w * s;
                }
            }
        }
        let sh = polygon_harmonics(x, &square);
        for (k, (a, b)) in sh.iter().zip(&brute).enumerate() {
            assert!((a - b).abs() < 1e-4, "L_{k}: {a} vs brute force {b}");
        }
    }
}
