//! Light transport (report §3.2, (3.9)–(3.11); DESIGN §3 "Galerkin coupling"): cubature
//! rules, the transport vector m(x, y), Galerkin coupling coefficients and form-factor bounds.
//!
//! Not built yet: the issue on transport fills this module.
