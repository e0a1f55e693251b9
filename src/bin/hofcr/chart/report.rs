//! The two tables: the report's §4 experiment beside its own figures, and the error
//! decomposition of `docs/VALIDATION.md` (each report approximation switched on alone, then all).

use super::measure::{Run, bytes, measure};
use super::reference::{VENUS_ROOM, load_benches};
use super::{Bench, ChartArgs};
use crate::progress::{progress, say};
use hofcr::basis::{BasisPair, HalfSpaceRule};
use hofcr::display::table::{Table, write_text};
use hofcr::display::{automatic_camera, automatic_exposure, render, write_image};
use hofcr::reference::TILT_BINS;
use hofcr::solver::{
    ClusterNormal, Directional, EmitterEstimate, EmitterVariation, HarmonicPush, LinkCubature,
    LinkRadiosity, NodePlane, PreparedScene, SelfTransfer, SolveOptions, UnfilledNear,
    VisibilityKind,
};
use std::time::Instant;

/// What report §4 states for one of its four solutions (Figs. 4.2 and 4.3; Pentium III
/// 1.13 GHz, four shooting iterations).
struct ReportFigure {
    pair: BasisPair,
    link_error: f64,
    leaves: usize,
    storage: &'static str,
    seconds: f64,
}

const REPORT: [ReportFigure; 4] = [
    ReportFigure {
        pair: BasisPair::ConstantConstant,
        link_error: 1e-3,
        leaves: 2403,
        storage: "165 KB",
        seconds: 8.0,
    },
    ReportFigure {
        pair: BasisPair::ConstantConstant,
        link_error: 1e-4,
        leaves: 16676,
        storage: "1.54 MB",
        seconds: 120.0,
    },
    ReportFigure {
        pair: BasisPair::ConstantLinear,
        link_error: 1e-3,
        leaves: 2370,
        storage: "545 KB",
        seconds: 8.0,
    },
    ReportFigure {
        pair: BasisPair::ConstantLinear,
        link_error: 1e-4,
        leaves: 16654,
        storage: "3.8 MB",
        seconds: 122.0,
    },
];

/// The report's iterations: "four shooting iterations".
const REPORT_ITERATIONS: u32 = 4;

/// Image size of the report's renderings here.
const IMAGE: (u32, u32) = (640, 360);

/// The report's experiment on the Venus room: writes `report.md`, `report.csv` and one image
/// per solution. The Venus room of `loaded` when it is there (`chart all`), else loaded
/// here; skipped, with a message, when its mesh is absent.
pub fn report(args: &ChartArgs, loaded: &[Bench]) -> hofcr::Result<()> {
    let own;
    let bench = match loaded.iter().find(|b| b.spec == VENUS_ROOM.spec) {
        Some(b) => b,
        None => {
            let venus = ChartArgs {
                scene: vec![VENUS_ROOM.spec.to_string()],
                probes: None,
                ..args.clone()
            };
            own = match load_benches(&venus) {
                Ok(b) => b,
                Err(e) => {
                    eprintln!("chart report: skipped, the Venus room does not load: {e}");
                    return Ok(());
                }
            };
            &own[0]
        }
    };
    let t = Instant::now();
    // The report's visibility, through the cluster hierarchy.
    let report_options = SolveOptions {
        visibility: VisibilityKind::Multires,
        ..SolveOptions::default()
    };
    let prepared = bench.prepare(&report_options)?;
    let prepare_seconds = t.elapsed().as_secs_f64();
    let model_bytes = prepared.cluster_stats().model_bytes + prepared.visibility_bytes();
    let camera = bench
        .scene
        .camera
        .unwrap_or_else(|| automatic_camera(&bench.scene));
    let bar = progress(REPORT.len() as u64, "report");
    let mut table = Table::new(&[
        "pair",
        "link error",
        "leaves (report)",
        "elements",
        "solution (formula; report)",
        "solve s, 2 cores (report, PIII)",
        "surface error",
        "mean ratio",
        "image",
    ]);
    let mut csv = Table::new(&[
        "pair",
        "link_error",
        "leaves",
        "report_leaves",
        "elements",
        "solution_bytes",
        "formula_bytes",
        "report_storage",
        "solve_seconds",
        "report_seconds",
        "error",
        "mean_ratio",
        "iterations",
    ]);
    for f in &REPORT {
        let options = SolveOptions {
            link_error: f.link_error,
            max_iterations: Some(REPORT_ITERATIONS),
            // Never met in four iterations: the report ran exactly four.
            tolerance: 1e-12,
            ..report_options
        };
        let (run, map) = measure(&prepared, &bench.yardstick, f.pair, &options)?;
        say(&bar, run.line(&bench.name));
        let image_name = format!(
            "report-{}-{:e}.png",
            f.pair.to_string().replace('/', "-"),
            f.link_error
        );
        let image = render(&bench.scene, &map, &camera, IMAGE.0, IMAGE.1)?;
        write_image(
            &args.out.join(&image_name),
            &image,
            automatic_exposure(&image),
        )?;
        table.push(vec![
            f.pair.to_string(),
            format!("{:e}", f.link_error),
            format!("{} ({})", run.leaves, f.leaves),
            run.elements.to_string(),
            format!(
                "{} ({}; {})",
                bytes(run.solution_bytes),
                bytes(run.formula_bytes),
                f.storage
            ),
            format!("{:.2} ({:.0})", run.solve_seconds, f.seconds),
            format!("{:.1}%", 100.0 * run.error),
            format!("{:.3}", run.mean_ratio),
            format!("![{image_name}]({image_name})"),
        ]);
        csv.push(vec![
            f.pair.to_string(),
            format!("{:e}", f.link_error),
            run.leaves.to_string(),
            f.leaves.to_string(),
            run.elements.to_string(),
            run.solution_bytes.to_string(),
            run.formula_bytes.to_string(),
            f.storage.to_string(),
            format!("{:.4}", run.solve_seconds),
            format!("{}", f.seconds),
            format!("{:.6}", run.error),
            format!("{:.4}", run.mean_ratio),
            run.iterations.to_string(),
        ]);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let stem = args.out.join("report");
    csv.write_csv(&stem)?;
    let text = format!(
        "# The report's experiment (§4, Figs. 4.2–4.3) on `{}`\n\n\
         Four shooting iterations, link error × the emitter's power, multiresolution \
         visibility, the `docs/MATH.md` corrections on. Preprocessing (hierarchies and \
         visibility) {prepare_seconds:.2} s here against the report's 23 s; model {} against \
         its 24 MB. Surface error: against Monte Carlo at 2 000 probes (computed once and \
         cached under `target/hofcr-cache`, `docs/VALIDATION.md`). The report's 165 KB does not match \
         its own formula (≈ 221 KB for 2 403 constant/constant leaves); \"formula\" is the \
         report's formula (§4) for our elements. The images are written beside this file; they are \
         not committed (the Venus scan has no stated licence).\n\n{}",
        bench.spec,
        bytes(model_bytes as u64),
        table.markdown()
    );
    write_text(&stem.with_extension("md"), &text)?;
    println!("{text}");
    Ok(())
}

/// One configuration of the decomposition.
struct Config {
    name: &'static str,
    apply: fn(SolveOptions) -> SolveOptions,
}

const CONFIGS: [Config; 18] = [
    Config {
        name: "hofcr defaults",
        apply: |o| o,
    },
    Config {
        name: "--emitter-estimate mean",
        apply: |o| SolveOptions {
            emitter_estimate: EmitterEstimate::Mean,
            ..o
        },
    },
    Config {
        name: "--cluster-normal unit",
        apply: |o| SolveOptions {
            cluster_normal: ClusterNormal::Unit,
            ..o
        },
    },
    Config {
        name: "--self-transfer upper",
        apply: |o| SolveOptions {
            self_transfer: SelfTransfer::Upper,
            ..o
        },
    },
    Config {
        name: "--self-transfer midpoint",
        apply: |o| SolveOptions {
            self_transfer: SelfTransfer::Midpoint,
            ..o
        },
    },
    Config {
        name: "--directional vector",
        apply: |o| SolveOptions {
            directional: Directional::Vector,
            ..o
        },
    },
    Config {
        name: "--directional fluence",
        apply: |o| SolveOptions {
            directional: Directional::Fluence,
            ..o
        },
    },
    Config {
        name: "--directional harmonics",
        apply: |o| SolveOptions {
            directional: Directional::Harmonics,
            ..o
        },
    },
    Config {
        name: "--emitter-variation off",
        apply: |o| SolveOptions {
            emitter_variation: EmitterVariation::Off,
            ..o
        },
    },
    Config {
        name: "--unfilled-near accept",
        apply: |o| SolveOptions {
            unfilled_near: UnfilledNear::Accept,
            ..o
        },
    },
    Config {
        name: "--node-plane emitter",
        apply: |o| SolveOptions {
            node_plane: NodePlane::Emitter,
            ..o
        },
    },
    Config {
        name: "--node-plane box",
        apply: |o| SolveOptions {
            node_plane: NodePlane::Box,
            ..o
        },
    },
    Config {
        name: "--harmonic-push basis",
        apply: |o| SolveOptions {
            harmonic_push: HarmonicPush::Basis,
            ..o
        },
    },
    Config {
        name: "--link-radiosity element",
        apply: |o| SolveOptions {
            link_radiosity: LinkRadiosity::Element,
            ..o
        },
    },
    Config {
        name: "--link-cubature receiver",
        apply: |o| SolveOptions {
            link_cubature: LinkCubature::Receiver,
            ..o
        },
    },
    Config {
        name: "--half-space-push off",
        apply: |o| SolveOptions {
            half_space_push: HalfSpaceRule::Off,
            ..o
        },
    },
    Config {
        name: "--visibility multires",
        apply: |o| SolveOptions {
            visibility: VisibilityKind::Multires,
            ..o
        },
    },
    Config {
        name: "--paper-literal",
        apply: SolveOptions::paper_literal,
    },
];

/// The configurations whose error is also split by normal tilt.
const TILT_CONFIGS: [&str; 3] = ["hofcr defaults", "--directional vector", "--paper-literal"];

/// The configurations whose per-vertex error is split by object.
const BLOCK_CONFIGS: [&str; 2] = ["hofcr defaults", "--paper-literal"];

/// The pairs of the decomposition: the default and a higher-order one.
const DECOMPOSITION_PAIRS: [BasisPair; 2] = [BasisPair::ConstantLinear, BasisPair::LinearQuadratic];

/// Writes `decomposition.md` and `.csv`.
pub fn decomposition(args: &ChartArgs, benches: &[Bench]) -> hofcr::Result<()> {
    let mut table = Table::new(&[
        "scene",
        "pair",
        "configuration",
        "surface error",
        "change",
        "mean ratio",
        "vertex error",
        "solve s",
        "time ratio",
        "leaves",
    ]);
    let mut csv = Table::new(&[
        "scene",
        "pair",
        "configuration",
        "error",
        "mean_ratio",
        "solve_seconds",
        "leaves",
        "iterations",
        "vertex_error",
        "vertex_mean_ratio",
    ]);
    let mut by_tilt = Table::new(&[
        "scene",
        "pair",
        "configuration",
        "normal tilt",
        "probes",
        "share of the squared error",
        "its own relative error",
        "mean ratio",
    ]);
    let mut by_object = Table::new(&[
        "scene",
        "pair",
        "object",
        "probes (∝ area)",
        "share of the squared error",
        "its own relative error",
        "mean ratio",
    ]);
    let mut by_block = Table::new(&[
        "scene",
        "pair",
        "configuration",
        "object",
        "vertices",
        "vertex error",
        "mean ratio",
    ]);
    let mut floors = Vec::new();
    for bench in benches {
        floors.push(format!(
            "{}: {} vertices, the reference's RMS standard error {:.2}%",
            bench.name,
            bench.vertices.rows().len(),
            100.0 * bench.vertices.reference_std_error()
        ));
        let bar = progress(
            (CONFIGS.len() * DECOMPOSITION_PAIRS.len()) as u64,
            &format!("decomposition {}", bench.name),
        );
        let mut prepared: Vec<(VisibilityKind, PreparedScene)> = Vec::new();
        for kind in [VisibilityKind::Multires, VisibilityKind::Exact] {
            let options = SolveOptions {
                visibility: kind,
                ..SolveOptions::default()
            };
            prepared.push((kind, bench.prepare(&options)?));
        }
        for pair in DECOMPOSITION_PAIRS {
            let mut baseline: Option<Run> = None;
            for c in &CONFIGS {
                let options = (c.apply)(SolveOptions::default());
                let p = prepared
                    .iter()
                    .find(|(k, _)| *k == options.visibility)
                    .map(|(_, p)| p)
                    .ok_or_else(|| hofcr::Error::Option("no prepared visibility".into()))?;
                let (run, map) = measure(p, &bench.yardstick, pair, &options)?;
                let at_vertices = bench.vertices.estimate(&map);
                let vertex = bench.vertices.error_of(&at_vertices)?;
                say(
                    &bar,
                    format!(
                        "{} [{}], per vertex {:.2}%",
                        run.line(&bench.name),
                        c.name,
                        100.0 * vertex.relative
                    ),
                );
                if BLOCK_CONFIGS.contains(&c.name) {
                    for part in bench.vertices.error_by_block(&at_vertices)? {
                        by_block.push(vec![
                            bench.name.clone(),
                            pair.to_string(),
                            format!("`{}`", c.name),
                            bench.scene.blocks[part.block as usize].source.to_string(),
                            part.vertices.to_string(),
                            format!("{:.1}%", 100.0 * part.error.relative),
                            format!("{:.3}", part.error.mean_ratio),
                        ]);
                    }
                }
                if baseline.is_none() {
                    let estimate = bench.yardstick.estimate(&map);
                    for part in bench.yardstick.error_by_instance(&estimate)? {
                        by_object.push(vec![
                            bench.name.clone(),
                            pair.to_string(),
                            bench.scene.instances[part.instance as usize].name.clone(),
                            part.probes.to_string(),
                            format!("{:.1}%", 100.0 * part.squared_share),
                            format!("{:.1}%", 100.0 * part.relative),
                            format!("{:.3}", part.mean_ratio),
                        ]);
                    }
                }
                if TILT_CONFIGS.contains(&c.name) {
                    let estimate = bench.yardstick.estimate(&map);
                    for part in bench.yardstick.error_by_tilt(&estimate)? {
                        by_tilt.push(vec![
                            bench.name.clone(),
                            pair.to_string(),
                            format!("`{}`", c.name),
                            TILT_BINS[part.group as usize].0.to_string(),
                            part.probes.to_string(),
                            format!("{:.1}%", 100.0 * part.squared_share),
                            format!("{:.1}%", 100.0 * part.relative),
                            format!("{:.3}", part.mean_ratio),
                        ]);
                    }
                }
                bar.inc(1);
                let base = baseline.get_or_insert_with(|| run.clone());
                table.push(vec![
                    bench.name.clone(),
                    pair.to_string(),
                    format!("`{}`", c.name),
                    format!("{:.2}%", 100.0 * run.error),
                    format!("{:+.2} pp", 100.0 * (run.error - base.error)),
                    format!("{:.3}", run.mean_ratio),
                    format!("{:.2}%", 100.0 * vertex.relative),
                    format!("{:.3}", run.solve_seconds),
                    format!("{:.2}", run.solve_seconds / base.solve_seconds.max(1e-9)),
                    run.leaves.to_string(),
                ]);
                csv.push(vec![
                    bench.name.clone(),
                    pair.to_string(),
                    c.name.to_string(),
                    format!("{:.6}", run.error),
                    format!("{:.4}", run.mean_ratio),
                    format!("{:.4}", run.solve_seconds),
                    run.leaves.to_string(),
                    run.iterations.to_string(),
                    format!("{:.6}", vertex.relative),
                    format!("{:.4}", vertex.mean_ratio),
                ]);
            }
        }
        bar.finish_and_clear();
    }
    let stem = args.out.join("decomposition");
    csv.write_csv(&stem)?;
    let text = format!(
        "# Error decomposition (`docs/VALIDATION.md`)\n\n\
         Each of the report's approximations (and each alternative of hofcr's own \
         switches) alone over hofcr's defaults (link error 1e-3, shooting, `--directional \
         hybrid`, `--self-transfer rays`, `--emitter-variation on`, `--unfilled-near \
         refine`, `--node-plane outline`, `--harmonic-push power`, `--link-radiosity leaves`, \
         `--link-cubature equal`, `--visibility exact`), then `--paper-literal` (the emitter \
         estimate, the cluster normal, the self-transfer bound, the irradiance vector, the \
         oracle without the emitter's variation and judging unfilled near emitters by their \
         node bounds, curved clusters' nodes on their boxes' mid-rectangles, links reading the emitter's \
         own radiosity and the multiresolution visibility, all the report's; the \
         half-space push rule is on in both). \"change\" is the surface error \
         minus the defaults'; \"time ratio\" the solve time over the defaults'; \
         \"vertex error\" the same measure at every {stride}th vertex of the scene's own \
         meshes (the vertex irradiance the CSV holds, against a per-vertex Monte Carlo \
         reference: what a user who bakes vertex colours sees; {floors}).\n\n{}\n\
         ## Where the error is, at the defaults\n\n\
         The surface error's squared differences summed per object (the probes are uniform \
         by area, so an object's probe count is its share of the area), and each object's \
         own relative error (against its own mean luminance).\n\n{}\n\
         ## By the tilt of the surface normal\n\n\
         The same split by the probe normal's z (down < −0.75 ≤ tilted down < −0.25 ≤ \
         sideways < 0.25 ≤ tilted up < 0.75 ≤ up), for the defaults, the report's vector \
         and `--paper-literal`: where the directional representation gains.\n\n{}\n\
         ## Per vertex, by object\n\n\
         The vertex error of each object (each output block of the CSV), for the defaults \
         and `--paper-literal`.\n\n{}",
        table.markdown(),
        by_object.markdown(),
        by_tilt.markdown(),
        by_block.markdown(),
        stride = hofcr::reference::CACHE_VERTEX_STRIDE,
        floors = floors.join("; "),
    );
    write_text(&stem.with_extension("md"), &text)?;
    println!("{text}");
    Ok(())
}
