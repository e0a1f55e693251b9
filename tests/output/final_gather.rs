//! The final gather (`hofcr::final_gather`): the direct light against Lambert's closed form
//! behind a square occluder, its error bar by a χ² over many points, the furnace unchanged,
//! the map's direct part where it is exact, `full` against the Monte Carlo reference, and
//! the same output for any thread count.

use crate::common;

use glam::Vec3;
use hofcr::basis::BasisPair;
use hofcr::final_gather::{FinalGather, FinalGatherMode, GatherOptions};
use hofcr::mesh::{Scene, load_scene};
use hofcr::reference::{PointEstimate, point_to_parallel_rectangle};
use hofcr::solution::{Probe, VertexTable};
use hofcr::solver::SolveOptions;

fn no_progress(_: u64) {}

/// A black floor (z = 0, facing up) under a 1 m square light at z = 1 ([−0.5, 0.5]²,
/// 10 W/m², facing down, `light_cells`² squares of two triangles), with a black 0.2 m square
/// occluder at z = 0.5 ([0, 0.2]²).
fn occluded_light(light_cells: u32) -> Scene {
    let dir = tempfile::tempdir().unwrap();
    let light = format!(
        "[[object]]\nname = \"light\"\nrectangle = {{ corner = [-0.5, -0.5, 1], edge_u = [0, 1, 0], edge_v = [1, 0, 0], subdivisions = {light_cells} }}\n\
         material = {{ reflectance = [0, 0, 0], emittance = [10, 10, 10] }}\n"
    );
    let toml = common::write(
        dir.path(),
        "occluded.toml",
        &("[[object]]\nname = \"floor\"\nrectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 8 }\n\
         material = { reflectance = [0, 0, 0] }\n\
         [[object]]\nname = \"occluder\"\nrectangle = { corner = [0, 0, 0.5], edge_u = [0, 0.2, 0], edge_v = [0.2, 0, 0], subdivisions = 1 }\n\
         material = { reflectance = [0, 0, 0] }\n"
            .to_string()
            + &light),
    );
    load_scene(toml.to_str().unwrap()).unwrap()
}

/// The exact irradiance at floor point (x, y) of [`occluded_light`]: 10 × (F(light) −
/// F(light ∩ the occluder's shadow on the light's plane)), the shadow the occluder scaled by
/// 2 about (x, y) (it is half-way up).
fn exact_occluded(x: f64, y: f64) -> f64 {
    let light = [-0.5, 0.5];
    let f_light = point_to_parallel_rectangle(x, y, light, light, 1.0);
    let shadow = |p: f64| [p + 2.0 * (0.0 - p), p + 2.0 * (0.2 - p)];
    let (sx, sy) = (shadow(x), shadow(y));
    let cut = |s: [f64; 2]| [s[0].max(light[0]), s[1].min(light[1])];
    let (cx, cy) = (cut(sx), cut(sy));
    let f_hidden = if cx[0] < cx[1] && cy[0] < cy[1] {
        point_to_parallel_rectangle(x, y, cx, cy, 1.0)
    } else {
        0.0
    };
    10.0 * (f_light - f_hidden)
}

/// Probes on the floor along a line through the occluder's shadow: lit, penumbra, umbra.
fn floor_probes(n: usize) -> Vec<Probe> {
    (0..n)
        .map(|i| {
            let t = i as f32 / (n - 1) as f32;
            Probe {
                position: Vec3::new(-0.4 + 0.8 * t, 0.07 + 0.2 * t, 0.0),
                normal: Vec3::Z,
            }
        })
        .collect()
}

fn gather_options(mode: FinalGatherMode) -> GatherOptions {
    GatherOptions {
        mode,
        target_error: 0.01,
        ..GatherOptions::DEFAULT
    }
}

fn direct_options() -> SolveOptions {
    SolveOptions {
        direct_part: true,
        ..SolveOptions::default()
    }
}

#[test]
fn direct_light_behind_an_occluder_matches_lamberts_formula_within_its_error_bar() {
    // Shadow rays of the light in 2 triangles, then in 128: one estimator spreads a point's
    // rays over a light's triangles, so the finer light costs about the same.
    let mut rays = Vec::new();
    for (cells, mode) in [
        (1, FinalGatherMode::Direct),
        (1, FinalGatherMode::Full),
        (8, FinalGatherMode::Direct),
    ] {
        let scene = occluded_light(cells);
        let map = common::solve(&scene, BasisPair::ConstantLinear, &direct_options()).map;
        let fg = FinalGather::new(&scene, &map).unwrap();
        let probes = floor_probes(200);
        let (est, stats) = fg
            .probes(&probes, &gather_options(mode), &no_progress)
            .unwrap();
        let (mut chi2, mut terms, mut penumbra, mut worst) = (0.0, 0usize, 0usize, 0.0f64);
        // Points whose shadow rays all agreed (a stated error of 0) but whose light is partly
        // hidden: a hidden part of a few percent of the light can be missed by every ray.
        let mut missed = 0;
        for (p, e) in probes.iter().zip(&est) {
            let exact = exact_occluded(f64::from(p.position.x), f64::from(p.position.y));
            let (got, se) = (e.irradiance[0], e.std_error[0]);
            worst = worst.max((got - exact).abs() / exact);
            if se > 0.0 {
                chi2 += ((got - exact) / se).powi(2);
                terms += 1;
                penumbra += 1;
            } else {
                // Wholly visible or wholly hidden: Lambert's formula (at the point moved
                // into its face by 10⁻³ of the way to the face's centroid), unless the rays
                // missed a small hidden part.
                if (got - exact).abs() >= 1e-3 * exact {
                    println!("all samples agreed, yet {p:?}: {got} vs {exact}");
                    missed += 1;
                }
            }
        }
        println!(
            "{mode}, light of {} triangles: {} probes, {penumbra} in penumbra, χ² {chi2:.1} for {terms} terms, worst {:.3}%, {} shadow rays",
            2 * cells * cells,
            probes.len(),
            100.0 * worst,
            stats.shadow_rays
        );
        assert!(penumbra >= 20, "the line crosses the penumbra");
        // The light of 2 triangles: none; of 128 (each ray on another triangle, strata less
        // even over the light): 1 in 200 measured.
        assert!(
            missed <= if cells == 1 { 0 } else { 2 },
            "{missed} points missed a hidden part"
        );
        assert!(worst < 0.05, "{mode}: worst {worst}");
        // The stated error is the error's size: χ² within k ± 5√(2k) (5σ of a χ²_k).
        let k = terms as f64;
        let slack = 5.0 * (2.0 * k).sqrt();
        assert!(
            (k - slack..=k + slack).contains(&chi2),
            "{mode}: χ² {chi2} for {terms} terms"
        );
        rays.push(stats.shadow_rays as f64);
    }
    assert!(rays[2] < 1.5 * rays[0], "shadow rays {rays:?}");
}

/// The furnace (closed, e = 1, ρ = 0.5: E = 2 everywhere) at constant/linear: the map is off
/// by +2.9% on average (its own furnace error); the gather replaces the direct part (e = 1,
/// exact) and keeps the map's indirect part (`direct`, +3.5% of 1: 2.035) or reads ρ E_map
/// where its rays land (`full`, about half the map's error): never further from 2 than the
/// map, and as close as the map's indirect error allows.
#[test]
fn the_furnace_is_unchanged_by_the_gather() {
    let scene = load_scene("builtin:furnace").unwrap();
    let map = common::solve(&scene, BasisPair::ConstantLinear, &direct_options()).map;
    let table = VertexTable::new(&scene);
    let fg = FinalGather::new(&scene, &map).unwrap();
    let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let total: Vec<f64> = map
        .vertex_irradiance(&table)
        .iter()
        .map(|e| f64::from(e.0[0]))
        .collect();
    let indirect: Vec<f64> = map
        .vertex_indirect(&table)
        .unwrap()
        .iter()
        .map(|e| f64::from(e.0[0]))
        .collect();
    let map_error = (m(&total) - 2.0).abs();
    println!(
        "furnace map: total {:.5}, indirect {:.5}",
        m(&total),
        m(&indirect)
    );
    for (mode, share) in [(FinalGatherMode::Direct, 1.0), (FinalGatherMode::Full, 0.6)] {
        let (est, _) = fg
            .vertices(&table, &gather_options(mode), &no_progress)
            .unwrap();
        let got: Vec<f64> = est.iter().map(|e| e.irradiance[0]).collect();
        let se =
            m(&est.iter().map(|e| e.std_error[0]).collect::<Vec<_>>()) / (est.len() as f64).sqrt();
        let error = (m(&got) - 2.0).abs();
        println!("furnace {mode}: mean {:.5} (± {se:.5})", m(&got));
        // The direct part is exactly e = 1 (the box is closed), so what remains is the
        // map's indirect error: its own in `direct`, ρ times the map's in `full`.
        let bound = share * (m(&indirect) - 1.0).abs().max(0.5 * map_error) + 3.0 * se + 1e-4;
        assert!(
            error <= bound && error < map_error,
            "{mode}: error {error}, bound {bound}, map {map_error}"
        );
    }
}

#[test]
fn the_maps_direct_part_is_the_exact_direct_light_where_nothing_occludes() {
    let dir = tempfile::tempdir().unwrap();
    let toml = common::write(
        dir.path(),
        "open.toml",
        "[[object]]\nname = \"floor\"\nrectangle = { corner = [-1, -1, 0], edge_u = [2, 0, 0], edge_v = [0, 2, 0], subdivisions = 8 }\n\
         material = { reflectance = [0.5, 0.5, 0.5] }\n\
         [[light]]\ncorner = [-0.5, -0.5, 1]\nedge_u = [0, 1, 0]\nedge_v = [1, 0, 0]\nemittance = [10, 10, 10]\n",
    );
    let scene = load_scene(toml.to_str().unwrap()).unwrap();
    for solver in [
        hofcr::solver::SolverKind::Shoot,
        hofcr::solver::SolverKind::Gather,
    ] {
        let options = SolveOptions {
            link_error: 1e-5,
            solver,
            ..direct_options()
        };
        let map = common::solve(&scene, BasisPair::LinearQuadratic, &options).map;
        let fg = FinalGather::new(&scene, &map).unwrap();
        let probes = floor_probes(40);
        let (est, _) = fg
            .probes(
                &probes,
                &gather_options(FinalGatherMode::Direct),
                &no_progress,
            )
            .unwrap();
        let mut worst = 0.0f64;
        for (p, e) in probes.iter().zip(&est) {
            let (x, y) = (f64::from(p.position.x), f64::from(p.position.y));
            let exact = 10.0 * point_to_parallel_rectangle(x, y, [-0.5, 0.5], [-0.5, 0.5], 1.0);
            let face = hofcr::visibility::ExactVisibility::build(&scene, None)
                .unwrap()
                .nearest_point(p.position, &mut Default::default())
                .unwrap();
            let from_map = map
                .direct_irradiance(face.instance, face.face, p.position.as_dvec3(), Vec3::Z)
                .unwrap()
                .0[0];
            let indirect = map
                .indirect_irradiance(face.instance, face.face, p.position.as_dvec3(), Vec3::Z)
                .unwrap()
                .0[0];
            // Nothing but the floor: no light reaches it by way of another surface.
            assert!(
                indirect.abs() < 1e-4 * exact as f32,
                "{solver:?}: indirect {indirect}"
            );
            worst = worst.max((f64::from(from_map) - exact).abs() / exact);
            // The gathered direct light is exact here (wholly visible; the point moved
            // into its face).
            assert!(
                (e.irradiance[0] - exact).abs() < 1e-3 * exact,
                "{} vs {exact}",
                e.irradiance[0]
            );
        }
        println!(
            "{solver:?}: the map's direct part within {:.3}% of Lambert's",
            100.0 * worst
        );
        assert!(worst < 0.01, "{solver:?}: {worst}");
    }
}

#[test]
fn the_gather_is_the_same_for_any_thread_count() {
    let scene = load_scene("builtin:cornell").unwrap();
    let map = common::solve(&scene, BasisPair::ConstantLinear, &SolveOptions::default()).map;
    let table = VertexTable::new(&scene);
    let run = |threads| {
        common::on_threads(threads, || {
            let fg = FinalGather::new(&scene, &map).unwrap();
            let opts = GatherOptions {
                mode: FinalGatherMode::Full,
                target_error: 0.05,
                ..GatherOptions::DEFAULT
            };
            fg.vertices(&table, &opts, &no_progress).unwrap()
        })
    };
    let (a, sa) = run(1);
    let (b, sb) = run(2);
    let same = |x: &[PointEstimate], y: &[PointEstimate]| {
        x.iter().zip(y).all(|(p, q)| {
            p.irradiance.map(f64::to_bits) == q.irradiance.map(f64::to_bits)
                && p.std_error.map(f64::to_bits) == q.std_error.map(f64::to_bits)
        })
    };
    assert!(same(&a, &b));
    assert_eq!(
        (sa.shadow_rays, sa.gather_rays),
        (sb.shadow_rays, sb.gather_rays)
    );
}

#[test]
fn direct_without_a_direct_part_is_refused() {
    let scene = load_scene("builtin:cornell").unwrap();
    let map = common::solve(&scene, BasisPair::ConstantLinear, &SolveOptions::default()).map;
    let fg = FinalGather::new(&scene, &map).unwrap();
    let table = VertexTable::new(&scene);
    let err = fg
        .vertices(
            &table,
            &gather_options(FinalGatherMode::Direct),
            &no_progress,
        )
        .unwrap_err()
        .to_string();
    assert!(err.contains("direct part"), "{err}");
}

/// Gathers an image of `scene` through its camera (or the automatic one).
fn gathered_image(
    scene: &Scene,
    map: &hofcr::solution::IrradianceMap,
    size: [u32; 2],
    opts: &GatherOptions,
    vertices: Option<&[PointEstimate]>,
) -> (hofcr::display::Image, hofcr::display::ImageGatherStats) {
    let table = VertexTable::new(scene);
    let camera = scene
        .camera
        .unwrap_or_else(|| hofcr::display::automatic_camera(scene));
    let fg = FinalGather::new(scene, map).unwrap();
    let plan = hofcr::display::GatherImage::new(scene, &table, &camera, size[0], size[1]).unwrap();
    plan.shade(&fg, &table, vertices, opts, &no_progress)
        .unwrap()
}

/// The furnace seen from inside, gathered per pixel (`direct`: e = 1 exactly, the map's
/// indirect part for the rest): b = 1 + ρ E at every pixel, nearer 2 than the map's own
/// image.
#[test]
fn a_gathered_image_of_the_furnace_is_nearer_b_2_than_the_maps() {
    let scene = load_scene("builtin:furnace").unwrap();
    let map = common::solve(&scene, BasisPair::ConstantLinear, &direct_options()).map;
    let camera = scene.camera.unwrap();
    let plain = hofcr::display::render(&scene, &map, &camera, 48, 32).unwrap();
    let (img, stats) = gathered_image(
        &scene,
        &map,
        [48, 32],
        &gather_options(FinalGatherMode::Direct),
        None,
    );
    assert!(img.covered.iter().all(|&c| c), "holes in the image");
    assert_eq!(stats.pixels, 48 * 32);
    // Mean and largest |b − 2| over the pixels.
    let deviation = |i: &hofcr::display::Image| {
        let d: Vec<f64> = i
            .pixels
            .iter()
            .map(|p| f64::from((p.0[0] - 2.0).abs()))
            .collect();
        (
            d.iter().sum::<f64>() / d.len() as f64,
            d.iter().cloned().fold(0.0, f64::max),
        )
    };
    let (map_mean, map_max) = deviation(&plain);
    let (mean, max) = deviation(&img);
    println!(
        "furnace image |b − 2|: map mean {map_mean:.4} max {map_max:.4}, gathered mean {mean:.4} \
         max {max:.4}; {} pixels gathered, {} from vertices",
        stats.pixels_gathered, stats.pixels_from_vertices
    );
    assert_eq!(stats.pixels_gathered, 48 * 32);
    assert!(mean < map_mean && max < map_max);
}

/// On Cornell at a size where its finer triangles cover under
/// [`hofcr::display::VERTEX_SHADED_PIXELS`] pixels and its coarser ones more: the image is
/// the same for 1 and 2 threads (`full`), and the vertices it gathers for itself have the
/// values of the full vertex gather (`direct`: without the cache a point's value is its
/// own), so its pixels are those drawn from that gather.
#[test]
fn a_gathered_image_reads_the_vertex_gather_and_is_the_same_for_any_thread_count() {
    let scene = load_scene("builtin:cornell").unwrap();
    let map = common::solve(&scene, BasisPair::ConstantLinear, &direct_options()).map;
    let table = VertexTable::new(&scene);
    let size = [192, 108];
    let differing = |a: &hofcr::display::Image, b: &hofcr::display::Image| {
        a.pixels
            .iter()
            .zip(&b.pixels)
            .filter(|(p, q)| p.0.map(f32::to_bits) != q.0.map(f32::to_bits))
            .count()
    };
    let full = GatherOptions {
        mode: FinalGatherMode::Full,
        target_error: 0.05,
        ..GatherOptions::DEFAULT
    };
    let (one, s1) = common::on_threads(1, || gathered_image(&scene, &map, size, &full, None));
    let (two, s2) = common::on_threads(2, || gathered_image(&scene, &map, size, &full, None));
    println!("{s1:?}");
    assert!(
        s1.pixels_gathered > 0 && s1.pixels_from_vertices > 0,
        "{s1:?}"
    );
    assert_eq!(differing(&one, &two), 0);
    assert_eq!(
        (s1.shadow_rays, s1.gather_rays),
        (s2.shadow_rays, s2.gather_rays)
    );

    let direct = GatherOptions {
        mode: FinalGatherMode::Direct,
        ..full
    };
    let fg = FinalGather::new(&scene, &map).unwrap();
    let (all, _) = fg.vertices(&table, &direct, &no_progress).unwrap();
    let (own, so) = gathered_image(&scene, &map, size, &direct, None);
    let (given, sg) = gathered_image(&scene, &map, size, &direct, Some(&all));
    assert!(so.vertices_gathered > 0 && sg.vertices_gathered == 0);
    assert_eq!(differing(&own, &given), 0);
}
