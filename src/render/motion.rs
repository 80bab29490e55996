//! `motion.svg`: an animated SVG (plain SMIL, no script) of the effector moving the object
//! through the trajectory.
//!
//! Step `k` is shown from `k / (N_t + 1)` to `(k + 1) / (N_t + 1)` of the loop (steps are
//! shown for equal times; `h[k]` only sets the order). The object snapshot of each step is a
//! group whose `opacity` is animated with `calcMode="discrete"`; the effector (its surfaces,
//! optional profile and frame axes, drawn in E) sits in a translate group and a rotate group
//! whose `<animateTransform>`s step through the poses `E[k]` with discrete `keyTimes`. The
//! static attributes show step 0, so a renderer without animation (resvg) draws step 0.

use nalgebra::Point2;
use std::fmt::Write as _;

use super::contact::{contact_world, obstacle_items, size_of, snapshot_world};
use super::profile::Profile;
use super::svg::{
    compose, palette, write_item, Figure, Item, Metrics, Panel, PanelFrame, Rgb, Swatch,
};
use super::{title_of, ContactMotion, FigureOptions, RenderError};
use crate::contact::ContactProblem;
use crate::geometry::Pose;

/// The animated `motion.svg` of a contact solution; `profile` (effector frame) is drawn with the
/// surfaces when given.
///
/// # Errors
/// [`RenderError::Mismatch`] when `motion` does not match `problem`;
/// [`RenderError::BadParameter`] for a non-positive `seconds_per_step`.
pub fn contact_motion_figure(
    problem: &ContactProblem,
    motion: &ContactMotion,
    profile: Option<&Profile>,
    options: &FigureOptions,
) -> Result<Figure, RenderError> {
    motion.validate(problem)?;
    let sps = options.seconds_per_step;
    if !(sps > 0.0 && sps.is_finite()) {
        return Err(RenderError::BadParameter {
            name: "seconds_per_step",
            value: sps,
        });
    }
    let n = problem.steps.len();
    let snaps: Vec<_> = (0..n).map(|k| snapshot_world(problem, k)).collect();
    // Effector-frame content, posed at every step for the bounds.
    let mut e_lines: Vec<Vec<Point2<f64>>> = motion.surfaces.clone();
    if let Some(p) = profile {
        e_lines.extend(p.loops().map(<[Point2<f64>]>::to_vec));
    }
    let mut core = snaps.clone();
    for e in &motion.effector {
        core.extend(
            e_lines
                .iter()
                .map(|l| l.iter().map(|p| e.transform_point(p)).collect::<Vec<_>>()),
        );
        core.push(vec![Point2::new(e.x, e.y)]);
    }
    let size = size_of(&core);
    let unit = 0.01 * size;
    let axes_len = 0.12 * size;
    let mut items = Vec::new();
    items.extend(obstacle_items(problem, &core, size));
    // Faint outlines of the whole trajectory, for context.
    for s in &snaps {
        items.push(Item::polygon(
            s.clone(),
            None,
            Some(palette::OBJECT_STROKE.lerp(Rgb(255, 255, 255), 0.8)),
            0.15,
        ));
    }
    let mut bound_pts: Vec<Point2<f64>> = core.iter().flatten().copied().collect();
    for e in &motion.effector {
        bound_pts.push(e.transform_point(&Point2::new(axes_len * 1.2, 0.0)));
        bound_pts.push(e.transform_point(&Point2::new(0.0, axes_len * 1.2)));
    }
    items.push(Item::Bounds(bound_pts));
    let panel = Panel {
        title: "world frame, animated".to_string(),
        items,
    };
    let dur = sps * n as f64;
    let key_times: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
    let tangent = options.tangent_length * size;
    let write_anim = |s: &mut String, m: &Metrics, frames: &[PanelFrame]| {
        let num = m.num;
        let o = frames[0].offset;
        let map = move |p: &Point2<f64>| [p.x + o.x, -p.y + o.y];
        let kt = key_times
            .iter()
            .map(|t| num.f(*t))
            .collect::<Vec<_>>()
            .join(";");
        let timing = format!(
            r##"keyTimes="{kt}" calcMode="discrete" dur="{}s" repeatCount="indefinite""##,
            num.f(dur)
        );
        for (k, snap) in snaps.iter().enumerate() {
            let values: Vec<&str> = (0..n).map(|j| if j == k { "1" } else { "0" }).collect();
            let _ = writeln!(
                s,
                r##"<g class="step" opacity="{}"><animate attributeName="opacity" values="{}" {timing}/>"##,
                if k == 0 { "1" } else { "0" },
                values.join(";")
            );
            write_item(
                s,
                &Item::polygon(
                    snap.clone(),
                    Some((palette::OBJECT_END, 0.8)),
                    Some(palette::OBJECT_STROKE),
                    0.25,
                ),
                m,
                &map,
            );
            for i in 0..problem.num_contacts() {
                let (p, d) = contact_world(problem, k, i);
                write_item(
                    s,
                    &Item::Arrow {
                        from: p,
                        vector: d * tangent,
                        stroke: palette::ORANGE,
                        width: 0.35,
                    },
                    m,
                    &map,
                );
                write_item(
                    s,
                    &Item::Dot {
                        center: p,
                        r: 0.9 * unit,
                        fill: palette::ORANGE,
                    },
                    m,
                    &map,
                );
            }
            let _ = writeln!(s, "</g>");
        }
        // Effector: translate(p_E[k]) then rotate(theta_E[k]), y flipped (see module docs).
        let tr = |e: &Pose| format!("{},{}", num.f(e.x + o.x), num.f(-e.y + o.y));
        let rot = |e: &Pose| num.f(-e.theta.to_degrees());
        let e0 = motion.effector[0];
        let _ = writeln!(
            s,
            r##"<g class="effector" transform="translate({})"><animateTransform attributeName="transform" type="translate" values="{}" {timing}/>"##,
            tr(&e0),
            motion.effector.iter().map(tr).collect::<Vec<_>>().join(";")
        );
        let _ = writeln!(
            s,
            r##"<g transform="rotate({})"><animateTransform attributeName="transform" type="rotate" values="{}" {timing}/>"##,
            rot(&e0),
            motion
                .effector
                .iter()
                .map(rot)
                .collect::<Vec<_>>()
                .join(";")
        );
        let flip = |p: &Point2<f64>| [p.x, -p.y];
        if let Some(p) = profile {
            for r in &p.regions {
                write_item(
                    s,
                    &Item::Shape {
                        region: r.clone(),
                        fill: Some((palette::ORANGE.lerp(Rgb(255, 255, 255), 0.6), 1.0)),
                        stroke: Some(palette::ORANGE),
                        width: 0.3,
                    },
                    m,
                    &flip,
                );
            }
        }
        for l in &motion.surfaces {
            write_item(
                s,
                &Item::Line {
                    points: l.clone(),
                    stroke: palette::ORANGE,
                    width: 0.9,
                    dashed: false,
                },
                m,
                &flip,
            );
        }
        write_item(
            s,
            &Item::Axes {
                pose: Pose::identity(),
                len: axes_len,
                width: 0.5,
            },
            m,
            &flip,
        );
        let _ = writeln!(s, "</g></g>");
    };
    let mut legend = vec![
        (
            Swatch::Fill(palette::OBJECT_END),
            "object (current step)".to_string(),
        ),
        (
            Swatch::Line(palette::ORANGE),
            "effector surfaces".to_string(),
        ),
        (Swatch::Dot(palette::ORANGE), "contact points".to_string()),
        (Swatch::Line(palette::BLACK), "effector frame".to_string()),
    ];
    if profile.is_some() {
        legend.push((
            Swatch::Fill(palette::ORANGE.lerp(Rgb(255, 255, 255), 0.6)),
            "effector profile".to_string(),
        ));
    }
    if !problem.obstacles.is_empty() {
        legend.push((Swatch::Fill(palette::OBSTACLE), "obstacles".to_string()));
    }
    Ok(compose(
        &title_of(&problem.name, "contact problem"),
        &[panel],
        &legend,
        &write_anim,
    ))
}
