//! Gauss–Legendre rules for the basis module's own integrals (Gram matrices and push-pull
//! matrices).
//!
//! Private on purpose: the transport module gets its own cubature rules (with the node
//! layouts the coupling and the oracle need); this helper only has to integrate products
//! of basis polynomials exactly, so it stays small and is not part of the public API.

use std::sync::OnceLock;

use super::Domain;

/// The most points per direction a rule here supports. The push-pull matrices need at most
/// `Cubic::CUBATURE_ORDER` = 4; the margin serves the module's own tests.
pub(crate) const MAX_POINTS: usize = 12;

/// An n-point Gauss–Legendre rule on [−1, 1]: exact for polynomials of degree 2n − 1.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rule {
    n: usize,
    nodes: [f64; MAX_POINTS],
    weights: [f64; MAX_POINTS],
}

impl Rule {
    /// The (node, weight) pairs of the rule; the weights sum to 2.
    pub(crate) fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.nodes[..self.n]
            .iter()
            .copied()
            .zip(self.weights[..self.n].iter().copied())
    }

    /// Newton iteration on P_n from the Chebyshev-like first guess cos(π (i + 3/4) / (n + 1/2)),
    /// which lies within the basin of the i-th root for every n.
    fn compute(n: usize) -> Rule {
        let mut rule = Rule {
            n,
            nodes: [0.0; MAX_POINTS],
            weights: [0.0; MAX_POINTS],
        };
        for i in 0..n {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (p, dp) = legendre_with_derivative(n, x);
                derivative = dp;
                let step = p / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    let (_, dp) = legendre_with_derivative(n, x);
                    derivative = dp;
                    break;
                }
            }
            rule.nodes[i] = x;
            rule.weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
        }
        rule
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence (n ≥ 1).
fn legendre_with_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let n = n as f64;
    (p1, n * (x * p1 - p0) / (x * x - 1.0))
}

/// The n-point rule, n clamped to 1..=[`MAX_POINTS`]; computed once per process.
pub(crate) fn gauss_legendre(n: usize) -> &'static Rule {
    static RULES: OnceLock<[Rule; MAX_POINTS]> = OnceLock::new();
    let rules = RULES.get_or_init(|| std::array::from_fn(|i| Rule::compute(i + 1)));
    let index = n.clamp(1, MAX_POINTS) - 1;
    &rules[index]
}

/// Calls `f(point, weight)` for every node of the product rule of `n` points per direction on
/// `domain`, with weights normalised to sum to 1 (the area-normalised measure of DESIGN §3
/// "Bases").
///
/// On the triangle this is the collapsed (Duffy) rule u = ξ, v = (1 − ξ) η: a polynomial
/// of total degree p becomes one of degree p + 1 in ξ (with the Jacobian 1 − ξ) and p in η,
/// so n points integrate total degree 2n − 2 exactly, with every node on the triangle.
pub(crate) fn for_each_node(domain: Domain, n: usize, mut f: impl FnMut([f64; 2], f64)) {
    let rule = gauss_legendre(n);
    match domain {
        Domain::Rectangle => {
            for (x, wx) in rule.points() {
                for (y, wy) in rule.points() {
                    f([x, y], 0.25 * wx * wy);
                }
            }
        }
        Domain::Triangle => {
            for (x, wx) in rule.points() {
                let xi = 0.5 * (1.0 + x);
                for (y, wy) in rule.points() {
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
        let pts: Vec<_> = r2.points().collect();
        assert!((pts[0].0.abs() - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert!((pts[0].1 - 1.0).abs() < 1e-14);
        let r3 = gauss_legendre(3);
        let mut nodes: Vec<f64> = r3.points().map(|p| p.0).collect();
        nodes.sort_by(f64::total_cmp);
        assert!((nodes[0] + (0.6f64).sqrt()).abs() < 1e-15);
        assert!(nodes[1].abs() < 1e-15);
    }

    #[test]
    fn rules_integrate_their_degree_exactly() {
        for n in 1..=MAX_POINTS {
            for degree in 0..2 * n {
                let sum: f64 = gauss_legendre(n)
                    .points()
                    .map(|(x, w)| w * x.powi(degree as i32))
                    .sum();
                let exact = if degree % 2 == 1 {
                    0.0
                } else {
                    2.0 / (degree as f64 + 1.0)
                };
                assert!((sum - exact).abs() < 1e-13, "n {n} degree {degree}: {sum}");
            }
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
