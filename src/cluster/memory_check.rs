//! [`check_clustering_memory`]: refuses a scene too large to cluster in the memory left,
//! before any allocation for it (a clear line instead of an allocation abort).

use super::PrebuiltHierarchy;
use crate::error::{Error, Result, Source};
use crate::mesh::Scene;

/// Peak heap bytes per input triangle of building a model's cluster hierarchy with its
/// multiresolution visibility: `bake builtin:sculpture:1000000` (1 003 820 triangles, next
/// to no solution elements) peaked at 670 MB resident; rounded up.
pub const CLUSTERING_BYTES_PER_TRIANGLE: u64 = 700;

/// The memory this process may still take: the lesser of the system's available memory
/// (`MemAvailable` in `/proc/meminfo`) and what an address-space limit (`RLIMIT_AS`) leaves
/// above the current size; `None` where neither is known (non-Linux systems).
pub fn available_memory_bytes() -> Option<u64> {
    let kb_field = |text: &str, key: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(key))?;
        let kb: u64 = line[key.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(kb * 1024)
    };
    let mut avail = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| kb_field(&t, "MemAvailable:"));
    #[cfg(unix)]
    {
        let mut lim = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit writes the struct it is given.
        let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } == 0;
        if ok && lim.rlim_cur != libc::RLIM_INFINITY {
            let used = std::fs::read_to_string("/proc/self/status")
                .ok()
                .and_then(|t| kb_field(&t, "VmSize:"))
                .unwrap_or(0);
            // rlim_t is u64 on Linux, not on every Unix.
            #[allow(clippy::unnecessary_cast)]
            let left = (lim.rlim_cur as u64).saturating_sub(used);
            avail = Some(avail.map_or(left, |a| a.min(left)));
        }
    }
    avail
}

/// Refuses, with one clear line, a scene whose cluster hierarchies would need more memory
/// than is available ([`available_memory_bytes`], at [`CLUSTERING_BYTES_PER_TRIANGLE`] per
/// triangle of each model without an entry in `prebuilt`), before anything is allocated for
/// them: otherwise the allocation fails mid-build and the process aborts (or the kernel's
/// OOM killer ends it) with no message.
pub fn check_clustering_memory(
    scene: &Scene,
    prebuilt: &[Option<PrebuiltHierarchy>],
) -> Result<()> {
    let triangles: u64 = scene
        .models
        .iter()
        .enumerate()
        .filter(|(i, _)| prebuilt.get(*i).is_none_or(Option::is_none))
        .map(|(_, m)| m.mesh.triangle_count() as u64)
        .sum();
    let need = triangles.saturating_mul(CLUSTERING_BYTES_PER_TRIANGLE);
    match available_memory_bytes() {
        Some(avail) if need > avail => Err(Error::invalid(
            &Source(scene.name.clone()),
            format!(
                "{triangles} triangles need about {:.1} GB to cluster ({CLUSTERING_BYTES_PER_TRIANGLE} bytes per triangle), but only {:.1} GB of memory is available: use a smaller mesh, or cluster it once on a larger machine into a .hfc model file and load that",
                need as f64 / 1e9,
                avail as f64 / 1e9
            ),
        )),
        _ => Ok(()),
    }
}
