//! Node tables for linear interpolation stored as **pairs of neighbouring
//! nodes** in one `u64` (issue 13): interpolating between nodes `j` and
//! `j + 1` then takes one 64-bit load instead of two 32-bit loads, so a
//! vectorised lane loop issues one gather per lane (and no `j + 1` index
//! vector) where it issued two. The values are the nodes' own bits, so
//! results are identical to two separate loads.

/// Interpolation nodes `v[0 ..= n]` as the pairs `(v[j], v[j + 1])`, `j < n`.
#[derive(Clone, Debug)]
pub struct NodePairs {
    first: f32,
    pairs: Vec<u64>,
}

impl NodePairs {
    /// The pairs of `nodes` (at least two).
    pub fn new(nodes: &[f32]) -> Self {
        assert!(nodes.len() >= 2, "an interpolation table needs two nodes");
        NodePairs {
            first: nodes[0],
            pairs: nodes
                .windows(2)
                .map(|w| w[0].to_bits() as u64 | (w[1].to_bits() as u64) << 32)
                .collect(),
        }
    }

    /// The largest valid interval index (`nodes − 2`).
    #[inline(always)]
    pub fn last(&self) -> usize {
        self.pairs.len() - 1
    }

    /// The first node.
    #[inline(always)]
    pub fn first(&self) -> f32 {
        self.first
    }

    /// Nodes `j` and `j + 1`, for `j ≤ last()` (clamped to it, without a
    /// bounds check that would keep the loads from vectorising).
    #[inline(always)]
    pub fn pair(&self, j: usize) -> (f32, f32) {
        let j = j.min(self.last());
        // SAFETY: j ≤ last = len − 1.
        let p = unsafe { *self.pairs.get_unchecked(j) };
        (f32::from_bits(p as u32), f32::from_bits((p >> 32) as u32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_the_neighbouring_nodes_and_clamp() {
        let v = [0.5f32, -1.0, f32::MAX, 3.25, f32::MIN_POSITIVE];
        let t = NodePairs::new(&v);
        assert_eq!((t.last(), t.first()), (3, 0.5));
        for j in 0..4 {
            let (a, b) = t.pair(j);
            assert_eq!(
                (a.to_bits(), b.to_bits()),
                (v[j].to_bits(), v[j + 1].to_bits())
            );
        }
        assert_eq!(t.pair(99), (3.25, f32::MIN_POSITIVE));
    }
}
