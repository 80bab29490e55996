//! The boundary of the union of a composite's members, with ownership tags, built once per
//! composite state and shared by every exclusion.
//!
//! Every member edge is split at its crossings with other members' edges. A piece between two
//! consecutive cuts lies either outside every other member (then it is on the boundary of the
//! union of any subset that contains its own member) or inside some others. The piece is on the
//! boundary of the union of the members whose owner is not `k` exactly when its own owner is not
//! `k` and every member covering it has owner `k`. So each piece keeps one tag: `Free` (covered
//! by nobody) or `Single(o)` (covered only by members of owner `o`); pieces covered by two owners
//! are never on the boundary of a one-owner-excluded union and are dropped. One build answers
//! the composite at every time `k` (Eq. (2.2)'s `phi[k]`), with no union per `k`.
//!
//! Degenerate input (collinear overlapping edges of two members, three edges through one
//! point) is a measure-zero case that this classification does not resolve exactly; random
//! poses never produce it.

use super::frame::{closest_on_segment, segment_crossing, Frame};
use crate::geometry::bvh::{Aabb, Bvh};
use nalgebra::Point2;

pub(crate) const NO_EDGE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cover {
    Free,
    Single(usize),
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    pub a: Point2<f64>,
    pub b: Point2<f64>,
    /// Global edge index (into `Frame::edges`) the piece lies on.
    pub edge: u32,
    /// Edge parameters of the piece's ends.
    pub t0: f64,
    pub t1: f64,
    /// The edge (global index) crossing at the piece's start / end, or `NO_EDGE` when the end
    /// is the edge's own vertex.
    pub start_cross: u32,
    pub end_cross: u32,
    pub cover: Cover,
    pub owner: usize,
}

impl Piece {
    #[inline]
    fn active(&self, exclude: Option<usize>) -> bool {
        match exclude {
            None => self.cover == Cover::Free,
            Some(k) => {
                self.owner != k && (self.cover == Cover::Free || self.cover == Cover::Single(k))
            }
        }
    }
}

pub(crate) struct Boundary {
    pub pieces: Vec<Piece>,
    bvh: Bvh,
}

impl Boundary {
    pub fn build(frame: &Frame) -> Self {
        let mut pieces = Vec::with_capacity(frame.edges.len() * 2);
        let mut cuts: Vec<(f64, u32)> = Vec::with_capacity(16);
        for (g, e) in frame.edges.iter().enumerate() {
            cuts.clear();
            cuts.push((0.0, NO_EDGE));
            let own = e.member;
            frame
                .edge_bvh
                .for_each_overlapping(&Aabb::of_segment(&e.a, &e.b), |h| {
                    let o = &frame.edges[h as usize];
                    if o.member != own {
                        if let Some((t, _)) = segment_crossing(&e.a, &e.b, &o.a, &o.b) {
                            cuts.push((t, h));
                        }
                    }
                });
            cuts.push((1.0, NO_EDGE));
            cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
            let owner = frame.owners[own as usize];
            for w in cuts.windows(2) {
                let ((t0, s), (t1, f)) = (w[0], w[1]);
                if t1 <= t0 {
                    continue;
                }
                let tm = 0.5 * (t0 + t1);
                let mid = e.a + (e.b - e.a) * tm;
                // None: uncovered so far; Some(Some(o)): covered by owner o only; Some(None): by
                // two or more owners.
                let mut tag: Option<Option<usize>> = None;
                frame.covers(&mid, own as usize, |j| {
                    let oj = frame.owners[j];
                    tag = match tag {
                        None => Some(Some(oj)),
                        Some(Some(o)) if o == oj => Some(Some(o)),
                        _ => Some(None),
                    };
                });
                let cover = match tag {
                    None => Cover::Free,
                    // Covered by its own owner's other members: never on a boundary.
                    Some(Some(o)) if o == owner => continue,
                    Some(Some(o)) => Cover::Single(o),
                    Some(None) => continue,
                };
                pieces.push(Piece {
                    a: e.a + (e.b - e.a) * t0,
                    b: e.a + (e.b - e.a) * t1,
                    edge: g as u32,
                    t0,
                    t1,
                    start_cross: s,
                    end_cross: f,
                    cover,
                    owner,
                });
            }
        }
        let boxes: Vec<Aabb> = pieces
            .iter()
            .map(|p| Aabb::of_segment(&p.a, &p.b))
            .collect();
        Self {
            bvh: Bvh::build(&boxes),
            pieces,
        }
    }

    /// The nearest piece on the boundary of the union of members whose owner is not `exclude`:
    /// `(squared distance, piece index, parameter along the piece)`.
    pub fn nearest(&self, p: &Point2<f64>, exclude: Option<usize>) -> Option<(f64, usize, f64)> {
        let mut found = None;
        self.bvh.nearest(p, f64::INFINITY, |i, best| {
            let pc = &self.pieces[i as usize];
            if !pc.active(exclude) {
                return best;
            }
            let (d2, s) = closest_on_segment(p, &pc.a, &pc.b);
            if d2 < best {
                found = Some((d2, i as usize, s));
                d2
            } else {
                best
            }
        });
        found
    }
}
