//! Rough timings and weight calibration (ignored; `cargo test --release --test hierarchy
//! cluster_timing:: -- --ignored --nocapture`).

use super::cluster_util::*;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights};
use std::time::Instant;

/// CPU seconds of the calling thread (utime + stime from /proc), for timings on a loaded
/// machine: the contraction is single-threaded.
fn thread_cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // Fields after the name: state, ppid, ... utime is the 12th numeric field here.
    if f.len() > 13 {
        (f[10] + f[11]) / 100.0
    } else {
        0.0
    }
}

#[test]
#[ignore]
fn timing() {
    for n in [100_000usize, 1_000_000] {
        let scene = hofcr::mesh::load_scene(&format!("builtin:sculpture:{n}")).unwrap();
        let m = (*scene.models[0].mesh).clone();
        let t = Instant::now();
        let c0 = thread_cpu();
        let (tree, _) =
            ClusterHierarchy::merge_tree(&m, &ClusterWeights::default(), &mut |_, _| {}, false)
                .unwrap();
        let t1 = t.elapsed().as_secs_f64();
        println!("contract cpu {:.3}s", thread_cpu() - c0);
        let h = ClusterHierarchy::build(&m, &ClusterWeights::default()).unwrap();
        let t2 = t.elapsed().as_secs_f64() - t1;
        println!(
            "{} tris: contract {t1:.3}s full {t2:.3}s depth {} bytes/tri {:.1} merges {}",
            m.triangle_count(),
            h.depth(),
            h.model_bytes() as f64 / m.triangle_count() as f64,
            tree.merges.len()
        );
    }
}

/// Median weighted cost terms per log2 of the merged cluster's face count.
#[test]
#[ignore]
fn calibrate() {
    let mut meshes = vec![("torus", torus_of(100_000))];
    if let Some(p) = shared_mesh("venus.ply") {
        meshes.push(("venus", read_scan(&p)));
    }
    let w = ClusterWeights::default();
    for (name, m) in meshes {
        let (tree, terms) = ClusterHierarchy::merge_tree(&m, &w, &mut |_, _| {}, true).unwrap();
        let terms = terms.unwrap();
        let n = tree.leaves;
        let mut size = vec![1usize; n + tree.merges.len()];
        let mut buckets: Vec<Vec<[f64; 3]>> = vec![Vec::new(); 40];
        for (i, [a, b]) in tree.merges.iter().enumerate() {
            size[n + i] = size[*a as usize] + size[*b as usize];
            let k = (size[n + i] as f64).log2() as usize;
            let t = terms[i];
            buckets[k].push([
                w.planarity * t.planarity,
                w.orientation * t.orientation,
                w.shape * t.shape,
            ]);
        }
        println!("{name}:");
        for (k, b) in buckets
            .iter_mut()
            .enumerate()
            .filter(|(_, b)| !b.is_empty())
        {
            let med = |j: usize, b: &mut Vec<[f64; 3]>| {
                let mut v: Vec<f64> = b.iter().map(|x| x[j].abs()).collect();
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            println!(
                "  2^{k:2} n={:7} P {:.2e} O {:.2e} |S| {:.2e}",
                b.len(),
                med(0, b),
                med(1, b),
                med(2, b)
            );
        }
    }
}

#[test]
#[ignore]
fn sculpture_1m() {
    let scene = hofcr::mesh::load_scene("builtin:sculpture:1000000").unwrap();
    let t = Instant::now();
    let (_, stats) =
        hofcr::cluster::build_scene(&scene, &[], &ClusterWeights::default(), &mut |_, _| {})
            .unwrap();
    println!("sculpture 1M: {:.3}s {stats:?}", t.elapsed().as_secs_f64());
}

#[test]
#[ignore]
fn contract_1m() {
    let m = torus_of(1_000_000);
    let t = Instant::now();
    let (tree, _) =
        ClusterHierarchy::merge_tree(&m, &ClusterWeights::default(), &mut |_, _| {}, false)
            .unwrap();
    println!(
        "contract {:.3}s {}",
        t.elapsed().as_secs_f64(),
        tree.merges.len()
    );
}

#[test]
#[ignore]
fn venus() {
    let Some(p) = shared_mesh("venus.ply") else {
        return;
    };
    let m = read_scan(&p);
    let t = Instant::now();
    let c0 = thread_cpu();
    ClusterHierarchy::merge_tree(&m, &ClusterWeights::default(), &mut |_, _| {}, false).unwrap();
    println!(
        "venus contract {:.3}s cpu {:.3}s",
        t.elapsed().as_secs_f64(),
        thread_cpu() - c0
    );
    let t = Instant::now();
    ClusterHierarchy::build(&m, &ClusterWeights::default()).unwrap();
    println!("venus full {:.3}s", t.elapsed().as_secs_f64());
}

#[test]
#[ignore]
fn small_scene() {
    let scene = hofcr::mesh::load_scene("builtin:sculpture:10000").unwrap();
    for m in &scene.models {
        println!("model {} triangles", m.mesh.triangle_count());
    }
    for _ in 0..20 {
        let t = Instant::now();
        let (_, stats) =
            hofcr::cluster::build_scene(&scene, &[], &ClusterWeights::default(), &mut |_, _| {})
                .unwrap();
        println!(
            "sculpture 10K: {:.4}s {}",
            t.elapsed().as_secs_f64(),
            stats.triangles
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let t = Instant::now();
    pool.install(|| {
        hofcr::cluster::build_scene(&scene, &[], &ClusterWeights::default(), &mut |_, _| {})
            .unwrap()
    });
    println!("1 thread: {:.4}s", t.elapsed().as_secs_f64());
}
