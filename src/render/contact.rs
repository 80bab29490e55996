//! Contact-trajectory figures (thesis Figs. 2-1, 2-6 to 2-9): the world frame and the
//! effector frame.

use nalgebra::{Point2, Vector2};

use super::geom::{bounds_of, clip_to_box, posed, union, Region};
use super::profile::Profile;
use super::svg::{compose, palette, Figure, Item, Panel, Rgb, Swatch};
use super::{title_of, ContactMotion, FigureOptions, RenderError};
use crate::contact::ContactProblem;
use crate::geometry::Pose;

/// Object snapshot `k` in the world.
pub(crate) fn snapshot_world(problem: &ContactProblem, k: usize) -> Vec<Point2<f64>> {
    let step = &problem.steps[k];
    posed(&step.object, &step.pose)
}

/// Object snapshot `k` in the effector frame `E[k]`: `Psi^E[k]`.
pub(crate) fn snapshot_effector(
    problem: &ContactProblem,
    motion: &ContactMotion,
    k: usize,
) -> Vec<Point2<f64>> {
    let step = &problem.steps[k];
    let pose = motion.effector[k].inverse().compose(&step.pose);
    posed(&step.object, &pose)
}

/// Contact `i` at step `k` in the world: point and unit tangent.
pub(crate) fn contact_world(
    problem: &ContactProblem,
    k: usize,
    i: usize,
) -> (Point2<f64>, Vector2<f64>) {
    let step = &problem.steps[k];
    let c = &step.contacts[i];
    (
        step.pose.transform_point(&c.point_o),
        step.pose.transform_vector(&c.tangent_o),
    )
}

/// Shade of object snapshot `k` of `n` (white to blue).
pub(crate) fn shade(k: usize, n: usize) -> Rgb {
    let s = if n <= 1 {
        1.0
    } else {
        k as f64 / (n - 1) as f64
    };
    palette::OBJECT_START.lerp(palette::OBJECT_END, s)
}

/// Evenly spaced indices into `0..n`, `count` of them, always including the last.
pub(crate) fn spaced(n: usize, count: usize) -> Vec<usize> {
    let count = count.clamp(1, n.max(1));
    if count == 1 {
        return vec![n - 1];
    }
    let mut v: Vec<usize> = (0..count)
        .map(|j| ((j as f64) * (n - 1) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// The size of a set of loops (bounding-box diagonal), at least a tiny positive number.
pub(crate) fn size_of(loops: &[Vec<Point2<f64>>]) -> f64 {
    bounds_of(loops.iter().flatten())
        .map(|(lo, hi)| (hi - lo).norm())
        .unwrap_or(1.0)
        .max(1e-9)
}

/// The problem's obstacles as grey shapes, cropped to the scene `core` (of size `size`) grown
/// by 15% of its size.
pub(crate) fn obstacle_items(
    problem: &ContactProblem,
    core: &[Vec<Point2<f64>>],
    size: f64,
) -> Vec<Item> {
    let obstacles: Vec<_> = problem
        .obstacles
        .iter()
        .map(|o| o.vertices().to_vec())
        .collect();
    cropped_obstacles(&obstacles, core, 0.15 * size)
        .into_iter()
        .map(|region| Item::Shape {
            region,
            fill: Some((palette::OBSTACLE, 1.0)),
            stroke: None,
            width: 0.0,
        })
        .collect()
}

/// Obstacles cut to the box of `core` grown by `grow` on each side (obstacles such as floors
/// are large; the thesis crops them too).
pub(crate) fn cropped_obstacles(
    obstacles: &[Vec<Point2<f64>>],
    core: &[Vec<Point2<f64>>],
    grow: f64,
) -> Vec<Region> {
    let Some((lo, hi)) = bounds_of(core.iter().flatten()) else {
        return Vec::new();
    };
    let g = Vector2::new(grow, grow);
    let (lo, hi) = (lo - g, hi + g);
    // Clipped in floating point first (a wall far longer than the scene would otherwise
    // cost the Boolean engine its whole length), then made regions.
    obstacles
        .iter()
        .map(|o| clip_to_box(o, &lo, &hi))
        .filter(|c| c.len() >= 3)
        .flat_map(|c| union(std::slice::from_ref(&c)))
        .collect()
}

fn contact_items(
    items: &mut Vec<Item>,
    points: &[(Point2<f64>, Vector2<f64>)],
    tangent: f64,
    unit: f64,
) {
    for (p, d) in points {
        items.push(Item::Arrow {
            from: *p,
            vector: d * tangent,
            stroke: palette::ORANGE,
            width: 0.35,
        });
        items.push(Item::Dot {
            center: *p,
            r: 0.9 * unit,
            fill: palette::ORANGE,
        });
    }
}

/// `world.svg`: object snapshots shaded white to blue over time, contact points and tangents
/// (orange), the effector contact surfaces drawn in the world at several poses (orange; the
/// last pose solid, earlier ones lighter), obstacles (grey, cropped to the scene), and the
/// effector frame axes at those poses.
///
/// # Errors
/// [`RenderError::Mismatch`] when `motion` does not match `problem`.
pub fn contact_world_figure(
    problem: &ContactProblem,
    motion: &ContactMotion,
    options: &FigureOptions,
) -> Result<Figure, RenderError> {
    motion.validate(problem)?;
    let n = problem.steps.len();
    let snaps: Vec<_> = (0..n).map(|k| snapshot_world(problem, k)).collect();
    let poses = spaced(n, options.world_poses);
    let surfaces_at = |e: &Pose| -> Vec<Vec<Point2<f64>>> {
        motion
            .surfaces
            .iter()
            .map(|s| s.iter().map(|p| e.transform_point(p)).collect())
            .collect()
    };
    let mut core = snaps.clone();
    for &k in &poses {
        core.extend(surfaces_at(&motion.effector[k]));
        let e = motion.effector[k];
        core.push(vec![Point2::new(e.x, e.y)]);
    }
    let size = size_of(&core);
    let unit = 0.01 * size;
    let mut items = Vec::new();
    items.extend(obstacle_items(problem, &core, size));
    for (k, s) in snaps.iter().enumerate() {
        items.push(Item::polygon(
            s.clone(),
            Some((shade(k, n), 0.7)),
            Some(palette::OBJECT_STROKE),
            0.2,
        ));
    }
    let last = *poses.last().unwrap_or(&(n - 1));
    for &k in &poses {
        let colour = if k == last {
            palette::ORANGE
        } else {
            palette::ORANGE.lerp(Rgb(255, 255, 255), 0.55)
        };
        for line in surfaces_at(&motion.effector[k]) {
            items.push(Item::Line {
                points: line,
                stroke: colour,
                width: if k == last { 0.9 } else { 0.5 },
                dashed: false,
            });
        }
        items.push(Item::Axes {
            pose: motion.effector[k],
            len: 0.12 * size,
            width: if k == last { 0.5 } else { 0.25 },
        });
    }
    let contacts: Vec<_> = (0..n)
        .flat_map(|k| (0..problem.num_contacts()).map(move |i| (k, i)))
        .map(|(k, i)| contact_world(problem, k, i))
        .collect();
    contact_items(&mut items, &contacts, options.tangent_length * size, unit);
    let mut legend = vec![
        (Swatch::Fill(shade(0, n)), "object, first step".to_string()),
        (
            Swatch::Fill(shade(n - 1, n)),
            "object, last step".to_string(),
        ),
        (Swatch::Dot(palette::ORANGE), "contact points".to_string()),
        (
            Swatch::Line(palette::ORANGE),
            "tangents, effector surfaces".to_string(),
        ),
        (Swatch::Line(palette::BLACK), "effector frame".to_string()),
    ];
    if !problem.obstacles.is_empty() {
        legend.push((Swatch::Fill(palette::OBSTACLE), "obstacles".to_string()));
    }
    let panel = Panel {
        title: "world frame".to_string(),
        items,
    };
    Ok(compose(
        &title_of(&problem.name, "contact problem"),
        &[panel],
        &legend,
        &|_, _, _| {},
    ))
}

/// `effector.svg`: the effector-frame view: every snapshot `Psi^E[k]` in grey, the composite
/// shape `U_k Psi^E[k]` (their union, outlined), contact points `p_i^E[k]` and tangents, the
/// extracted surfaces (orange polylines) with grey dashed connectors from the frame origin to
/// their ends, the effector frame axes, and optionally the exported profile (light orange).
///
/// # Errors
/// [`RenderError::Mismatch`] when `motion` does not match `problem`.
pub fn contact_effector_figure(
    problem: &ContactProblem,
    motion: &ContactMotion,
    profile: Option<&Profile>,
    options: &FigureOptions,
) -> Result<Figure, RenderError> {
    motion.validate(problem)?;
    let n = problem.steps.len();
    let snaps: Vec<_> = (0..n)
        .map(|k| snapshot_effector(problem, motion, k))
        .collect();
    let mut core = snaps.clone();
    core.extend(motion.surfaces.iter().cloned());
    core.push(vec![Point2::origin()]);
    let size = size_of(&core);
    let unit = 0.01 * size;
    let mut items = Vec::new();
    if let Some(p) = profile {
        for r in &p.regions {
            items.push(Item::Shape {
                region: r.clone(),
                fill: Some((palette::ORANGE.lerp(Rgb(255, 255, 255), 0.6), 1.0)),
                stroke: Some(palette::ORANGE),
                width: 0.3,
            });
        }
    }
    for s in &snaps {
        items.push(Item::polygon(
            s.clone(),
            Some((palette::GREY, 0.35)),
            Some(palette::DARK_GREY),
            0.15,
        ));
    }
    for r in union(&snaps) {
        items.push(Item::Shape {
            region: r,
            fill: None,
            stroke: Some(palette::BLACK),
            width: 0.45,
        });
    }
    for s in &motion.surfaces {
        // Grey connectors from the frame origin to the surface's ends (Sec. 1.4: not optimized,
        // for clarity only).
        for end in [s.first(), s.last()].into_iter().flatten() {
            items.push(Item::Line {
                points: vec![Point2::origin(), *end],
                stroke: palette::GREY,
                width: 0.3,
                dashed: true,
            });
        }
        items.push(Item::Line {
            points: s.clone(),
            stroke: palette::ORANGE,
            width: 0.9,
            dashed: false,
        });
    }
    let contacts: Vec<_> = (0..n)
        .flat_map(|k| (0..problem.num_contacts()).map(move |i| (k, i)))
        .map(|(k, i)| {
            let (_, d_w) = contact_world(problem, k, i);
            (
                motion.surfaces[i][k],
                motion.effector[k].inverse_transform_vector(&d_w),
            )
        })
        .collect();
    contact_items(&mut items, &contacts, options.tangent_length * size, unit);
    items.push(Item::Axes {
        pose: Pose::identity(),
        len: 0.12 * size,
        width: 0.5,
    });
    let mut legend = vec![
        (Swatch::Fill(palette::GREY), "object snapshots".to_string()),
        (
            Swatch::Line(palette::BLACK),
            "composite shape, frame".to_string(),
        ),
        (Swatch::Dot(palette::ORANGE), "contact points".to_string()),
        (
            Swatch::Line(palette::ORANGE),
            "tangents, surfaces".to_string(),
        ),
        (Swatch::Line(palette::GREY), "connectors".to_string()),
    ];
    if profile.is_some() {
        legend.push((
            Swatch::Fill(palette::ORANGE.lerp(Rgb(255, 255, 255), 0.6)),
            "exported profile".to_string(),
        ));
    }
    let panel = Panel {
        title: "effector frame".to_string(),
        items,
    };
    Ok(compose(
        &title_of(&problem.name, "contact problem"),
        &[panel],
        &legend,
        &|_, _, _| {},
    ))
}
