//! Light transport between elements and the visibility it needs: the coupling integrals,
//! exact visibility and multiresolution visibility (`cargo test --test transport`).

mod common;

/// One module per former test file, in `tests/transport/`.
mod transport {
    #![allow(clippy::module_inception)]
    mod multires_visibility;
    mod transport;
    mod visibility;
}
