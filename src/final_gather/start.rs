//! Where a gathered point's samples start: a vertex's adjacent faces (the vertex moved into
//! each, weighted by area, as `docs/MATH.md` "Vertex radiosity" averages them), a probe's
//! nearest surface point, or a given surface point (an image's pixel).

use crate::sampling::SplitMix64;
use crate::solution::{FaceRef, Probe};
use crate::visibility::{ExactVisibility, Exclusion, ExclusionItem, RayCounters};
use glam::Vec3;

/// A surface point samples leave from, with the normal its irradiance is measured about
/// and the face's own (directions behind the face count as dark).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start {
    pub(crate) x: Vec3,
    pub(crate) face_normal: Vec3,
    pub(crate) receiver_normal: Vec3,
    pub(crate) instance: u32,
    pub(crate) face: u32,
}

impl Start {
    /// What a ray leaving the start ignores: its own face.
    pub(crate) fn own(&self) -> Exclusion {
        Exclusion::NONE.with(face(self.instance, self.face))
    }

    /// What a shadow ray from the start to a point of triangle (instance, face) ignores: its
    /// own face and that triangle.
    pub(crate) fn towards(&self, instance: u32, face_index: u32) -> Exclusion {
        self.own().with(face(instance, face_index))
    }
}

/// A start drawn by its weight (the weights summing to 1 or so; the last on rounding).
pub(crate) fn pick<'s>(starts: &'s [(Start, f64)], rng: &mut SplitMix64) -> &'s Start {
    let total: f64 = starts.iter().map(|(_, w)| w).sum();
    let mut u = rng.next_f64() * total;
    for (s, w) in starts {
        if u < *w {
            return s;
        }
        u -= w;
    }
    &starts[starts.len() - 1].0
}

/// The exclusion of one triangle.
fn face(instance: u32, face: u32) -> ExclusionItem {
    ExclusionItem {
        instance,
        keys: face..face.saturating_add(1),
    }
}

/// The starts of a vertex at `position` with adjacent `faces`, weighted A_f / Σ A_f, each
/// measured about its face's normal; empty for an unused vertex.
pub(crate) fn vertex_starts(
    vis: &ExactVisibility,
    position: Vec3,
    faces: &[FaceRef],
) -> Vec<(Start, f64)> {
    let total: f64 = faces.iter().map(|f| f64::from(f.area)).sum();
    if !(total > 0.0 && total.is_finite()) {
        return Vec::new();
    }
    faces
        .iter()
        .filter_map(|f| {
            let g = vis.global_index(f.instance, f.face)?;
            let x = vis.into_face(position, g)?;
            let start = Start {
                x,
                face_normal: f.normal,
                receiver_normal: f.normal,
                instance: f.instance,
                face: f.face,
            };
            Some((start, f64::from(f.area) / total))
        })
        .collect()
}

/// The start of a probe: its nearest surface point (moved into the face), measured about
/// the probe's normal; empty for an empty scene.
pub(crate) fn probe_starts(
    vis: &ExactVisibility,
    normals: &[Vec3],
    probe: &Probe,
    rc: &mut RayCounters,
) -> Vec<(Start, f64)> {
    let Some(np) = vis.nearest_point(probe.position, rc) else {
        return Vec::new();
    };
    let at = SurfacePoint {
        instance: np.instance,
        face: np.face,
        x: np.point,
        normal: probe.normal,
    };
    surface_starts(vis, normals, &at)
}

/// A point on a face of the scene and the normal its irradiance is measured about (a
/// pixel's surface point and its interpolated shading normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Index into the scene's instances.
    pub instance: u32,
    /// Triangle index in the instance's mesh.
    pub face: u32,
    /// World position on the face.
    pub x: Vec3,
    /// The normal the irradiance is measured about (the face's own where zero).
    pub normal: Vec3,
}

/// The start of a surface point: the point moved into its face, measured about its normal;
/// empty for a face that is not the scene's.
pub(crate) fn surface_starts(
    vis: &ExactVisibility,
    normals: &[Vec3],
    point: &SurfacePoint,
) -> Vec<(Start, f64)> {
    let Some(g) = vis.global_index(point.instance, point.face) else {
        return Vec::new();
    };
    let Some(x) = vis.into_face(point.x, g) else {
        return Vec::new();
    };
    let n = normals[g];
    vec![(
        Start {
            x,
            face_normal: n,
            receiver_normal: point.normal.normalize_or(n),
            instance: point.instance,
            face: point.face,
        },
        1.0,
    )]
}
