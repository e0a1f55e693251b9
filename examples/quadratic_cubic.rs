//! Quadratic radiosity and cubic irradiance: bakes a scene, prints its time, elements,
//! memory and error against the yardstick, and writes an image (see `examples/pair/mod.rs`).
//!
//! ```text
//! cargo run --release --example quadratic_cubic -- [SCENE] [PROBES.csv] [--link-error F] [--out IMAGE.png]
//! ```

mod pair;

use hofcr::basis::{Cubic, Quadratic};

fn main() -> std::process::ExitCode {
    pair::run::<Quadratic, Cubic>()
}
