//! Refinement oracle (report §3.3.2–§3.3.3; DESIGN §3 "Oracle", "Self-transfer bounds"):
//! link error from projected-area bounds at control points, self-transfer error, and the
//! decision to subdivide the receiver, subdivide the emitter or accept.
//!
//! Not built yet: the issue on hierarchical vector radiosity fills this module.
