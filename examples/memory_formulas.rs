//! Prints the memory formulas of report §4 for every valid basis pair, with the report's own
//! worked figures beside the formula's where it gives them (`docs/MATH.md` "Memory" explains why
//! they disagree), and the model size for a few face counts.
//!
//! `cargo run --release --example memory_formulas`

use hofcr::basis::BasisPair;
use hofcr::basis::memory::{
    element_bytes_internal, element_bytes_leaf, model_bytes, report_worked_figures,
};

fn main() {
    println!("solution element bytes: internal 12 + 24 N_b + 4 N_e^2, leaf + 36 N_e (report §4)");
    for pair in BasisPair::ALL {
        let mut row = format!(
            "{:<20} internal {:>4}  leaf {:>5}  (N_b {:>2}, N_e {:>2})",
            pair.to_string(),
            element_bytes_internal(pair),
            element_bytes_leaf(pair),
            pair.radiosity_count(),
            pair.irradiance_count(),
        );
        if let Some(report) = report_worked_figures(pair) {
            row.push_str(&format!(
                "  report {}/{}: {}",
                report.internal, report.leaf, report.note
            ));
        }
        println!("{row}");
    }
    println!();
    println!("model bytes: 110 per cluster, 12 per triangle, 12 per vertex (report §4)");
    for faces in [10_000u64, 100_000, 1_000_000] {
        // The report's assumption: 2N clusters and N/2 vertices for N faces.
        let bytes = model_bytes(2 * faces, faces, faces / 2);
        println!(
            "{faces:>9} faces  {bytes:>11} bytes  ({} per face)",
            bytes / faces
        );
    }
}
