//! The work arrays of [`super::factorize_in`], kept between factorizations so that a sequence
//! of them (Ipopt's `ma27bd_` once per iteration) grows them to the largest size it needs
//! once and then allocates nothing: the front, the index maps, the contribution blocks
//! waiting for their parents and the factors themselves. Before, each factorization allocated
//! and freed them; the allocator handed the large ones back to the kernel and the next
//! factorization faulted them in again (docs/benchmarks.md).

use super::{Factors, NONE};

/// Contribution blocks waiting for their parents, on two stacks (rows and packed lower
/// triangles) in the order they were made. A parent takes its children's blocks and frees
/// them; the stacks shrink from their top over freed blocks, so in a postordered tree (the
/// fill-reducing orders') they are used as a stack, and otherwise a freed block below a live
/// one waits until the live one is freed. The space is kept for the next factorization.
#[derive(Debug, Default)]
pub(super) struct Blocks {
    /// The blocks, in the order they were pushed.
    list: Vec<Block>,
    /// Rows of the blocks (positions; each block's first `delayed` are pivots passed up).
    rows: Vec<usize>,
    /// Lower triangles of the blocks, packed by columns (column `j` of an `m`-row block holds
    /// rows `j..m`).
    values: Vec<f64>,
    /// First and last block waiting for each supernode ([`NONE`]: none), linked by
    /// [`Block::next`] in the order they were pushed.
    head: Vec<usize>,
    tail: Vec<usize>,
}

/// One contribution block.
#[derive(Debug, Clone, Copy)]
struct Block {
    rows_at: usize,
    m: usize,
    delayed: usize,
    values_at: usize,
    next: usize,
    alive: bool,
}

/// A contribution block as its parent reads it: its rows (the first `delayed` are pivots passed
/// up) and its lower triangle packed by columns.
pub(super) struct BlockRef<'a> {
    pub(super) rows: &'a [usize],
    pub(super) delayed: usize,
    pub(super) values: &'a [f64],
}

impl Blocks {
    /// Empties the stacks for a factorization with `supernodes` supernodes (keeps the space).
    pub(super) fn reset(&mut self, supernodes: usize) {
        self.list.clear();
        self.rows.clear();
        self.values.clear();
        self.head.clear();
        self.head.resize(supernodes, NONE);
        self.tail.clear();
        self.tail.resize(supernodes, NONE);
    }

    /// Pushes the block of the front `front` (`f` rows, column-major lower triangle) below its
    /// `e` eliminated columns, with rows `rows` (`f - e` of them, the first `delayed` passed up),
    /// for the supernode `parent`.
    pub(super) fn push(
        &mut self,
        parent: usize,
        rows: &[usize],
        delayed: usize,
        front: &[f64],
        f: usize,
        e: usize,
    ) {
        let at = self.list.len();
        self.list.push(Block {
            rows_at: self.rows.len(),
            m: rows.len(),
            delayed,
            values_at: self.values.len(),
            next: NONE,
            alive: true,
        });
        self.rows.extend_from_slice(rows);
        for c in e..f {
            self.values
                .extend_from_slice(&front[c + c * f..(c + 1) * f]);
        }
        match self.tail[parent] {
            NONE => self.head[parent] = at,
            t => self.list[t].next = at,
        }
        self.tail[parent] = at;
    }

    /// The first block waiting for the supernode `s`, as an index for [`Blocks::get`] and
    /// [`Blocks::next`] ([`NONE`]: none).
    pub(super) fn first(&self, s: usize) -> usize {
        self.head[s]
    }

    /// The block after `b` waiting for the same supernode.
    pub(super) fn next(&self, b: usize) -> usize {
        self.list[b].next
    }

    /// The block `b`.
    pub(super) fn get(&self, b: usize) -> BlockRef<'_> {
        let k = self.list[b];
        BlockRef {
            rows: &self.rows[k.rows_at..k.rows_at + k.m],
            delayed: k.delayed,
            values: &self.values[k.values_at..k.values_at + k.m * (k.m + 1) / 2],
        }
    }

    /// Frees the blocks waiting for the supernode `s` (its front has assembled them).
    pub(super) fn free(&mut self, s: usize) {
        let mut b = self.head[s];
        while b != NONE {
            self.list[b].alive = false;
            b = self.list[b].next;
        }
        (self.head[s], self.tail[s]) = (NONE, NONE);
        while let Some(k) = self.list.last().filter(|k| !k.alive).copied() {
            self.list.pop();
            self.rows.truncate(k.rows_at);
            self.values.truncate(k.values_at);
        }
    }
}

/// The work arrays of [`super::factorize_in`] and the factors it wrote last.
#[derive(Debug, Default)]
pub struct Workspace {
    /// Supernode of each position.
    pub(super) supernode: Vec<usize>,
    /// First position of each supernode, then `n`.
    pub(super) first: Vec<usize>,
    /// Row of each position in the current front ([`NONE`] outside it).
    pub(super) local: Vec<usize>,
    /// Times each position was delayed so far.
    pub(super) delays: Vec<u8>,
    /// Rows of the current front.
    pub(super) rows: Vec<usize>,
    /// The current front, column-major.
    pub(super) front: Vec<f64>,
    /// Pivot kinds of the current front.
    pub(super) kinds: Vec<i32>,
    /// Contribution blocks waiting for their parents.
    pub(super) blocks: Blocks,
    /// The front's row of each row of the contribution block being assembled.
    pub(super) map: Vec<usize>,
    /// The factors of the last factorization.
    pub(super) factors: Factors,
}

impl Workspace {
    /// An empty workspace (nothing allocated until the first factorization).
    pub fn new() -> Self {
        Self::default()
    }

    /// The factors of the last successful [`super::factorize_in`] with this workspace (not
    /// meaningful after one that stopped).
    pub fn factors(&self) -> &Factors {
        &self.factors
    }

    /// Takes the factors out, leaving an empty pair.
    pub fn take_factors(&mut self) -> Factors {
        std::mem::take(&mut self.factors)
    }

    /// Reals held by the work arrays and factors (their capacities), for tests and
    /// measurements.
    pub fn reals_held(&self) -> usize {
        self.front.capacity() + self.blocks.values.capacity() + self.factors.reals.capacity()
    }
}
