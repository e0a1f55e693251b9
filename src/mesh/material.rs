//! Diffuse materials and the sRGB conversions of vertex colours.

use crate::error::{Error, Result, Source};
pub use crate::rgb::Rgb;
use serde::{Deserialize, Serialize};

/// Adds `area × e` to a per-channel power sum (f64, so large scenes sum exactly enough).
pub(crate) fn add_power(power: &mut [f64; 3], area: f64, e: Rgb) {
    for (p, c) in power.iter_mut().zip(e.0) {
        *p += area * f64::from(c);
    }
}

/// The sRGB electro-optical transfer function: an 8-bit sRGB value to linear [0, 1].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear [0, 1] (clamped; non-finite → 0) to an 8-bit sRGB value: the inverse of
/// [`srgb_to_linear`], for vertex colours and images.
pub fn linear_to_srgb8(v: f32) -> u8 {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// The largest reflectance a PLY vertex colour is clamped to (`docs/CLI.md`): ρ = 1 makes the
/// radiosity iteration diverge in a closed scene.
pub const MAX_VERTEX_REFLECTANCE: f32 = 0.95;

/// The ending of every warning about a default material: an instance's material override
/// makes such a warning moot, so scene loaders drop it then.
pub(crate) const OVERRIDABLE: &str = " (a material override replaces it)";

/// The reflectance given to meshes that come without a material (`docs/CLI.md`).
pub const DEFAULT_REFLECTANCE: f32 = 0.5;

/// A Lambertian material: diffuse reflectance ρ ∈ [0, 1) and emittance e ≥ 0 (W/m²,
/// emitted from the front face, the counter-clockwise side).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// A name for messages (the MTL name, or a description).
    pub name: String,
    /// Diffuse reflectance per channel, in [0, 1).
    pub reflectance: Rgb,
    /// Emittance (radiant exitance of the light itself) per channel, W/m², ≥ 0.
    pub emittance: Rgb,
}

impl Material {
    /// The default grey material for meshes without one.
    pub fn default_grey() -> Material {
        Material {
            name: "default".to_string(),
            reflectance: Rgb::splat(DEFAULT_REFLECTANCE),
            emittance: Rgb::ZERO,
        }
    }

    /// True when the material emits light.
    pub fn is_emitter(&self) -> bool {
        self.emittance.is_nonzero()
    }

    /// Checks the physical ranges: every reflectance channel finite and in [0, 1) (ρ ≥ 1
    /// makes the iteration diverge) and every emittance channel finite and ≥ 0.
    pub fn validate(&self, source: &Source) -> Result<()> {
        for (c, &r) in self.reflectance.0.iter().enumerate() {
            if !r.is_finite() || !(0.0..1.0).contains(&r) {
                return Err(Error::invalid(
                    source,
                    format!(
                        "material '{}': reflectance {} in channel {} is outside [0, 1) \
                         (reflectance of 1 or more makes the solution diverge)",
                        self.name,
                        r,
                        channel_name(c)
                    ),
                ));
            }
        }
        for (c, &e) in self.emittance.0.iter().enumerate() {
            if !e.is_finite() || e < 0.0 {
                return Err(Error::invalid(
                    source,
                    format!(
                        "material '{}': emittance {} in channel {} must be finite and non-negative",
                        self.name,
                        e,
                        channel_name(c)
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn channel_name(c: usize) -> &'static str {
    ["red", "green", "blue"][c.min(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_endpoints() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214_041).abs() < 1e-5);
    }

    #[test]
    fn validation_rejects_out_of_range() {
        let src = Source("x.mtl".into());
        let mut m = Material::default_grey();
        assert!(m.validate(&src).is_ok());
        m.reflectance = Rgb([0.5, 1.0, 0.5]);
        let e = m.validate(&src).unwrap_err().to_string();
        assert!(
            e.contains("x.mtl") && e.contains("green") && e.contains("[0, 1)"),
            "{e}"
        );
        m.reflectance = Rgb([0.5, f32::NAN, 0.5]);
        assert!(m.validate(&src).is_err());
        m.reflectance = Rgb::splat(0.5);
        m.emittance = Rgb([-1.0, 0.0, 0.0]);
        assert!(
            m.validate(&src)
                .unwrap_err()
                .to_string()
                .contains("emittance")
        );
        m.emittance = Rgb([f32::INFINITY, 0.0, 0.0]);
        assert!(m.validate(&src).is_err());
    }
}
