//! The solved answer and what is made of it: the `.irrmap` file, the irradiance map's
//! queries, rendering, the per-vertex and probe CSV files, and the Monte Carlo reference
//! with its cached data (`cargo test --test output`).

mod common;

/// One module per former test file, in `tests/output/`.
mod output {
    mod display_map;
    mod final_gather;
    mod irrmap;
    mod reference;
    mod reference_data;
    mod render;
    mod vertex_output;
}
