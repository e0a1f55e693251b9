//! The rectangle domain: orthonormal Legendre products and the rectangle frames of cluster
//! elements in 3D.

use glam::DVec3;

use super::Affine2;

/// The (a, b) exponents of s^a t^b for the ten monomials, in basis order (`docs/MATH.md`
/// "Bases"); shared with the triangle, which orthonormalises the same monomials.
pub const EXPONENTS: [(u32, u32); 10] = [
    (0, 0),
    (1, 0),
    (0, 1),
    (1, 1),
    (2, 0),
    (0, 2),
    (2, 1),
    (1, 2),
    (3, 0),
    (0, 3),
];

/// √(2a+1) P_a(x) for a = 0..=3: Legendre polynomials normalised so that
/// ∫ L_a L_b dx / 2 = δ_ab on [−1, 1].
#[inline]
fn normalised_legendre(x: f64) -> [f64; 4] {
    let x2 = x * x;
    [
        1.0,
        3f64.sqrt() * x,
        5f64.sqrt() * 0.5 * (3.0 * x2 - 1.0),
        7f64.sqrt() * 0.5 * x * (5.0 * x2 - 3.0),
    ]
}

/// The first N rectangle basis functions Φ = L_a(s) L_b(t) at (s, t). Gram–Schmidt of the
/// monomials in basis order gives exactly these products: s^a t^b minus its projection on
/// the earlier monomials is P_a(s) P_b(t) up to scale, because every lower-order product
/// P_a' P_b' (a' ≤ a, b' ≤ b) comes earlier in the order.
#[inline]
pub(crate) fn legendre_prefix<const N: usize>(s: f64, t: f64) -> [f64; N] {
    const { assert!(N <= 10) };
    let ls = normalised_legendre(s);
    let lt = normalised_legendre(t);
    std::array::from_fn(|k| {
        let (a, b) = EXPONENTS[k];
        ls[a as usize] * lt[b as usize]
    })
}

/// Why a rectangle frame was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// A coordinate of the centre, an axis or an extent is NaN or infinite.
    #[error("rectangle frame has a non-finite centre, axis or extent")]
    NonFinite,
    /// A half-extent is zero or negative.
    #[error("rectangle frame half-extent {axis} is {value}, must be positive")]
    NonPositiveExtent {
        /// 0 for the x axis, 1 for y.
        axis: usize,
        /// The value given.
        value: f64,
    },
    /// The axes are zero or (nearly) parallel.
    #[error("rectangle frame axes are zero or parallel")]
    DegenerateAxes,
}

/// The rectangle of a cluster element in 3D (`docs/MATH.md` "Element frames"): a centre, two
/// orthonormal in-plane axes and two half-extents. A point p has domain coordinates
/// (s, t) = ((p − c)·x / a, (p − c)·y / b), by projection onto the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectFrame {
    center: DVec3,
    axes: [DVec3; 2],
    half_extents: [f64; 2],
}

impl RectFrame {
    /// A frame from its centre, its two axes and its half-extents (a, b) > 0. The axes
    /// are orthonormalised (x normalised, y made orthogonal to it and normalised), so frames
    /// built in f32 by rotating calipers may be passed as they are.
    pub fn new(
        center: DVec3,
        x_axis: DVec3,
        y_axis: DVec3,
        half_extents: [f64; 2],
    ) -> Result<RectFrame, FrameError> {
        let finite = center.is_finite()
            && x_axis.is_finite()
            && y_axis.is_finite()
            && half_extents.iter().all(|h| h.is_finite());
        if !finite {
            return Err(FrameError::NonFinite);
        }
        if let Some((axis, &value)) = half_extents.iter().enumerate().find(|(_, h)| **h <= 0.0) {
            return Err(FrameError::NonPositiveExtent { axis, value });
        }
        let x = x_axis.try_normalize().ok_or(FrameError::DegenerateAxes)?;
        let y_len = y_axis.length();
        let y_orth = y_axis - x * x.dot(y_axis);
        // Relative test: an axis pair within 1e-9 rad of parallel has no usable plane.
        if y_orth.length() <= 1e-9 * y_len {
            return Err(FrameError::DegenerateAxes);
        }
        let y = y_orth.try_normalize().ok_or(FrameError::DegenerateAxes)?;
        Ok(RectFrame {
            center,
            axes: [x, y],
            half_extents,
        })
    }

    /// A frame from axes that are already orthonormal, kept bit for bit (a frame read back
    /// from a file must equal the one written; [`RectFrame::new`] would renormalise them).
    /// Refused like `new`, and also when the axes are not unit length and orthogonal to
    /// within 1e-9.
    pub(crate) fn from_stored(
        center: DVec3,
        axes: [DVec3; 2],
        half_extents: [f64; 2],
    ) -> Result<RectFrame, FrameError> {
        let frame = RectFrame::new(center, axes[0], axes[1], half_extents)?;
        let [x, y] = axes;
        let orthonormal = (x.length() - 1.0).abs() <= 1e-9
            && (y.length() - 1.0).abs() <= 1e-9
            && x.dot(y).abs() <= 1e-9;
        if !orthonormal {
            return Err(FrameError::DegenerateAxes);
        }
        Ok(RectFrame { axes, ..frame })
    }

    /// The centre c.
    pub fn center(&self) -> DVec3 {
        self.center
    }

    /// The orthonormal axes (x, y).
    pub fn axes(&self) -> [DVec3; 2] {
        self.axes
    }

    /// The half-extents (a, b).
    pub fn half_extents(&self) -> [f64; 2] {
        self.half_extents
    }

    /// The unit normal x × y: the positive half-space of the push rule.
    pub fn normal(&self) -> DVec3 {
        self.axes[0].cross(self.axes[1])
    }

    /// The rectangle's area 4ab.
    pub fn area(&self) -> f64 {
        4.0 * self.half_extents[0] * self.half_extents[1]
    }

    /// The domain coordinates (s, t) of `p`, by projection onto the frame's plane.
    pub fn to_local(&self, p: DVec3) -> [f64; 2] {
        let d = p - self.center;
        [
            d.dot(self.axes[0]) / self.half_extents[0],
            d.dot(self.axes[1]) / self.half_extents[1],
        ]
    }

    /// The point of the plane at domain coordinates (s, t).
    pub fn to_world(&self, [s, t]: [f64; 2]) -> DVec3 {
        self.center
            + self.axes[0] * (s * self.half_extents[0])
            + self.axes[1] * (t * self.half_extents[1])
    }

    /// The affine map from `child`'s domain to this frame's domain: a child point is placed
    /// in 3D and projected onto this frame's plane (a tilted or rotated child's rectangle
    /// becomes a parallelogram, possibly reaching beyond [−1, 1]²).
    pub fn map_from(&self, child: &RectFrame) -> Affine2 {
        let [px, py] = self.axes;
        let [pa, pb] = self.half_extents;
        let [cx, cy] = child.axes;
        let [ca, cb] = child.half_extents;
        let offset = child.center - self.center;
        Affine2 {
            linear: [
                [ca * cx.dot(px) / pa, cb * cy.dot(px) / pa],
                [ca * cx.dot(py) / pb, cb * cy.dot(py) / pb],
            ],
            offset: [offset.dot(px) / pa, offset.dot(py) / pb],
        }
    }
}
