//! Bytes per solution element, measured two ways (`docs/MATH.md` "Memory", `docs/ARCHITECTURE.md` "Dependencies"): the element
//! hierarchy's own accounting ([`hofcr::solver::ElementMemory`]: the report's formula
//! 12 + 24 N_b + 4 N_e² per element + 36 N_e per leaf, what is stored for it, and the rest),
//! and a counting allocator's peak heap during the solve above the heap held before it.
//!
//! `cargo run --release --example element_memory -- [SCENE] [LINK_ERROR]`

use hofcr::basis::BasisPair;
use hofcr::cluster::ClusterWeights;
use hofcr::solver::{PreparedScene, SolveOptions};

#[global_allocator]
static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;

fn main() -> hofcr::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let spec = args.get(1).map_or("builtin:sculpture", String::as_str);
    let link_error: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let scene = hofcr::mesh::load_scene(spec)?;
    let options = SolveOptions {
        link_error,
        ..SolveOptions::default()
    };
    let prepared =
        PreparedScene::new(&scene, &options, &ClusterWeights::default(), &mut |_, _| {})?;
    println!("{spec}, link error {link_error:e}");
    println!(
        "pair | elements | leaves | formula B/elt | stored-for-formula B/elt | rest B/elt | peak heap above start B/elt"
    );
    for pair in [
        BasisPair::ConstantConstant,
        BasisPair::ConstantLinear,
        BasisPair::LinearQuadratic,
        BasisPair::CubicCubic,
    ] {
        let before = hofcr::heap::start_peak();
        let r = prepared.run(pair, &options, None, &mut |_| {})?;
        let peak = hofcr::heap::peak_heap_bytes() - before;
        let m = r.memory;
        let n = (m.internal + m.leaves) as f64;
        println!(
            "{pair} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0}",
            m.internal + m.leaves,
            m.leaves,
            m.formula_bytes as f64 / n,
            m.counted_bytes as f64 / n,
            m.rest_bytes as f64 / n,
            peak as f64 / n
        );
    }
    Ok(())
}
