//! Basis families (report §3.2, §3.3.4; DESIGN §3 "Bases", "Push/pull", "Memory"): the
//! orthonormal constant, linear, bilinear, quadratic and cubic bases on rectangles and
//! triangles, the valid (radiosity, irradiance) pairs, push-pull matrices and the memory
//! formulas.
//!
//! Not built yet: the issue on basis families fills this module.
