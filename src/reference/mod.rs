//! Independent references (DESIGN §6): closed-form form factors and a brute-force Monte
//! Carlo irradiance estimator with exact visibility.
//!
//! Not built yet: the issues on transport and on the Monte Carlo yardstick fill this module.
