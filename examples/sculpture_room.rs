//! Writes the sculpture of `builtin:sculpture:N` alone as a binary PLY, and a TOML scene
//! that places it (or its `.hfc` model file) in the room of `builtin:sculpture` (the walls
//! and the light of `scenes/venus-room.toml`), for measuring `bake` from a mesh file
//! against `bake` from a `.hfc` (BENCHMARKS "Model file (.hfc)").
//!
//! `cargo run --release --example sculpture_room -- N DIR` writes `DIR/sculpture.ply`,
//! `DIR/room-ply.toml` (mesh = "sculpture.ply") and `DIR/room-hfc.toml`
//! (mesh = "sculpture.hfc", to be written by `hofcr cluster DIR/sculpture.ply --out
//! DIR/sculpture.hfc`).

use hofcr::error::Source;
use hofcr::mesh::{Mesh, PlyEncoding, sculpture_surface, write_ply};
use std::path::PathBuf;

fn main() -> hofcr::Result<()> {
    let mut args = std::env::args().skip(1);
    let n: usize = args
        .next()
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| ".".into()));
    let mesh = Mesh::new(&Source("sculpture".into()), sculpture_surface(n))?;
    let ply = dir.join("sculpture.ply");
    write_ply(&ply, &mesh, PlyEncoding::BinaryLittleEndian)?;
    let room = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/venus-room.toml"),
    )
    .map_err(|e| hofcr::Error::read(std::path::Path::new("scenes/venus-room.toml"), e))?;
    for (ext, name) in [("ply", "room-ply.toml"), ("hfc", "room-hfc.toml")] {
        let text = room
            .replace(
                "mesh = \"../../shared/data/venus.ply\"",
                &format!("mesh = \"sculpture.{ext}\""),
            )
            .replace(
                "translate = [0.0, 0.0, -0.05]       # rest the neck cap 3 mm above the floor at z = -0.55",
                "translate = [0.0, 0.0, 0.0]         # the sculpture's base rests above z = -0.55",
            )
            .replace("name = \"venus\"", "name = \"sculpture\"");
        // The room file's own comments speak of the Venus: replace them.
        let body: String = text
            .lines()
            .skip_while(|l| l.starts_with('#'))
            .map(|l| format!("{l}\n"))
            .collect();
        let text = format!(
            "# Written by `cargo run --release --example sculpture_room -- {n}`: the room of\n\
             # scenes/venus-room.toml with the sculpture of builtin:sculpture:{n} (sculpture.{ext}).\n{body}"
        );
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| hofcr::Error::write(&path, e))?;
    }
    println!(
        "{}: {} triangles, {} vertices",
        ply.display(),
        mesh.triangle_count(),
        mesh.vertex_count()
    );
    Ok(())
}
