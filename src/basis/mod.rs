//! Basis families (report §3.2, §3.3.4, §4; `docs/MATH.md` "Bases", "Element frames",
//! "Push/pull", "Memory"): the orthonormal constant, linear, bilinear, quadratic and cubic
//! bases on rectangles and triangles, the valid (radiosity, irradiance) pairs, push-pull
//! matrices and the memory formulas.
//!
//! - [`Basis`] and the markers [`Constant`], [`Linear`], [`Bilinear`], [`Quadratic`],
//!   [`Cubic`]: evaluation on both [`Domain`]s, coefficient arrays ([`Basis::Array`]).
//! - [`SubBasis`]: the compile-time R ⊆ E relation; [`BasisPair`]: the 15 valid pairs at
//!   run time, with [`BasisPair::dispatch`] into generic code ([`PairVisitor`]).
//! - [`PushPull`]: the child matrices between [`RectFrame`]s in 3D (by cubature) and the
//!   four fixed [`TriangleChild`] matrices; push of scalar, RGB and vector irradiance
//!   coefficients (with the [`HalfSpaceRule`]); pull of radiosity with area weights.
//! - [`memory`]: the byte counts of report §4.

mod cubature;
mod family;
pub mod harmonics;
pub mod memory;
mod pair;
mod push_pull;
mod rect;
mod triangle;

pub use cubature::{GaussLegendre, MAX_POINTS, gauss_legendre};
pub use family::{
    ArrayItem, Basis, BasisKind, BasisVisitor, Bilinear, Constant, Cubic, Domain, Linear,
    Quadratic, UnknownBasis,
};
pub use harmonics::{RgbSh, SH_COUNT};
pub use pair::{BasisPair, InvalidPair, PairVisitor, ParsePairError, SubBasis};
pub use push_pull::{
    Affine2, ChildMap, Coefficient, HalfSpaceRule, PushPull, PushedIrradiance, RgbVector,
    UnknownHalfSpaceRule, pull, push_direct, push_matrix_f64,
};
/// The (a, b) exponents of the ten monomials s^a t^b in basis order (both domains).
pub use rect::EXPONENTS as MONOMIAL_EXPONENTS;
pub use rect::{FrameError, RectFrame};
pub use triangle::TriangleChild;
