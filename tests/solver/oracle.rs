//! The refinement rule is swappable (`hofcr::oracle::Oracle`): one custom oracle drives both
//! hierarchical solvers through the front door `PreparedScene::run`, on a visibility
//! structure the caller built (`PreparedScene::from_parts`).

use crate::common;

use hofcr::basis::BasisPair;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, build_scene};
use hofcr::mesh::load_scene;
use hofcr::oracle::{Decision, Link, Oracle, SelfLink, Verdict};
use hofcr::reference::{relative_surface_error, surface_probes};
use hofcr::solution::IrradianceMap;
use hofcr::solver::{FaceKeys, PreparedScene, SolveOptions, SolverKind, face_keys};
use hofcr::visibility::ExactVisibility;

/// Accepts every link and every self-link where it is first asked: the coarsest solution.
struct AcceptAll;

impl Oracle for AcceptAll {
    fn link(&self, _: &Link<'_>) -> Verdict {
        Verdict {
            decision: Decision::Accept,
            error: 0.0,
            at_floor: false,
            gap: 0.0,
            reach: 0.0,
        }
    }
    fn self_link(&self, _: &SelfLink) -> Verdict {
        Verdict {
            decision: Decision::Accept,
            error: 0.0,
            at_floor: false,
            gap: 0.0,
            reach: 0.0,
        }
    }
}

/// An oracle that accepts every link leaves one element per instance for shooting and for
/// gathering alike (measured on Cornell: 8 elements, 8 iterations each); both converge,
/// neither creates energy, both still deliver the light, and they agree with each other.
/// The answer is coarser than the report's oracle's, which refines more than ten times as
/// many elements: against the Monte Carlo probes 63.7% (shoot) and 63.7% (gather) with
/// `AcceptAll`, 25.0% and 24.2% with the report's oracle.
#[test]
fn one_custom_oracle_drives_shooting_and_gathering() {
    let scene = load_scene("builtin:cornell").unwrap();
    let pair = BasisPair::ConstantLinear;
    let (h, _) = build_scene(&scene, &[], &ClusterWeights::default(), &mut |_, _| {}).unwrap();
    let refs: Vec<&ClusterHierarchy> = h.iter().collect();
    let keys = face_keys(&refs);
    let vis = ExactVisibility::build(&scene, Some(&keys)).unwrap();
    let prepared =
        PreparedScene::from_parts(&scene, h, Box::new(vis), FaceKeys::Hierarchy).unwrap();
    let emitted = scene.emitted_power();
    let mut maps = Vec::new();
    for solver in [SolverKind::Shoot, SolverKind::Gather] {
        let options = SolveOptions {
            solver,
            ..SolveOptions::default()
        };
        let r = prepared
            .run(pair, &options, Some(&AcceptAll), &mut |_| {})
            .unwrap();
        let stats = r.stats.clone();
        let map = IrradianceMap::from(r.leaves);
        let absorbed = map.absorbed_power();
        println!(
            "{solver} with AcceptAll: {} elements, {} leaves, {} iterations, absorbed {absorbed:?} of {emitted:?}",
            stats.elements, stats.leaf_elements, stats.iterations
        );
        assert!(stats.converged, "{solver}");
        assert_eq!(stats.elements, scene.instances.len(), "{solver}");
        assert_eq!(stats.leaf_elements, scene.instances.len(), "{solver}");
        assert_eq!(stats.accepted_at_floor, 0, "{solver}");
        assert!(absorbed[0] > 0.0, "{solver}");
        for c in 0..3 {
            assert!(
                absorbed[c] <= emitted[c],
                "{solver}: absorbed {absorbed:?} > emitted {emitted:?}"
            );
        }
        let default = common::solve(&scene, pair, &options);
        assert!(default.stats.converged, "{solver}");
        assert!(
            default.stats.elements > 10 * stats.elements,
            "{solver}: {} elements with the report's oracle",
            default.stats.elements
        );
        assert!(default.map != map, "{solver}");
        let (coarse, fine) = (
            common::reference_error(&scene, &map, "cornell-probes.csv"),
            common::reference_error(&scene, &default.map, "cornell-probes.csv"),
        );
        println!(
            "{solver}: against Monte Carlo {coarse:.4} with AcceptAll, {fine:.4} with the report's oracle"
        );
        assert!(coarse > fine, "{solver}: {coarse} vs {fine}");
        maps.push(map);
    }
    // The same elements and the same links: the two iterations solve the same system, so they
    // agree to their convergence tolerance (measured 0.33%).
    let vis = ExactVisibility::build(&scene, None).unwrap();
    let probes = surface_probes(&scene, 1500, 11);
    let shot = common::irradiance(&maps[0], &vis, &probes);
    let gathered = common::irradiance(&maps[1], &vis, &probes);
    let d = relative_surface_error(&shot, &gathered).unwrap();
    println!("AcceptAll: shoot vs gather {:.2}%", 100.0 * d);
    assert!(d <= 0.01, "shoot vs gather {:.2}%", 100.0 * d);
}
