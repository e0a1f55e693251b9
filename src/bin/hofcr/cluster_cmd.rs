//! `hofcr cluster`: builds the face cluster hierarchy of every model.

use crate::{ClusterArgs, Outcome, load_scene_reporting};

/// Runs `hofcr cluster`.
pub fn run(args: &ClusterArgs) -> hofcr::Result<Outcome> {
    let _scene = load_scene_reporting(&args.mesh)?;
    Ok(Outcome::NotImplemented(
        "the face cluster hierarchy (issue on face cluster hierarchy)".into(),
    ))
}
