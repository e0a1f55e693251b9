//! Closed-form form factors (`docs/VALIDATION.md`), in f64. Standard results of radiative transfer
//! (Howell's catalogue of configuration factors; Lambert's polygon formula).

use glam::DVec3;
use std::f64::consts::PI;

/// Differential area dA₁ to a parallel rectangle a × b whose corner lies straight above dA₁
/// at height h (dA₁ faces the rectangle). With A = a/h, B = b/h:
///
/// F = 1/(2π) [ A/√(1+A²) · atan(B/√(1+A²)) + B/√(1+B²) · atan(A/√(1+B²)) ].
///
/// The expression is odd in a and in b, which [`point_to_parallel_rectangle`] uses to
/// combine four corners for any foot point. Returns 0 for h ≤ 0 or non-finite input.
pub fn point_to_rectangle_corner(a: f64, b: f64, h: f64) -> f64 {
    if !(h > 0.0 && a.is_finite() && b.is_finite() && h.is_finite()) {
        return 0.0;
    }
    let (x, y) = (a / h, b / h);
    let sx = (1.0 + x * x).sqrt();
    let sy = (1.0 + y * y).sqrt();
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

/// Differential area at the foot point (px, py), height h below the parallel rectangle
/// [x0, x1] × [y0, y1] and facing it: the four-corner (four-quadrant) combination
///
/// F = f(x1−px, y1−py) − f(x0−px, y1−py) − f(x1−px, y0−py) + f(x0−px, y0−py),
///
/// f = [`point_to_rectangle_corner`], valid for a foot point inside or outside the
/// rectangle (f is odd in each argument). Unit square, h = 1: 0.239456 at the centre,
/// 0.138532 at a corner.
pub fn point_to_parallel_rectangle(px: f64, py: f64, x: [f64; 2], y: [f64; 2], h: f64) -> f64 {
    let f = |a: f64, b: f64| point_to_rectangle_corner(a, b, h);
    let (ax, bx) = (x[0] - px, x[1] - px);
    let (ay, by) = (y[0] - py, y[1] - py);
    f(bx, by) - f(ax, by) - f(bx, ay) + f(ax, ay)
}

/// Between two directly opposed, parallel, equal rectangles a × b at distance c. With
/// X = a/c, Y = b/c:
///
/// F = 2/(π X Y) { ln √[(1+X²)(1+Y²)/(1+X²+Y²)] + X √(1+Y²) atan(X/√(1+Y²))
///     + Y √(1+X²) atan(Y/√(1+X²)) − X atan X − Y atan Y }.
///
/// Unit squares 1 apart: 0.199825; 2 × 1 rectangles 1 apart: 0.285875. Returns 0 for
/// non-positive or non-finite sizes.
pub fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    if !(a > 0.0 && b > 0.0 && c > 0.0 && (a * b * c).is_finite()) {
        return 0.0;
    }
    let (x, y) = (a / c, b / c);
    let (x2, y2) = (x * x, y * y);
    let sx = (1.0 + x2).sqrt();
    let sy = (1.0 + y2).sqrt();
    let t = 0.5 * ((1.0 + x2) * (1.0 + y2) / (1.0 + x2 + y2)).ln()
        + x * sy * (x / sy).atan()
        + y * sx * (y / sx).atan()
        - x * x.atan()
        - y * y.atan();
    2.0 / (PI * x * y) * t
}

/// From rectangle 1 (w wide, perpendicular to the shared edge) to rectangle 2 (h tall)
/// sharing an edge of length l at a right angle. With W = w/l, H = h/l:
///
/// F₁₂ = 1/(π W) { W atan(1/W) + H atan(1/H) − √(H²+W²) atan(1/√(H²+W²))
///     + ¼ ln( (1+W²)(1+H²)/(1+W²+H²) · [W²(1+W²+H²)/((1+W²)(W²+H²))]^{W²}
///     · [H²(1+H²+W²)/((1+H²)(H²+W²))]^{H²} ) }.
///
/// Unit squares: 0.200044; unit square to a 1 × 2 rectangle on the shared unit edge:
/// 0.232853 (the reverse, by reciprocity, 0.116426). Returns 0 for non-positive or
/// non-finite sizes.
pub fn perpendicular_rectangles(w: f64, h: f64, l: f64) -> f64 {
    if !(w > 0.0 && h > 0.0 && l > 0.0 && (w * h * l).is_finite()) {
        return 0.0;
    }
    let (ww, hh) = (w / l, h / l);
    let (w2, h2) = (ww * ww, hh * hh);
    let s = (w2 + h2).sqrt();
    let a = (1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2);
    let b = w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2));
    let c = h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2));
    // Logs of the powers, so large W or H cannot overflow.
    let log = a.ln() + w2 * b.ln() + h2 * c.ln();
    (ww * (1.0 / ww).atan() + hh * (1.0 / hh).atan() - s * (1.0 / s).atan() + 0.25 * log)
        / (PI * ww)
}

/// Differential area to a coaxial parallel disk of radius r at height h, facing it:
/// F = r² / (h² + r²) (0.5 for r = h). Returns 0 for h < 0 or non-finite input.
pub fn point_to_coaxial_disk(r: f64, h: f64) -> f64 {
    if !(h >= 0.0 && r.is_finite() && h.is_finite()) || r == 0.0 {
        return 0.0;
    }
    r * r / (h * h + r * r)
}

/// Disk of radius r₁ to a coaxial parallel disk of radius r₂ at distance h. With
/// R₁ = r₁/h, R₂ = r₂/h, X = 1 + (1 + R₂²)/R₁²:
///
/// F₁₂ = ½ [ X − √(X² − 4 (R₂/R₁)²) ].
///
/// r₁ = 0.1, r₂ = 0.2, h = 0.5: 0.133931. Returns 0 for non-positive or non-finite input.
pub fn disk_to_coaxial_disk(r1: f64, r2: f64, h: f64) -> f64 {
    if !(r1 > 0.0 && r2 > 0.0 && h > 0.0 && (r1 * r2 * h).is_finite()) {
        return 0.0;
    }
    let (a, b) = (r1 / h, r2 / h);
    let x = 1.0 + (1.0 + b * b) / (a * a);
    let q = b / a;
    // X − √(X² − 4q²) = 4q² / (X + √(X² − 4q²)): no cancellation for small disks.
    let root = (x * x - 4.0 * q * q).max(0.0).sqrt();
    0.5 * 4.0 * q * q / (x + root)
}

/// Lambert's formula: the form factor from a differential area at x with unit normal n to
/// a planar polygon (vertices in order, either winding):
///
/// F = (1/2π) | Σᵢ γᵢ n · (Rᵢ × Rᵢ₊₁) / ‖Rᵢ × Rᵢ₊₁‖ |,
///
/// Rᵢ = pᵢ − x, γᵢ the angle between Rᵢ and Rᵢ₊₁ (atan2 of ‖Rᵢ × Rᵢ₊₁‖ and Rᵢ · Rᵢ₊₁).
/// The polygon is first clipped to the half-space in front of x (n · (p − x) ≥ 0), so the
/// result is exact for any planar polygon, including one that crosses x's tangent plane.
/// Edges through x contribute nothing. Unoccluded; emission direction is not checked
/// (both sides of the polygon count).
pub fn lambert_polygon(x: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let clipped = clip_to_half_space(x, n, polygon);
    let k = clipped.len();
    if k < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 0..k {
        let a = clipped[i] - x;
        let b = clipped[(i + 1) % k] - x;
        let c = a.cross(b);
        let len = c.length();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        let gamma = len.atan2(a.dot(b));
        sum += gamma * n.dot(c) / len;
    }
    (sum / (2.0 * PI)).abs()
}

/// Sutherland–Hodgman clipping of a polygon to n · (p − x) ≥ 0.
fn clip_to_half_space(x: DVec3, n: DVec3, polygon: &[DVec3]) -> Vec<DVec3> {
    let k = polygon.len();
    let mut out = Vec::with_capacity(k + 2);
    for i in 0..k {
        let p = polygon[i];
        let q = polygon[(i + 1) % k];
        let dp = n.dot(p - x);
        let dq = n.dot(q - x);
        if dp >= 0.0 {
            out.push(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let t = dp / (dp - dq);
            out.push(p + t * (q - p));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    #[test]
    fn design_section_6_values() {
        close(parallel_rectangles(1.0, 1.0, 1.0), 0.199825, 1e-6);
        close(parallel_rectangles(2.0, 1.0, 1.0), 0.285875, 1e-6);
        close(perpendicular_rectangles(1.0, 1.0, 1.0), 0.200044, 1e-6);
        close(perpendicular_rectangles(1.0, 2.0, 1.0), 0.232853, 1e-6);
        // Reciprocity: A₂ F₂₁ = A₁ F₁₂.
        close(perpendicular_rectangles(2.0, 1.0, 1.0), 0.116426, 1e-6);
        close(
            point_to_parallel_rectangle(0.5, 0.5, [0.0, 1.0], [0.0, 1.0], 1.0),
            0.239456,
            1e-6,
        );
        close(point_to_rectangle_corner(1.0, 1.0, 1.0), 0.138532, 1e-6);
        close(point_to_coaxial_disk(1.0, 1.0), 0.5, 1e-15);
        close(disk_to_coaxial_disk(0.1, 0.2, 0.5), 0.133931, 1e-6);
    }

    #[test]
    fn reciprocity_of_perpendicular_rectangles() {
        for (w, h, l) in [(0.3, 2.0, 1.5), (4.0, 0.2, 0.7), (1.0, 1.0, 3.0)] {
            close(
                w * l * perpendicular_rectangles(w, h, l),
                h * l * perpendicular_rectangles(h, w, l),
                1e-12,
            );
        }
    }

    #[test]
    fn disk_reciprocity_and_point_limit() {
        close(
            0.1f64.powi(2) * disk_to_coaxial_disk(0.1, 0.3, 0.4),
            0.3f64.powi(2) * disk_to_coaxial_disk(0.3, 0.1, 0.4),
            1e-14,
        );
        // A tiny disk sees the big one as a point does.
        close(
            disk_to_coaxial_disk(1e-6, 0.7, 0.7),
            point_to_coaxial_disk(0.7, 0.7),
            1e-9,
        );
    }

    #[test]
    fn lambert_matches_the_corner_formula_anywhere_and_either_winding() {
        let sq = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let rev: Vec<DVec3> = sq.iter().rev().copied().collect();
        for (px, py, h) in [
            (0.5, 0.5, 1.0),
            (0.0, 0.0, 1.0),
            (-0.7, 1.3, 0.4),
            (0.2, 0.9, 3.0),
        ] {
            let x = DVec3::new(px, py, 1.0 - h);
            let expect = point_to_parallel_rectangle(px, py, [0.0, 1.0], [0.0, 1.0], h);
            close(lambert_polygon(x, DVec3::Z, &sq), expect, 1e-12);
            close(lambert_polygon(x, DVec3::Z, &rev), expect, 1e-12);
        }
        // Unit square, point at the centre of a perpendicular unit square sharing an edge:
        // the polygon crosses nothing; a polygon entirely behind gives 0.
        let behind: Vec<DVec3> = sq.iter().map(|p| *p - DVec3::new(0.0, 0.0, 3.0)).collect();
        assert_eq!(lambert_polygon(DVec3::ZERO, DVec3::Z, &behind), 0.0);
        // Half the square behind the tangent plane: the front half only.
        let x = DVec3::new(0.5, 0.5, 1.0);
        let n = DVec3::X;
        let tall: Vec<DVec3> = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .map(|&(u, v)| DVec3::new(2.0 * u - 0.5, v, 2.0))
            .collect();
        let front_half: Vec<DVec3> = [(0.5, 0.0), (1.5, 0.0), (1.5, 1.0), (0.5, 1.0)]
            .iter()
            .map(|&(u, v)| DVec3::new(u, v, 2.0))
            .collect();
        close(
            lambert_polygon(x, n, &tall),
            lambert_polygon(x, n, &front_half),
            1e-12,
        );
    }

    #[test]
    fn degenerate_inputs_give_zero_not_nan() {
        assert_eq!(parallel_rectangles(0.0, 1.0, 1.0), 0.0);
        assert_eq!(perpendicular_rectangles(1.0, f64::NAN, 1.0), 0.0);
        assert_eq!(point_to_rectangle_corner(1.0, 1.0, 0.0), 0.0);
        assert_eq!(disk_to_coaxial_disk(1.0, 1.0, -1.0), 0.0);
        assert_eq!(lambert_polygon(DVec3::ZERO, DVec3::Z, &[DVec3::X]), 0.0);
        assert!(perpendicular_rectangles(1e6, 1e-6, 1.0).is_finite());
    }
}
