//! Constant radiosity and quadratic irradiance: bakes a scene, prints its time, elements,
//! memory and error against the yardstick, and writes an image (see `examples/pair/mod.rs`).
//!
//! ```text
//! cargo run --release --example constant_quadratic -- [SCENE] [PROBES.csv] [--link-error F] [--out IMAGE.png]
//! ```

mod pair;

use hofcr::basis::{Constant, Quadratic};

fn main() -> std::process::ExitCode {
    pair::run::<Constant, Quadratic>()
}
