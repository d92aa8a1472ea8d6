//! Whether a contact set read back from a checkpoint holds together: every array the search and
//! the force pass index has its size, and every index points inside what it indexes.

use crate::ContactSet;

/// Whether `starts` are the group starts of `len` items over `groups` groups: one more entry than
/// groups, from 0, never decreasing, ending at `len`.
fn starts_fit(starts: &[u32], groups: usize, len: usize) -> bool {
    starts.len() == groups + 1
        && starts[0] == 0
        && starts.windows(2).all(|w| w[0] <= w[1])
        && starts[groups] as usize == len
}

impl ContactSet {
    /// Checks the set against a model of `nodes` nodes and `tets` tetrahedra; the reason it does
    /// not fit otherwise. A set not yet searched (no candidates) passes with empty search arrays.
    pub fn check_sizes(&self, nodes: usize, tets: usize) -> Result<(), String> {
        if self.tets.len() != tets || self.tets.iter().flatten().any(|&i| i as usize >= nodes) {
            return Err(format!(
                "its {} tetrahedra do not fit the model's {tets} over {nodes} nodes",
                self.tets.len()
            ));
        }
        if self.node_vertex.len() != nodes
            || self.history.len() != nodes
            || self.written.len() != nodes
        {
            return Err(format!(
                "its per-node arrays have {}, {} and {} entries for {nodes} nodes",
                self.node_vertex.len(),
                self.history.len(),
                self.written.len()
            ));
        }
        if self.in_contact.iter().any(|&i| i as usize >= nodes)
            || self.cand_nodes.iter().any(|&i| i as usize >= nodes)
        {
            return Err(format!(
                "a node in contact or a candidate node is beyond the {nodes}"
            ));
        }
        if self.cand_tets.iter().any(|&t| t as usize >= tets) {
            return Err(format!("a candidate tetrahedron is beyond the {tets}"));
        }
        let cand = self.cand_nodes.len();
        let searched = !(self.surface_face.is_empty() && self.share_start.is_empty());
        if self.node_area.len() != cand
            || (searched
                && (self.surface_face.len() != tets
                    || !starts_fit(&self.share_start, cand, self.share.len())))
        {
            return Err(format!(
                "its {cand} candidate nodes do not fit their areas ({}), shares ({} starts over {}) or the faces ({} of {tets} tetrahedra)",
                self.node_area.len(),
                self.share_start.len(),
                self.share.len(),
                self.surface_face.len()
            ));
        }
        if !self.pairs.is_empty() && !searched
            || self
                .pairs
                .iter()
                .any(|&(k, t)| k as usize >= cand || t as usize >= tets)
            || self.pairs.windows(2).any(|w| w[0] > w[1])
        {
            return Err(format!(
                "its {} candidate pairs are not sorted pairs of its {cand} candidate nodes and {tets} tetrahedra",
                self.pairs.len()
            ));
        }
        // (group starts of another length are rebuilt from the pairs before use)
        if self.group_start.len() == cand + 1
            && !starts_fit(&self.group_start, cand, self.pairs.len())
        {
            return Err("its candidate pairs' group starts do not fit the pairs".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::starts_fit;

    #[test]
    fn group_starts_fit_only_from_zero_rising_to_the_length() {
        assert!(starts_fit(&[0, 2, 2, 5], 3, 5));
        assert!(starts_fit(&[0], 0, 0));
        assert!(!starts_fit(&[0, 3, 2, 5], 3, 5));
        assert!(!starts_fit(&[1, 2, 2, 5], 3, 5));
        assert!(!starts_fit(&[0, 2, 5], 3, 5));
        assert!(!starts_fit(&[0, 2, 2, 6], 3, 5));
    }
}
