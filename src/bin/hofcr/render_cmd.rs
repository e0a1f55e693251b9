//! `hofcr render`: re-render a `.irrmap` vector irradiance map against its scene.

use crate::bake_cmd::{Renderer, camera_for, render_with};
use crate::{Outcome, RenderArgs, load_scene_reporting};
use hofcr::display::{automatic_exposure, write_image};
use hofcr::solution::read_irrmap;

/// Runs `hofcr render MAP.irrmap --scene SCENE --out IMAGE`. Refused, before anything is
/// written, when the scene's geometry differs from the one the map was baked from.
pub fn run(args: &RenderArgs) -> hofcr::Result<Outcome> {
    let renderer = match Renderer::parse(&args.renderer) {
        Ok(r) => r,
        Err(outcome) => return Ok(outcome),
    };
    let file = read_irrmap(&args.map)?;
    let scene = load_scene_reporting(&args.scene)?.scene;
    file.check_scene(&scene)?;
    let camera = camera_for(&scene, args.camera);
    let image = render_with(
        renderer,
        &scene,
        &file.map,
        &camera,
        [args.width, args.height],
    )?;
    write_image(&args.out, &image, automatic_exposure(&image))?;
    println!(
        "render: {} on {} ({}), {}x{} -> {}",
        args.map.display(),
        args.scene,
        file.map.pair(),
        args.width,
        args.height,
        args.out.display()
    );
    Ok(Outcome::Done)
}
