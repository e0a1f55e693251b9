//! The GPU renderer (feature `gpu`) against the software renderer: the same map, the same
//! camera, pixel by pixel where both see a surface away from silhouettes and element
//! edges (rasterisation rules differ there), and the refusal of a map of another scene.
//! No GPU is needed: wgpu finds Mesa's llvmpipe (GL) or lavapipe (Vulkan).
#![cfg(feature = "gpu")]

mod common;

use hofcr::basis::BasisPair;
use hofcr::display::gpu::GpuRenderer;
use hofcr::display::{Image, automatic_camera, render};
use hofcr::mesh::{Scene, load_scene};
use hofcr::reference::luminance;
use hofcr::solution::IrradianceMap;
use hofcr::solver::SolveOptions;

fn solve(scene: &Scene, pair: BasisPair) -> IrradianceMap {
    common::shoot(scene, pair, &SolveOptions::default()).map
}

fn lum(p: &hofcr::mesh::Rgb) -> f64 {
    luminance(&p.0.map(f64::from))
}

/// Per-pixel relative luminance differences where both images cover the pixel and its
/// 8 neighbours and the software image is smooth there (no edge within one pixel: the
/// neighbours' luminance within 2% of the pixel's), relative to the image's mean.
fn differences(sw: &Image, gpu: &Image) -> (Vec<f64>, usize) {
    assert_eq!((sw.width, sw.height), (gpu.width, gpu.height));
    let (w, h) = (sw.width as usize, sw.height as usize);
    let covered: Vec<f64> = (0..w * h)
        .filter(|&i| sw.covered[i])
        .map(|i| lum(&sw.pixels[i]))
        .collect();
    let mean = covered.iter().sum::<f64>() / covered.len() as f64;
    let mut d = Vec::new();
    let mut coverage_mismatch = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if sw.covered[i] != gpu.covered[i] {
                coverage_mismatch += 1;
            }
            let ring = [
                i - w - 1,
                i - w,
                i - w + 1,
                i - 1,
                i + 1,
                i + w - 1,
                i + w,
                i + w + 1,
            ];
            let centre = lum(&sw.pixels[i]);
            let smooth = ring.iter().all(|&j| {
                sw.covered[j]
                    && gpu.covered[j]
                    && (lum(&sw.pixels[j]) - centre).abs() <= 0.02 * mean
            });
            if sw.covered[i] && gpu.covered[i] && smooth {
                d.push((lum(&gpu.pixels[i]) - centre).abs() / mean);
            }
        }
    }
    d.sort_by(f64::total_cmp);
    (d, coverage_mismatch)
}

#[test]
fn the_gpu_image_is_the_software_image() {
    let gpu = GpuRenderer::new().expect("an adapter: llvmpipe or lavapipe");
    eprintln!("adapter: {}", gpu.adapter());
    let scene = load_scene("builtin:cornell").unwrap();
    let camera = scene.camera.unwrap_or_else(|| automatic_camera(&scene));
    for pair in [
        BasisPair::ConstantConstant,
        BasisPair::ConstantLinear,
        BasisPair::LinearBilinear,
        BasisPair::LinearQuadratic,
        BasisPair::CubicCubic,
    ] {
        let map = solve(&scene, pair);
        let sw = render(&scene, &map, &camera, 200, 200).unwrap();
        let (g, timings) = gpu.render(&scene, &map, &camera, 200, 200).unwrap();
        assert!(timings.pieces >= scene.triangle_count());
        let (d, mismatch) = differences(&sw, &g);
        let n = d.len();
        let median = d[n / 2];
        let p99 = d[n * 99 / 100];
        eprintln!(
            "{pair}: {n} pixels compared, median {median:.2e}, 99th percentile {p99:.2e}, max {:.2e}, coverage differs at {mismatch}",
            d[n - 1]
        );
        // Most of the image is compared, and the renderers agree there: a half-float
        // target (GL) rounds to 2^-11 ≈ 5e-4 relative; f32 polynomial evaluation adds
        // less.
        assert!(n > 20_000, "{pair}: only {n} pixels compared");
        assert!(median < 2e-3, "{pair}: median {median}");
        assert!(p99 < 2e-2, "{pair}: 99th percentile {p99}");
        // Silhouettes may move by a pixel between rasterisers; nothing more.
        assert!(
            mismatch < 400,
            "{pair}: coverage differs at {mismatch} pixels"
        );
    }
}

/// A bumpy sphere's curved leaves keep harmonics (the default `hybrid`): the GPU draws
/// them as the software renderer does.
#[test]
fn the_gpu_draws_the_harmonics_of_curved_leaves() {
    let gpu = GpuRenderer::new().expect("an adapter: llvmpipe or lavapipe");
    let scene = load_scene("builtin:bumpy-sphere:2000").unwrap();
    let camera = scene.camera.unwrap_or_else(|| automatic_camera(&scene));
    let map = solve(&scene, BasisPair::ConstantLinear);
    assert!(map.elements().iter().any(|e| e.has_harmonics()));
    let sw = render(&scene, &map, &camera, 200, 200).unwrap();
    let (g, _) = gpu.render(&scene, &map, &camera, 200, 200).unwrap();
    let (d, mismatch) = differences(&sw, &g);
    let n = d.len();
    let (median, p99) = (d[n / 2], d[n * 99 / 100]);
    eprintln!(
        "bumpy sphere: {n} pixels compared, median {median:.2e}, 99th percentile {p99:.2e}, coverage differs at {mismatch}"
    );
    assert!(n > 5_000, "only {n} pixels compared");
    assert!(median < 2e-3, "median {median}");
    assert!(p99 < 2e-2, "99th percentile {p99}");
}

#[test]
fn a_map_of_another_scene_is_refused() {
    let gpu = GpuRenderer::new().expect("an adapter");
    let cornell = load_scene("builtin:cornell").unwrap();
    let plates = load_scene("builtin:plates").unwrap();
    let map = solve(&plates, BasisPair::ConstantLinear);
    let camera = automatic_camera(&cornell);
    let e = gpu
        .render(&cornell, &map, &camera, 64, 64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not computed for this scene"), "{e}");
    let e = gpu
        .render(&plates, &map, &camera, 0, 64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("image size"), "{e}");
}
