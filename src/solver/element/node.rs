//! [`ElementNode`]: one element's solution state — ΔB, ΔB′, the vector irradiance E of a
//! leaf and the child nodes — owned by its parent, so each subtree is written by one task.

use super::data::{ElementData, TreeContext};
use crate::basis::{Basis, Coefficient, RgbSh, RgbVector, SubBasis};
use crate::rgb::Rgb;
use crate::solver::received::{Received, keeps_harmonics};
use std::sync::Arc;

/// One element's solution state (see the module docs).
pub struct ElementNode<R: SubBasis<E>, E: Basis> {
    pub(crate) data: Arc<ElementData<R, E>>,
    /// ΔB.
    pub(crate) unshot: R::Array<Rgb>,
    /// ΔB′.
    pub(crate) next_unshot: R::Array<Rgb>,
    /// E, at leaves only.
    pub(crate) irradiance: Option<Box<E::Array<RgbVector>>>,
    /// The harmonics of a curved leaf that keeps them.
    pub(crate) sh: Option<Box<E::Array<RgbSh>>>,
    /// What of E came straight from the emitters, at leaves of a solve that records it
    /// (`SolveOptions::direct_part`).
    pub(crate) direct: Option<Box<Received<E>>>,
    pub(crate) children: Box<[ElementNode<R, E>]>,
}

impl<R: SubBasis<E>, E: Basis> ElementNode<R, E> {
    pub(crate) fn new(data: Arc<ElementData<R, E>>, unshot: R::Array<Rgb>) -> Self {
        ElementNode {
            data,
            unshot,
            next_unshot: R::Array::<Rgb>::default(),
            irradiance: Some(Box::default()),
            sh: None,
            direct: None,
            children: Box::new([]),
        }
    }

    /// An element assembled by a solver that keeps its own state (Jacobi gathering): its
    /// radiosity B in the first radiosity slot (for gathering the two slots are B and B′;
    /// B′ is left zero), E (and its direct part, when recorded) at a leaf, and its
    /// children in order.
    pub(crate) fn assembled(
        data: Arc<ElementData<R, E>>,
        radiosity: R::Array<Rgb>,
        irradiance: Option<Received<E>>,
        direct: Option<Received<E>>,
        children: Vec<ElementNode<R, E>>,
    ) -> Self {
        let leaf = children.is_empty();
        ElementNode {
            direct: direct.filter(|_| leaf).map(Box::new),
            data,
            unshot: radiosity,
            next_unshot: R::Array::<Rgb>::default(),
            irradiance: leaf.then(|| Box::new(irradiance.map(|e| e.vector).unwrap_or_default())),
            sh: irradiance.and_then(|e| e.sh).filter(|_| leaf).map(Box::new),
            children: children.into_boxed_slice(),
        }
    }

    /// What the element is.
    pub fn data(&self) -> &Arc<ElementData<R, E>> {
        &self.data
    }

    /// ΔB.
    pub fn unshot_radiosity(&self) -> &R::Array<Rgb> {
        &self.unshot
    }

    /// ΔB′.
    pub fn next_unshot_radiosity(&self) -> &R::Array<Rgb> {
        &self.next_unshot
    }

    /// Sets ΔB′.
    pub fn set_next_unshot(&mut self, b: R::Array<Rgb>) {
        self.next_unshot = b;
    }

    /// The vector irradiance E of a leaf (None for an internal element).
    pub fn irradiance(&self) -> Option<&E::Array<RgbVector>> {
        self.irradiance.as_deref()
    }

    /// The harmonics of a curved leaf that keeps them (None otherwise).
    pub fn harmonics(&self) -> Option<&E::Array<RgbSh>> {
        self.sh.as_deref()
    }

    /// What of a leaf's E came straight from the emitters (None for an internal element or
    /// a solve that does not record it).
    pub(crate) fn direct(&self) -> Option<&Received<E>> {
        self.direct.as_deref()
    }

    /// Adds ΔE to a leaf's direct part (the first shooting iteration's).
    pub(crate) fn add_direct(&mut self, de: &Received<E>) {
        if self.irradiance.is_none() {
            return;
        }
        match self.direct.as_deref_mut() {
            Some(d) => d.add(de),
            None => self.direct = Some(Box::new(*de)),
        }
    }

    /// What a leaf has received so far (None for an internal element).
    pub(crate) fn received(&self) -> Option<Received<E>> {
        self.irradiance.as_deref().map(|v| Received {
            vector: *v,
            sh: self.sh.as_deref().copied(),
        })
    }

    /// Adds ΔE to a leaf's E (and its harmonics).
    pub(crate) fn add_irradiance(&mut self, de: &Received<E>) {
        let Some(e) = self.irradiance.as_deref_mut() else {
            return;
        };
        for (e, d) in e.as_mut().iter_mut().zip(de.vector.as_ref()) {
            for (ec, dc) in e.0.iter_mut().zip(&d.0) {
                *ec += *dc;
            }
        }
        if let Some(d) = &de.sh {
            let s: &mut E::Array<RgbSh> = self.sh.get_or_insert_with(Box::default);
            for (s, d) in s.as_mut().iter_mut().zip(d.as_ref()) {
                s.add_scaled(1.0, d);
            }
        }
    }

    /// True for a leaf.
    pub fn is_leaf(&self) -> bool {
        self.children.is_empty()
    }

    /// The child nodes (empty for a leaf).
    pub fn children(&self) -> &[ElementNode<R, E>] {
        &self.children
    }

    /// The child nodes, to be solved (each by its own task).
    pub fn children_mut(&mut self) -> &mut [ElementNode<R, E>] {
        &mut self.children
    }

    /// Creates the children if there are none (the caller checked
    /// [`ElementData::can_split`]) and returns how many it created. A leaf that becomes
    /// internal hands its E (half-space rule) and its ΔB′ to the children; their ΔB is
    /// [`ElementData::push_unshot`] of its ΔB.
    pub fn split(&mut self, ctx: &TreeContext<'_, E>, emission_unshot: bool) -> usize {
        if !self.children.is_empty() || self.data.children(ctx).is_empty() {
            return 0;
        }
        let parent_e = self.received().map(|e| self.data.to_push(ctx, &e));
        let parent_direct = self.direct.take().map(|d| self.data.to_push(ctx, &d));
        self.irradiance = None;
        self.sh = None;
        let kids: Vec<ElementNode<R, E>> = self
            .data
            .children(ctx)
            .iter()
            .map(|child| {
                let p = child.push_matrix(ctx);
                let g = child.geometry(ctx);
                let normal = g.frame_normal.as_vec3();
                let unshot = self
                    .data
                    .push_unshot(ctx, &self.unshot, emission_unshot, child);
                let mut node = ElementNode::new(Arc::clone(child), unshot);
                if let Some(pe) = &parent_e {
                    let harmonics = keeps_harmonics(ctx.directional, g.planar);
                    let pushed = pe.push(p, normal, ctx.half_space, harmonics);
                    node.irradiance = Some(Box::new(pushed.vector));
                    node.sh = pushed.sh.map(Box::new);
                }
                if let Some(pd) = &parent_direct {
                    let harmonics = keeps_harmonics(ctx.directional, g.planar);
                    node.direct = Some(Box::new(pd.push(p, normal, ctx.half_space, harmonics)));
                }
                node.next_unshot = p.push_radiosity::<R, Rgb>(&self.next_unshot);
                node
            })
            .collect();
        self.children = kids.into_boxed_slice();
        self.children.len()
    }

    /// ΔB′ of an internal element from its children's: Σ_k (A_k / A) P_kᵀ ΔB′_k on the
    /// radiosity block (report §3.4.1, "pullcoefficients").
    pub fn pull_next_unshot(&mut self, ctx: &TreeContext<'_, E>) {
        let area = self.data.area;
        let mut acc = R::Array::<Rgb>::default();
        for child in self.children.iter() {
            let w = if area > 0.0 {
                (child.data.area / area) as f32
            } else {
                0.0
            };
            child
                .data
                .push_matrix(ctx)
                .pull_add::<R, Rgb>(w, &child.next_unshot, &mut acc);
        }
        self.next_unshot = acc;
    }

    /// ΔB ← ΔB′ and ΔB′ ← 0 in this subtree, depth first; folds the largest |ΔB|
    /// coefficient over the leaves into `residual` and adds Σ_leaves A ΔB_0 into `power`
    /// in that fixed order.
    pub(crate) fn swap_unshot(&mut self, residual: &mut f64, power: &mut [f64; 3]) {
        self.unshot = std::mem::take(&mut self.next_unshot);
        if self.children.is_empty() {
            for c in self.unshot.as_ref() {
                for v in c.0 {
                    *residual = residual.max(f64::from(v.abs()));
                }
            }
            let a = self.data.area;
            for (p, v) in power.iter_mut().zip(self.unshot.as_ref()[0].0) {
                *p += a * f64::from(v);
            }
        }
        for c in self.children.iter_mut() {
            c.swap_unshot(residual, power);
        }
    }

    /// (elements, leaves, cluster-child matrices, bytes held by the nodes) in this subtree.
    pub(crate) fn census(&self) -> (usize, usize, usize, usize) {
        let mut out = (
            1,
            usize::from(self.children.is_empty()),
            usize::from(self.data.push.is_some()),
            std::mem::size_of::<Self>()
                + self
                    .irradiance
                    .as_ref()
                    .map_or(0, |_| std::mem::size_of::<E::Array<RgbVector>>())
                + self
                    .sh
                    .as_ref()
                    .map_or(0, |_| std::mem::size_of::<E::Array<RgbSh>>())
                + self
                    .direct
                    .as_ref()
                    .map_or(0, |_| std::mem::size_of::<Received<E>>()),
        );
        for c in self.children.iter() {
            let (n, l, p, b) = c.census();
            out = (out.0 + n, out.1 + l, out.2 + p, out.3 + b);
        }
        out
    }
}

/// Ends a shooting iteration on the trees of `top`: ΔB ← ΔB′ and ΔB′ ← 0 everywhere
/// (internal ΔB′ already pulled). Returns (the largest |ΔB| coefficient over the leaves,
/// the unshot power Σ_leaves A ΔB_0 per channel, summed depth first).
pub(crate) fn swap_unshot<R: SubBasis<E>, E: Basis>(
    top: &mut [ElementNode<R, E>],
) -> (f64, [f64; 3]) {
    let mut residual = 0.0f64;
    let mut power = [0.0f64; 3];
    for t in top {
        t.swap_unshot(&mut residual, &mut power);
    }
    (residual, power)
}
