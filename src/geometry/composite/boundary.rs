//! The boundary of the union of a composite's members, with ownership tags, built once per
//! composite state and shared by every exclusion.
//!
//! Every member edge is split at its crossings with other members' edges. A piece between two
//! consecutive cuts has its outer side either uncovered by every other member (then it is on the
//! boundary of the union of any subset that contains its own member) or covered by some others.
//! The piece is on the boundary of the union of the members whose owner is not `k` exactly when
//! its own owner is not `k` and every member covering its outer side has owner `k`. So each
//! piece keeps one tag: `Free` (covered by nobody) or `Single(o)` (covered only by members of
//! owner `o`); pieces covered by two owners are never on the boundary of a one-owner-excluded
//! union and are dropped. One build answers the composite at every time `k` (Eq. (2.2)'s
//! `phi[k]`), with no union per `k`.
//!
//! Degenerate layouts (coincident members, collinear overlapping edges, touching vertices, three
//! edges through one point), within the frame's touch tolerance: an edge touching another
//! member's boundary is also cut at the other members' vertices on it and its pieces are
//! classified directly ([`Frame::covers_outward`]): a member with the piece's midpoint on its
//! boundary covers the piece's outer side only along an edge running the other way (abutting
//! members), not along one running the same way (coincident or collinear overlapping edges,
//! whose pieces all stay on the boundary). The walk, exact for proper crossings, handles the
//! other edges.

use super::frame::{closest_on_segment, meet, Frame, Meeting, WorldEdge};
use super::smooth::Window;
use crate::geometry::bvh::{Aabb, Bvh};
use crate::geometry::polygon::cross;
use nalgebra::Point2;

pub(crate) const NO_EDGE: u32 = u32::MAX;

/// A cut along an edge: `(parameter, global index of the other edge, proper crossing)`.
type Cut = (f64, u32, bool);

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
    /// The stretch of edge `e` (global index `g`) between parameters `start.0` and `end.0`,
    /// each with the edge crossing there (`NO_EDGE` at the edge's own vertices).
    fn on_edge(
        e: &WorldEdge,
        g: usize,
        start: (f64, u32),
        end: (f64, u32),
        cover: Cover,
        owner: usize,
    ) -> Self {
        let r = e.b - e.a;
        Piece {
            a: e.a + r * start.0,
            b: e.a + r * end.0,
            edge: g as u32,
            t0: start.0,
            t1: end.0,
            start_cross: start.1,
            end_cross: end.1,
            cover,
            owner,
        }
    }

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

/// The set of members covering the current point of a walk along an edge, with what `tag`
/// needs kept up to date in O(1) per change: when every member of an owner overlaps every other
/// (a wall translating through all snapshots) the set holds O(N) members, and scanning it per
/// crossing or per piece made the build O(N^3).
struct CoverSet {
    /// The covering members, in no order.
    list: Vec<u32>,
    /// `pos[m]`: index of member `m` in `list`, or `u32::MAX`.
    pos: Vec<u32>,
    /// Dense owner index of each member (owners are arbitrary tags).
    dense: Vec<u32>,
    /// Dense index to owner tag.
    owner_of: Vec<usize>,
    /// Covering members per dense owner.
    per_owner: Vec<u32>,
    /// Number of owners with a covering member.
    distinct: u32,
    /// Sum of the covering members' dense owners (the owner itself when `distinct == 1`).
    dense_sum: u64,
}

impl CoverSet {
    fn new(frame: &Frame) -> Self {
        let mut owner_of = frame.owners.clone();
        owner_of.sort_unstable();
        owner_of.dedup();
        let dense = frame
            .owners
            .iter()
            .map(|o| owner_of.binary_search(o).unwrap_or(0) as u32)
            .collect();
        Self {
            list: Vec::with_capacity(16),
            pos: vec![u32::MAX; frame.owners.len()],
            dense,
            per_owner: vec![0; owner_of.len()],
            owner_of,
            distinct: 0,
            dense_sum: 0,
        }
    }

    fn len(&self) -> usize {
        self.list.len()
    }

    fn contains(&self, m: u32) -> bool {
        self.pos[m as usize] != u32::MAX
    }

    /// Adds `m`; false when it was already in.
    fn insert(&mut self, m: u32) -> bool {
        if self.contains(m) {
            return false;
        }
        self.pos[m as usize] = self.list.len() as u32;
        self.list.push(m);
        let d = self.dense[m as usize];
        if self.per_owner[d as usize] == 0 {
            self.distinct += 1;
        }
        self.per_owner[d as usize] += 1;
        self.dense_sum += u64::from(d);
        true
    }

    /// Removes `m`; false when it was not in.
    fn remove(&mut self, m: u32) -> bool {
        let i = self.pos[m as usize];
        if i == u32::MAX {
            return false;
        }
        self.list.swap_remove(i as usize);
        if let Some(&moved) = self.list.get(i as usize) {
            self.pos[moved as usize] = i;
        }
        self.pos[m as usize] = u32::MAX;
        let d = self.dense[m as usize];
        self.per_owner[d as usize] -= 1;
        if self.per_owner[d as usize] == 0 {
            self.distinct -= 1;
        }
        self.dense_sum -= u64::from(d);
        true
    }

    fn clear(&mut self) {
        while let Some(&m) = self.list.last() {
            self.remove(m);
        }
    }

    /// The tag of a stretch with this cover on an edge of owner `owner`, or `None` when the
    /// stretch can never be on a one-owner-excluded union's boundary (covered by two owners, or
    /// by another member of its own owner).
    fn tag(&self, owner: usize) -> Option<Cover> {
        match self.distinct {
            0 => Some(Cover::Free),
            1 => {
                let o = self.owner_of[(self.dense_sum / self.list.len() as u64) as usize];
                (o != owner).then_some(Cover::Single(o))
            }
            _ => None,
        }
    }
}

pub(crate) struct Boundary {
    pub pieces: Vec<Piece>,
    bvh: Bvh,
}

impl Boundary {
    pub fn build(frame: &Frame) -> Self {
        match Self::build_until(frame, &mut || false) {
            Some(b) => b,
            None => unreachable!("a poll that never stops stopped the build"),
        }
    }

    /// [`Boundary::build`], polling `stop` before each member edge: `None` as soon as it
    /// returns true. Where many members overlap without coinciding (collinear overlapping
    /// edges, vertices on other members' edges) each degenerate edge's pieces are classified
    /// directly, and the build grows about as the cube of the number of members.
    pub fn build_until(frame: &Frame, stop: &mut dyn FnMut() -> bool) -> Option<Self> {
        let mut pieces = Vec::with_capacity(frame.edges.len() * 2);
        let mut cuts: Vec<Cut> = Vec::with_capacity(32);
        let mut cover = CoverSet::new(frame);
        let mut end_cover: Vec<u32> = Vec::with_capacity(16);
        for m in 0..frame.owners.len() {
            let edges = frame.offsets[m]..frame.offsets[m + 1];
            let before = pieces.len();
            // Walk the member's loop: the cover at each edge's end is the next edge's start.
            // An edge that touches another member's boundary (shared or touching vertices,
            // collinear overlaps, concurrent crossings) has its pieces after each touching
            // point classified directly (see `classify_edge`); the walk then restarts from a
            // direct inside test at the next clean edge's start (which is no nearer than the
            // touch tolerance to any other member's boundary).
            let mut cover_valid = false;
            let mut first_clean = false;
            for g in edges.clone() {
                if stop() {
                    return None;
                }
                let degenerate = Self::crossings(frame, g, &mut cuts);
                if !degenerate {
                    if !cover_valid {
                        cover.clear();
                        frame.covers(&frame.edges[g].a, m, |j| {
                            cover.insert(j as u32);
                        });
                    }
                    let mark = pieces.len();
                    if Self::walk_edge(frame, g, &cuts, &mut cover, &mut pieces) {
                        cover_valid = true;
                        first_clean |= g == edges.start;
                        continue;
                    }
                    pieces.truncate(mark);
                }
                Self::classify_edge(frame, g, &cuts, &mut cover, &mut pieces, true);
                cover_valid = false;
            }
            let mut consistent = true;
            if cover_valid && first_clean {
                // Back at a clean vertex 0: the walk must agree with a direct inside test.
                end_cover.clear();
                frame.covers(&frame.edges[edges.start].a, m, |j| end_cover.push(j as u32));
                consistent =
                    end_cover.len() == cover.len() && end_cover.iter().all(|&j| cover.contains(j));
            }
            if !consistent {
                // The enter/leave bookkeeping disagreed with the direct inside test (rounding):
                // classify each piece directly.
                pieces.truncate(before);
                for g in edges {
                    Self::crossings(frame, g, &mut cuts);
                    Self::classify_edge(frame, g, &cuts, &mut cover, &mut pieces, false);
                }
            }
        }
        let boxes: Vec<Aabb> = pieces
            .iter()
            .map(|p| Aabb::of_segment(&p.a, &p.b))
            .collect();
        Some(Self {
            bvh: Bvh::build(&boxes),
            pieces,
        })
    }

    /// The crossings of edge `g` with other members' edges, sorted along `g`; true when the edge
    /// touches another member's boundary (see [`Meeting::Touching`]) or two crossings are within
    /// the touch tolerance of each other: the walk's enter/leave rule does not apply there, and
    /// `cuts` also holds where other members' vertices lie on the edge, each group of cuts
    /// within the tolerance of each other merged into one that is not a proper crossing, and
    /// none within the tolerance of the edge's start or end.
    fn crossings(frame: &Frame, g: usize, cuts: &mut Vec<Cut>) -> bool {
        let e = &frame.edges[g];
        let tol = frame.tol;
        cuts.clear();
        let mut degenerate = false;
        let mut query = Aabb::of_segment(&e.a, &e.b);
        query.lo -= nalgebra::Vector2::new(tol, tol);
        query.hi += nalgebra::Vector2::new(tol, tol);
        frame.edge_bvh.for_each_overlapping(&query, |h| {
            let o = &frame.edges[h as usize];
            if o.member == e.member {
                return;
            }
            match meet(e, o, tol) {
                Meeting::Apart => {}
                Meeting::Crossing(t) => cuts.push((t, h, true)),
                Meeting::Touching { cuts: ts } => {
                    degenerate = true;
                    cuts.extend(ts.iter().filter(|t| !t.is_nan()).map(|&t| (t, h, false)));
                }
            }
        });
        cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
        let te = tol / (e.b - e.a).norm();
        if !degenerate && cuts.windows(2).any(|w| w[1].0 - w[0].0 <= te) {
            degenerate = true;
        }
        if degenerate {
            // Chains of cuts with gaps within the tolerance form one touching point.
            let (mut kept, mut prev, mut at_start) = (0, 0.0, true);
            for i in 0..cuts.len() {
                let c = cuts[i];
                if c.0 - prev <= te {
                    if !at_start {
                        cuts[kept - 1].2 = false;
                    }
                } else {
                    at_start = false;
                    cuts[kept] = c;
                    kept += 1;
                }
                prev = c.0;
            }
            cuts.truncate(kept);
            while cuts.last().is_some_and(|c| c.0 >= 1.0 - te) {
                cuts.pop();
            }
        }
        degenerate
    }

    /// Enters or leaves the member of edge `h` at its proper crossing with an edge along `r`:
    /// crossing an edge of a counter-clockwise member from its right to its left enters it, the
    /// other way leaves it. False when that member was already entered / not entered.
    fn step(frame: &Frame, r: &nalgebra::Vector2<f64>, h: u32, cover: &mut CoverSet) -> bool {
        let o = &frame.edges[h as usize];
        if cross(&(o.b - o.a), r) > 0.0 {
            cover.insert(o.member)
        } else {
            cover.remove(o.member)
        }
    }

    /// Walks edge `g` through its sorted crossings (all proper), starting with `cover` (the
    /// members covering its start vertex) and leaving in it the members covering its end.
    /// Returns false when a crossing enters a member already entered or leaves one not entered.
    fn walk_edge(
        frame: &Frame,
        g: usize,
        cuts: &[Cut],
        cover: &mut CoverSet,
        pieces: &mut Vec<Piece>,
    ) -> bool {
        let e = &frame.edges[g];
        let own = e.member as usize;
        let owner = frame.owners[own];
        let r = e.b - e.a;
        let (mut t_prev, mut c_prev) = (0.0, NO_EDGE);
        for &(t, h, _) in cuts.iter().chain(std::iter::once(&(1.0, NO_EDGE, false))) {
            if t > t_prev {
                if let Some(tag) = cover.tag(owner) {
                    pieces.push(Piece::on_edge(e, g, (t_prev, c_prev), (t, h), tag, owner));
                }
            }
            if h != NO_EDGE && !Self::step(frame, &r, h, cover) {
                return false;
            }
            t_prev = t;
            c_prev = h;
        }
        true
    }

    /// Classifies the pieces of edge `g` by a direct test at the midpoint of which members
    /// cover its outer side ([`Frame::covers_outward`]: inside them, or on an edge of theirs
    /// running the other way): the first piece and every piece after a cut that is not a
    /// proper crossing; with `walk`, the cover is carried across proper crossings as in
    /// `walk_edge` (the only places where it changes between touching points), otherwise every
    /// piece is tested.
    fn classify_edge(
        frame: &Frame,
        g: usize,
        cuts: &[Cut],
        cover: &mut CoverSet,
        pieces: &mut Vec<Piece>,
        walk: bool,
    ) {
        let e = &frame.edges[g];
        let own = e.member as usize;
        let owner = frame.owners[own];
        let r = e.b - e.a;
        let (mut t_prev, mut c_prev) = (0.0, NO_EDGE);
        let mut valid = false;
        for &(t, h, proper) in cuts.iter().chain(std::iter::once(&(1.0, NO_EDGE, false))) {
            if t > t_prev {
                if !valid {
                    cover.clear();
                    frame.covers_outward(&(e.a + r * (0.5 * (t_prev + t))), &r, own, |j| {
                        cover.insert(j as u32);
                    });
                    valid = walk;
                }
                if let Some(tag) = cover.tag(owner) {
                    pieces.push(Piece::on_edge(e, g, (t_prev, c_prev), (t, h), tag, owner));
                }
            }
            if h != NO_EDGE {
                valid = valid && proper && Self::step(frame, &r, h, cover);
            }
            t_prev = t;
            c_prev = h;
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

impl Boundary {
    /// Offers every piece on the boundary of the union of members whose owner is not `exclude`
    /// within the window to `win` (squared distance, piece index, parameter along the piece).
    pub fn pieces_within(&self, p: &Point2<f64>, exclude: Option<usize>, win: &mut Window) {
        self.bvh.nearest(p, win.bound(), |i, best| {
            let pc = &self.pieces[i as usize];
            if !pc.active(exclude) {
                return best;
            }
            let (d2, s) = closest_on_segment(p, &pc.a, &pc.b);
            win.offer(d2, i, s)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::composite::Member;
    use crate::geometry::{Polygon, Pose};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::sync::Arc;

    #[test]
    fn walking_an_edge_agrees_with_direct_classification() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let poly = Arc::new(
            Polygon::new(
                (0..14)
                    .map(|i| {
                        let a = i as f64 * std::f64::consts::TAU / 14.0;
                        let r = if i % 2 == 0 { 1.0 } else { 0.5 };
                        nalgebra::Point2::new(r * a.cos(), r * a.sin())
                    })
                    .collect(),
            )
            .unwrap(),
        );
        let members: Vec<Member> = (0..25)
            .map(|i| Member {
                polygon: poly.clone(),
                pose: Pose::new(
                    rng.random_range(0.0..3.0),
                    rng.random_range(0.0..3.0),
                    rng.random_range(-3.0..3.0),
                ),
                owner: i / 3,
            })
            .collect();
        let frame = Frame::build(&members);
        let (mut walked, mut cover, mut cuts) = (0, CoverSet::new(&frame), Vec::new());
        for g in 0..frame.edges.len() {
            let e = &frame.edges[g];
            // Brute-force crossings, independent of the hierarchy.
            let mut brute = Vec::new();
            for (h, o) in frame.edges.iter().enumerate() {
                if o.member != e.member {
                    match meet(e, o, frame.tol) {
                        Meeting::Crossing(t) => brute.push((t, h as u32, true)),
                        Meeting::Touching { .. } => panic!("random poses do not touch"),
                        Meeting::Apart => {}
                    }
                }
            }
            brute.sort_by(|x, y| x.0.total_cmp(&y.0));
            assert!(!Boundary::crossings(&frame, g, &mut cuts));
            assert_eq!(cuts, brute);
            cover.clear();
            frame.covers(&e.a, e.member as usize, |j| {
                cover.insert(j as u32);
            });
            let (mut a, mut b) = (Vec::new(), Vec::new());
            if Boundary::walk_edge(&frame, g, &cuts, &mut cover, &mut a) {
                walked += 1;
                let mut walked_cover = cover.list.clone();
                Boundary::classify_edge(&frame, g, &cuts, &mut cover, &mut b, false);
                assert_eq!(a.len(), b.len());
                for (x, y) in a.iter().zip(&b) {
                    assert_eq!((x.t0, x.t1, x.cover), (y.t0, y.t1, y.cover));
                }
                let mut end = Vec::new();
                frame.covers(&e.b, e.member as usize, |j| end.push(j as u32));
                end.sort();
                walked_cover.sort();
                assert_eq!(
                    walked_cover, end,
                    "the walk ends with the end vertex's cover"
                );
            }
        }
        assert_eq!(walked, frame.edges.len(), "no edge needed the fallback");
    }
}
