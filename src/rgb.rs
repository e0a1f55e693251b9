//! [`Rgb`]: the linear RGB triple of reflectances, emittances, radiosities and irradiances.

use serde::{Deserialize, Serialize};

/// A linear RGB triple: reflectance (dimensionless, each channel in [0, 1)) or radiant
/// exitance / irradiance (W/m²).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Serialize,
    Deserialize,
    bytemuck::Pod,
    bytemuck::Zeroable,
)]
#[repr(transparent)]
pub struct Rgb(pub [f32; 3]);

impl Rgb {
    /// Black.
    pub const ZERO: Rgb = Rgb([0.0; 3]);

    /// The same value in every channel.
    pub const fn splat(v: f32) -> Rgb {
        Rgb([v, v, v])
    }

    /// The largest channel (the oracle reduces RGB errors this way).
    pub fn max_channel(self) -> f32 {
        self.0[0].max(self.0[1]).max(self.0[2])
    }

    /// The smallest channel.
    pub fn min_channel(self) -> f32 {
        self.0[0].min(self.0[1]).min(self.0[2])
    }

    /// Rec. 709 luminance Y = 0.2126 R + 0.7152 G + 0.0722 B (the error measure of `docs/VALIDATION.md`).
    pub fn luminance(self) -> f32 {
        0.2126 * self.0[0] + 0.7152 * self.0[1] + 0.0722 * self.0[2]
    }

    /// True when every channel is finite.
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }

    /// True when any channel is non-zero.
    pub fn is_nonzero(self) -> bool {
        self.0.iter().any(|&c| c != 0.0)
    }
}

impl std::ops::Mul for Rgb {
    type Output = Rgb;
    /// Channel-wise product.
    fn mul(self, o: Rgb) -> Rgb {
        Rgb([self.0[0] * o.0[0], self.0[1] * o.0[1], self.0[2] * o.0[2]])
    }
}

impl std::ops::Mul<f32> for Rgb {
    type Output = Rgb;
    /// Every channel scaled by `s`.
    fn mul(self, s: f32) -> Rgb {
        Rgb(self.0.map(|c| c * s))
    }
}
