//! `hofcr render`: re-render a `.irrmap` vector irradiance map against its scene.

use crate::bake_cmd::camera_for;
use crate::{Outcome, RenderArgs, load_scene_reporting};
use hofcr::display::{automatic_exposure, read_irrmap, render, write_image};
use std::time::Instant;

/// Runs `hofcr render MAP.irrmap --scene SCENE --out IMAGE`. Refused, before anything is
/// written, when the scene's geometry differs from the one the map was baked from.
pub fn run(args: &RenderArgs) -> hofcr::Result<Outcome> {
    if args.renderer == "gpu" {
        return Ok(Outcome::NotImplemented(
            "--renderer gpu (issue on the GPU renderer); --renderer software works".into(),
        ));
    }
    let file = read_irrmap(&args.map)?;
    let scene = load_scene_reporting(&args.scene)?;
    file.check_scene(&scene)?;
    let camera = camera_for(&scene, args.camera);
    let t = Instant::now();
    let image = render(&scene, &file.map, &camera, args.width, args.height)?;
    let seconds = t.elapsed().as_secs_f64();
    write_image(&args.out, &image, automatic_exposure(&image))?;
    println!(
        "render: {} on {} ({}), {}x{} in {seconds:.3} s -> {}",
        args.map.display(),
        args.scene,
        file.map.pair(),
        args.width,
        args.height,
        args.out.display()
    );
    Ok(Outcome::Done)
}
