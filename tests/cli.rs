//! The command-line tool: its commands and their contract, `hofcr chart`, and the per-pair
//! examples (`cargo test --test cli`).

mod common;

/// One module per former test file, in `tests/cli/`.
mod cli {
    #![allow(clippy::module_inception)]
    mod chart;
    mod cli;
    mod examples;
    mod scenes;
}
