//! Outputs a designer can use: SVG figures in the world and effector frames (thesis Figs. 2-1,
//! 2-6 to 2-9, 3-4 to 3-22), an animated SVG of the motion, and manufacturable exports of the
//! effector (a closed profile with a backing, checked against the object; DXF, SVG outline, STL).
//!
//! Everything here is a pure function of plain data: a typed problem plus a small solution
//! struct ([`ContactMotion`], [`GraspDesign`]); figures come back as [`Figure`] (SVG text) and
//! exports as `String` / `Vec<u8>`, so the caller decides where to write them.
//!
//! Colour scheme (thesis Sec. 1.4): object snapshots are shaded white to blue over time (over
//! the object index in grasp figures); contact points, tangents and effector contact surfaces
//! are orange; obstacles grey; in grasp figures jaw 0 (left) is red and jaw 1 (right) orange.
//! Drawing convention: y up (world and effector frames); SVG's y-down page is handled by the
//! writer (see [`Figure::svg_point`]).

pub mod contact;
pub mod export;
pub mod geom;
pub mod grasp;
pub mod motion;
pub mod preview;
pub mod profile;
pub mod robustness;
pub mod svg;

use nalgebra::Point2;
use thiserror::Error;

use crate::contact::{ContactProblem, ContactSolution};
use crate::geometry::Pose;

pub use contact::{contact_effector_figure, contact_world_figure};
pub use export::{dxf, stl_binary, svg_outline};
pub use geom::Region;
pub use grasp::{check_jaws, grasp_figure, jaw_profiles};
pub use motion::contact_motion_figure;
pub use preview::{contact_preview, grasp_preview};
pub use profile::{
    check_profile, effector_profile, effector_profile_until, Profile, ProfileOptions, ProfileReport,
};
pub use svg::{Figure, PanelFrame};

/// Why a figure or an export could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The solution does not match the problem (counts of steps, contacts or objects).
    #[error("the solution does not match the problem: {0}")]
    Mismatch(String),
    /// A number that must be positive and finite is not (thickness, depth, tolerance).
    #[error("{name} must be positive and finite, got {value}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The profile construction produced no material (degenerate surfaces).
    #[error("the effector profile is empty: {0}")]
    EmptyProfile(String),
    /// A polygon (a jaw) is not simple.
    #[error("invalid polygon: {0}")]
    InvalidPolygon(String),
    /// A polygon to export or triangulate is degenerate.
    #[error("cannot triangulate the profile: {0}")]
    Triangulation(String),
    /// The caller's stop check said stop (Ctrl-C, a time limit) before the work was done.
    #[error("stopped before the {0} was done")]
    Stopped(&'static str),
}

/// A contact-trajectory solution as rendering needs it (thesis Chapter 2).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMotion {
    /// The effector poses `E[k]` in the world, `k = 0..=N_t`.
    pub effector: Vec<Pose>,
    /// Per contact `i`, the contact points in the effector frame `p_i^E[k]`, `k = 0..=N_t`:
    /// the extracted contact surface (a polyline).
    pub surfaces: Vec<Vec<Point2<f64>>>,
}

impl ContactMotion {
    /// The motion with its surfaces computed from the problem: `p_i^E[k] = E[k]^-1 O[k] p_i^O[k]`.
    ///
    /// # Errors
    /// [`RenderError::Mismatch`] when `effector` does not hold `N_t + 1` poses.
    pub fn from_effector(
        problem: &ContactProblem,
        effector: Vec<Pose>,
    ) -> Result<Self, RenderError> {
        if effector.len() != problem.steps.len() {
            return Err(RenderError::Mismatch(format!(
                "{} effector poses for {} steps",
                effector.len(),
                problem.steps.len()
            )));
        }
        let surfaces = (0..problem.num_contacts())
            .map(|i| {
                problem
                    .steps
                    .iter()
                    .zip(&effector)
                    .map(|(step, e)| {
                        e.inverse_transform_point(
                            &step.pose.transform_point(&step.contacts[i].point_o),
                        )
                    })
                    .collect()
            })
            .collect();
        Ok(Self { effector, surfaces })
    }

    /// The motion of a solution (its `effector` poses and `surfaces`, as written).
    pub fn from_solution(solution: &ContactSolution) -> Self {
        Self {
            effector: solution.effector.clone(),
            surfaces: solution.surfaces.clone(),
        }
    }

    /// Checks the counts against `problem`, and that every number is finite.
    ///
    /// # Errors
    /// [`RenderError::Mismatch`] naming the first count that differs, or a non-finite value.
    pub fn validate(&self, problem: &ContactProblem) -> Result<(), RenderError> {
        let steps = problem.steps.len();
        if self.effector.len() != steps {
            return Err(RenderError::Mismatch(format!(
                "{} effector poses for {steps} steps",
                self.effector.len()
            )));
        }
        if self.surfaces.len() != problem.num_contacts() {
            return Err(RenderError::Mismatch(format!(
                "{} surfaces for {} contacts",
                self.surfaces.len(),
                problem.num_contacts()
            )));
        }
        if let Some((i, s)) = self
            .surfaces
            .iter()
            .enumerate()
            .find(|(_, s)| s.len() != steps)
        {
            return Err(RenderError::Mismatch(format!(
                "surface {i} has {} points for {steps} steps",
                s.len()
            )));
        }
        let finite_poses = self
            .effector
            .iter()
            .all(|e| e.x.is_finite() && e.y.is_finite() && e.theta.is_finite());
        let finite_points = self
            .surfaces
            .iter()
            .flatten()
            .all(|p| p.x.is_finite() && p.y.is_finite());
        if !(finite_poses && finite_points) {
            return Err(RenderError::Mismatch(
                "a pose or surface point is not finite".to_string(),
            ));
        }
        Ok(())
    }
}

/// How one object is grasped in a gripper design: the grasp module's own configuration type.
pub use crate::grasp::config::ObjectGrasp;

/// One kept gripper design: a grasp per object and the two jaw shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspDesign {
    /// Its cost (shown in the figure's title), if known.
    pub cost: Option<f64>,
    /// One grasp per object, problem order.
    pub grasps: Vec<ObjectGrasp>,
    /// The jaw polygons, each in its own jaw frame: `[jaw 0, jaw 1]`.
    pub jaws: [Vec<Point2<f64>>; 2],
}

/// Figure settings.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureOptions {
    /// How many effector poses (evenly spaced, always the last) show the surfaces and frame
    /// axes in the world-frame figure. Default 4.
    pub world_poses: usize,
    /// Tangent arrow length as a fraction of the scene size. Default 0.08.
    pub tangent_length: f64,
    /// Seconds each step is shown in `motion.svg`. Default 0.5.
    pub seconds_per_step: f64,
    /// Sweep length in grasp figures as a multiple of the objects' size. Default 1.0.
    pub sweep_length: f64,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            world_poses: 4,
            tangent_length: 0.08,
            seconds_per_step: 0.5,
            sweep_length: 1.0,
        }
    }
}

/// Every figure of a contact solution, as `(file name, SVG text)`: `world.svg`,
/// `effector.svg` and `motion.svg` (`profile`, when given, is drawn in the last two).
///
/// # Errors
/// As [`contact_world_figure`], [`contact_effector_figure`] and [`contact_motion_figure`].
pub fn contact_figure_files(
    problem: &ContactProblem,
    motion: &ContactMotion,
    profile: Option<&Profile>,
    options: &FigureOptions,
) -> Result<Vec<(String, String)>, RenderError> {
    Ok(vec![
        (
            "world.svg".to_string(),
            contact_world_figure(problem, motion, options)?.svg,
        ),
        (
            "effector.svg".to_string(),
            contact_effector_figure(problem, motion, profile, options)?.svg,
        ),
        (
            "motion.svg".to_string(),
            contact_motion_figure(problem, motion, profile, options)?.svg,
        ),
    ])
}

/// Every figure of a grasp solution, as `(file name, SVG text)`: `grasp-1.svg` for the best
/// kept design, `grasp-2.svg` for the next, and so on.
///
/// # Errors
/// As [`grasp_figure`].
pub fn grasp_figure_files(
    problem: &crate::grasp::problem::GraspProblem,
    designs: &[GraspDesign],
    options: &FigureOptions,
) -> Result<Vec<(String, String)>, RenderError> {
    designs
        .iter()
        .enumerate()
        .map(|(r, d)| {
            Ok((
                format!("grasp-{}.svg", r + 1),
                grasp_figure(problem, d, r, options)?.svg,
            ))
        })
        .collect()
}

/// The figure title: the problem's name, or a fallback.
pub(crate) fn title_of(name: &Option<String>, fallback: &str) -> String {
    match name {
        Some(n) if !n.trim().is_empty() => n.clone(),
        _ => fallback.to_string(),
    }
}
