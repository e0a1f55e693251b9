//! The `.hfc` model file (issue 9): opening a model file, and preparing + solving
//! `builtin:sculpture:N` with the statue's hierarchy built (as `bake builtin:…` does) or
//! opened from a `.hfc` (the same model, so the same solve), at N = 100K and 1M triangles
//! (10 samples each). Run with
//! `cargo bench --bench hfc -- --warm-up-time 1 --measurement-time 5` (the 1M build takes
//! ~10 s a sample; `cargo bench --bench hfc -- '/100000$'` for the 100K case alone).

use criterion::{Criterion, criterion_group, criterion_main};
use hofcr::basis::BasisPair;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights, PrebuiltHierarchy};
use hofcr::mesh::{Instance, Scene, Similarity, load_scene};
use hofcr::model::{read_hfc, write_hfc};
use hofcr::solver::{PreparedScene, SolveOptions};
use std::hint::black_box;

/// Prepares `scene` (reusing the hierarchies of `prebuilt`) and shoots it.
fn solve(scene: &Scene, prebuilt: &[Option<PrebuiltHierarchy>]) -> f64 {
    let options = SolveOptions::default();
    PreparedScene::with_prebuilt(
        scene,
        prebuilt,
        &options,
        &ClusterWeights::default(),
        &mut |_, _| {},
    )
    .expect("prepares")
    .run(BasisPair::default(), &options, None, &mut |_| {})
    .expect("solves")
    .stats
    .residual
}

fn open_and_solve(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let mut g = c.benchmark_group("hfc");
    g.sample_size(10);
    for n in [100_000usize, 1_000_000] {
        let scene = load_scene(&format!("builtin:sculpture:{n}")).expect("built-in scene");
        let (k, inst) = scene
            .instances
            .iter()
            .enumerate()
            .find(|(_, i)| scene.model_of(i).mesh.name() == "sculpture")
            .map(|(_, i)| (i.model as usize, i.clone()))
            .expect("the statue");
        let w = ClusterWeights::default();
        let h = ClusterHierarchy::build(&scene.models[k].mesh, &w).expect("builds");
        // The statue alone, as `hofcr cluster` would see a single mesh file.
        let single = Scene {
            name: format!("sculpture:{n}"),
            models: vec![scene.models[k].clone()],
            instances: vec![Instance {
                model: 0,
                block: 0,
                transform: Similarity::IDENTITY,
                material_override: None,
                ..inst.clone()
            }],
            blocks: vec![scene.blocks[inst.block as usize].clone()],
            ..Scene::default()
        };
        let path = dir.path().join(format!("sculpture-{n}.hfc"));
        let bytes = write_hfc(&path, &single, &h, &w).expect("writes");
        eprintln!("sculpture:{n}: {bytes} bytes");
        // The scene with the statue's model and hierarchy from the file.
        let with_file = || {
            let file = read_hfc(&path).expect("opens");
            let mut prebuilt = vec![None; scene.models.len()];
            prebuilt[k] = Some(file.prebuilt());
            let mut s = scene.clone();
            s.models[k] = file.model;
            (s, prebuilt)
        };
        g.bench_function(format!("open/{n}"), |b| {
            b.iter(|| black_box(read_hfc(&path).expect("opens").bytes))
        });
        g.bench_function(format!("build_and_solve/{n}"), |b| {
            b.iter(|| black_box(solve(&scene, &[])))
        });
        g.bench_function(format!("open_and_solve/{n}"), |b| {
            b.iter(|| {
                let (s, prebuilt) = with_file();
                black_box(solve(&s, &prebuilt))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, open_and_solve);
criterion_main!(benches);
