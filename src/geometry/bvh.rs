//! A small axis-aligned bounding-box hierarchy over indexed items (segments, polygons).
//!
//! Why our own rather than parry2d-f64's `Bvh`: the composite's queries need a nearest-item search
//! whose per-item test is a closure that can *reject* items (members of the excluded owner, union
//! boundary pieces inactive for that owner) and report exact distances, with no allocation per
//! query and nalgebra points throughout. The tree is a flat array built once per composite state
//! by median splits along the longer axis of the item centroids; traversal uses a fixed-size stack.

use nalgebra::Point2;

/// An axis-aligned box `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub lo: Point2<f64>,
    /// Upper corner.
    pub hi: Point2<f64>,
}

impl Aabb {
    /// The empty box (contains nothing; growing it by a point gives that point).
    pub fn empty() -> Self {
        Self {
            lo: Point2::new(f64::INFINITY, f64::INFINITY),
            hi: Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }

    /// The box of the segment `ab`.
    pub fn of_segment(a: &Point2<f64>, b: &Point2<f64>) -> Self {
        Self {
            lo: Point2::new(a.x.min(b.x), a.y.min(b.y)),
            hi: Point2::new(a.x.max(b.x), a.y.max(b.y)),
        }
    }

    /// The box of a point set.
    pub fn of_points(points: &[Point2<f64>]) -> Self {
        let mut b = Self::empty();
        for p in points {
            b.grow_point(p);
        }
        b
    }

    /// Grows the box to contain `p`.
    pub fn grow_point(&mut self, p: &Point2<f64>) {
        self.lo = Point2::new(self.lo.x.min(p.x), self.lo.y.min(p.y));
        self.hi = Point2::new(self.hi.x.max(p.x), self.hi.y.max(p.y));
    }

    /// The smallest box containing both.
    pub fn merge(&self, o: &Aabb) -> Aabb {
        Aabb {
            lo: Point2::new(self.lo.x.min(o.lo.x), self.lo.y.min(o.lo.y)),
            hi: Point2::new(self.hi.x.max(o.hi.x), self.hi.y.max(o.hi.y)),
        }
    }

    /// True when `p` lies in the closed box.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        p.x >= self.lo.x && p.x <= self.hi.x && p.y >= self.lo.y && p.y <= self.hi.y
    }

    /// True when the closed boxes share a point.
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.lo.x <= o.hi.x && o.lo.x <= self.hi.x && self.lo.y <= o.hi.y && o.lo.y <= self.hi.y
    }

    /// The squared distance from `p` to the box (0 inside): a lower bound on the squared
    /// distance to anything in the box.
    pub fn distance_squared(&self, p: &Point2<f64>) -> f64 {
        let dx = (self.lo.x - p.x).max(p.x - self.hi.x).max(0.0);
        let dy = (self.lo.y - p.y).max(p.y - self.hi.y).max(0.0);
        dx * dx + dy * dy
    }

    fn center(&self) -> Point2<f64> {
        Point2::new(0.5 * (self.lo.x + self.hi.x), 0.5 * (self.lo.y + self.hi.y))
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    aabb: Aabb,
    /// Leaf: first index into `items`; inner: index of the left child (right is `first + 1`).
    first: u32,
    /// Leaf: number of items (> 0); inner: 0.
    count: u32,
}

/// The hierarchy. Items are the indices `0..n` of the boxes it was built from.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
    /// The items' boxes, by item index (leaves test them individually).
    boxes: Vec<Aabb>,
}

const LEAF_SIZE: usize = 4;
const STACK: usize = 64;

impl Bvh {
    /// Builds the hierarchy over `boxes` (item `i` has box `boxes[i]`).
    pub fn build(boxes: &[Aabb]) -> Self {
        let mut items: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 2);
        if !boxes.is_empty() {
            nodes.push(Node {
                aabb: Aabb::empty(),
                first: 0,
                count: 0,
            });
            build_node(&mut nodes, 0, &mut items, 0, boxes);
        }
        Self {
            nodes,
            items,
            boxes: boxes.to_vec(),
        }
    }

    /// The number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when built over no items.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Branch-and-bound nearest search. `visit(item, best)` is called for every item whose box
    /// is nearer (squared distance) than the current `best`; it returns the new best squared distance
    /// (`best` itself to reject the item). Returns the final best. Children are visited nearer
    /// first so that pruning bites early.
    pub fn nearest(
        &self,
        p: &Point2<f64>,
        mut best: f64,
        mut visit: impl FnMut(u32, f64) -> f64,
    ) -> f64 {
        if self.nodes.is_empty() {
            return best;
        }
        let mut stack = [(0u32, 0.0f64); STACK];
        let mut top = 1;
        stack[0] = (0, self.nodes[0].aabb.distance_squared(p));
        while top > 0 {
            top -= 1;
            let (ni, bound) = stack[top];
            if bound >= best {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let s = node.first as usize;
                for &it in &self.items[s..s + node.count as usize] {
                    if self.boxes[it as usize].distance_squared(p) < best {
                        best = visit(it, best);
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let dl = self.nodes[l as usize].aabb.distance_squared(p);
                let dr = self.nodes[r as usize].aabb.distance_squared(p);
                // Push the farther first so the nearer pops first.
                let (far, dfar, near, dnear) = if dl <= dr {
                    (r, dr, l, dl)
                } else {
                    (l, dl, r, dr)
                };
                if dfar < best {
                    stack[top] = (far, dfar);
                    top += 1;
                }
                if dnear < best {
                    stack[top] = (near, dnear);
                    top += 1;
                }
            }
        }
        best
    }

    /// Calls `f(item)` for every item whose own box contains `p` (and only those); stops early when `f` returns
    /// `false`. Returns `false` when stopped early.
    pub fn for_each_containing(&self, p: &Point2<f64>, mut f: impl FnMut(u32) -> bool) -> bool {
        self.for_each_where(|b| b.contains(p), &mut f)
    }

    /// Calls `f(item)` for every item whose box overlaps `query`.
    pub fn for_each_overlapping(&self, query: &Aabb, mut f: impl FnMut(u32)) {
        self.for_each_where(|b| b.overlaps(query), &mut |i| {
            f(i);
            true
        });
    }

    fn for_each_where(
        &self,
        test: impl Fn(&Aabb) -> bool,
        f: &mut impl FnMut(u32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return true;
        }
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !test(&node.aabb) {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &it in &self.items[s..s + node.count as usize] {
                    if test(&self.boxes[it as usize]) && !f(it) {
                        return false;
                    }
                }
            } else {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
            }
        }
        true
    }
}

fn build_node(nodes: &mut Vec<Node>, ni: usize, items: &mut [u32], first: usize, boxes: &[Aabb]) {
    let mut aabb = Aabb::empty();
    let mut cb = Aabb::empty();
    for &i in items.iter() {
        aabb = aabb.merge(&boxes[i as usize]);
        cb.grow_point(&boxes[i as usize].center());
    }
    nodes[ni].aabb = aabb;
    if items.len() <= LEAF_SIZE {
        nodes[ni].first = first as u32;
        nodes[ni].count = items.len() as u32;
        return;
    }
    let axis = usize::from(cb.hi.y - cb.lo.y > cb.hi.x - cb.lo.x);
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |&a, &b| {
        let ca = boxes[a as usize].center()[axis];
        let cb = boxes[b as usize].center()[axis];
        ca.total_cmp(&cb)
    });
    let left = nodes.len();
    let blank = Node {
        aabb: Aabb::empty(),
        first: 0,
        count: 0,
    };
    nodes.push(blank);
    nodes.push(blank);
    nodes[ni].first = left as u32;
    nodes[ni].count = 0;
    let (l, r) = items.split_at_mut(mid);
    build_node(nodes, left, l, first, boxes);
    build_node(nodes, left + 1, r, first + mid, boxes);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn nearest_and_containment_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let boxes: Vec<Aabb> = (0..500)
            .map(|_| {
                let a = Point2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
                let b = a + nalgebra::Vector2::new(
                    rng.random_range(0.0..1.0),
                    rng.random_range(0.0..1.0),
                );
                Aabb::of_segment(&a, &b)
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        for _ in 0..200 {
            let p = Point2::new(rng.random_range(-12.0..12.0), rng.random_range(-12.0..12.0));
            let brute = boxes
                .iter()
                .map(|b| b.distance_squared(&p))
                .fold(f64::INFINITY, f64::min);
            let got = bvh.nearest(&p, f64::INFINITY, |i, best| {
                best.min(boxes[i as usize].distance_squared(&p))
            });
            assert_eq!(got, brute);
            let mut n = 0;
            bvh.for_each_containing(&p, |_| {
                n += 1;
                true
            });
            assert_eq!(n, boxes.iter().filter(|b| b.contains(&p)).count());
        }
    }
}
