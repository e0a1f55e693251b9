//! The Gauss–Legendre rule ([`gauss_legendre`]) and the product rules the basis module
//! integrates its push-pull matrices with ([`for_each_node`]); the transport module builds
//! the coupling's rules on the same [`GaussLegendre`].

use std::sync::OnceLock;

use super::Domain;

/// The most points per direction a rule supports (the push-pull matrices need at most
/// `Cubic::CUBATURE_ORDER` = 4, the coupling 9).
pub const MAX_POINTS: usize = 12;

/// An n-point Gauss–Legendre rule on [−1, 1]: exact for polynomials of degree 2n − 1; the
/// nodes ascend and are symmetric about 0, the weights sum to 2. The one rule of the crate:
/// the coupling's and the visibility's cubature (`crate::transport`) is built on it.
#[derive(Clone, Copy, Debug)]
pub struct GaussLegendre {
    n: usize,
    nodes: [f64; MAX_POINTS],
    weights: [f64; MAX_POINTS],
}

impl GaussLegendre {
    /// The nodes, ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes[..self.n]
    }

    /// The weights, in the nodes' order.
    pub fn weights(&self) -> &[f64] {
        &self.weights[..self.n]
    }

    /// Newton iteration on P_n from the Chebyshev-like first guess cos(π (i + 3/4) / (n + ½)),
    /// which lies within the basin of the i-th root for every n; each root found gives its
    /// mirror image too.
    fn compute(n: usize) -> GaussLegendre {
        let mut rule = GaussLegendre {
            n,
            nodes: [0.0; MAX_POINTS],
            weights: [0.0; MAX_POINTS],
        };
        if n == 1 {
            rule.weights[0] = 2.0;
            return rule;
        }
        for i in 0..n.div_ceil(2) {
            let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre_with_derivative(n, z);
                dp = d;
                let dz = p / dp;
                z -= dz;
                if dz.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - z * z) * dp * dp);
            rule.nodes[i] = -z;
            rule.nodes[n - 1 - i] = z;
            rule.weights[i] = w;
            rule.weights[n - 1 - i] = w;
        }
        rule
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence (n ≥ 2).
fn legendre_with_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0f64, x);
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// The n-point rule, n clamped to 1..=[`MAX_POINTS`]; computed once per process.
pub fn gauss_legendre(n: usize) -> &'static GaussLegendre {
    static RULES: OnceLock<[GaussLegendre; MAX_POINTS]> = OnceLock::new();
    let rules = RULES.get_or_init(|| std::array::from_fn(|i| GaussLegendre::compute(i + 1)));
    &rules[n.clamp(1, MAX_POINTS) - 1]
}

/// Calls `f(point, weight)` for every node of the product rule of `n` points per direction on
/// `domain`, with weights normalised to sum to 1 (the area-normalised measure of `docs/MATH.md`
/// "Bases").
///
/// On the triangle this is the collapsed (Duffy) rule u = ξ, v = (1 − ξ) η: a polynomial
/// of total degree p becomes one of degree p + 1 in ξ (with the Jacobian 1 − ξ) and p in η,
/// so n points integrate total degree 2n − 2 exactly, with every node on the triangle.
pub(crate) fn for_each_node(domain: Domain, n: usize, mut f: impl FnMut([f64; 2], f64)) {
    let rule = gauss_legendre(n);
    // Descending: the order these sums have always been taken in (another order moves the
    // matrices, and every result, in the last bit).
    let points = || {
        rule.nodes()
            .iter()
            .copied()
            .zip(rule.weights().iter().copied())
            .rev()
    };
    match domain {
        Domain::Rectangle => {
            for (x, wx) in points() {
                for (y, wy) in points() {
                    f([x, y], 0.25 * wx * wy);
                }
            }
        }
        Domain::Triangle => {
            for (x, wx) in points() {
                let xi = 0.5 * (1.0 + x);
                for (y, wy) in points() {
                    let eta = 0.5 * (1.0 + y);
                    f([xi, (1.0 - xi) * eta], 0.5 * wx * wy * (1.0 - xi));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms_of_small_rules() {
        let r2 = gauss_legendre(2);
        assert!((r2.nodes()[0] + 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert!((r2.weights()[0] - 1.0).abs() < 1e-14);
        let r3 = gauss_legendre(3);
        assert!((r3.nodes()[0] + (0.6f64).sqrt()).abs() < 1e-15);
        assert!(r3.nodes()[1].abs() < 1e-15);
        // Ascending and symmetric.
        for n in 1..=MAX_POINTS {
            let r = gauss_legendre(n);
            assert!(r.nodes().windows(2).all(|w| w[0] < w[1]), "n {n}");
            for (a, b) in r.nodes().iter().zip(r.nodes().iter().rev()) {
                assert_eq!(*a, -*b);
            }
        }
    }

    #[test]
    fn rules_integrate_their_degree_exactly() {
        for n in 1..=MAX_POINTS {
            for degree in 0..2 * n {
                let r = gauss_legendre(n);
                let sum: f64 = r
                    .nodes()
                    .iter()
                    .zip(r.weights())
                    .map(|(x, w)| w * x.powi(degree as i32))
                    .sum();
                let exact = if degree % 2 == 1 {
                    0.0
                } else {
                    2.0 / (degree as f64 + 1.0)
                };
                assert!((sum - exact).abs() < 1e-13, "n {n} degree {degree}: {sum}");
            }
            // And not one degree more (the even degree is the informative one; its error
            // falls from 0.67 at n = 1 to 1.8e-7 at n = 12, far above the 1e-13 of exactness).
            let r = gauss_legendre(n);
            let d = 2 * n as i32;
            let q: f64 = r
                .nodes()
                .iter()
                .zip(r.weights())
                .map(|(x, w)| w * x.powi(d))
                .sum();
            assert!((q - 2.0 / (f64::from(d) + 1.0)).abs() > 1e-10, "n {n}");
        }
    }

    #[test]
    fn triangle_rule_integrates_monomials() {
        // ∫_T u^a v^b dA / |T| = 2 a! b! / (a + b + 2)!
        let fact = |k: u32| (1..=k).map(f64::from).product::<f64>();
        for n in 1..=5usize {
            for a in 0..=(2 * n - 2) as u32 {
                for b in 0..=(2 * n - 2) as u32 - a {
                    let mut sum = 0.0;
                    for_each_node(Domain::Triangle, n, |[u, v], w| {
                        sum += w * u.powi(a as i32) * v.powi(b as i32)
                    });
                    let exact = 2.0 * fact(a) * fact(b) / fact(a + b + 2);
                    assert!((sum - exact).abs() < 1e-14, "n {n} u^{a} v^{b}");
                }
            }
        }
    }
}
