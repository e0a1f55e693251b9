//! Tests of the basis families, pairs, push-pull and memory formulas (issue 4).
//!
//! Integrals here use the test's own Gauss–Legendre rules (Golub–Welsch, by nalgebra's
//! symmetric eigen-solver), independent of the library's Newton-iteration helper, and
//! Monte Carlo with a fixed-seed generator.

use glam::{DQuat, DVec3, Vec3};
use hofcr::basis::memory::{
    element_bytes_internal, element_bytes_leaf, model_bytes, report_worked_figures,
};
use hofcr::basis::{
    Affine2, Basis, BasisKind, BasisPair, BasisVisitor, Bilinear, ChildMap, Constant, Cubic,
    Domain, FrameError, HalfSpaceRule, Linear, PairVisitor, ParsePairError, PushPull, Quadratic,
    RectFrame, RgbVector, SubBasis, TriangleChild, pull, push_direct, push_matrix_f64,
};
use hofcr::mesh::Rgb;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

// ---------------------------------------------------------------- helpers

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x4f43_5242_6173_6973),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Runs `$f::<B>($args)` for the five families.
macro_rules! each_family {
    ($f:ident ( $($arg:expr),* )) => {{
        $f::<Constant>($($arg),*);
        $f::<Linear>($($arg),*);
        $f::<Bilinear>($($arg),*);
        $f::<Quadratic>($($arg),*);
        $f::<Cubic>($($arg),*);
    }};
}

/// An n-point Gauss–Legendre rule on [−1, 1] by Golub–Welsch: the nodes are the eigenvalues
/// of the Jacobi matrix of the Legendre recurrence, the weights 2 v_0².
fn golub_welsch(n: usize) -> Vec<(f64, f64)> {
    let jacobi = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        let k = i.max(j) as f64;
        if i.abs_diff(j) == 1 {
            k / (4.0 * k * k - 1.0).sqrt()
        } else {
            0.0
        }
    });
    let eigen = jacobi.symmetric_eigen();
    (0..n)
        .map(|i| {
            (
                eigen.eigenvalues[i],
                2.0 * eigen.eigenvectors[(0, i)].powi(2),
            )
        })
        .collect()
}

/// A product rule of `n` points per direction on `domain`, weights summing to 1.
fn test_rule(domain: Domain, n: usize) -> Vec<([f64; 2], f64)> {
    let gl = golub_welsch(n);
    let mut out = Vec::new();
    for &(x, wx) in &gl {
        for &(y, wy) in &gl {
            match domain {
                Domain::Rectangle => out.push(([x, y], wx * wy / 4.0)),
                Domain::Triangle => {
                    let (xi, eta) = ((1.0 + x) / 2.0, (1.0 + y) / 2.0);
                    out.push(([xi, (1.0 - xi) * eta], wx * wy * (1.0 - xi) / 2.0));
                }
            }
        }
    }
    out
}

/// SplitMix64: a fixed-seed generator for the Monte Carlo integrals.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform point of `domain`.
    fn point(&mut self, domain: Domain) -> [f64; 2] {
        let (a, b) = (self.next_f64(), self.next_f64());
        match domain {
            Domain::Rectangle => [2.0 * a - 1.0, 2.0 * b - 1.0],
            Domain::Triangle if a + b > 1.0 => [1.0 - a, 1.0 - b],
            Domain::Triangle => [a, b],
        }
    }
}

fn values<B: Basis>(domain: Domain, p: [f64; 2]) -> Vec<f64> {
    B::eval(domain, p).as_ref().to_vec()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// The f64 push-pull matrix as nested vectors, row α' (child) by column α (parent).
fn matrix<E: Basis>(at: &ChildMap) -> Vec<Vec<f64>> {
    push_matrix_f64::<E>(at)
        .as_ref()
        .iter()
        .map(|r| r.as_ref().to_vec())
        .collect()
}

fn mat_vec(m: &[Vec<f64>], c: &[f64]) -> Vec<f64> {
    m.iter().map(|row| dot(row, c)).collect()
}

fn to_array<B: Basis, T: hofcr::basis::ArrayItem>(v: &[T]) -> B::Array<T> {
    let mut a = B::Array::<T>::default();
    for (a, v) in a.as_mut().iter_mut().zip(v) {
        *a = *v;
    }
    a
}

/// The map from a child frame's domain to a parent's, by the test's own projection of
/// world points (independent of `RectFrame::map_from`).
fn project(parent: &RectFrame, child: &RectFrame, p: [f64; 2]) -> [f64; 2] {
    let q = child.center()
        + child.axes()[0] * (p[0] * child.half_extents()[0])
        + child.axes()[1] * (p[1] * child.half_extents()[1]);
    let d = q - parent.center();
    [
        d.dot(parent.axes()[0]) / parent.half_extents()[0],
        d.dot(parent.axes()[1]) / parent.half_extents()[1],
    ]
}

fn frame(rotation: [f64; 3], center: [f64; 3], half: [f64; 2]) -> RectFrame {
    let q = DQuat::from_euler(glam::EulerRot::XYZ, rotation[0], rotation[1], rotation[2]);
    RectFrame::new(DVec3::from(center), q * DVec3::X, q * DVec3::Y, half)
        .expect("rotated unit axes and positive extents make a valid frame")
}

/// A child in the parent's plane at (s, t), rotated by `angle` in the plane, its
/// half-extents `scale` times the parent's.
fn coplanar_child(parent: &RectFrame, st: [f64; 2], angle: f64, scale: [f64; 2]) -> RectFrame {
    let [x, y] = parent.axes();
    let (sin, cos) = angle.sin_cos();
    let h = parent.half_extents();
    RectFrame::new(
        parent.to_world(st),
        x * cos + y * sin,
        y * cos - x * sin,
        [h[0] * scale[0], h[1] * scale[1]],
    )
    .expect("a rotation of valid axes is valid")
}

fn coefficients(raw: &[f64], n: usize) -> Vec<f64> {
    raw[..n].to_vec()
}

/// Asserts that the n × n matrix `m(a, b)` is the identity within `tolerance(a, b)`.
fn assert_identity(
    what: &str,
    n: usize,
    m: impl Fn(usize, usize) -> f64,
    tolerance: impl Fn(usize, usize) -> f64,
) {
    for a in 0..n {
        for b in 0..n {
            let (x, expected) = (m(a, b), if a == b { 1.0 } else { 0.0 });
            assert!(
                (x - expected).abs() <= tolerance(a, b),
                "{what}: [{a}][{b}] = {x} ± {}",
                tolerance(a, b)
            );
        }
    }
}

// ---------------------------------------------------------------- orthonormality

fn gram_by_cubature<B: Basis>(domain: Domain) {
    let rule = test_rule(domain, B::CUBATURE_ORDER + 4);
    let phi: Vec<(Vec<f64>, f64)> = rule
        .iter()
        .map(|&(p, w)| (values::<B>(domain, p), w))
        .collect();
    let gram = |a: usize, b: usize| phi.iter().map(|(v, w)| w * v[a] * v[b]).sum();
    assert_identity(
        &format!("{} {domain:?} Gram", B::KIND),
        B::N,
        gram,
        |_, _| 1e-5,
    );
}

#[test]
fn orthonormal_by_higher_order_cubature() {
    for domain in [Domain::Rectangle, Domain::Triangle] {
        each_family!(gram_by_cubature(domain));
    }
}

fn gram_by_monte_carlo<B: Basis>(domain: Domain) {
    const SAMPLES: usize = 400_000;
    let mut rng = SplitMix(0x5eed_0000 + B::N as u64);
    let mut sum = vec![vec![0.0; B::N]; B::N];
    let mut sum_sq = vec![vec![0.0; B::N]; B::N];
    for _ in 0..SAMPLES {
        let v = values::<B>(domain, rng.point(domain));
        for a in 0..B::N {
            for b in 0..B::N {
                let x = v[a] * v[b];
                sum[a][b] += x;
                sum_sq[a][b] += x * x;
            }
        }
    }
    let n = SAMPLES as f64;
    let mean = |a: usize, b: usize| sum[a][b] / n;
    // The standard error of the mean, from the sample variance.
    let sigma =
        |a: usize, b: usize| ((sum_sq[a][b] / n - mean(a, b).powi(2)).max(0.0) / (n - 1.0)).sqrt();
    let what = format!("{} {domain:?} Monte Carlo Gram", B::KIND);
    assert_identity(&what, B::N, mean, |a, b| 5.0 * sigma(a, b) + 1e-12);
}

#[test]
fn orthonormal_by_monte_carlo_within_5_sigma() {
    for domain in [Domain::Rectangle, Domain::Triangle] {
        each_family!(gram_by_monte_carlo(domain));
    }
}

/// Gram–Schmidt in the monomial order: ⟨Φ_j, m_i⟩ = 0 for i < j and > 0 for i = j (with
/// orthonormality, this pins Φ to Gram–Schmidt of 1, s, t, st, s², t², s²t, st², s³, t³).
#[test]
fn gram_schmidt_of_the_monomials_in_order() {
    #[rustfmt::skip]
    const EXPONENTS: [(i32, i32); 10] =
        [(0, 0), (1, 0), (0, 1), (1, 1), (2, 0), (0, 2), (2, 1), (1, 2), (3, 0), (0, 3)];
    for domain in [Domain::Rectangle, Domain::Triangle] {
        let rule = test_rule(domain, 8);
        for j in 0..10 {
            for (i, &(a, b)) in EXPONENTS.iter().enumerate().take(j + 1) {
                let ip: f64 = rule
                    .iter()
                    .map(|&(p, w)| w * values::<Cubic>(domain, p)[j] * p[0].powi(a) * p[1].powi(b))
                    .sum();
                if i < j {
                    assert!(ip.abs() < 1e-12, "{domain:?} <Φ{j}, m{i}> = {ip}");
                } else {
                    assert!(ip > 1e-3, "{domain:?} <Φ{j}, m{j}> = {ip}");
                }
            }
        }
    }
}

/// The order each family declares integrates its products exactly: the push-pull matrix of
/// the identity map, by the library's rule of that order, is the identity.
fn own_order_is_exact<B: Basis>(domain: Domain) {
    let m = matrix::<B>(&ChildMap {
        child: domain,
        parent: domain,
        map: Affine2::IDENTITY,
    });
    let what = format!("{} {domain:?} identity push", B::KIND);
    assert_identity(&what, B::N, |a, b| m[a][b], |_, _| 1e-12);
}

#[test]
fn declared_cubature_order_integrates_products_exactly() {
    for domain in [Domain::Rectangle, Domain::Triangle] {
        each_family!(own_order_is_exact(domain));
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn each_family_is_a_prefix_of_the_next(s in -2.0..2.0f64, t in -2.0..2.0f64) {
        for domain in [Domain::Rectangle, Domain::Triangle] {
            let cubic = values::<Cubic>(domain, [s, t]);
            let smaller = [
                values::<Constant>(domain, [s, t]),
                values::<Linear>(domain, [s, t]),
                values::<Bilinear>(domain, [s, t]),
                values::<Quadratic>(domain, [s, t]),
            ];
            for v in smaller {
                for (a, b) in v.iter().zip(&cubic) {
                    prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
                }
            }
        }
    }
}

// ---------------------------------------------------------------- rectangle push

/// Pushing the parent function onto `child` (f64 matrix) and evaluating there; returns the
/// largest difference from the parent function at the test points, relative to the
/// coefficients' size.
fn rect_reproduction_error<B: Basis>(parent: &RectFrame, child: &RectFrame, c: &[f64]) -> f64 {
    let c = coefficients(c, B::N);
    let m = matrix::<B>(&ChildMap::rect(parent, child));
    let pushed = mat_vec(&m, &c);
    let scale: f64 = c.iter().map(|x| x.abs()).sum::<f64>().max(1e-300);
    let mut worst: f64 = 0.0;
    for &(p, _) in &test_rule(Domain::Rectangle, 5) {
        let on_child = dot(&pushed, &values::<B>(Domain::Rectangle, p));
        let on_parent = dot(
            &c,
            &values::<B>(Domain::Rectangle, project(parent, child, p)),
        );
        worst = worst.max((on_child - on_parent).abs() / scale);
    }
    worst
}

fn assert_reproduces<B: Basis>(parent: &RectFrame, child: &RectFrame, c: &[f64]) {
    let e = rect_reproduction_error::<B>(parent, child, c);
    assert!(e < 1e-9, "{}: error {e}", B::KIND);
}

fn assert_total_degree_reproduces(parent: &RectFrame, child: &RectFrame, c: &[f64]) {
    assert_reproduces::<Constant>(parent, child, c);
    assert_reproduces::<Linear>(parent, child, c);
    assert_reproduces::<Quadratic>(parent, child, c);
    assert_reproduces::<Cubic>(parent, child, c);
}

/// The L² projection of the parent function onto the child's basis, by brute-force
/// integration with a 12-point rule per axis and the test's own projection map.
fn brute_force_projection<B: Basis>(parent: &RectFrame, child: &RectFrame, c: &[f64]) -> Vec<f64> {
    let c = coefficients(c, B::N);
    let mut out = vec![0.0; B::N];
    for &(p, w) in &test_rule(Domain::Rectangle, 12) {
        let f = dot(
            &c,
            &values::<B>(Domain::Rectangle, project(parent, child, p)),
        );
        for (o, phi) in out.iter_mut().zip(values::<B>(Domain::Rectangle, p)) {
            *o += w * f * phi;
        }
    }
    out
}

fn push_matches_projection<B: Basis>(parent: &RectFrame, child: &RectFrame, c: &[f64]) {
    let expected = brute_force_projection::<B>(parent, child, c);
    let scale: f64 = 1.0 + expected.iter().map(|x| x.abs()).sum::<f64>();
    // f64 matrix: exact up to rounding.
    let exact = mat_vec(
        &matrix::<B>(&ChildMap::rect(parent, child)),
        &coefficients(c, B::N),
    );
    // The f32 matrix an element stores, and the matrix-free push.
    let c32: Vec<f32> = coefficients(c, B::N).iter().map(|&x| x as f32).collect();
    let stored = PushPull::<B>::rect(parent, child).push(&to_array::<B, f32>(&c32));
    let direct = push_direct::<B, f32>(&ChildMap::rect(parent, child), &to_array::<B, f32>(&c32));
    for k in 0..B::N {
        assert!(
            (exact[k] - expected[k]).abs() < 1e-10 * scale,
            "{} exact",
            B::KIND
        );
        assert!(
            (f64::from(stored.as_ref()[k]) - expected[k]).abs() < 1e-5 * scale,
            "{} stored",
            B::KIND
        );
        assert!(
            (f64::from(direct.as_ref()[k]) - expected[k]).abs() < 1e-5 * scale,
            "{} direct",
            B::KIND
        );
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Any position, size and in-plane rotation for the total-degree families; quarter
    /// turns only (axis-aligned) for bilinear.
    #[test]
    fn coplanar_push_reproduces_parent_polynomials(
        rot in prop::array::uniform3(-3.2..3.2f64),
        center in prop::array::uniform3(-5.0..5.0f64),
        half in prop::array::uniform2(0.1..3.0f64),
        st in prop::array::uniform2(-1.0..1.0f64),
        angle in -3.2..3.2f64,
        quarter_turns in 0..4u32,
        scale in prop::array::uniform2(0.05..1.0f64),
        c in prop::array::uniform10(-1.0..1.0f64),
    ) {
        let parent = frame(rot, center, half);
        let child = coplanar_child(&parent, st, angle, scale);
        assert_total_degree_reproduces(&parent, &child, &c);
        let aligned_angle = f64::from(quarter_turns) * std::f64::consts::FRAC_PI_2;
        let aligned = coplanar_child(&parent, st, aligned_angle, scale);
        assert_reproduces::<Bilinear>(&parent, &aligned, &c);
    }

    /// On a rotated child bilinear push is the L² projection, not an identity.
    #[test]
    fn rotated_bilinear_push_is_a_projection(
        rot in prop::array::uniform3(-3.2..3.2f64),
        half in prop::array::uniform2(0.1..3.0f64),
        st in prop::array::uniform2(-1.0..1.0f64),
        angle in 0.1..1.4f64,
        scale in prop::array::uniform2(0.05..1.0f64),
        c in prop::array::uniform10(-1.0..1.0f64),
    ) {
        let parent = frame(rot, [0.0; 3], half);
        let child = coplanar_child(&parent, st, angle, scale);
        push_matches_projection::<Bilinear>(&parent, &child, &c);
    }

    /// A tilted (and rotated, offset) child: push equals the brute-force L² projection.
    #[test]
    fn tilted_push_is_the_l2_projection(
        rot in prop::array::uniform3(-3.2..3.2f64),
        tilt in prop::array::uniform3(-1.0..1.0f64),
        center in prop::array::uniform3(-1.0..1.0f64),
        half in prop::array::uniform2(0.1..3.0f64),
        child_half in prop::array::uniform2(0.05..2.0f64),
        c in prop::array::uniform10(-1.0..1.0f64),
    ) {
        let parent = frame(rot, [0.0; 3], half);
        let child_rot = [rot[0] + tilt[0], rot[1] + tilt[1], rot[2] + tilt[2]];
        let child = frame(child_rot, center, child_half);
        each_family!(push_matches_projection(&parent, &child, &c));
    }
}

#[test]
fn rotated_bilinear_loses_the_st_term() {
    let parent = frame([0.3, -0.2, 0.1], [0.0; 3], [1.0, 1.0]);
    let child = coplanar_child(
        &parent,
        [0.2, -0.1],
        std::f64::consts::FRAC_PI_4,
        [0.5, 0.5],
    );
    let mut c = [0.0; 10];
    c[3] = 1.0; // pure st
    // Under a 45° rotation st becomes (s'² − t'²)/2 terms: no bilinear function reproduces it.
    assert!(rect_reproduction_error::<Bilinear>(&parent, &child, &c) > 0.05);
    // The quadratic family holds s'², t'²: it does.
    assert_reproduces::<Quadratic>(&parent, &child, &c);
}

// ---------------------------------------------------------------- triangle children

fn triangle_children_reproduce<B: Basis>(c: &[f64], p: [f64; 2]) {
    let c = coefficients(c, B::N);
    let scale: f64 = c.iter().map(|x| x.abs()).sum::<f64>().max(1e-300);
    for child in TriangleChild::ALL {
        let m = matrix::<B>(&ChildMap::triangle_child(child));
        // The fixed f32 matrix is the f64 one, rounded.
        let fixed = PushPull::<B>::triangle_child(child);
        for (row32, row) in fixed.rows().as_ref().iter().zip(&m) {
            for (a, b) in row32.as_ref().iter().zip(row) {
                assert!((f64::from(*a) - b).abs() <= 1e-6 * (1.0 + b.abs()));
            }
        }
        let pushed = mat_vec(&m, &c);
        let on_child = dot(&pushed, &values::<B>(Domain::Triangle, p));
        // The parent point of child point p, from the corners in the order of `docs/MATH.md`
        // "Element frames".
        let [c0, c1, c2] = child.corners();
        let q = [
            c0[0] + p[0] * (c1[0] - c0[0]) + p[1] * (c2[0] - c0[0]),
            c0[1] + p[0] * (c1[1] - c0[1]) + p[1] * (c2[1] - c0[1]),
        ];
        let on_parent = dot(&c, &values::<B>(Domain::Triangle, q));
        // The same through the f32 path an element uses (observed error ≈ 2e-7 × scale).
        let c32: Vec<f32> = c.iter().map(|&x| x as f32).collect();
        let pushed32 = fixed.push(&to_array::<B, f32>(&c32));
        let on_child32 = B::evaluate(Domain::Triangle, &pushed32, p);
        assert!(
            (f64::from(on_child32) - on_parent).abs() < 1e-5 * scale,
            "{} {child:?} f32: {on_child32} vs {on_parent}",
            B::KIND
        );
        assert!(
            (on_child - on_parent).abs() < 1e-9 * scale,
            "{} {child:?}: {on_child} vs {on_parent}",
            B::KIND
        );
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn four_triangle_children_reproduce_parent_polynomials(
        c in prop::array::uniform10(-1.0..1.0f64),
        a in 0.0..1.0f64,
        b in 0.0..1.0f64,
    ) {
        let p = if a + b > 1.0 { [1.0 - a, 1.0 - b] } else { [a, b] };
        each_family!(triangle_children_reproduce(&c, p));
    }
}

#[test]
fn triangle_children_follow_the_design_corner_order() {
    // Midpoints of a 3D triangle, and each child's barycentric map composed with the
    // parent's, must agree with the corners `docs/MATH.md` lists.
    let p = [
        DVec3::new(0.3, -1.0, 2.0),
        DVec3::new(2.0, 0.5, -0.5),
        DVec3::new(-1.0, 1.5, 0.7),
    ];
    let mid = |a: usize, b: usize| (p[a] + p[b]) / 2.0;
    let expected = [
        [p[0], mid(0, 1), mid(2, 0)],
        [mid(0, 1), p[1], mid(1, 2)],
        [mid(2, 0), mid(1, 2), p[2]],
        [mid(1, 2), mid(2, 0), mid(0, 1)],
    ];
    let world = |[u, v]: [f64; 2]| p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * v;
    for (child, corners) in TriangleChild::ALL.iter().zip(expected) {
        let map = child.map();
        for (local, want) in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]].iter().zip(corners) {
            assert!(world(map.apply(*local)).distance(want) < 1e-12, "{child:?}");
        }
        // Diagonal linear part: u^a v^b stays in the span of u^a' v^b', a' ≤ a, b' ≤ b.
        assert_eq!(map.linear[0][1], 0.0);
        assert_eq!(map.linear[1][0], 0.0);
        assert!((map.area_ratio() - 0.25).abs() < 1e-15);
    }
}

#[test]
fn cyclic_centre_order_would_lose_the_bilinear_term() {
    // The centre child with corners (m01, m12, m20): its map is not diagonal.
    let cyclic = Affine2 {
        linear: [[0.0, -0.5], [0.5, 0.5]],
        offset: [0.5, 0.0],
    };
    let mut c = [0.0; 10];
    c[3] = 1.0;
    let m = matrix::<Bilinear>(&ChildMap {
        child: Domain::Triangle,
        parent: Domain::Triangle,
        map: cyclic,
    });
    let pushed = mat_vec(&m, &c[..4]);
    let p = [0.2, 0.3];
    let on_child = dot(&pushed, &values::<Bilinear>(Domain::Triangle, p));
    let on_parent = dot(
        &c[..4],
        &values::<Bilinear>(Domain::Triangle, cyclic.apply(p)),
    );
    assert!((on_child - on_parent).abs() > 1e-3);
}

// ---------------------------------------------------------------- triangles below rectangles

/// The two triangles (p00, p10, p11) and (p00, p11, p01) of a rectangle, each of area ratio
/// ½; `tilt` lifts the corners by ±tilt along the normal, so the triangles leave the plane.
fn triangles_of(parent: &RectFrame, tilt: f64) -> [[DVec3; 3]; 2] {
    let n = parent.normal();
    let corner = |s: f64, t: f64| parent.to_world([s, t]) + n * (tilt * s * t);
    let (p00, p10, p11, p01) = (
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    );
    [[p00, p10, p11], [p00, p11, p01]]
}

/// Pushing a total-degree parent function onto a coplanar triangle reproduces it; with
/// two triangles tiling the rectangle, pull after push is the identity.
fn triangles_in_rect<B: Basis>(parent: &RectFrame, c: &[f64], p: [f64; 2]) {
    let c = coefficients(c, B::N);
    let scale: f64 = c.iter().map(|x| x.abs()).sum::<f64>();
    let mut tiling = Vec::new();
    for corners in triangles_of(parent, 0.0) {
        let at = ChildMap::triangle_in_rect(parent, corners);
        let pushed = mat_vec(&matrix::<B>(&at), &c);
        let world =
            corners[0] + (corners[1] - corners[0]) * p[0] + (corners[2] - corners[0]) * p[1];
        let on_child = dot(&pushed, &values::<B>(Domain::Triangle, p));
        let on_parent = dot(&c, &values::<B>(Domain::Rectangle, parent.to_local(world)));
        assert!((on_child - on_parent).abs() < 1e-9 * scale, "{}", B::KIND);
        tiling.push((0.5, at));
    }
    pull_after_push_is_identity::<B>(&tiling);
}

/// On a tilted triangle, push is the L² projection by brute force (12 × 12 collapsed rule).
fn tilted_triangle_is_projection<B: Basis>(parent: &RectFrame, c: &[f64]) {
    let c = coefficients(c, B::N);
    for corners in triangles_of(parent, 0.7) {
        let mut expected = vec![0.0; B::N];
        for &(p, w) in &test_rule(Domain::Triangle, 12) {
            let world =
                corners[0] + (corners[1] - corners[0]) * p[0] + (corners[2] - corners[0]) * p[1];
            let f = dot(&c, &values::<B>(Domain::Rectangle, parent.to_local(world)));
            for (e, phi) in expected.iter_mut().zip(values::<B>(Domain::Triangle, p)) {
                *e += w * f * phi;
            }
        }
        let got = mat_vec(
            &matrix::<B>(&ChildMap::triangle_in_rect(parent, corners)),
            &c,
        );
        let scale: f64 = 1.0 + expected.iter().map(|x| x.abs()).sum::<f64>();
        for (g, e) in got.iter().zip(&expected) {
            assert!((g - e).abs() < 1e-10 * scale, "{}: {g} vs {e}", B::KIND);
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn triangles_below_a_rectangle(
        c in prop::array::uniform10(-1.0..1.0f64),
        a in 0.0..1.0f64,
        b in 0.0..1.0f64,
        rot in prop::array::uniform3(-3.2..3.2f64),
        half in prop::array::uniform2(0.1..3.0f64),
    ) {
        let parent = frame(rot, [0.5, -0.5, 2.0], half);
        let p = if a + b > 1.0 { [1.0 - a, 1.0 - b] } else { [a, b] };
        triangles_in_rect::<Constant>(&parent, &c, p);
        triangles_in_rect::<Linear>(&parent, &c, p);
        triangles_in_rect::<Quadratic>(&parent, &c, p);
        triangles_in_rect::<Cubic>(&parent, &c, p);
        each_family!(tilted_triangle_is_projection(&parent, &c));
    }
}

// ---------------------------------------------------------------- pull

/// Σ_children w_c P_cᵀ P_c = I when the children tile the parent and the parent's
/// functions are reproduced on each.
fn pull_after_push_is_identity<E: Basis>(maps: &[(f64, ChildMap)]) {
    let mut sum = vec![vec![0.0; E::N]; E::N];
    for (w, map) in maps {
        let m = matrix::<E>(map);
        for (a, row) in sum.iter_mut().enumerate() {
            for (b, x) in row.iter_mut().enumerate() {
                *x += w * (0..E::N).map(|k| m[k][a] * m[k][b]).sum::<f64>();
            }
        }
    }
    let what = format!("{} {:?} pull after push", E::KIND, maps[0].1.child);
    assert_identity(&what, E::N, |a, b| sum[a][b], |_, _| 1e-10);
}

/// The four axis-aligned children of a split at (sx, sy), with their area ratios.
fn quadrants(parent: &RectFrame, sx: f64, sy: f64) -> Vec<(f64, RectFrame)> {
    let [x, y] = parent.axes();
    let h = parent.half_extents();
    let mut out = Vec::new();
    for (s0, s1) in [(-1.0, sx), (sx, 1.0)] {
        for (t0, t1) in [(-1.0, sy), (sy, 1.0)] {
            let child = RectFrame::new(
                parent.to_world([(s0 + s1) / 2.0, (t0 + t1) / 2.0]),
                x,
                y,
                [h[0] * (s1 - s0) / 2.0, h[1] * (t1 - t0) / 2.0],
            )
            .expect("a split strictly inside the parent has positive extents");
            out.push((child.area() / parent.area(), child));
        }
    }
    out
}

/// Through the public f32 API, for a pair: push an R function with E matrices, restrict
/// each child to R and pull: the parent's R coefficients come back.
struct PullRoundTrip<'a> {
    children: &'a [(f64, ChildMap)],
    coeffs: &'a [f64],
}

impl PairVisitor for PullRoundTrip<'_> {
    type Output = f64;

    fn visit<R: SubBasis<E>, E: Basis>(self) -> f64 {
        let rgb: Vec<Rgb> = self.coeffs[..R::N]
            .iter()
            .map(|&x| Rgb([x as f32, -0.5 * x as f32, 2.0 * x as f32]))
            .collect();
        let parent_r = to_array::<R, Rgb>(&rgb);
        let parent_e = R::extend(&parent_r);
        let matrices: Vec<_> = self
            .children
            .iter()
            .map(|(w, map)| (*w as f32, PushPull::<E>::compute(map)))
            .collect();
        let pushed: Vec<R::Array<Rgb>> = matrices
            .iter()
            .map(|(_, p)| R::restrict(&p.push(&parent_e)))
            .collect();
        let back = pull::<R, E, Rgb>(matrices.iter().zip(&pushed).map(|((w, p), b)| (*w, p, b)));
        back.as_ref()
            .iter()
            .zip(parent_r.as_ref())
            .flat_map(|(a, b)| a.0.iter().zip(b.0).map(|(a, b)| (a - b).abs()))
            .fold(0.0f32, f32::max)
            .into()
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn pull_after_push_is_identity_on_tilings(
        rot in prop::array::uniform3(-3.2..3.2f64),
        half in prop::array::uniform2(0.1..3.0f64),
        sx in -0.8..0.8f64,
        sy in -0.8..0.8f64,
        c in prop::array::uniform10(-1.0..1.0f64),
    ) {
        let parent = frame(rot, [1.0, 2.0, 3.0], half);
        let rect: Vec<(f64, ChildMap)> = quadrants(&parent, sx, sy)
            .iter()
            .map(|(w, child)| (*w, ChildMap::rect(&parent, child)))
            .collect();
        let tri: Vec<(f64, ChildMap)> =
            TriangleChild::ALL.iter().map(|c| (0.25, ChildMap::triangle_child(*c))).collect();
        each_family!(pull_after_push_is_identity(&rect));
        each_family!(pull_after_push_is_identity(&tri));
        for pair in BasisPair::ALL {
            for children in [&rect, &tri] {
                let err = pair.dispatch(PullRoundTrip { children, coeffs: &c });
                prop_assert!(err < 2e-5, "{pair} {:?}: {err}", children[0].1.child);
            }
        }
    }

    /// Whatever the children's geometry and weights, pull keeps Σ A_child b_child,0:
    /// the constant row of every P is (1, 0, …, 0).
    #[test]
    fn pull_preserves_the_area_weighted_mean(
        rot in prop::array::uniform3(-3.2..3.2f64),
        tilts in prop::collection::vec(prop::array::uniform3(-1.0..1.0f64), 1..5),
        weights in prop::collection::vec(0.01..1.0f32, 4),
        c in prop::collection::vec(-1.0..1.0f32, 40),
    ) {
        let parent = frame(rot, [0.0; 3], [1.0, 2.0]);
        let children: Vec<RectFrame> = tilts
            .iter()
            .map(|t| frame([rot[0] + t[0], rot[1] + t[1], rot[2] + t[2]], [t[2], t[0], t[1]], [0.5, 0.3]))
            .collect();
        let matrices: Vec<PushPull<Cubic>> =
            children.iter().map(|ch| PushPull::rect(&parent, ch)).collect();
        let coeffs: Vec<[f32; 10]> = (0..children.len())
            .map(|i| std::array::from_fn(|k| c[(i * 10 + k) % 40]))
            .collect();
        let expected: f64 = weights
            .iter()
            .zip(&coeffs)
            .map(|(w, b)| f64::from(*w) * f64::from(b[0]))
            .sum();
        let scale: f64 = coeffs.iter().flatten().map(|x| f64::from(x.abs())).sum::<f64>() + 1.0;
        let check = |got: f32| (f64::from(got) - expected).abs() < 1e-5 * scale;
        let cubic = pull::<Cubic, Cubic, f32>(weights.iter().zip(&matrices).zip(&coeffs).map(|((w, p), b)| (*w, p, b)));
        prop_assert!(check(cubic[0]));
        let restricted: Vec<[f32; 3]> = coeffs.iter().map(|b| [b[0], b[1], b[2]]).collect();
        let linear = pull::<Linear, Cubic, f32>(weights.iter().zip(&matrices).zip(&restricted).map(|((w, p), b)| (*w, p, b)));
        prop_assert!(check(linear[0]));
    }

    // ------------------------------------------------------------ vector push

    #[test]
    fn vector_push_follows_the_half_space_rule(
        rot in prop::array::uniform3(-3.2..3.2f64),
        tilt in prop::array::uniform3(-1.5..1.5f64),
        e in prop::collection::vec(-1.0..1.0f32, 90),
    ) {
        let parent = frame(rot, [0.0; 3], [1.0, 1.0]);
        let child = frame([rot[0] + tilt[0], rot[1] + tilt[1], rot[2] + tilt[2]], [0.1, 0.2, 0.0], [0.4, 0.6]);
        let p = PushPull::<Cubic>::rect(&parent, &child);
        let vectors: [RgbVector; 10] = std::array::from_fn(|k| {
            RgbVector(std::array::from_fn(|ch| Vec3::from_slice(&e[k * 9 + ch * 3..k * 9 + ch * 3 + 3])))
        });
        let n = child.normal().as_vec3();
        let on = p.push_irradiance(&vectors, n, HalfSpaceRule::On);
        let off = p.push_irradiance(&vectors, n, HalfSpaceRule::Off);
        for ch in 0..3 {
            let faces = n.dot(vectors[0].0[ch]) > 0.0;
            prop_assert_eq!(on.pushed[ch], faces);
            prop_assert!(off.pushed[ch]);
            for axis in 0..3 {
                let scalar: [f32; 10] = std::array::from_fn(|k| vectors[k].0[ch][axis]);
                let pushed = p.push(&scalar);
                for ((on, off), pushed) in on.coeffs.iter().zip(&off.coeffs).zip(pushed) {
                    prop_assert_eq!(off.0[ch][axis], pushed);
                    let want = if faces { pushed } else { 0.0 };
                    prop_assert_eq!(on.0[ch][axis], want);
                }
            }
        }
    }
}

// ---------------------------------------------------------------- pairs and kinds

struct Kinds;

impl PairVisitor for Kinds {
    type Output = (BasisKind, BasisKind, usize, usize);

    fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output {
        (R::KIND, E::KIND, R::N, E::N)
    }
}

struct Count;

impl BasisVisitor for Count {
    type Output = (BasisKind, usize, u32);

    fn visit<B: Basis>(self) -> Self::Output {
        (B::KIND, B::N, B::DEGREE)
    }
}

#[test]
fn pairs_parse_print_and_dispatch() {
    let mut seen = std::collections::HashSet::new();
    for pair in BasisPair::ALL {
        assert!(seen.insert(pair));
        let name = pair.to_string();
        assert_eq!(name.parse::<BasisPair>(), Ok(pair));
        assert_eq!(name, format!("{}/{}", pair.radiosity(), pair.irradiance()));
        let (r, e, nr, ne) = pair.dispatch(Kinds);
        assert_eq!((r, e), (pair.radiosity(), pair.irradiance()));
        assert_eq!((nr, ne), (r.coefficient_count(), e.coefficient_count()));
        assert!(nr <= ne);
    }
    assert_eq!(seen.len(), 15);
    assert_eq!(
        "constant/linear".parse::<BasisPair>(),
        Ok(BasisPair::ConstantLinear)
    );
    assert_eq!(BasisPair::default(), BasisPair::ConstantLinear);
}

#[test]
fn exactly_the_contained_pairs_are_valid() {
    let mut valid = 0;
    for r in BasisKind::ALL {
        for e in BasisKind::ALL {
            match BasisPair::new(r, e) {
                Ok(pair) => {
                    valid += 1;
                    assert!(e.contains(r));
                    assert_eq!((pair.radiosity(), pair.irradiance()), (r, e));
                }
                Err(err) => {
                    assert!(!e.contains(r));
                    let msg = err.to_string();
                    assert!(msg.contains(&format!("{r}/{e}")), "{msg}");
                    assert!(msg.contains("not contained"), "{msg}");
                    assert!(matches!(
                        format!("{r}/{e}").parse::<BasisPair>(),
                        Err(ParsePairError::Invalid(_))
                    ));
                }
            }
        }
    }
    assert_eq!(valid, 15);
    assert!(matches!(
        "constant".parse::<BasisPair>(),
        Err(ParsePairError::Syntax(_))
    ));
    assert!(matches!(
        "constant/cubicc".parse::<BasisPair>(),
        Err(ParsePairError::Unknown(_))
    ));
    assert!(matches!(
        "/".parse::<BasisPair>(),
        Err(ParsePairError::Unknown(_))
    ));
}

#[test]
fn kinds_parse_print_and_dispatch() {
    for kind in BasisKind::ALL {
        assert_eq!(kind.to_string().parse::<BasisKind>(), Ok(kind));
        let (k, n, degree) = kind.dispatch(Count);
        assert_eq!(
            (k, n, degree),
            (kind, kind.coefficient_count(), kind.degree())
        );
    }
    let counts: Vec<usize> = BasisKind::ALL
        .iter()
        .map(|k| k.coefficient_count())
        .collect();
    assert_eq!(counts, [1, 3, 4, 6, 10]);
    assert!("Constant".parse::<BasisKind>().is_err());
    assert!("".parse::<BasisKind>().is_err());
}

#[test]
fn half_space_rule_parses_and_prints() {
    for rule in [HalfSpaceRule::On, HalfSpaceRule::Off] {
        assert_eq!(rule.to_string().parse::<HalfSpaceRule>(), Ok(rule));
    }
    assert_eq!(HalfSpaceRule::default(), HalfSpaceRule::On);
    let err = "yes"
        .parse::<HalfSpaceRule>()
        .expect_err("only on and off are rules");
    assert!(err.to_string().contains("`yes`"));
}

// ---------------------------------------------------------------- frames

#[test]
fn frames_reject_bad_input_and_map_to_themselves() {
    let ok = |x, y, h| RectFrame::new(DVec3::ZERO, x, y, h);
    assert_eq!(
        ok(DVec3::X, DVec3::Y, [0.0, 1.0]),
        Err(FrameError::NonPositiveExtent {
            axis: 0,
            value: 0.0
        })
    );
    assert_eq!(
        ok(DVec3::X, DVec3::Y, [1.0, f64::NAN]),
        Err(FrameError::NonFinite)
    );
    assert_eq!(
        ok(DVec3::X, DVec3::X * 2.0, [1.0, 1.0]),
        Err(FrameError::DegenerateAxes)
    );
    assert_eq!(
        ok(DVec3::ZERO, DVec3::Y, [1.0, 1.0]),
        Err(FrameError::DegenerateAxes)
    );
    assert!(
        RectFrame::new(
            DVec3::new(f64::INFINITY, 0.0, 0.0),
            DVec3::X,
            DVec3::Y,
            [1.0, 1.0]
        )
        .is_err()
    );
    // Non-orthonormal axes are orthonormalised.
    let f = ok(DVec3::X * 3.0, DVec3::new(1.0, 2.0, 0.0), [2.0, 0.5]).expect("valid");
    assert!((f.axes()[1] - DVec3::Y).length() < 1e-15);
    assert!((f.normal() - DVec3::Z).length() < 1e-15);
    let id = f.map_from(&f);
    for (a, b) in id
        .linear
        .iter()
        .flatten()
        .zip(Affine2::IDENTITY.linear.iter().flatten())
    {
        assert!((a - b).abs() < 1e-15);
    }
    let p = f.to_world([0.3, -0.7]);
    let back = f.to_local(p);
    assert!((back[0] - 0.3).abs() < 1e-15 && (back[1] + 0.7).abs() < 1e-15);
}

// ---------------------------------------------------------------- memory

#[test]
fn memory_formulas_and_the_reports_figures() {
    use BasisPair::*;
    // `docs/MATH.md` "Memory": 72/180, 228/444, 652/1012.
    for (pair, internal, leaf) in [
        (ConstantLinear, 72, 180),
        (LinearQuadratic, 228, 444),
        (CubicCubic, 652, 1012),
    ] {
        assert_eq!(
            (element_bytes_internal(pair), element_bytes_leaf(pair)),
            (internal, leaf),
            "{pair}"
        );
    }
    for pair in BasisPair::ALL {
        let (nb, ne) = (
            pair.radiosity_count() as u64,
            pair.irradiance_count() as u64,
        );
        assert_eq!(
            element_bytes_leaf(pair) - element_bytes_internal(pair),
            36 * ne
        );
        assert_eq!(element_bytes_internal(pair), 12 + 24 * nb + 4 * ne * ne);
    }
    // The worked figures are the formula without the 12 reference bytes (and, for the
    // second, with N_b = 1).
    let cl = report_worked_figures(ConstantLinear).expect("the report works this pair out");
    assert_eq!(
        (cl.internal, cl.leaf),
        (
            element_bytes_internal(ConstantLinear) - 12,
            element_bytes_leaf(ConstantLinear) - 12
        )
    );
    let lq = report_worked_figures(LinearQuadratic).expect("the report works this pair out");
    assert_eq!(
        (lq.internal, lq.leaf),
        (
            element_bytes_internal(ConstantQuadratic) - 12,
            element_bytes_leaf(ConstantQuadratic) - 12
        )
    );
    assert_eq!(
        BasisPair::ALL
            .iter()
            .filter(|p| report_worked_figures(**p).is_some())
            .count(),
        2
    );
    // 2N clusters, N faces, N/2 vertices: 238 N bytes.
    assert_eq!(model_bytes(200_000, 100_000, 50_000), 238 * 100_000);
    assert_eq!(model_bytes(u64::MAX, 1, 1), u64::MAX);
}
