//! The dense Galerkin solver against closed forms: the furnace for all 15 pairs and the
//! plates against Lambert's formula.

use crate::common;

use glam::Vec3;
use hofcr::basis::BasisPair;
use hofcr::mesh::load_scene;
use hofcr::reference::point_to_parallel_rectangle;
use hofcr::solution::VertexTable;
use hofcr::solver::SolveOptions;
use hofcr::visibility::{ExactVisibility, Exclusion, RayCounters, Visibility};

/// Every segment between two points of the furnace's walls is open (the box is convex and
/// each query excludes the two elements' own triangles), so the exact visibility answers 1
/// for every node pair; this answers 1 without tracing, for the 15-pair furnace below
/// (the test checks one pair against the exact structure, bit for bit).
#[derive(Clone)]
struct Open;

impl Visibility for Open {
    fn transmittance(&self, _: Vec3, _: Vec3, _: &Exclusion, _: &mut RayCounters) -> f32 {
        1.0
    }
}

#[test]
fn furnace_gives_b_equal_two_for_every_pair() {
    let scene = load_scene("builtin:furnace").unwrap();
    let table = VertexTable::new(&scene);
    let opts = SolveOptions {
        max_elements: Some(192),
        ..SolveOptions::default()
    };
    let exact = ExactVisibility::build(&scene, None).unwrap();
    let (exact_map, _) = common::dense(&scene, BasisPair::ConstantLinear, &opts, &exact);
    let (open_map, _) = common::dense(&scene, BasisPair::ConstantLinear, &opts, &Open);
    assert_eq!(
        exact_map, open_map,
        "the furnace's exact visibility is open everywhere"
    );
    for pair in BasisPair::ALL {
        let (map, stats) = common::dense(&scene, pair, &opts, &Open);
        assert!(stats.converged, "{pair}: {stats:?}");
        assert_eq!(stats.leaf_elements, 192);
        let irr = map.vertex_irradiance(&table);
        let mut worst = 0.0f64;
        for (row, e) in table.rows().iter().zip(&irr) {
            let b = row.radiosity(*e);
            for c in b.0 {
                worst = worst.max((f64::from(c) - 2.0).abs());
            }
        }
        assert!(worst < 1e-3, "{pair}: worst |b − 2| = {worst}");
        // And per point, anywhere on a face: b(x) = e + ρ max(0, n·E(x)).
        let mesh = &scene.models[0].mesh;
        for t in (0..mesh.triangle_count()).step_by(17) {
            let c = mesh.corners(t);
            let x = c[0].as_dvec3() * 0.6 + c[1].as_dvec3() * 0.3 + c[2].as_dvec3() * 0.1;
            let b = map.radiosity(&scene, 0, t as u32, x, mesh.normal(t));
            assert!(
                b.0.iter().all(|v| (v - 2.0).abs() < 1e-3),
                "{pair}: b(x) = {b:?}"
            );
        }
        // Energy balance: emitted 6 W = absorbed in a closed scene.
        let absorbed = map.absorbed_power();
        assert!(
            (absorbed[0] - 6.0).abs() < 6e-3,
            "{pair}: absorbed {absorbed:?}"
        );
    }
}

#[test]
fn plates_match_lamberts_formula_at_every_receiver_vertex() {
    let scene = load_scene("builtin:plates").unwrap();
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let table = VertexTable::new(&scene);
    let (map, stats) = common::dense(&scene, BasisPair::default(), &SolveOptions::default(), &vis);
    assert!(stats.converged);
    let irr = map.vertex_irradiance(&table);
    let mut checked = 0;
    for (row, e) in table.rows().iter().zip(&irr) {
        if row.block != 0 {
            continue;
        }
        let p = row.position;
        let exact = point_to_parallel_rectangle(
            f64::from(p.x),
            f64::from(p.y),
            [0.0, 1.0],
            [0.0, 1.0],
            1.0,
        );
        let got = f64::from(e.0[0]);
        assert!(
            (got - exact).abs() < 5e-3 * exact,
            "at {p}: {got} vs {exact}"
        );
        checked += 1;
    }
    assert_eq!(checked, 17 * 17);
}

#[test]
fn the_budget_is_refused_clearly() {
    let scene = load_scene("builtin:plates").unwrap();
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let opts = SolveOptions {
        max_elements: Some(100),
        ..SolveOptions::default()
    };
    let e = common::try_dense(&scene, BasisPair::default(), &opts, &vis)
        .unwrap_err()
        .to_string();
    // The library names the field; the binary shows it as `--max-elements`.
    assert!(
        e.contains("544 triangles") && e.contains("max_elements 100"),
        "{e}"
    );
}
