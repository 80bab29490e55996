//! A pivot order that uses the values: rows whose diagonal is small against their column are
//! matched with a neighbour into a 2 × 2 pivot candidate, each pair is compressed into one
//! node, the compressed graph is ordered with AMD and the pairs are expanded next to each
//! other, to be eliminated in one front (the idea of Duff & Pralet 2005, "Strategies for
//! scaling and pivoting for sparse symmetric indefinite problems"; here with a greedy matching
//! instead of a maximum weighted one).
//!
//! On Ipopt's augmented KKT matrix the rows of the equality constraints (and of the inequality
//! constraints, until their slack is eliminated) have a zero or tiny diagonal, `-δ_c` or
//! `-δ_d`. AMD on the pattern alone may place such a row where it is eliminated before any of
//! its neighbours: its 1 × 1 pivot fails the threshold test and it is delayed up the tree,
//! where the delays pile up. Paired with its largest neighbour it forms a 2 × 2 pivot
//! `[d_i a; a d_j]` whose determinant is about `-a²`.

/// A row's diagonal is small, and the row a candidate for a pair, when
/// `|a_ii| < SMALL_DIAGONAL · max_j |a_ij|`.
pub const SMALL_DIAGONAL: f64 = 1e-2;

/// The symmetric matrix in variables: per variable its diagonal and its neighbours with the
/// values of the entries to them (duplicates summed, either triangle given).
pub struct Graph {
    /// Diagonal of each variable.
    pub diagonal: Vec<f64>,
    /// Column starts into `neighbour` and `value`, `n + 1`.
    pub start: Vec<usize>,
    /// Neighbours (sorted within a column, no duplicates, no diagonal).
    pub neighbour: Vec<usize>,
    /// Values of the off-diagonal entries.
    pub value: Vec<f64>,
}

impl Graph {
    /// Builds the graph from entries `(i, j, v)` (0-based variables, in range).
    pub fn new(n: usize, entries: impl Iterator<Item = (usize, usize, f64)>) -> Self {
        let mut diagonal = vec![0.0; n];
        let mut pairs = Vec::new();
        for (i, j, v) in entries {
            if i == j {
                diagonal[i] += v;
            } else {
                pairs.push((i, j, v));
                pairs.push((j, i, v));
            }
        }
        pairs.sort_unstable_by_key(|&(c, r, _)| (c, r));
        let mut start = vec![0usize; n + 1];
        let (mut neighbour, mut value): (Vec<usize>, Vec<f64>) = (Vec::new(), Vec::new());
        let mut last = (usize::MAX, usize::MAX);
        for (c, r, v) in pairs {
            if (c, r) == last {
                *value.last_mut().expect("a previous entry") += v;
            } else {
                start[c + 1] += 1;
                neighbour.push(r);
                value.push(v);
                last = (c, r);
            }
        }
        for j in 0..n {
            start[j + 1] += start[j];
        }
        Graph {
            diagonal,
            start,
            neighbour,
            value,
        }
    }

    fn n(&self) -> usize {
        self.diagonal.len()
    }

    fn column(&self, j: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.start[j]..self.start[j + 1];
        self.neighbour[r.clone()]
            .iter()
            .copied()
            .zip(self.value[r].iter().copied())
    }
}

/// The matched pairs: `mate[i]` is the variable paired with `i`, or `None`. A row with a small
/// diagonal (see [`SMALL_DIAGONAL`]) is paired, fewest neighbours first, with the unmatched
/// neighbour `j` that maximizes `a_ij² / (max_k |a_ik| · max_k |a_jk|)` (the 2 × 2 block's
/// determinant against its columns when `a_ii ≈ 0`), among those with a nonzero entry.
pub fn match_small_diagonals(g: &Graph) -> Vec<Option<usize>> {
    let n = g.n();
    let col_max: Vec<f64> = (0..n)
        .map(|j| {
            g.column(j)
                .fold(g.diagonal[j].abs(), |m, (_, v)| m.max(v.abs()))
        })
        .collect();
    let mut small: Vec<usize> = (0..n)
        .filter(|&i| {
            let off = g.column(i).fold(0.0_f64, |m, (_, v)| m.max(v.abs()));
            off > 0.0 && g.diagonal[i].abs() < SMALL_DIAGONAL * off
        })
        .collect();
    small.sort_by_key(|&i| (g.start[i + 1] - g.start[i], i));
    let mut mate = vec![None; n];
    for i in small {
        if mate[i].is_some() {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for (j, v) in g.column(i) {
            if mate[j].is_some() || v == 0.0 {
                continue;
            }
            let score = v * v / (col_max[i] * col_max[j]);
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((j, score));
            }
        }
        if let Some((j, _)) = best {
            mate[i] = Some(j);
            mate[j] = Some(i);
        }
    }
    mate
}

/// A pivot order: `position[v]` of each variable, and `joined[k]` (by position) when position
/// `k` is the second row of a pair whose first is `k - 1`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Order {
    /// Position of each variable.
    pub position: Vec<usize>,
    /// Whether each position continues the pair begun at the position before.
    pub joined: Vec<bool>,
}

/// The order of the compressed graph (one node per pair or unmatched variable) by AMD,
/// expanded with each pair's small-diagonal row first. Falls back to the identity on the
/// compressed nodes when AMD refuses the graph (it cannot for a well-formed one).
pub fn matched_order(g: &Graph, mate: &[Option<usize>]) -> Order {
    let n = g.n();
    // Compressed nodes: each variable's node; a pair's node is numbered at its first member.
    let mut node = vec![usize::MAX; n];
    let mut members: Vec<[usize; 2]> = Vec::new();
    for v in 0..n {
        if node[v] != usize::MAX {
            continue;
        }
        node[v] = members.len();
        match mate[v] {
            Some(w) => {
                node[w] = members.len();
                // The small-diagonal row first: the one whose diagonal is smaller against
                // the entry that pairs them.
                let first = if g.diagonal[v].abs() <= g.diagonal[w].abs() {
                    [v, w]
                } else {
                    [w, v]
                };
                members.push(first);
            }
            None => members.push([v, usize::MAX]),
        }
    }
    let nc = members.len();
    let mut ap = vec![0usize; nc + 1];
    let mut ai = Vec::new();
    let mut seen = vec![usize::MAX; nc];
    for (c, m) in members.iter().enumerate() {
        seen[c] = c;
        for &v in m.iter().filter(|&&v| v != usize::MAX) {
            for (w, _) in g.column(v) {
                let d = node[w];
                if seen[d] != c {
                    seen[d] = c;
                    ai.push(d);
                }
            }
        }
        ap[c + 1] = ai.len();
        ai[ap[c]..].sort_unstable();
    }
    let compressed = amd::order(nc, &ap, &ai, &amd::Control::default())
        .map(|(p, _, _)| p)
        .unwrap_or_else(|_| (0..nc).collect());
    let mut position = vec![0usize; n];
    let mut joined = vec![false; n];
    let mut k = 0;
    for &c in &compressed {
        let [a, b] = members[c];
        position[a] = k;
        k += 1;
        if b != usize::MAX {
            position[b] = k;
            joined[k] = true;
            k += 1;
        }
    }
    Order { position, joined }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[H Jᵀ; J 0]` with H = diag(2, 3, 4) and J = [1 1 0; 0 1 1].
    fn kkt() -> Graph {
        let mut e = vec![(0, 0, 2.0), (1, 1, 3.0), (2, 2, 4.0)];
        e.extend([(3, 0, 1.0), (3, 1, 1.0), (4, 1, 1.0), (4, 2, 1.0)]);
        Graph::new(5, e.into_iter())
    }

    #[test]
    fn zero_diagonal_rows_are_paired_with_a_neighbour() {
        let g = kkt();
        let mate = match_small_diagonals(&g);
        for c in [3, 4] {
            let v = mate[c].expect("a constraint row is paired");
            assert!(v < 3, "paired with a variable");
            assert_eq!(mate[v], Some(c));
        }
        assert_eq!(mate.iter().filter(|m| m.is_some()).count(), 4);
    }

    #[test]
    fn pairs_are_adjacent_and_small_diagonal_first() {
        let g = kkt();
        let mate = match_small_diagonals(&g);
        let o = matched_order(&g, &mate);
        let mut seen = [false; 5];
        for &p in &o.position {
            assert!(!seen[p], "a permutation");
            seen[p] = true;
        }
        for c in [3, 4] {
            let v = mate[c].unwrap();
            assert_eq!(o.position[v], o.position[c] + 1);
            assert!(o.joined[o.position[v]]);
        }
        assert_eq!(o.joined.iter().filter(|&&j| j).count(), 2);
    }

    #[test]
    fn duplicates_are_summed_and_cancelling_entries_not_matched() {
        // Entry (1, 0) given twice, summing to 0: row 0 has no usable neighbour.
        let g = Graph::new(2, [(1, 0, 1.0), (0, 1, -1.0), (1, 1, 1.0)].into_iter());
        assert_eq!(g.value, vec![0.0, 0.0]);
        assert_eq!(match_small_diagonals(&g), vec![None, None]);
    }
}
