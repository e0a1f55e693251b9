//! `hofcr render`: re-render a `.irrmap` vector irradiance map against its scene, from the
//! map or with the final gather.

use crate::bake_cmd::{Renderer, Shading, camera_for, shade_image};
use crate::{Outcome, RenderArgs, load_scene_reporting};
use hofcr::display::{automatic_exposure, write_image};
use hofcr::final_gather::{FinalGather, FinalGatherMode};
use hofcr::solution::{VertexTable, read_irrmap};

/// Runs `hofcr render MAP.irrmap --scene SCENE --out IMAGE [--final-gather direct|full]`.
/// Refused, before anything is written, when the scene's geometry differs from the one the
/// map was baked from.
pub fn run(args: &RenderArgs) -> hofcr::Result<Outcome> {
    let renderer = match Renderer::parse(&args.renderer) {
        Ok(r) => r,
        Err(outcome) => return Ok(outcome),
    };
    let gather = args.gather.options()?;
    if gather.mode != FinalGatherMode::Off && renderer == Renderer::Gpu {
        return Err(hofcr::Error::setting(
            "renderer",
            "gpu draws the map; with --final-gather the image is gathered per pixel by the \
             software renderer (leave --renderer out)",
        ));
    }
    let file = read_irrmap(&args.map)?;
    let scene = load_scene_reporting(&args.scene)?.scene;
    file.check_scene(&scene)?;
    let camera = camera_for(&scene, args.camera);
    let table = VertexTable::new(&scene);
    let gatherer = match gather.mode {
        FinalGatherMode::Off => None,
        _ => Some(FinalGather::new(&scene, &file.map)?),
    };
    let shading = match &gatherer {
        None => Shading::Map(renderer),
        Some(fg) => Shading::Gathered {
            gather: fg,
            options: &gather,
            vertices: None,
        },
    };
    let (image, _) = shade_image(
        &shading,
        &scene,
        &file.map,
        &table,
        &camera,
        [args.width, args.height],
    )?;
    write_image(&args.out, &image, automatic_exposure(&image))?;
    println!(
        "render: {} on {} ({}{}), {}x{} -> {}",
        args.map.display(),
        args.scene,
        file.map.pair(),
        match gather.mode {
            FinalGatherMode::Off => String::new(),
            m => format!(", final gather {m}"),
        },
        args.width,
        args.height,
        args.out.display()
    );
    Ok(Outcome::Done)
}
