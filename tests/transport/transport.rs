//! Coupling against closed forms (`docs/VALIDATION.md`), reciprocity, convergence with the order, and
//! finite values for coincident, touching and back-facing pairs.

use glam::{DVec3, Vec3};
use hofcr::basis::{
    Basis, BasisPair, Bilinear, Constant, Cubic, Domain, Linear, PairVisitor, Quadratic, RectFrame,
    SubBasis,
};
use hofcr::reference::{
    parallel_rectangles, perpendicular_rectangles, point_to_parallel_rectangle,
};
use hofcr::transport::{InnerIntegral, Patch, coupling, polygon_irradiance_vector};
use hofcr::visibility::{Exclusion, RayCounters, Visibility};

/// Nothing occludes: isolates the coupling from visibility.
struct Clear;
impl Visibility for Clear {
    fn transmittance(&self, _: Vec3, _: Vec3, _: &Exclusion, c: &mut RayCounters) -> f32 {
        c.rays += 1;
        1.0
    }
}

/// A planar rectangle patch: centre, in-plane axes (front = x × y), half-extents.
fn rect(center: DVec3, x: DVec3, y: DVec3, half: [f64; 2]) -> Patch<'static> {
    Patch::rectangle(RectFrame::new(center, x, y, half).unwrap())
}

fn tri(c: [DVec3; 3]) -> Patch<'static> {
    Patch::triangle(c)
}

/// F_ij = n_i · K_{i0;j0} for the constant pair.
fn form_factor(i: &Patch, j: &Patch, order: usize) -> f64 {
    let inner = InnerIntegral::<Constant>::new(j, order, &Clear, &Exclusion::NONE);
    let mut k = [DVec3::ZERO; 1];
    coupling::<Constant, Constant>(i, &inner, order, &mut RayCounters::default(), &mut k);
    i.planar_normal().unwrap().dot(k[0])
}

#[test]
fn parallel_rectangles_match_the_closed_form() {
    for (a, b) in [(1.0, 1.0), (2.0, 1.0), (0.5, 3.0), (4.0, 0.25)] {
        for c in [0.2, 0.5, 1.0, 3.0] {
            let lower = rect(DVec3::ZERO, DVec3::X, DVec3::Y, [a / 2.0, b / 2.0]);
            let upper = rect(
                DVec3::new(0.0, 0.0, c),
                DVec3::Y,
                DVec3::X,
                [b / 2.0, a / 2.0],
            );
            let f = form_factor(&lower, &upper, 4);
            let exact = parallel_rectangles(a, b, c);
            assert!(
                (f - exact).abs() < 5e-3 * exact,
                "{a}×{b} at {c}: {f} vs {exact}"
            );
        }
    }
    // the pinned value of `docs/VALIDATION.md`.
    let lower = rect(DVec3::ZERO, DVec3::X, DVec3::Y, [0.5, 0.5]);
    let upper = rect(DVec3::Z, DVec3::Y, DVec3::X, [0.5, 0.5]);
    assert!((form_factor(&lower, &upper, 4) - 0.199_825).abs() < 1e-3);
}

#[test]
fn perpendicular_rectangles_sharing_an_edge_match_the_closed_form() {
    for (w, h, l) in [
        (1.0, 1.0, 1.0),
        (1.0, 2.0, 1.0),
        (2.0, 1.0, 1.0),
        (0.5, 0.5, 2.0),
        (3.0, 1.0, 0.5),
    ] {
        // Rectangle 1 in the xy plane, x ∈ [0, w], y ∈ [0, l], facing +z; rectangle 2 in the
        // yz plane, z ∈ [0, h], facing +x; the shared edge is the y axis.
        let r1 = rect(
            DVec3::new(w / 2.0, l / 2.0, 0.0),
            DVec3::X,
            DVec3::Y,
            [w / 2.0, l / 2.0],
        );
        let r2 = rect(
            DVec3::new(0.0, l / 2.0, h / 2.0),
            DVec3::Y,
            DVec3::Z,
            [l / 2.0, h / 2.0],
        );
        let f = form_factor(&r1, &r2, 4);
        let exact = perpendicular_rectangles(w, h, l);
        assert!(
            (f - exact).abs() < 5e-3 * exact,
            "w {w} h {h} l {l}: {f} vs {exact}"
        );
    }
}

#[test]
fn point_to_rectangle_within_0_2_percent() {
    let emitter = rect(DVec3::new(0.5, 0.5, 1.0), DVec3::Y, DVec3::X, [0.5, 0.5]);
    let inner = InnerIntegral::<Constant>::new(&emitter, 4, &Clear, &Exclusion::NONE);
    for (x, y, h) in [
        (0.5, 0.5, 0.0),
        (0.0, 0.0, 0.0),
        (0.2, 0.9, 0.5),
        (1.5, 0.5, 0.0),
        (0.5, 0.5, 0.95),
    ] {
        let p = DVec3::new(x, y, h);
        let e = inner.at(p, Some(DVec3::Z), &mut RayCounters::default())[0];
        let exact = point_to_parallel_rectangle(x, y, [0.0, 1.0], [0.0, 1.0], 1.0 - h);
        assert!(
            (e.z - exact).abs() < 2e-3 * exact,
            "({x}, {y}, {h}): {} vs {exact}",
            e.z
        );
    }
}

#[test]
fn reciprocity_for_planar_triangles() {
    let a = tri([
        DVec3::ZERO,
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
    ]);
    let cases = [
        [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 2.0, 1.5),
            DVec3::new(1.0, 0.0, 1.2),
        ],
        [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 0.0),
        ],
        [
            DVec3::new(2.0, 2.0, 0.3),
            DVec3::new(-1.0, 1.0, 0.5),
            DVec3::new(0.5, -1.0, 0.4),
        ],
    ];
    for c in cases {
        // Wind b so that its front faces a.
        let n = (c[1] - c[0]).cross(c[2] - c[0]);
        let towards_a = DVec3::new(0.3, 0.3, 0.0) - (c[0] + c[1] + c[2]) / 3.0;
        let c = if n.dot(towards_a) > 0.0 {
            c
        } else {
            [c[0], c[2], c[1]]
        };
        let b = tri(c);
        let (fab, fba) = (form_factor(&a, &b, 4), form_factor(&b, &a, 4));
        assert!(fab > 0.0 && fba > 0.0);
        let (l, r) = (a.area * fab, b.area * fba);
        assert!(
            (l - r).abs() < 5e-3 * l.max(r),
            "A_i F_ij {l} vs A_j F_ji {r}"
        );
    }
}

#[test]
fn nothing_is_nan_for_coincident_touching_and_back_facing_pairs() {
    let a = tri([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let flipped = tri([DVec3::ZERO, DVec3::Y, DVec3::X]);
    let touching = tri([DVec3::X, DVec3::Y, DVec3::new(0.3, 0.3, 1e-9)]);
    let behind = tri([
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(0.0, 1.0, -1.0),
        DVec3::new(1.0, 0.0, -1.0),
    ]);
    for (i, j) in [
        (&a, &a),
        (&a, &flipped),
        (&flipped, &a),
        (&a, &touching),
        (&touching, &a),
        (&a, &behind),
        (&behind, &a),
    ] {
        struct V;
        impl PairVisitor for V {
            type Output = Box<dyn Fn(&Patch, &Patch) -> Vec<DVec3>>;
            fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output {
                Box::new(|i, j| {
                    let inner =
                        InnerIntegral::<R>::new(j, E::CUBATURE_ORDER, &Clear, &Exclusion::NONE);
                    let mut k = vec![DVec3::ZERO; E::N * R::N];
                    coupling::<R, E>(
                        i,
                        &inner,
                        E::CUBATURE_ORDER,
                        &mut RayCounters::default(),
                        &mut k,
                    );
                    k
                })
            }
        }
        for pair in BasisPair::ALL {
            let k = pair.dispatch(V)(i, j);
            assert!(k.iter().all(|v| v.is_finite()), "{pair}: {k:?}");
        }
    }
    // Back-facing pairs transfer nothing.
    assert_eq!(form_factor(&a, &behind, 3), 0.0);
    assert_eq!(form_factor(&behind, &a, 3), 0.0);
}

/// The L2 error, over a receiver under a tilted emitter, of E(x) = Σ_α K_α Φ_α(x) against
/// the exact point irradiance vector, for irradiance basis E.
fn reconstruction_error<E: Basis>() -> f64
where
    Constant: SubBasis<E>,
{
    let receiver = rect(DVec3::ZERO, DVec3::X, DVec3::Y, [1.0, 1.0]);
    let corners = [
        DVec3::new(-0.4, -0.3, 0.8),
        DVec3::new(0.2, 0.9, 1.3),
        DVec3::new(0.9, -0.5, 0.6),
    ];
    // Front towards the receiver: reverse the winding if needed.
    let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
    let corners = if n.z < 0.0 {
        corners
    } else {
        [corners[0], corners[2], corners[1]]
    };
    let emitter = tri(corners);
    let order = 6;
    let inner = InnerIntegral::<Constant>::new(&emitter, order, &Clear, &Exclusion::NONE);
    let mut k = vec![DVec3::ZERO; E::N];
    coupling::<Constant, E>(
        &receiver,
        &inner,
        order,
        &mut RayCounters::default(),
        &mut k,
    );
    let mut err = 0.0;
    let mut norm = 0.0;
    let m = 24;
    for j in 0..m {
        for i in 0..m {
            let p = [
                -1.0 + (2 * i + 1) as f64 / m as f64,
                -1.0 + (2 * j + 1) as f64 / m as f64,
            ];
            let x = DVec3::new(p[0], p[1], 0.0);
            let exact = polygon_irradiance_vector(x, &corners);
            let phi = E::eval(Domain::Rectangle, p);
            let approx = k
                .iter()
                .zip(phi.as_ref())
                .fold(DVec3::ZERO, |a, (k, f)| a + *k * *f);
            err += (approx - exact).length_squared();
            norm += exact.length_squared();
        }
    }
    (err / norm).sqrt()
}

#[test]
fn irradiance_coefficients_converge_as_the_order_rises() {
    let e = [
        reconstruction_error::<Constant>(),
        reconstruction_error::<Linear>(),
        reconstruction_error::<Quadratic>(),
        reconstruction_error::<Cubic>(),
    ];
    for w in e.windows(2) {
        assert!(w[1] < 0.8 * w[0], "errors {e:?}");
    }
    let bilinear = reconstruction_error::<Bilinear>();
    assert!(
        bilinear <= e[1] * 1.0001 && bilinear >= e[2] * 0.9999,
        "bilinear {bilinear}, {e:?}"
    );
}

/// A curved cluster's visibility queries ignore its box and, towards its front, the box
/// stretched above its front face by its own height; a flat box stays as it is.
#[test]
fn shell_towards_the_front_reaches_its_height_above_the_box() {
    use hofcr::transport::Shell;
    let shell = Shell {
        centre: DVec3::ZERO,
        axes: [DVec3::X, DVec3::Y, DVec3::Z],
        half: [1.0, 1.0, 0.1],
        sheet: true,
    };
    let x = DVec3::new(0.5, 0.0, 0.0);
    let up = DVec3::new(0.0, 0.0, 1.0);
    // Up through the front: the box ends at z = 0.1, the stretched one at z = 0.3.
    let (_, t1) = shell.clip(x, up).unwrap();
    assert!((t1 - 0.1).abs() < 1e-12);
    let (_, t1) = shell.towards(up).clip(x, up).unwrap();
    assert!((t1 - 0.3).abs() < 1e-12);
    // Down through the back: unchanged.
    assert_eq!(shell.towards(-up), shell);
    // A cluster whose faces turn back is not stretched.
    let folded = Shell {
        sheet: false,
        ..shell
    };
    assert_eq!(folded.towards(up), folded);
    // A flat box stays flat.
    let flat = Shell {
        half: [1.0, 1.0, 0.0],
        ..shell
    };
    assert_eq!(flat.towards(up).half, flat.half);
}

/// A wall cut by the plane of a small emitter standing out from it (a block's top face beside
/// a wall): only the part above the plane is lit. The hierarchical solvers' coupling (no
/// sub-cells, 3 × 3 nodes) takes its nodes from that part; a 3 × 3 rule over the whole
/// receiver integrated the kink at the cut, 1.9% high on the wall and 9.5% low on the
/// triangle here, twice the transfer with the emitter 0.1–0.3 m out (`docs/MATH.md`
/// "Receivers cut by the emitter's plane").
#[test]
fn a_receiver_cut_by_the_emitters_plane_gets_the_transfer_of_its_front_part() {
    use hofcr::transport::NearField;
    let none = NearField {
        receiver_splits: 0,
        emitter_splits: 0,
    };
    // The emitter: 0.2 m square at height y = 0.4, 0.5–0.7 m out from the wall, facing up
    // (nearer, the 3 × 3 rule on the front part alone errs by more: 1.2% at 0.4–0.6 m).
    let emitter = rect(DVec3::new(0.6, 0.4, 0.5), DVec3::Z, DVec3::X, [0.1, 0.1]);
    let corners: Vec<DVec3> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(s, t)| DVec3::new(0.6 + 0.1 * t, 0.4, 0.5 + 0.1 * s))
        .collect();
    // Exact mean irradiance factor over a receiver in the plane x = 0 facing +x: Lambert's
    // formula at the points of a fine grid above the emitter's plane.
    let exact = |inside: &dyn Fn(f64, f64) -> bool| {
        let m = 400;
        let (mut sum, mut count) = (0.0, 0usize);
        for j in 0..m {
            for i in 0..m {
                let (y, z) = ((i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64);
                if !inside(y, z) {
                    continue;
                }
                count += 1;
                if y > 0.4 {
                    let x = DVec3::new(0.0, y, z);
                    sum += DVec3::X.dot(polygon_irradiance_vector(x, &corners));
                }
            }
        }
        sum / count as f64
    };
    let factor = |receiver: &Patch| {
        let inner =
            InnerIntegral::<Constant>::with_near_field(&emitter, 3, &Clear, &Exclusion::NONE, none);
        let mut k = [DVec3::ZERO; 1];
        coupling::<Constant, Constant>(receiver, &inner, 3, &mut RayCounters::default(), &mut k);
        receiver.planar_normal().unwrap().dot(k[0])
    };
    let wall = rect(DVec3::new(0.0, 0.5, 0.5), DVec3::Y, DVec3::Z, [0.5, 0.5]);
    let half = tri([DVec3::ZERO, DVec3::Y, DVec3::Z]);
    for (name, receiver, inside) in [
        (
            "wall",
            &wall,
            &(|_: f64, _: f64| true) as &dyn Fn(f64, f64) -> bool,
        ),
        ("triangle", &half, &|y: f64, z: f64| y + z < 1.0),
    ] {
        let (f, e) = (factor(receiver), exact(inside));
        assert!((f - e).abs() < 0.01 * e, "{name}: {f} vs exact {e}");
    }
}

/// A rectangle's nodes beyond its inscribed ellipse move by `rim_bend` (r² − 1) along its
/// normal (`docs/MATH.md` "A curved emitter's nodes"); those inside, and every node with no
/// bend, stay on the rectangle.
#[test]
fn nodes_beyond_the_rim_bend_along_the_normal() {
    let mut p = rect(DVec3::new(1.0, 2.0, 3.0), DVec3::X, DVec3::Y, [2.0, 1.0]);
    let plain = p.shape;
    assert_eq!(p.node([1.0, 1.0]), plain.world([1.0, 1.0]));
    p.rim_bend = 0.25;
    for q in [[0.0, 0.0], [0.6, -0.7], [1.0, 0.0], [0.0, -1.0]] {
        assert_eq!(p.node(q), plain.world(q), "{q:?}");
    }
    for (q, r2) in [([1.0, 1.0], 2.0), ([-0.9, 0.8], 1.45)] {
        let moved = p.node(q) - plain.world(q);
        assert!(
            (moved - DVec3::Z * 0.25 * (r2 - 1.0)).length() < 1e-12,
            "{q:?} {moved}"
        );
    }
}
