//! Basis benchmarks (issue 4), the push-pull's "sizes" being the basis pairs and families:
//!
//! * `push_pull_matrix`: for every pair of `BasisPair::ALL`, a cluster child's rectangle
//!   matrix by cubature, the four fixed triangle-child matrices, and the copy of one out of
//!   the process cache;
//! * `eval`: evaluation throughput (1 024 points) of every family on both domains;
//! * `push_irradiance`: for every family, pushing a vector irradiance through a stored
//!   push-pull matrix, recomputing the matrix at each push, or pushing without one.
//!
//! `cargo bench --bench basis -- --warm-up-time 1 --measurement-time 3` (one group:
//! `cargo bench --bench basis -- push_pull_matrix`).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{DQuat, DVec3, EulerRot, Vec3};
use hofcr::basis::{
    Basis, BasisKind, BasisPair, BasisVisitor, ChildMap, Domain, HalfSpaceRule, PairVisitor,
    PushPull, RectFrame, RgbVector, SubBasis, TriangleChild, push_direct,
};

/// A parent cluster rectangle and a tilted, rotated, offset child, as a cluster hierarchy
/// produces them.
fn frames() -> (RectFrame, RectFrame) {
    let q = DQuat::from_euler(EulerRot::XYZ, 0.3, -0.2, 0.7);
    let parent = RectFrame::new(
        DVec3::new(0.1, 0.2, 0.3),
        q * DVec3::X,
        q * DVec3::Y,
        [1.0, 0.6],
    )
    .expect("rotated unit axes and positive extents make a valid frame");
    let t = q * DQuat::from_euler(EulerRot::XYZ, 0.4, 0.1, -0.9);
    let child = RectFrame::new(
        parent.to_world([0.3, -0.2]),
        t * DVec3::X,
        t * DVec3::Y,
        [0.4, 0.3],
    )
    .expect("rotated unit axes and positive extents make a valid frame");
    (parent, child)
}

fn vector_coefficients<E: Basis>() -> E::Array<RgbVector> {
    let mut a = E::Array::<RgbVector>::default();
    for (k, v) in a.as_mut().iter_mut().enumerate() {
        let k = k as f32;
        *v = RgbVector([
            Vec3::new(0.1 + k, 0.2, 1.0),
            Vec3::new(0.3, 0.1 * k, 0.9),
            Vec3::new(-0.2, 0.4, 1.1 - 0.05 * k),
        ]);
    }
    a
}

struct MatrixBench<'a> {
    c: &'a mut Criterion,
}

impl PairVisitor for MatrixBench<'_> {
    type Output = ();

    fn visit<R: SubBasis<E>, E: Basis>(self) {
        let pair = format!("{}/{}", R::KIND, E::KIND);
        let (parent, child) = frames();
        let mut group = self.c.benchmark_group("push_pull_matrix");
        group.bench_function(BenchmarkId::new("rect_cubature", &pair), |b| {
            b.iter(|| PushPull::<E>::rect(black_box(&parent), black_box(&child)))
        });
        // The one-time computation of the four fixed matrices (what the process cache
        // saves), and the per-use copy out of that cache.
        group.bench_function(BenchmarkId::new("triangle_four_children", &pair), |b| {
            b.iter(|| {
                TriangleChild::ALL
                    .map(|ch| PushPull::<E>::compute(black_box(&ChildMap::triangle_child(ch))))
            })
        });
        group.bench_function(BenchmarkId::new("triangle_fixed_copy", &pair), |b| {
            b.iter(|| PushPull::<E>::triangle_child(black_box(TriangleChild::Centre)))
        });
        group.finish();
    }
}

fn push_pull_matrices(c: &mut Criterion) {
    for pair in BasisPair::ALL {
        pair.dispatch(MatrixBench { c });
    }
}

struct FamilyBench<'a> {
    c: &'a mut Criterion,
}

impl BasisVisitor for FamilyBench<'_> {
    type Output = ();

    fn visit<B: Basis>(self) {
        const POINTS: usize = 1024;
        let points: Vec<[f64; 2]> = (0..POINTS)
            .map(|i| {
                let a = (i as f64 * 0.618_033_988_75).fract();
                let b = (i as f64 * 0.754_877_666_2).fract();
                if a + b > 1.0 {
                    [1.0 - a, 1.0 - b]
                } else {
                    [a, b]
                }
            })
            .collect();
        let mut group = self.c.benchmark_group("eval");
        group.throughput(Throughput::Elements(POINTS as u64));
        for domain in [Domain::Rectangle, Domain::Triangle] {
            let name = format!("{domain:?}").to_lowercase();
            group.bench_function(BenchmarkId::new(name, B::KIND), |b| {
                b.iter(|| {
                    let mut acc = 0.0;
                    for p in &points {
                        acc += B::eval(domain, black_box(*p)).as_ref().iter().sum::<f64>();
                    }
                    acc
                })
            });
        }
        group.finish();
        store_or_recompute::<B>(self.c);
    }
}

/// Storing P (4 N_e² bytes per element) against recomputing it at each push, or pushing
/// the vector irradiance without a matrix.
fn store_or_recompute<E: Basis>(c: &mut Criterion) {
    let (parent, child) = frames();
    let map = ChildMap::rect(&parent, &child);
    let stored = PushPull::<E>::rect(&parent, &child);
    let e = vector_coefficients::<E>();
    let n = child.normal().as_vec3();
    let mut group = c.benchmark_group("push_irradiance");
    group.bench_function(BenchmarkId::new("stored_matrix", E::KIND), |b| {
        b.iter(|| black_box(&stored).push_irradiance(black_box(&e), n, HalfSpaceRule::On))
    });
    group.bench_function(BenchmarkId::new("recompute_matrix", E::KIND), |b| {
        b.iter(|| {
            PushPull::<E>::rect(black_box(&parent), black_box(&child)).push_irradiance(
                black_box(&e),
                n,
                HalfSpaceRule::On,
            )
        })
    });
    group.bench_function(BenchmarkId::new("matrix_free", E::KIND), |b| {
        b.iter(|| push_direct::<E, RgbVector>(black_box(&map), black_box(&e)))
    });
    group.finish();
}

/// Evaluation throughput, then store against recompute, per family.
fn per_family(c: &mut Criterion) {
    for kind in BasisKind::ALL {
        kind.dispatch(FamilyBench { c });
    }
}

criterion_group!(benches, push_pull_matrices, per_family);
criterion_main!(benches);
