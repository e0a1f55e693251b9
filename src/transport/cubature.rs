//! Cubature rules: Gauss–Legendre product rules on the rectangle [−1, 1]² (cluster element
//! frames) and rules on the reference triangle {u, v ≥ 0, u + v ≤ 1} (sub-face elements),
//! with weights normalised to sum to 1 per element: Σ_p w_p f(x_p) approximates the mean of
//! f over the element. The one-dimensional rule is [`crate::basis::gauss_legendre`].

use crate::basis::gauss_legendre;

/// The largest Gauss–Legendre order (points per axis) offered.
pub const MAX_ORDER: usize = 8;

/// One cubature node: a point of the element's domain and its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// First domain coordinate (s on the rectangle, u on the triangle).
    pub a: f64,
    /// Second domain coordinate (t on the rectangle, v on the triangle).
    pub b: f64,
    /// Weight; the weights of a rule sum to 1.
    pub w: f64,
}

/// A product Gauss–Legendre rule on [−1, 1]² with `order` points per axis: exact for every
/// polynomial of degree ≤ 2·order − 1 in each variable.
#[derive(Clone, Debug, PartialEq)]
pub struct RectangleRule {
    order: usize,
    nodes: Vec<Node>,
}

impl RectangleRule {
    /// The rule with `order` points per axis (clamped to 1..=[`MAX_ORDER`]).
    pub fn new(order: usize) -> RectangleRule {
        let order = order.clamp(1, MAX_ORDER);
        let rule = gauss_legendre(order);
        let (x, w) = (rule.nodes(), rule.weights());
        let mut nodes = Vec::with_capacity(order * order);
        for j in 0..order {
            for i in 0..order {
                nodes.push(Node {
                    a: x[i],
                    b: x[j],
                    w: w[i] * w[j] / 4.0,
                });
            }
        }
        RectangleRule { order, nodes }
    }

    /// Points per axis.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The nodes, row by row.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
}

/// A rule on the reference triangle {u, v ≥ 0, u + v ≤ 1} exact for every polynomial of
/// total degree ≤ `degree`: the symmetric (Strang–Fix / Dunavant) rules up to degree 5, and
/// the collapsed Gauss product rule (Stroud's conical product) above — all nodes strictly
/// inside the triangle, all weights positive.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleRule {
    degree: usize,
    nodes: Vec<Node>,
}

/// Fully symmetric orbits in barycentric coordinates, with the weight of each point: the
/// centroid, or the three points (a, a, 1 − 2a).
enum Orbit {
    Centroid(f64),
    Three(f64, f64),
}

fn symmetric(orbits: &[Orbit]) -> Vec<Node> {
    let mut nodes = Vec::new();
    for o in orbits {
        match *o {
            Orbit::Centroid(w) => nodes.push(Node {
                a: 1.0 / 3.0,
                b: 1.0 / 3.0,
                w,
            }),
            Orbit::Three(w, a) => {
                let c = 1.0 - 2.0 * a;
                for (u, v) in [(a, a), (c, a), (a, c)] {
                    nodes.push(Node { a: u, b: v, w });
                }
            }
        }
    }
    nodes
}

impl TriangleRule {
    /// The rule for total degree `degree` (at least 1; at most 2·[`MAX_ORDER`] − 1).
    pub fn for_degree(degree: usize) -> TriangleRule {
        let degree = degree.clamp(1, 2 * MAX_ORDER - 1);
        let nodes = match degree {
            1 => symmetric(&[Orbit::Centroid(1.0)]),
            2 => symmetric(&[Orbit::Three(1.0 / 3.0, 1.0 / 6.0)]),
            3 | 4 => symmetric(&[
                Orbit::Three(0.223_381_589_678_011, 0.445_948_490_915_965),
                Orbit::Three(0.109_951_743_655_322, 0.091_576_213_509_771),
            ]),
            5 => symmetric(&[
                Orbit::Centroid(0.225),
                Orbit::Three(0.132_394_152_788_506, 0.470_142_064_105_115),
                Orbit::Three(0.125_939_180_544_827, 0.101_286_507_323_456),
            ]),
            _ => collapsed(degree),
        };
        TriangleRule { degree, nodes }
    }

    /// The rule matching a Gauss–Legendre order: degree 2·order − 1.
    pub fn matching_order(order: usize) -> TriangleRule {
        TriangleRule::for_degree(2 * order.clamp(1, MAX_ORDER) - 1)
    }

    /// The total degree integrated exactly.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The nodes (u, v, w).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
}

/// Stroud's conical product: u = ξ(1 − η), v = η with Jacobian (1 − η); Gauss–Legendre in
/// ξ (n points) and in η (n + 1 points, for the extra degree of the Jacobian), n = ⌊d/2⌋ + 1:
/// exact for total degree ≤ 2n − 1 ≥ d.
fn collapsed(degree: usize) -> Vec<Node> {
    let n = degree / 2 + 1;
    let (xr, yr) = (gauss_legendre(n), gauss_legendre(n + 1));
    let (xs, ws, ys, wy) = (xr.nodes(), xr.weights(), yr.nodes(), yr.weights());
    let mut nodes = Vec::with_capacity(n * (n + 1));
    for (j, &y) in ys.iter().enumerate() {
        let eta = 0.5 * (y + 1.0);
        for (i, &x) in xs.iter().enumerate() {
            let xi = 0.5 * (x + 1.0);
            // ∫_T f dA / |T| = 2 ∫₀¹∫₀¹ f (1 − η) dξ dη; the GL weights on [0, 1] are w/2.
            nodes.push(Node {
                a: xi * (1.0 - eta),
                b: eta,
                w: 2.0 * (ws[i] / 2.0) * (wy[j] / 2.0) * (1.0 - eta),
            });
        }
    }
    nodes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫₀¹∫₀^{1−u} u^p v^q dv du / (1/2) = 2 p! q! / (p + q + 2)!.
    fn triangle_moment(p: u32, q: u32) -> f64 {
        let f = |k: u32| (1..=k).map(f64::from).product::<f64>();
        2.0 * f(p) * f(q) / f(p + q + 2)
    }

    #[test]
    fn rectangle_rules_average_products() {
        for order in 1..=MAX_ORDER {
            let r = RectangleRule::new(order);
            assert_eq!(r.nodes().len(), order * order);
            for p in 0..2 * order as i32 {
                for q in 0..2 * order as i32 {
                    let v: f64 = r
                        .nodes()
                        .iter()
                        .map(|n| n.w * n.a.powi(p) * n.b.powi(q))
                        .sum();
                    let m = |k: i32| {
                        if k % 2 == 0 {
                            1.0 / (k as f64 + 1.0)
                        } else {
                            0.0
                        }
                    };
                    assert!((v - m(p) * m(q)).abs() < 1e-13, "order {order} s^{p} t^{q}");
                }
            }
        }
    }

    #[test]
    fn triangle_rules_are_exact_to_their_degree_with_positive_inner_nodes() {
        for degree in 1..=2 * MAX_ORDER - 1 {
            let r = TriangleRule::for_degree(degree);
            for n in r.nodes() {
                assert!(
                    n.w > 0.0 && n.a > 0.0 && n.b > 0.0 && n.a + n.b < 1.0,
                    "degree {degree}"
                );
            }
            for p in 0..=degree as u32 {
                for q in 0..=(degree as u32 - p) {
                    let v: f64 = r
                        .nodes()
                        .iter()
                        .map(|n| n.w * n.a.powi(p as i32) * n.b.powi(q as i32))
                        .sum();
                    let e = triangle_moment(p, q);
                    assert!(
                        (v - e).abs() < 1e-11,
                        "degree {degree}: u^{p} v^{q} {v} vs {e}"
                    );
                }
            }
        }
    }
}
