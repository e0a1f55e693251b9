//! Visibility (report §3.3.1; DESIGN §3 "Visibility"): the `Visibility` trait with a
//! multiresolution implementation through the face cluster hierarchy and an exact
//! ray–triangle implementation over a BVH.
//!
//! Not built yet: the issues on transport and on multiresolution visibility fill this module.
