//! Generates cached Monte Carlo reference irradiance at surface probes (the test data of
//! `tests/data/`, read back by `hofcr::reference::read_reference_probes`): N probes spread
//! uniformly by area with `surface_probes(scene, N, SEED)` (`docs/VALIDATION.md`), the Monte Carlo
//! estimator at each (K samples, in parallel), written as the probe CSV with the standard
//! error columns.
//!
//! ```text
//! cargo run --release --example reference_probes -- SCENE --probes N --seed S \
//!     --samples K [--mc-seed M] [--threads T] --out tests/data/NAME.csv
//! ```
//!
//! Prints the time, the rays, the mean reference luminance and the RMS and maximum over
//! probes of the luminance standard error relative to that mean (the bound Σ_c w_c se_c of
//! `ReferenceProbe::luminance_std_error`). The result depends only on the arguments, not on
//! the thread count.

use hofcr::mesh::load_scene;
use hofcr::reference::{
    McOptions, MonteCarlo, ReferenceProbe, std_error_summary, surface_probes,
    write_reference_probes,
};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

const USAGE: &str = "usage: reference_probes SCENE --probes N --seed S --samples K \
                     [--mc-seed M] [--threads T] --out FILE.csv";

struct Args {
    scene: String,
    probes: usize,
    seed: u64,
    samples: u64,
    mc_seed: u64,
    threads: Option<usize>,
    out: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut scene = None;
    let mut probes = None;
    let mut seed = None;
    let mut samples = None;
    let mut mc_seed = McOptions::default().seed;
    let mut threads = None;
    let mut out = None;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--probes" => probes = Some(num(&value("--probes")?, "--probes")?),
            "--seed" => seed = Some(num(&value("--seed")?, "--seed")?),
            "--samples" => samples = Some(num(&value("--samples")?, "--samples")?),
            "--mc-seed" => mc_seed = num(&value("--mc-seed")?, "--mc-seed")?,
            "--threads" => threads = Some(num(&value("--threads")?, "--threads")?),
            "--out" => out = Some(PathBuf::from(value("--out")?)),
            "-h" | "--help" => return Err(USAGE.into()),
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            s if scene.is_none() => scene = Some(s.to_string()),
            s => return Err(format!("unexpected argument {s}")),
        }
    }
    let need = |what: &str| format!("{what} is required");
    Ok(Args {
        scene: scene.ok_or(need("SCENE"))?,
        probes: probes.ok_or(need("--probes"))?,
        seed: seed.ok_or(need("--seed"))?,
        samples: samples.ok_or(need("--samples"))?,
        mc_seed,
        threads,
        out: out.ok_or(need("--out"))?,
    })
}

fn num<T: std::str::FromStr>(s: &str, name: &str) -> Result<T, String> {
    s.parse()
        .map_err(|_| format!("{name}: '{s}' is not a valid number"))
}

fn run(args: &Args) -> hofcr::Result<()> {
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .map_err(|e| hofcr::Error::Option(format!("--threads: {e}")))?;
    }
    let start = Instant::now();
    let scene = load_scene(&args.scene)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let probes = surface_probes(&scene, args.probes, args.seed);
    let opts = McOptions {
        samples: args.samples,
        seed: args.mc_seed,
        ..McOptions::default()
    };
    let mc = MonteCarlo::new(&scene)?;
    eprintln!(
        "{}: {} triangles, {} probes (seed {}), {} samples each (MC seed {:#x}), {} threads",
        args.scene,
        scene.triangle_count(),
        probes.len(),
        args.seed,
        opts.samples,
        opts.seed,
        rayon::current_num_threads()
    );
    let t = Instant::now();
    let done = AtomicU64::new(0);
    let total = probes.len() as u64;
    let step = (total / 50).max(1);
    let (est, rays) = mc.probes(&probes, &opts, &|k| {
        let d = done.fetch_add(k, Ordering::Relaxed) + k;
        if d.is_multiple_of(step) || d == total {
            let s = t.elapsed().as_secs_f64();
            let eta = s / d as f64 * (total - d) as f64;
            eprintln!("  {d}/{total} probes, {s:.0} s, about {eta:.0} s left");
        }
    })?;
    let seconds = t.elapsed().as_secs_f64();
    let (irr, se) = write_reference_probes(&args.out, &probes, &est)?;
    // The summary of what was written (the f32 values), as the readers will see it.
    let written: Vec<ReferenceProbe> = probes
        .iter()
        .zip(irr.iter().zip(&se))
        .map(|(p, (i, s))| ReferenceProbe {
            probe: *p,
            irradiance: i.0.map(f64::from),
            std_error: s.0.map(f64::from),
        })
        .collect();
    let summary = std_error_summary(&written)?;
    let samples = total * opts.samples;
    println!(
        "time: {seconds:.1} s Monte Carlo ({:.1} s total), {:.0} samples/s",
        start.elapsed().as_secs_f64(),
        samples as f64 / seconds.max(1e-9)
    );
    println!(
        "rays: {} ({:.0} rays/s), node tests {}, triangle tests {}",
        rays.rays,
        rays.rays as f64 / seconds.max(1e-9),
        rays.node_tests,
        rays.triangle_tests
    );
    println!("mean reference luminance: {:.6}", summary.mean_luminance);
    println!(
        "luminance standard error / mean: RMS {:.4}%, max {:.4}%",
        100.0 * summary.rms_relative,
        100.0 * summary.max_relative
    );
    println!("-> {}", args.out.display());
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
