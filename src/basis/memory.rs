//! Memory formulas of report §4 (`docs/MATH.md` "Memory").
//!
//! They count what the report counts: for a solution element the push-pull matrix, the two
//! unshot radiosities, the references and, at a leaf, the vector irradiance. Shooter
//! lists, frames of sub-face elements and the fourth child of a 4-way split are outside the
//! formula and have to be reported separately.

use super::BasisPair;

/// Bytes of a face cluster node (report §4).
pub const CLUSTER_NODE_BYTES: u64 = 110;
/// Bytes of a triangle: three 32-bit vertex indices (report §4).
pub const TRIANGLE_BYTES: u64 = 12;
/// Bytes of a vertex: three f32 coordinates (report §4).
pub const VERTEX_BYTES: u64 = 12;
/// Bytes of an element's references to its two sub-elements and its face cluster
/// (three 32-bit indices): the "12" of the formula.
pub const ELEMENT_REFERENCE_BYTES: u64 = 12;

/// Bytes of an internal solution element, 12 + 24 N_b + 4 N_e² (report §4): the
/// references, two unshot radiosities (ΔB, ΔB′) × RGB × f32 per radiosity coefficient and
/// the N_e × N_e f32 push-pull matrix.
pub const fn element_bytes_internal(pair: BasisPair) -> u64 {
    let nb = pair.radiosity_count() as u64;
    let ne = pair.irradiance_count() as u64;
    ELEMENT_REFERENCE_BYTES + 24 * nb + 4 * ne * ne
}

/// Bytes of a leaf solution element, 12 + 24 N_b + 4 N_e² + 36 N_e (report §4): an internal
/// element plus the vector irradiance, a 3D vector × RGB × f32 per irradiance coefficient.
pub const fn element_bytes_leaf(pair: BasisPair) -> u64 {
    element_bytes_internal(pair) + 36 * pair.irradiance_count() as u64
}

/// Bytes of a clustered model (report §4): 110 per cluster, 12 per triangle, 12 per vertex.
/// With 2N clusters and N/2 vertices for N faces that is 238 N. Saturates instead of
/// overflowing.
pub const fn model_bytes(clusters: u64, triangles: u64, vertices: u64) -> u64 {
    CLUSTER_NODE_BYTES
        .saturating_mul(clusters)
        .saturating_add(TRIANGLE_BYTES.saturating_mul(triangles))
        .saturating_add(VERTEX_BYTES.saturating_mul(vertices))
}

/// The element sizes the report itself works out (§4), where it gives them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReportFigures {
    /// The report's bytes for an internal element.
    pub internal: u64,
    /// The report's bytes for a leaf element.
    pub leaf: u64,
    /// How the figure departs from the formula (`docs/MATH.md` "Memory").
    pub note: &'static str,
}

/// The report's worked figures: 60/168 for constant/linear and 168/384 for
/// linear/quadratic. They disagree with its own formula (72/180 and 228/444): both drop the
/// 12 reference bytes and the second also uses N_b = 1. The measured totals of report §4
/// (3.8 MB for 16 654 leaves, 1.54 MB for 16 676) match the smaller sizes.
pub const fn report_worked_figures(pair: BasisPair) -> Option<ReportFigures> {
    match pair {
        BasisPair::ConstantLinear => Some(ReportFigures {
            internal: 60,
            leaf: 168,
            note: "formula without the 12 reference bytes",
        }),
        BasisPair::LinearQuadratic => Some(ReportFigures {
            internal: 168,
            leaf: 384,
            note: "formula without the 12 reference bytes and with N_b = 1",
        }),
        _ => None,
    }
}
