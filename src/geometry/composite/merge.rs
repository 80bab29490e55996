//! Coinciding members merged into one before a composite is built.
//!
//! Where snapshots coincide (the effector following the object: the default initial guess of
//! every 3-DOF contact problem) every member's box overlaps every query and every other
//! member's edges, so the union's boundary and each query cost O(N) per member: O(N^2) for a
//! check of every point. The union of coinciding copies is one copy, so merging them first
//! leaves the union unchanged. Excluding owner `k` removes a merged member only when all of its
//! copies are `k`'s: a member merged from several owners gets the tag [`MERGED_OWNER`], which
//! no query excludes.

use super::Member;
use nalgebra::Point2;
use std::collections::HashMap;
use std::sync::Arc;

/// The owner tag of a member merged from copies of several owners. Queries never exclude it
/// (the union without any one owner still holds another owner's copy).
pub const MERGED_OWNER: usize = usize::MAX;

/// Relative tolerance (times the members' extent) within which two copies of one polygon count
/// as coinciding: every vertex of one within it of the same vertex of the other.
pub const MERGE_REL: f64 = 1e-12;

/// `members` with every group of coinciding copies replaced by its first member, tagged with
/// the copies' common owner, or [`MERGED_OWNER`] when they belong to several owners.
///
/// Two members coincide when they share the polygon (the same `Arc`, or equal vertex lists) and
/// each world vertex of one lies within `MERGE_REL` times the extent (the largest world
/// coordinate's magnitude, at least 1) of the other's. The union of the result is that of
/// `members` up to that distance: every signed distance, with any owner excluded, changes by at
/// most `MERGE_REL` times the extent (the Hausdorff distance between merged copies). Members
/// are kept in their order of first appearance; the result's indices are not `members`'
/// (use it where only distances are read, such as an exact check).
pub fn merge_coinciding(members: Vec<Member>) -> Vec<Member> {
    if members.len() < 2 {
        return members;
    }
    // Distinct polygons (usually one: the object at every step).
    let mut shapes: Vec<Arc<crate::geometry::Polygon>> = Vec::new();
    let shape_of: Vec<usize> = members
        .iter()
        .map(|m| {
            shapes
                .iter()
                .position(|s| Arc::ptr_eq(s, &m.polygon) || s.vertices() == m.polygon.vertices())
                .unwrap_or_else(|| {
                    shapes.push(m.polygon.clone());
                    shapes.len() - 1
                })
        })
        .collect();
    let world: Vec<Vec<Point2<f64>>> = members
        .iter()
        .map(|m| {
            m.polygon
                .vertices()
                .iter()
                .map(|v| m.pose.transform_point(v))
                .collect()
        })
        .collect();
    let extent = world
        .iter()
        .flatten()
        .map(|p| p.x.abs().max(p.y.abs()))
        .fold(1.0, f64::max);
    let tol = MERGE_REL * extent;
    // Buckets of candidate groups by the first world vertex on a grid much coarser than `tol`:
    // coinciding copies land in one bucket unless they straddle a cell's edge, when they stay
    // apart (only slower, never wrong).
    let cell = 1e3 * tol;
    let key = |i: usize| {
        let p = world[i][0];
        (
            shape_of[i],
            (p.x / cell).round() as i64,
            (p.y / cell).round() as i64,
        )
    };
    let same = |a: usize, b: usize| {
        world[a]
            .iter()
            .zip(&world[b])
            .all(|(p, q)| (p - q).amax() <= tol)
    };
    let mut buckets: HashMap<(usize, i64, i64), Vec<usize>> = HashMap::new();
    // Per group: its first member and the common owner (or MERGED_OWNER).
    let mut groups: Vec<(usize, usize)> = Vec::new();
    for (i, m) in members.iter().enumerate() {
        let bucket = buckets.entry(key(i)).or_default();
        match bucket.iter().find(|&&g| same(groups[g].0, i)) {
            Some(&g) => {
                if groups[g].1 != m.owner {
                    groups[g].1 = MERGED_OWNER;
                }
            }
            None => {
                bucket.push(groups.len());
                groups.push((i, m.owner));
            }
        }
    }
    if groups.len() == members.len() {
        return members;
    }
    groups
        .into_iter()
        .map(|(i, owner)| Member {
            owner,
            ..members[i].clone()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::composite::Composite;
    use crate::geometry::{Polygon, Pose};

    fn square() -> Arc<Polygon> {
        Arc::new(
            Polygon::new(vec![
                Point2::new(-0.5, -0.5),
                Point2::new(0.5, -0.5),
                Point2::new(0.5, 0.5),
                Point2::new(-0.5, 0.5),
            ])
            .unwrap(),
        )
    }

    #[test]
    fn coinciding_copies_merge_and_keep_every_one_owner_excluded_union() {
        let s = square();
        let m = |x: f64, owner: usize| Member {
            polygon: s.clone(),
            pose: Pose::new(x, 0.0, 0.0),
            owner,
        };
        // Owners 0, 1, 2 coincide (one within rounding), owner 3 is alone, owner 4 has two
        // coinciding copies of its own.
        let members = vec![
            m(0.0, 0),
            m(1e-15, 1),
            m(0.0, 2),
            m(0.3, 3),
            m(2.0, 4),
            m(2.0, 4),
        ];
        let merged = merge_coinciding(members.clone());
        assert_eq!(merged.len(), 3);
        assert_eq!(
            merged.iter().map(|m| m.owner).collect::<Vec<_>>(),
            [MERGED_OWNER, 3, 4]
        );
        let (a, b) = (Composite::new(members), Composite::new(merged));
        for p in [
            Point2::new(0.5, 0.0),
            Point2::new(0.6, 0.1),
            Point2::new(0.0, 0.0),
            Point2::new(2.2, 0.4),
            Point2::new(1.2, -0.3),
            Point2::new(-0.5, 0.5),
        ] {
            for exclude in [None, Some(0), Some(1), Some(3), Some(4), Some(7)] {
                let (da, db) = (
                    a.signed_distance(&p, exclude).distance,
                    b.signed_distance(&p, exclude).distance,
                );
                assert!((da - db).abs() <= 1e-12, "{p} {exclude:?}: {da} vs {db}");
            }
        }
    }

    #[test]
    fn distinct_members_are_returned_unchanged() {
        let s = square();
        let members: Vec<Member> = (0..5)
            .map(|j| Member {
                polygon: s.clone(),
                pose: Pose::new(0.1 * j as f64, 0.0, 0.01 * j as f64),
                owner: j,
            })
            .collect();
        let merged = merge_coinciding(members.clone());
        assert_eq!(merged.len(), 5);
        assert!(merged
            .iter()
            .zip(&members)
            .all(|(a, b)| a.owner == b.owner && a.pose == b.pose));
    }
}
