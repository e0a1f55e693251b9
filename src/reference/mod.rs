//! Independent references (DESIGN §6): closed-form form factors ([`form_factors`]) and a
//! brute-force Monte Carlo irradiance estimator with exact visibility ([`monte_carlo`]),
//! with the surface error measure that compares any solution against it ([`error`]).

pub mod form_factors;

pub use form_factors::{
    disk_to_coaxial_disk, lambert_polygon, parallel_rectangles, perpendicular_rectangles,
    point_to_coaxial_disk, point_to_parallel_rectangle, point_to_rectangle_corner,
};
pub mod monte_carlo;
pub mod vertices;

pub use monte_carlo::{McOptions, MonteCarlo, PointEstimate, Probe, SplitMix64, vertex_radiosity};
pub use vertices::{AdjacentFace, VertexRow, VertexTable};
pub mod csv;
pub mod surface_error;

pub use surface_error::{luminance, relative_surface_error, surface_probes};
