//! Rough timings and weight calibration (ignored; `cargo test --release --test
//! cluster_timing -- --ignored --nocapture`).

mod cluster_util;
use cluster_util::*;
use hofcr::cluster::{ClusterHierarchy, ClusterWeights};
use std::time::Instant;

#[test]
#[ignore]
fn timing() {
    for n in [100_000usize, 1_000_000] {
        let m = torus_of(n);
        let t = Instant::now();
        let (tree, _) =
            ClusterHierarchy::merge_tree(&m, &ClusterWeights::default(), &mut |_, _| {}, false)
                .unwrap();
        let t1 = t.elapsed().as_secs_f64();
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
    if let Some(p) = shared_data("venus.ply") {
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
