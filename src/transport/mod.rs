//! Light transport (report §3.2, (3.9)–(3.11); `docs/MATH.md` "Galerkin coupling"): cubature
//! rules, and (with the transport issue) the transport vector m(x, y), Galerkin coupling
//! coefficients and form-factor bounds.

mod coupling;
mod cubature;
mod element;
mod front_part;
mod kernel;
mod polygon_harmonics;

pub use coupling::{
    EMITTER_NEAR_SPLITS, InnerIntegral, MAX_RECEIVER_SPLITS, NEAR_FACTOR, NearField, NoObserver,
    PairObserver, Patch, Projection, Shell, coupling, coupling_observed, is_near,
};
pub use cubature::{MAX_ORDER, Node, RectangleRule, TriangleRule};
pub use element::{ElementShape, barycentric, triangle_children};
pub use kernel::{cluster_kernel, polygon_irradiance_vector, transport_vector};
pub use polygon_harmonics::polygon_harmonics;
