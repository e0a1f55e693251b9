//! Coupling evaluations per second for every basis pair (the "size" of a coupling is its
//! pair: N_e × N_b coefficients, cubature order from the irradiance basis) between a
//! receiving triangle and three emitters: a far triangle, a near (edge-sharing,
//! perpendicular) triangle and a far cluster-sized rectangle (group `coupling`, ids
//! `far|near|far_rect/<pair>`); and the dense solver on the furnace at 192 elements for
//! constant/linear and cubic/cubic (group `dense_furnace_192`, 10 samples).
//!
//! `cargo bench --bench transport` (one pair: `cargo bench --bench transport -- cubic/cubic`).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use hofcr::basis::{Basis, BasisPair, PairVisitor, RectFrame, SubBasis};
use hofcr::mesh::load_scene;
use hofcr::solver::{FaceKeys, PreparedScene, SolveOptions, SolverKind};
use hofcr::transport::{InnerIntegral, Patch, coupling};
use hofcr::visibility::{ExactVisibility, Exclusion, RayCounters, Visibility};
use std::hint::black_box;
use std::time::Duration;

struct Clear;
impl Visibility for Clear {
    fn transmittance(&self, _: Vec3, _: Vec3, _: &Exclusion, _: &mut RayCounters) -> f32 {
        1.0
    }
}

fn tri(c: [DVec3; 3]) -> Patch<'static> {
    Patch::triangle(c)
}

struct Couple<'a> {
    receiver: &'a Patch<'a>,
    emitter: &'a Patch<'a>,
}

impl PairVisitor for Couple<'_> {
    type Output = usize;
    fn visit<R: SubBasis<E>, E: Basis>(self) -> usize {
        let order = E::CUBATURE_ORDER.max(3);
        let inner = InnerIntegral::<R>::new(self.emitter, order, &Clear, &Exclusion::NONE);
        let mut k = vec![DVec3::ZERO; E::N * R::N];
        let mut c = RayCounters::default();
        coupling::<R, E>(self.receiver, &inner, order, &mut c, &mut k);
        black_box(&k);
        k.len()
    }
}

fn couplings(c: &mut Criterion) {
    let receiver = tri([DVec3::ZERO, DVec3::X, DVec3::Y]);
    let far = tri([
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::new(0.0, 1.0, 3.0),
        DVec3::new(1.0, 0.0, 3.0),
    ]);
    let near = tri([DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0), DVec3::Y]);
    // A cluster's rectangle facing the receiver, tilted and larger than it.
    let far_rect = Patch::rectangle(
        RectFrame::new(
            DVec3::new(0.3, 0.3, 3.0),
            DVec3::new(1.0, 0.0, 0.2).normalize(),
            -DVec3::Y,
            [1.5, 1.0],
        )
        .expect("orthonormal axes and positive extents make a valid frame"),
    );
    let mut g = c.benchmark_group("coupling");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    for pair in BasisPair::ALL {
        for (name, emitter) in [("far", &far), ("near", &near), ("far_rect", &far_rect)] {
            g.bench_with_input(
                BenchmarkId::new(name, pair.to_string()),
                &pair,
                |b, &pair| {
                    b.iter(|| {
                        pair.dispatch(Couple {
                            receiver: &receiver,
                            emitter,
                        })
                    })
                },
            );
        }
    }
    g.finish();
}

fn dense(c: &mut Criterion) {
    let scene = load_scene("builtin:furnace").unwrap();
    let vis = ExactVisibility::build(&scene, None).unwrap();
    // Prepared once: the dense solver on this visibility structure, keyed by mesh face.
    let prepared =
        PreparedScene::from_parts(&scene, Vec::new(), Box::new(vis), FaceKeys::Mesh).unwrap();
    let opts = SolveOptions {
        solver: SolverKind::Dense,
        max_elements: Some(192),
        ..SolveOptions::default()
    };
    let mut g = c.benchmark_group("dense_furnace_192");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for pair in [BasisPair::default(), "cubic/cubic".parse().unwrap()] {
        g.bench_with_input(
            BenchmarkId::from_parameter(pair.to_string()),
            &pair,
            |b, &pair| b.iter(|| prepared.run(pair, &opts, None, &mut |_| {}).unwrap()),
        );
    }
    g.finish();
}

criterion_group!(benches, couplings, dense);
criterion_main!(benches);
