//! The export of a solved element tree into a [`LeafTable`]: a cluster leaf covers its
//! faces; a sub-face tree is added children first, each four siblings consecutive.

use super::data::Domain;
use super::node::ElementNode;
use super::tree::ElementTree;
use crate::basis::{Basis, SubBasis};
use crate::error::Result;
use crate::solver::{LeafData, LeafTable};

impl<R: SubBasis<E>, E: Basis> ElementTree<'_, R, E> {
    /// Writes the leaves into `map` (a [`LeafTable::new`] of the tree's scene, which keeps
    /// the leaves' direct parts when [`LeafTable::keep_direct_part`] was called) and checks
    /// that every face is covered.
    pub fn fill_leaves(&self, map: &mut LeafTable) -> Result<()> {
        for top in &self.top {
            self.add_subtree(map, top, 0)?;
        }
        map.check_complete()
    }

    fn leaf_data(&self, node: &ElementNode<R, E>, depth: u32) -> LeafData {
        let g = node.data.geometry(&self.ctx);
        LeafData {
            shape: g.shape,
            area: g.area,
            area_normal: g.area_normal,
            reflectance: g.reflectance,
            depth,
        }
    }

    fn add_leaf(&self, map: &mut LeafTable, node: &ElementNode<R, E>, depth: u32) -> Result<u32> {
        let idx = self.add_total(map, node, depth)?;
        if map.has_direct_part()
            && let Some(d) = node.direct()
        {
            map.set_direct(idx, d.vector.as_ref(), d.sh.as_ref().map(|s| s.as_ref()))?;
        }
        Ok(idx)
    }

    fn add_total(&self, map: &mut LeafTable, node: &ElementNode<R, E>, depth: u32) -> Result<u32> {
        let coeffs = node.irradiance().copied().unwrap_or_default();
        match (node.harmonics(), node.data.moments()) {
            (Some(sh), Some(moments)) => map.add_leaf_with_harmonics(
                self.leaf_data(node, depth),
                coeffs.as_ref(),
                sh.as_ref(),
                moments,
            ),
            _ => map.add_leaf(self.leaf_data(node, depth), coeffs.as_ref()),
        }
    }

    /// Adds the four children of internal sub-face `node` (and their subtrees) as one
    /// group; returns the index of the first child.
    fn add_group(&self, map: &mut LeafTable, node: &ElementNode<R, E>, depth: u32) -> Result<u32> {
        let mut below = Vec::with_capacity(4);
        for k in node.children.iter() {
            below.push(if k.is_leaf() {
                None
            } else {
                Some(self.add_group(map, k, depth + 1)?)
            });
        }
        let mut first = None;
        for (k, b) in node.children.iter().zip(below) {
            let idx = match b {
                None => self.add_leaf(map, k, depth + 1)?,
                Some(fc) => map.add_split(self.leaf_data(k, depth + 1), fc)?,
            };
            first.get_or_insert(idx);
        }
        Ok(first.unwrap_or(0))
    }

    fn add_subtree(&self, map: &mut LeafTable, node: &ElementNode<R, E>, depth: u32) -> Result<()> {
        let instance = node.data.instance;
        let cid = match node.data.domain {
            Domain::SubFace(sf) => {
                let idx = if node.is_leaf() {
                    self.add_leaf(map, node, depth)?
                } else {
                    let first = self.add_group(map, node, depth)?;
                    map.add_split(self.leaf_data(node, depth), first)?
                };
                return map.set_face_element(instance, sf.face, idx);
            }
            Domain::Cluster(cid) => cid,
        };
        if node.is_leaf() {
            let idx = self.add_leaf(map, node, depth)?;
            let h = self.ctx.hierarchy(instance);
            for pos in h.face_range(cid) {
                map.set_face_element(instance, h.faces()[pos], idx)?;
            }
            return Ok(());
        }
        for k in node.children.iter() {
            self.add_subtree(map, k, depth + 1)?;
        }
        Ok(())
    }
}
