//! The analysis of a pattern in its pivot order: elimination tree, column counts, supernodes
//! (fundamental, then amalgamated) and the space and work of the factorization without delays.

use super::{HEADER, NONE};

/// Default `nemin` of [`analyse`]: two neighbouring supernodes of a chain are merged while both
/// have fewer columns than this. On the contact KKT matrices almost every fundamental
/// supernode is one column, and the work per front (assembly, the contribution block handed
/// to the parent) dominated the factorization; merging trades that for some explicit zeros in
/// the merged fronts (docs/benchmarks.md). The value is MA57's default `NEMIN` (16).
pub const NEMIN: usize = 16;

/// What [`analyse`] finds of a pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Elimination-tree parent of each position ([`NONE`] for a root).
    pub parent: Vec<usize>,
    /// Whether each position starts a supernode.
    pub starts: Vec<bool>,
    /// Reals the factors take when no pivot is delayed.
    pub reals: usize,
    /// Integers the factors take when no pivot is delayed.
    pub ints: usize,
    /// Largest front, rows.
    pub max_front: usize,
    /// Operations (multiply-adds) of the factorization without delays.
    pub ops: f64,
}

/// Elimination tree, column counts and supernodes of the symmetric pattern given by `adj[k]`:
/// the positions adjacent to position `k` (either side of the diagonal, any order, duplicates
/// allowed). The supernodes are the fundamental ones, with position `k` also kept in the
/// supernode of `k - 1` when `joined[k]` (a 2 × 2 pivot candidate of [`super::ordering`];
/// `k - 1` must be adjacent to `k`, so that `k` is its parent). `joined` may be empty. Then
/// neighbouring supernodes of a chain are amalgamated while both have fewer than `nemin`
/// columns (node amalgamation, below; `nemin <= 1` keeps the fundamental supernodes).
pub fn analyse(adj: &[Vec<usize>], joined: &[bool], nemin: usize) -> Analysis {
    let n = adj.len();
    // Liu's algorithm with path compression through `ancestor`.
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for (k, neighbours) in adj.iter().enumerate() {
        for &i0 in neighbours {
            let mut i = i0;
            while i < k && i != NONE {
                let next = ancestor[i];
                ancestor[i] = k;
                if next == NONE {
                    parent[i] = k;
                }
                i = next;
            }
        }
    }
    // Column counts of L (below the diagonal) by the row-subtree marking: row k of L holds the
    // positions reached from each j < k adjacent to k, walking up the tree until a node
    // already marked for k.
    let mut count = vec![0usize; n];
    let mut mark = vec![NONE; n];
    for k in 0..n {
        mark[k] = k;
        for &j0 in &adj[k] {
            let mut j = j0;
            while j < k && mark[j] != k {
                count[j] += 1;
                mark[j] = k;
                j = parent[j];
            }
        }
    }
    let mut children = vec![0usize; n];
    for &p in &parent {
        if p != NONE {
            children[p] += 1;
        }
    }
    let mut starts = vec![true; n];
    for k in 1..n {
        let fundamental = children[k] == 1 && count[k] + 1 == count[k - 1];
        let pair = joined.get(k).copied().unwrap_or(false);
        starts[k] = !(parent[k - 1] == k && (fundamental || pair));
    }
    amalgamate(&parent, &mut starts, nemin);
    let (mut reals, mut ints, mut max_front, mut ops) = (0usize, HEADER, 0usize, 0.0);
    let mut k = 0;
    while k < n {
        let mut end = k + 1;
        while end < n && !starts[end] {
            end += 1;
        }
        // The front: the supernode's columns and the rows below its last column (the rows of
        // each earlier column below the next one are among those, by the tree's property).
        let front = (end - k) + count[end - 1];
        max_front = max_front.max(front);
        ints += 2 + front + (end - k);
        for c in 0..end - k {
            let below = (front - c - 1) as f64;
            reals += front - c;
            ops += below * (below + 1.0) / 2.0;
        }
        k = end;
    }
    Analysis {
        parent,
        starts,
        reals,
        ints,
        max_front,
        ops,
    }
}

/// Node amalgamation (Duff & Reid 1983, the `NEMIN` rule of MA27/MA57): the supernode `[b, c)`
/// joins the one before it, `[a, b)`, when the last column of `[a, b)` has `b` as its parent
/// (the two form a chain, so the merged front's rows are the first one's: no row is added
/// below the merged columns, only zeros inside their diagonal block) and both have fewer
/// than `nemin` columns; `[a, b)` counts its earlier merges.
fn amalgamate(parent: &[usize], starts: &mut [bool], nemin: usize) {
    let n = starts.len();
    if nemin <= 1 || n == 0 {
        return;
    }
    let fundamental: Vec<usize> = (0..n).filter(|&k| starts[k]).chain([n]).collect();
    let mut lo = 0;
    for w in fundamental.windows(2).skip(1) {
        let (b, c) = (w[0], w[1]);
        if parent[b - 1] == b && b - lo < nemin && c - b < nemin {
            starts[b] = false;
        } else {
            lo = b;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of a tridiagonal matrix: a chain whose fundamental supernodes are each one
    /// column but the last two (column n-2's structure is column n-1 only, nested).
    fn tridiagonal(n: usize) -> Vec<Vec<usize>> {
        (0..n)
            .map(|k| {
                let mut v = Vec::new();
                if k > 0 {
                    v.push(k - 1);
                }
                if k + 1 < n {
                    v.push(k + 1);
                }
                v
            })
            .collect()
    }

    fn widths(starts: &[bool]) -> Vec<usize> {
        let s: Vec<usize> = (0..starts.len())
            .filter(|&k| starts[k])
            .chain([starts.len()])
            .collect();
        s.windows(2).map(|w| w[1] - w[0]).collect()
    }

    #[test]
    fn chain_is_merged_in_groups_below_nemin() {
        let adj = tridiagonal(40);
        let fundamental = analyse(&adj, &[], 1);
        let merged = analyse(&adj, &[], 4);
        assert_eq!(fundamental.parent, merged.parent);
        assert!(widths(&fundamental.starts).iter().all(|&w| w <= 2));
        // Every merged supernode but the last has at least nemin - 1 columns, and at most
        // 2 (nemin - 1).
        let w = widths(&merged.starts);
        assert!(w.len() < widths(&fundamental.starts).len());
        assert!(
            w[..w.len() - 1].iter().all(|&x| (3..=6).contains(&x)),
            "{w:?}"
        );
        assert_eq!(w.iter().sum::<usize>(), 40);
        // A chain's merged front adds zeros inside the diagonal block only: more reals, the
        // same largest front plus the merged columns.
        assert!(merged.reals >= fundamental.reals);
        assert!(merged.max_front <= 2 * 3 + 1);
    }

    #[test]
    fn no_merge_across_a_branch() {
        // Two independent diagonal blocks: two roots, never merged whatever nemin.
        let mut adj = tridiagonal(6);
        adj[2].retain(|&v| v != 3);
        adj[3].retain(|&v| v != 2);
        let an = analyse(&adj, &[], 100);
        assert_eq!(an.parent[2], NONE);
        assert!(an.starts[3]);
        assert!(!an.starts[1] && !an.starts[4]);
    }
}
