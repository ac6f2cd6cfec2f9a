//! Whether a digraph has a directed spanning tree: an agent whose state
//! every other agent hears, directly or along a chain of listeners.
//!
//! For switching directed graphs this, of the union (integral) graph, is
//! the connectivity that consensus needs (Moreau 2005; Ren and Beard
//! 2005). Weak connectivity is not enough: if agent 1 listens to agents 0
//! and 2 and they listen to no one, the graph is weakly connected, but 0
//! and 2 keep their states and never agree.
//!
//! Found in `O(n + m)`: search from each agent not yet reached, in order;
//! the agent that starts the last search is a root if any agent is (a root
//! reached by an earlier search would have reached it too), and one more
//! search from it decides.

use crate::graph::{mark_reachable, Graph};

/// An agent every agent hears along edges `(i, j)` (`i` listens to `j`),
/// if there is one: the root of a directed spanning tree. For an
/// undirected graph, any agent exactly when the graph is connected.
pub(crate) fn root(g: &Graph) -> Option<usize> {
    let n = g.n();
    if n == 0 {
        return None;
    }
    // Row `j`: the agents that listen to `j`.
    let heard_by = g.adjacency().transpose();
    let mut seen = vec![false; n];
    let mut last = 0;
    for v in 0..n {
        if !seen[v] {
            mark_reachable(&heard_by, v, &mut seen);
            last = v;
        }
    }
    seen.fill(false);
    mark_reachable(&heard_by, last, &mut seen);
    seen.iter().all(|&s| s).then_some(last)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The roots by brute force: agents every agent reaches by listening.
    fn roots(g: &Graph) -> Vec<usize> {
        (0..g.n())
            .filter(|&r| {
                let mut seen = vec![false; g.n()];
                mark_reachable(&g.adjacency().transpose(), r, &mut seen);
                seen.iter().all(|&s| s)
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_small_digraphs() {
        // Every digraph on 4 agents whose edges are a subset of these 7.
        let pool = [(0, 1), (1, 0), (1, 2), (2, 3), (3, 2), (0, 3), (2, 0)];
        for mask in 0u32..(1 << pool.len()) {
            let edges: Vec<_> = pool
                .iter()
                .enumerate()
                .filter(|(k, _)| mask >> k & 1 == 1)
                .map(|(_, &(i, j))| (i, j, 1.0))
                .collect();
            let g = Graph::from_edges(4, &edges, true).unwrap();
            let want = roots(&g);
            match root(&g) {
                Some(r) => assert!(want.contains(&r), "{edges:?}"),
                None => assert!(want.is_empty(), "{edges:?}"),
            }
        }
    }
}
