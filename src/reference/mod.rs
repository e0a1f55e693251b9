//! Independent references (`docs/VALIDATION.md`): closed-form form factors ([`form_factors`]) and a
//! brute-force Monte Carlo irradiance estimator with exact visibility ([`monte_carlo`]),
//! with the surface error measure that compares any solution against it
//! ([`surface_error`]), and the cached Monte Carlo probes of `tests/data/` it is measured
//! at ([`probe_data`]), and the per-vertex yardstick at a scene's own vertices
//! ([`vertex_yardstick`]). The per-vertex rows and the CSV files are
//! [`display`](crate::display)'s, shared with every solver.

pub mod cache;
pub mod form_factors;

pub use cache::{
    CACHE_DIR, CACHE_PROBE_SEED, CACHE_PROBES, CACHE_SAMPLES, CACHE_VERTEX_SAMPLES,
    CACHE_VERTEX_STRIDE, CachedReference, CachedVertexReference, cached_reference,
    cached_vertex_reference, reference_key, short_name,
};
pub use form_factors::{
    disk_to_coaxial_disk, lambert_polygon, parallel_rectangles, perpendicular_rectangles,
    point_to_coaxial_disk, point_to_parallel_rectangle, point_to_rectangle_corner,
};
pub mod monte_carlo;

pub use crate::sampling::{PointEstimate, SplitMix64};
pub use monte_carlo::{McOptions, MonteCarlo};
pub mod surface_error;

pub use surface_error::{
    COVERED_FRACTION, luminance, relative_surface_error, surface_probes, surface_segments,
    uncovered_probes,
};
pub mod probe_data;

pub use probe_data::{
    ReferenceProbe, StdErrorSummary, parse_reference_probes, read_reference_probes,
    std_error_summary, write_reference_probes,
};
pub mod yardstick;

pub use yardstick::{GroupError, InstanceError, MapError, TILT_BINS, Yardstick};
pub mod vertex_yardstick;

pub use vertex_yardstick::{BlockError, VertexYardstick, sampled_rows};
