//! The body of the 15 per-pair examples (`examples/<radiosity>_<irradiance>.rs`): bake a
//! scene by hierarchical shooting with one (radiosity, irradiance) basis pair, print the
//! time, the elements, the memory and the error against the cached Monte Carlo yardstick,
//! and write an image.
//!
//! ```text
//! cargo run --release --example constant_linear -- [SCENE] [PROBES.csv] [--link-error F] [--out IMAGE.png] [--size WxH]
//! cargo run --release --example linear_quadratic
//! cargo run --release --example cubic_cubic -- builtin:sculpture tests/data/sculpture-probes.csv --link-error 3e-3
//! ```
//!
//! Defaults: `builtin:cornell` measured against `tests/data/cornell-probes.csv`, the
//! default link error of [`SolveOptions`] (1e-3), the image
//! `out/examples/<radiosity>-<irradiance>.png` (480×480 for the Cornell box, 640×360
//! otherwise). Another scene is measured only against the probes given with it: without
//! them the error is skipped, with a note.
//!
//! The generic [`run`] is bounded by `R: SubBasis<E>`, so an example for an invalid pair
//! does not compile. A directory with no `main.rs` is not an example target itself.

use hofcr::basis::{Basis, BasisPair, SubBasis};
use hofcr::cluster::ClusterWeights;
use hofcr::display::{automatic_camera, automatic_exposure, render, write_image};
use hofcr::reference::{MapError, Yardstick, read_reference_probes};
use hofcr::solution::IrradianceMap;
use hofcr::solver::{PreparedScene, SolveOptions};
use hofcr::{Error, Result};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

// Every binary that includes this module (the 15 examples, `tests/examples.rs`) measures
// the solve's peak heap with the counting allocator.
#[global_allocator]
static ALLOCATOR: hofcr::heap::CountingAllocator = hofcr::heap::CountingAllocator;

/// The scene baked when none is given.
pub const DEFAULT_SCENE: &str = "builtin:cornell";

/// The yardstick of [`DEFAULT_SCENE`], relative to the crate's root.
pub const DEFAULT_PROBES: &str = "tests/data/cornell-probes.csv";

/// What to bake and where to write it.
#[derive(Clone, Debug, PartialEq)]
pub struct Args {
    /// A scene file or `builtin:NAME`.
    pub scene: String,
    /// Reference probes of that scene; `None`: no error is measured.
    pub probes: Option<PathBuf>,
    /// The link error threshold of the solve.
    pub link_error: f64,
    /// The PNG (or `.exr`/`.hdr`) image written.
    pub out: PathBuf,
    /// Image width and height in pixels.
    pub size: [u32; 2],
}

impl Args {
    /// The defaults for the pair `R`/`E`: see the module documentation.
    pub fn defaults<R: SubBasis<E>, E: Basis>() -> Args {
        Args {
            scene: DEFAULT_SCENE.to_string(),
            probes: Some(Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_PROBES)),
            link_error: SolveOptions::default().link_error,
            out: Path::new("out/examples").join(format!("{}-{}.png", R::KIND, E::KIND)),
            size: default_size(DEFAULT_SCENE),
        }
    }

    /// Parses `[SCENE] [PROBES.csv] [--link-error F] [--out IMAGE] [--size WxH]` (the
    /// program name left out). A given scene uses only the probes given after it.
    pub fn parse<R: SubBasis<E>, E: Basis>(args: impl IntoIterator<Item = String>) -> Result<Args> {
        let mut a = Args::defaults::<R, E>();
        let mut positional = Vec::new();
        let mut size = None;
        let mut args = args.into_iter();
        while let Some(arg) = args.next() {
            let mut value = |name: &str| {
                args.next()
                    .ok_or_else(|| Error::Option(format!("{name} needs a value")))
            };
            match arg.as_str() {
                "--link-error" => {
                    let v = value("--link-error")?;
                    a.link_error = v
                        .parse()
                        .ok()
                        .filter(|e: &f64| e.is_finite() && *e > 0.0)
                        .ok_or_else(|| Error::Option(format!("bad link error '{v}'")))?;
                }
                "--out" => a.out = PathBuf::from(value("--out")?),
                "--size" => size = Some(parse_size(&value("--size")?)?),
                "-h" | "--help" => return Err(Error::Option(usage::<R, E>())),
                s if s.starts_with("--") => {
                    return Err(Error::Option(format!("unknown option '{s}'")));
                }
                _ => positional.push(arg),
            }
        }
        let mut positional = positional.into_iter();
        if let Some(scene) = positional.next() {
            a.scene = scene;
            a.probes = positional.next().map(PathBuf::from);
        }
        if let Some(extra) = positional.next() {
            return Err(Error::Option(format!("unexpected argument '{extra}'")));
        }
        a.size = size.unwrap_or_else(|| default_size(&a.scene));
        Ok(a)
    }
}

/// The one-line usage of the example for `R`/`E`.
pub fn usage<R: SubBasis<E>, E: Basis>() -> String {
    format!(
        "usage: {}_{} [SCENE] [PROBES.csv] [--link-error F] [--out IMAGE.png] [--size WxH]",
        R::KIND,
        E::KIND
    )
}

/// 480×480 for the (square) Cornell box, 640×360 for anything else.
fn default_size(scene: &str) -> [u32; 2] {
    if scene == DEFAULT_SCENE {
        [480, 480]
    } else {
        [640, 360]
    }
}

fn parse_size(s: &str) -> Result<[u32; 2]> {
    let bad = || Error::Option(format!("bad image size '{s}', expected WxH, e.g. 640x360"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    match (w.parse::<u32>(), h.parse::<u32>()) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok([w, h]),
        _ => Err(bad()),
    }
}

/// What one bake measured.
#[derive(Clone, Debug)]
pub struct Report {
    /// The scene baked.
    pub scene: String,
    /// Its triangles.
    pub triangles: usize,
    /// The basis pair.
    pub pair: BasisPair,
    /// The link error threshold.
    pub link_error: f64,
    /// Seconds building the hierarchies and the visibility structure.
    pub preprocess_seconds: f64,
    /// Seconds of the solve.
    pub solve_seconds: f64,
    /// Shooting iterations.
    pub iterations: u32,
    /// Whether the solve converged.
    pub converged: bool,
    /// Solution elements, internal ones included.
    pub elements: usize,
    /// Leaf elements.
    pub leaves: usize,
    /// Bytes of the solution, as the solver accounts them.
    pub solution_bytes: u64,
    /// The bytes report §4's formula gives for the same elements.
    pub formula_bytes: u64,
    /// Peak heap of the solve above the heap live before it (counting allocator).
    pub peak_heap_bytes: u64,
    /// The error against the probes, when there were probes.
    pub error: Option<MapError>,
    /// The probes measured at.
    pub probes: Option<PathBuf>,
    /// The image written.
    pub image: PathBuf,
    /// Its size in pixels.
    pub size: [u32; 2],
    /// Seconds rendering and writing it.
    pub render_seconds: f64,
}

/// Bakes `args.scene` with the pair `R`/`E` and writes the image (creating its folder).
pub fn bake<R: SubBasis<E>, E: Basis>(args: &Args) -> Result<Report> {
    // `R: SubBasis<E>` holds for exactly the pairs of `BasisPair::ALL`, so this finds one.
    let pair = BasisPair::new(R::KIND, E::KIND).map_err(|e| Error::Option(e.to_string()))?;
    // The model loader: `.hfc` models (alone or placed by a TOML scene) bring their
    // hierarchies.
    let loaded = hofcr::model::load_scene(&args.scene)?;
    let scene = loaded.scene;
    // Read (and checked) before the solve, so a bad probes file fails fast.
    let reference = match &args.probes {
        Some(p) => Some(read_reference_probes(p)?),
        None => None,
    };
    let options = SolveOptions {
        link_error: args.link_error,
        ..SolveOptions::default()
    };
    let prepared = PreparedScene::with_prebuilt(
        &scene,
        &loaded.prebuilt,
        &options,
        &ClusterWeights::default(),
        &mut |_, _| {},
    )?;
    let before = hofcr::heap::start_peak();
    let result = prepared.run(pair, &options, None, &mut |_| {})?;
    let peak_heap_bytes = hofcr::heap::peak_heap_bytes().saturating_sub(before);
    let map = IrradianceMap::from(result.leaves);
    let error = match &reference {
        Some(r) => Some(Yardstick::new(&scene, r)?.error(&map)?),
        None => None,
    };
    let t = Instant::now();
    let camera = scene.camera.unwrap_or_else(|| automatic_camera(&scene));
    let image = render(&scene, &map, &camera, args.size[0], args.size[1])?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            action: "cannot create",
            source: e,
        })?;
    }
    write_image(&args.out, &image, automatic_exposure(&image))?;
    let s = &result.stats;
    Ok(Report {
        scene: args.scene.clone(),
        triangles: s.triangles,
        pair,
        link_error: args.link_error,
        preprocess_seconds: s.preprocess_seconds,
        solve_seconds: s.solve_seconds,
        iterations: s.iterations,
        converged: s.converged,
        elements: s.elements,
        leaves: s.leaf_elements,
        solution_bytes: s.solution_bytes,
        formula_bytes: s.formula_bytes,
        peak_heap_bytes,
        error,
        probes: args.probes.clone(),
        image: args.out.clone(),
        size: args.size,
        render_seconds: t.elapsed().as_secs_f64(),
    })
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        writeln!(
            f,
            "scene          {} ({} triangles)",
            self.scene, self.triangles
        )?;
        writeln!(
            f,
            "pair           {} (radiosity/irradiance), link error {:e}",
            self.pair, self.link_error
        )?;
        writeln!(f, "preprocess     {:.3} s", self.preprocess_seconds)?;
        writeln!(
            f,
            "solve          {:.3} s, {} iterations{}",
            self.solve_seconds,
            self.iterations,
            if self.converged {
                ""
            } else {
                " (NOT converged)"
            }
        )?;
        writeln!(
            f,
            "elements       {} ({} leaves)",
            self.elements, self.leaves
        )?;
        writeln!(
            f,
            "solution       {} B ({:.2} MiB; report §4 formula {} B, {:.2} MiB)",
            self.solution_bytes,
            mib(self.solution_bytes),
            self.formula_bytes,
            mib(self.formula_bytes)
        )?;
        writeln!(
            f,
            "peak heap      {} B ({:.2} MiB) during the solve, above the heap before it",
            self.peak_heap_bytes,
            mib(self.peak_heap_bytes)
        )?;
        match (&self.error, &self.probes) {
            (Some(e), Some(p)) => writeln!(
                f,
                "surface error  {:.2}% (mean ratio {:.3}) against {}",
                100.0 * e.relative,
                e.mean_ratio,
                p.display()
            )?,
            _ => writeln!(
                f,
                "surface error  not measured: give the scene's reference probes \
                 (SCENE PROBES.csv) to measure it"
            )?,
        }
        write!(
            f,
            "image          {} ({}×{}, {:.3} s)",
            self.image.display(),
            self.size[0],
            self.size[1],
            self.render_seconds
        )
    }
}

/// An example's `main`: parses the process's arguments, bakes and prints the report.
pub fn run<R: SubBasis<E>, E: Basis>() -> std::process::ExitCode {
    if std::env::args().any(|a| a == "-h" || a == "--help") {
        println!("{}", usage::<R, E>());
        return std::process::ExitCode::SUCCESS;
    }
    let result = Args::parse::<R, E>(std::env::args().skip(1)).and_then(|a| bake::<R, E>(&a));
    match result {
        Ok(report) => {
            println!("{report}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            // The one-line message of the error, as `hofcr` prints it (not its Debug form).
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
