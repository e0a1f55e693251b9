//! The dense Galerkin solver: the ground truth every hierarchical solver is held against
//! (transport issue). Every input triangle is subdivided uniformly into sub-face elements,
//! every pair of elements is coupled with (3.9) and exact visibility, and the linear system
//! (3.10)–(3.11) is solved by Gauss–Seidel to machine precision.

use super::element::ElementMemory;
use super::leaf_table::{LeafData, LeafTable};
use super::prepared::Solved;
use super::{SolveOptions, SolveStats};
use crate::basis::{Basis, BasisPair, PairVisitor, RgbVector, SubBasis};
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::rgb::Rgb;
use crate::transport::{
    ElementShape, InnerIntegral, Patch, barycentric, coupling, triangle_children,
};
use crate::visibility::{Exclusion, ExclusionItem, RayCounters, Visibility};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::time::Instant;

/// The element budget of the dense solver when `max_elements` is not given.
pub const DEFAULT_DENSE_ELEMENTS: u64 = 1024;

/// The most bytes the dense coupling matrix may take.
pub const MAX_DENSE_MATRIX_BYTES: u64 = 4 << 30;

/// Gauss–Seidel stops when the largest change of a sweep falls below this fraction of the
/// largest emittance ("machine precision" for f32 outputs).
pub const DENSE_TOLERANCE: f64 = 1e-12;

/// One sub-face element.
struct Element {
    instance: u32,
    face: u32,
    corners: [DVec3; 3],
    area: f64,
    normal: DVec3,
    reflectance: [f64; 3],
    emittance: [f64; 3],
}

/// The subdivision level: the deepest uniform level within the budget and `max_depth`.
fn level_for(triangles: u64, budget: u64, max_depth: u32) -> Result<u32> {
    if triangles > budget {
        return Err(Error::setting(
            "max_elements",
            format!(
                "{budget} is less than the scene's {triangles} triangles: the dense solver needs \
                 at least one element per triangle (it is a ground truth for small scenes)"
            ),
        ));
    }
    let mut level = 0;
    while level < max_depth && triangles.saturating_mul(4u64.pow(level + 1)) <= budget {
        level += 1;
    }
    Ok(level)
}

fn elements(scene: &Scene, level: u32) -> Vec<Element> {
    let mut out = Vec::new();
    for (ii, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.model_of(inst).mesh;
        for t in 0..mesh.triangle_count() {
            let face = mesh.corners(t).map(|p| inst.transform.point(p).as_dvec3());
            let e = scene.material(inst, t).emittance.0.map(f64::from);
            let mut stack = vec![(face, 0u32)];
            // Depth-first in child order: the same order the map is built in.
            let mut leaves = Vec::new();
            while let Some((c, l)) = stack.pop() {
                if l == level {
                    leaves.push(c);
                } else {
                    for child in triangle_children(&c).into_iter().rev() {
                        stack.push((child, l + 1));
                    }
                }
            }
            for c in leaves {
                let a = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                let centroid = (c[0] + c[1] + c[2]) / 3.0;
                out.push(Element {
                    instance: ii as u32,
                    face: t as u32,
                    corners: c,
                    area: a.length(),
                    normal: a.normalize_or_zero(),
                    reflectance: scene
                        .reflectance_at(inst, t, barycentric(&face, centroid))
                        .0
                        .map(f64::from),
                    emittance: e,
                });
            }
        }
    }
    out
}

/// True when no point of `b` lies strictly in front of `a`'s plane: nothing `b` emits can
/// reach `a`'s front, and nothing `a` emits reaches b.
fn behind(a: &Element, b: &Element) -> bool {
    b.corners
        .iter()
        .all(|&p| (p - a.corners[0]).dot(a.normal) <= 1e-12 * a.area.sqrt())
}

/// Solves `scene` with the dense Galerkin method for `pair`, with `visibility` keyed by
/// mesh face; returns the leaves and the statistics (no iteration reports: its
/// Gauss–Seidel sweeps are not reported one by one).
pub(crate) fn solve_dense(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    visibility: &dyn Visibility,
) -> Result<Solved> {
    struct Visit<'a> {
        scene: &'a Scene,
        pair: BasisPair,
        options: &'a SolveOptions,
        visibility: &'a dyn Visibility,
    }
    impl PairVisitor for Visit<'_> {
        type Output = Result<Solved>;
        fn visit<R: SubBasis<E>, E: Basis>(self) -> Self::Output {
            solve_typed::<R, E>(self.scene, self.pair, self.options, self.visibility)
        }
    }
    pair.dispatch(Visit {
        scene,
        pair,
        options,
        visibility,
    })
}

fn solve_typed<R: SubBasis<E>, E: Basis>(
    scene: &Scene,
    pair: BasisPair,
    options: &SolveOptions,
    visibility: &dyn Visibility,
) -> Result<Solved> {
    let start = Instant::now();
    let triangles = scene.triangle_count() as u64;
    let budget = options.max_elements.unwrap_or(DEFAULT_DENSE_ELEMENTS);
    let level = level_for(triangles, budget, options.max_depth)?;
    let els = elements(scene, level);
    let n = els.len();
    let block = E::N * R::N;
    let matrix_bytes = (n as u64).pow(2) * block as u64 * std::mem::size_of::<Vec3>() as u64;
    if matrix_bytes > MAX_DENSE_MATRIX_BYTES {
        return Err(Error::setting(
            "max_elements",
            format!(
                "{budget} gives a dense coupling matrix of {n} elements for {pair} of {} MB (at \
                 most {} MB): lower it",
                matrix_bytes >> 20,
                MAX_DENSE_MATRIX_BYTES >> 20
            ),
        ));
    }
    // Enough nodes for the 1/r² kernel even for the constant basis.
    let order = E::CUBATURE_ORDER.max(3);
    let patches: Vec<Patch> = els.iter().map(|e| Patch::triangle(e.corners)).collect();

    // Couplings, one receiver row per task: rows are independent, so the result does not
    // depend on the thread count.
    let rows: Vec<(Vec<Vec3>, RayCounters, u64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut row = vec![Vec3::ZERO; n * block];
            let mut counters = RayCounters::default();
            let mut links = 0u64;
            let mut k = vec![DVec3::ZERO; block];
            for j in 0..n {
                if i == j || behind(&els[i], &els[j]) || behind(&els[j], &els[i]) {
                    continue;
                }
                let exclude = Exclusion::two(
                    ExclusionItem {
                        instance: els[i].instance,
                        keys: els[i].face..els[i].face + 1,
                    },
                    ExclusionItem {
                        instance: els[j].instance,
                        keys: els[j].face..els[j].face + 1,
                    },
                );
                let inner = InnerIntegral::<R>::new(&patches[j], order, visibility, &exclude)
                    .seen_from(&patches[i]);
                coupling::<R, E>(&patches[i], &inner, order, &mut counters, &mut k);
                for (dst, src) in row[j * block..(j + 1) * block].iter_mut().zip(&k) {
                    *dst = src.as_vec3();
                }
                links += 1;
            }
            (row, counters, links)
        })
        .collect();
    let mut counters = RayCounters::default();
    let mut links = 0;
    for (_, c, l) in &rows {
        counters.merge(c);
        links += l;
    }
    let preprocess_seconds = start.elapsed().as_secs_f64();

    // Gauss–Seidel on b_iβ = e_iβ + ρ_i n_i · Σ_j Σ_β' K_{iβ;jβ'} b_jβ' (β < N_b).
    let solve_start = Instant::now();
    let e_max = els.iter().flat_map(|e| e.emittance).fold(0.0f64, f64::max);
    let mut b = vec![[0.0f64; 3]; n * R::N];
    for (i, e) in els.iter().enumerate() {
        b[i * R::N] = e.emittance;
    }
    let gather = |row: &[Vec3], b: &[[f64; 3]], alpha: usize| -> [DVec3; 3] {
        let mut acc = [DVec3::ZERO; 3];
        for j in 0..n {
            for beta in 0..R::N {
                let k = row[j * block + alpha * R::N + beta].as_dvec3();
                if k == DVec3::ZERO {
                    continue;
                }
                let bj = b[j * R::N + beta];
                for c in 0..3 {
                    acc[c] += k * bj[c];
                }
            }
        }
        acc
    };
    let max_iterations = options.max_iterations.unwrap_or(10_000);
    let (mut iterations, mut residual, mut converged, mut clamps) = (0u32, 0.0f64, false, 0u64);
    let scale = if e_max > 0.0 { e_max } else { 1.0 };
    while iterations < max_iterations {
        iterations += 1;
        let mut delta = 0.0f64;
        for (i, el) in els.iter().enumerate() {
            let row = &rows[i].0;
            // N_b ≤ 10 for every family.
            let mut new = [[0.0f64; 3]; 10];
            for (beta, nb) in new.iter_mut().take(R::N).enumerate() {
                let e = gather(row, &b, beta);
                for c in 0..3 {
                    let own = if beta == 0 { el.emittance[c] } else { 0.0 };
                    nb[c] = own + el.reflectance[c] * el.normal.dot(e[c]);
                }
            }
            for c in 0..3 {
                if new[0][c] < 0.0 {
                    // `docs/MATH.md` "No negative radiosity".
                    new[0][c] = 0.0;
                    for coeff in new.iter_mut().take(R::N).skip(1) {
                        coeff[c] = 0.0;
                    }
                    clamps += 1;
                }
            }
            for (old, nb) in b[i * R::N..(i + 1) * R::N].iter_mut().zip(&new) {
                for c in 0..3 {
                    delta = delta.max((nb[c] - old[c]).abs());
                }
                *old = *nb;
            }
        }
        residual = delta / scale;
        if residual < DENSE_TOLERANCE {
            converged = true;
            break;
        }
    }

    // The irradiance map: every element's E coefficients from the converged radiosity.
    let mut map = LeafTable::new(pair, scene);
    let mut leaf_coeffs: Vec<Vec<RgbVector>> = (0..n)
        .into_par_iter()
        .map(|i| {
            (0..E::N)
                .map(|alpha| {
                    let e = gather(&rows[i].0, &b, alpha);
                    RgbVector(e.map(|v| v.as_vec3()))
                })
                .collect()
        })
        .collect();
    build_map(&mut map, scene, &els, &mut leaf_coeffs, level)?;
    map.check_complete()?;

    let stats = SolveStats {
        solver: "dense".into(),
        basis: pair.to_string(),
        triangles: scene.triangle_count(),
        clusters: 0,
        vertices: scene.vertex_count(),
        preprocess_seconds,
        solve_seconds: solve_start.elapsed().as_secs_f64(),
        iterations,
        converged,
        residual,
        elements: map.elements().len(),
        leaf_elements: map.leaf_count(),
        links,
        links_stored: links,
        link_bytes: matrix_bytes,
        rays: counters.rays,
        clamps,
        model_bytes: scene
            .models
            .iter()
            .map(|m| (12 * m.mesh.triangle_count() + 12 * m.mesh.vertex_count()) as u64)
            .sum(),
        solution_bytes: matrix_bytes
            + (n * (R::N * 24 + E::N * std::mem::size_of::<RgbVector>())) as u64,
        peak_heap_bytes: 0,
        ..SolveStats::default()
    };
    Ok(Solved {
        leaves: map,
        stats,
        memory: ElementMemory::default(),
        iterations: Vec::new(),
    })
}

/// Adds every face's sub-face tree to the map: children before parents, each group of four
/// siblings consecutive, leaves in the order [`elements`] produced them.
fn build_map(
    map: &mut LeafTable,
    scene: &Scene,
    els: &[Element],
    coeffs: &mut [Vec<RgbVector>],
    level: u32,
) -> Result<()> {
    let mut next = 0usize;
    let mut leaf = |map: &mut LeafTable, next: &mut usize| -> Result<u32> {
        let e = &els[*next];
        let idx = map.add_leaf(
            LeafData {
                shape: ElementShape::Triangle(e.corners),
                area: e.area,
                area_normal: e.normal * e.area,
                reflectance: Rgb(e.reflectance.map(|v| v as f32)),
                depth: level,
            },
            &std::mem::take(&mut coeffs[*next]),
        )?;
        *next += 1;
        Ok(idx)
    };
    // Adds the four children of `corners` (at `depth`) and everything below them; returns
    // the index of the first child.
    fn group(
        map: &mut LeafTable,
        corners: &[DVec3; 3],
        depth: u32,
        level: u32,
        next: &mut usize,
        leaf: &mut dyn FnMut(&mut LeafTable, &mut usize) -> Result<u32>,
    ) -> Result<u32> {
        let children = triangle_children(corners);
        if depth == level {
            let first = leaf(map, next)?;
            for _ in 1..4 {
                leaf(map, next)?;
            }
            return Ok(first);
        }
        let mut firsts = [0u32; 4];
        for (k, c) in children.iter().enumerate() {
            firsts[k] = group(map, c, depth + 1, level, next, leaf)?;
        }
        let mut first = None;
        for (k, c) in children.iter().enumerate() {
            let idx = map.add_split(split_data(c, depth), firsts[k])?;
            first.get_or_insert(idx);
        }
        // Four children were added just above.
        Ok(first.unwrap_or(0))
    }
    fn split_data(c: &[DVec3; 3], depth: u32) -> LeafData {
        let a = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
        LeafData {
            shape: ElementShape::Triangle(*c),
            area: a.length(),
            area_normal: a,
            reflectance: Rgb::ZERO,
            depth,
        }
    }
    for (ii, inst) in scene.instances.iter().enumerate() {
        let mesh = &scene.model_of(inst).mesh;
        for t in 0..mesh.triangle_count() {
            let face = mesh.corners(t).map(|p| inst.transform.point(p).as_dvec3());
            let root = if level == 0 {
                leaf(map, &mut next)?
            } else {
                let first = group(map, &face, 1, level, &mut next, &mut leaf)?;
                map.add_split(split_data(&face, 0), first)?
            };
            map.set_face_element(ii as u32, t as u32, root)?;
        }
    }
    Ok(())
}
