//! [`ElementTree`]: the element hierarchy of a solve — one [`ElementNode`] tree per
//! instance and the [`TreeContext`] they refer to.

use super::data::TreeContext;
use super::node::ElementNode;
use crate::basis::{Basis, HalfSpaceRule, PushPull, SubBasis, TriangleChild};
use crate::cluster::ClusterHierarchy;
use crate::error::{Error, Result};
use crate::mesh::Scene;
use crate::solver::{Directional, HarmonicPush};
use std::sync::Arc;

/// The element hierarchy of a solve, generic over the basis pair: one [`ElementNode`]
/// tree per instance.
pub struct ElementTree<'s, R: SubBasis<E>, E: Basis> {
    pub(crate) ctx: TreeContext<'s, E>,
    pub(crate) top: Vec<ElementNode<R, E>>,
}

impl<'s, R: SubBasis<E>, E: Basis> ElementTree<'s, R, E> {
    /// A top-level element per instance, its unshot radiosity set to its emittance.
    ///
    /// Errors when the hierarchies do not match the scene's models.
    pub fn new(
        scene: &'s Scene,
        hierarchies: &'s [&'s ClusterHierarchy],
        half_space: HalfSpaceRule,
        directional: Directional,
        harmonic_push: HarmonicPush,
        self_transfer: &'s [Vec<f32>],
    ) -> Result<Self> {
        if hierarchies.len() != scene.models.len() {
            return Err(Error::Option(format!(
                "{} cluster hierarchies for {} models",
                hierarchies.len(),
                scene.models.len()
            )));
        }
        for (m, h) in hierarchies.iter().enumerate() {
            if h.triangle_count() != scene.models[m].mesh.triangle_count() {
                return Err(Error::Option(format!(
                    "the hierarchy of model {m} has {} triangles, the mesh {}",
                    h.triangle_count(),
                    scene.models[m].mesh.triangle_count()
                )));
            }
        }
        let ctx = TreeContext {
            scene,
            hierarchies,
            triangle_push: TriangleChild::ALL.map(PushPull::triangle_child),
            half_space,
            directional,
            harmonic_push,
            self_transfer,
        };
        let top = scene
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                let root = hierarchies[inst.model as usize].root();
                let data = ctx.cluster_data::<R>(i as u32, root, None);
                let e = data.emission();
                ElementNode::new(Arc::new(data), e)
            })
            .collect();
        Ok(ElementTree { ctx, top })
    }

    /// What the elements refer to.
    pub fn context(&self) -> &TreeContext<'s, E> {
        &self.ctx
    }

    /// The top-level elements, one per instance.
    pub fn top_level(&self) -> &[ElementNode<R, E>] {
        &self.top
    }

    /// The context and the top-level elements, to be solved (each by its own task; a
    /// solver that keeps its own state replaces them at the end).
    pub fn parts_mut(&mut self) -> (&TreeContext<'s, E>, &mut Vec<ElementNode<R, E>>) {
        (&self.ctx, &mut self.top)
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        census(&self.top).0
    }

    /// True only for a scene without instances (each instance has a top-level element).
    pub fn is_empty(&self) -> bool {
        self.top.is_empty()
    }

    /// Number of leaves.
    pub fn leaf_count(&self) -> usize {
        census(&self.top).1
    }
}

/// (elements, leaves) of the trees of `top`.
pub(crate) fn census<R: SubBasis<E>, E: Basis>(top: &[ElementNode<R, E>]) -> (usize, usize) {
    top.iter().fold((0, 0), |(n, l), t| {
        let (a, b, _, _) = t.census();
        (n + a, l + b)
    })
}
