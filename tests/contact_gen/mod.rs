//! A seeded generator of valid contact problems (thesis Problem (2.3)) with known feasible
//! answers, built forward: the effector motion is chosen first or with the object's, so that
//! continuity (2.1), non-penetration (2.2), the obstacles (2.3d) and the rate limits (2.3e-f)
//! hold exactly at it. Shared by `tests/contact_generated.rs` (a few cases per family) and
//! `examples/bench_contact_family.rs` (the whole family).
//!
//! Every case varies the object (rectangles, regular n-gons, random convex polygons, L and T
//! shapes), the scale (`10^-2 .. 10^2`), `N_t` (5..=40), the step lengths, the cost term (cycled
//! by seed through proximity, motion, path length, constant and none), the rate limits (set
//! above the known motion's own rates) and the obstacles (placed clear of every effector
//! surface point carried through the whole known motion). A proximity cost always comes with
//! rate limits and a fixed start: `J_d` rewards distance and is bounded only then.
#![allow(dead_code)]

pub mod exact;
pub mod file;
pub mod motions;
pub mod shapes;

use std::f64::consts::PI;
use std::fmt;
use std::time::Instant;

use effopt::contact::solution::{ContactKind, ContactSolution};
use effopt::contact::{
    self, verify, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, SolveOptions,
    SolverSpec, Step,
};
use effopt::geometry::Polygon;
use effopt::nlp::{
    IpoptStatus, IterationInfo, Observer, ObserverAction, Residuals, Status, Termination,
};
use nalgebra::{Point2, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use motions::{Motion, Rolling};
use shapes::ShapeKind;

/// The generated families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Dofs x, y, theta; the effector rigidly follows the object; 1-3 contacts fixed in `E`
    /// or sliding along their object edge.
    FollowXyt,
    /// Dofs x, y; the object translates, the effector follows; 1-2 contacts.
    TranslateXy,
    /// An object edge rolls without slipping on a chosen convex effector profile.
    Roll,
    /// An object edge slides and rolls on a chosen convex effector profile.
    Slide,
    /// An object vertex rocks and slides on a chosen convex effector profile.
    Rock,
    /// More contacts than DOFs: dofs theta, the object rotates about the effector's pivot with
    /// 2-3 contacts fixed in `E`.
    PivotOver,
    /// More contacts than DOFs: dofs x, y, a translating object, 3 contacts.
    TranslateOver,
    /// More contacts than DOFs: one DOF, the object tumbling between two circular fingers
    /// (2 contacts whose effector surfaces are arcs).
    RollersOver,
}

impl Family {
    pub const ALL: [Family; 8] = [
        Family::FollowXyt,
        Family::TranslateXy,
        Family::Roll,
        Family::Slide,
        Family::Rock,
        Family::PivotOver,
        Family::TranslateOver,
        Family::RollersOver,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Family::FollowXyt => "follow-xyt",
            Family::TranslateXy => "translate-xy",
            Family::Roll => "roll",
            Family::Slide => "slide",
            Family::Rock => "rock",
            Family::PivotOver => "pivot-over",
            Family::TranslateOver => "translate-over",
            Family::RollersOver => "rollers-over",
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The cost terms, cycled by seed.
pub const COSTS: [&str; 5] = ["proximity", "motion", "path_length", "constant", "none"];

/// A generated problem with its known feasible answer.
pub struct Case {
    pub family: Family,
    pub seed: u64,
    pub shape: ShapeKind,
    pub scale: f64,
    /// One of [`COSTS`].
    pub cost: &'static str,
    pub obstacles: usize,
    pub rates: bool,
    pub problem: ContactProblem,
    /// The known motion as a solution (status `solved`, objective unset).
    pub known: ContactSolution,
}

impl fmt::Display for Case {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = self.problem.effector.dofs;
        write!(
            f,
            "{} seed {}: {:?}, scale {:.3}, N_t {}, N_c {}, dofs {}{}{}, cost {}, {} obstacles, rates {}",
            self.family,
            self.seed,
            self.shape,
            self.scale,
            self.problem.num_intervals(),
            self.problem.num_contacts(),
            if d.x { "x" } else { "" },
            if d.y { "y" } else { "" },
            if d.theta { "t" } else { "" },
            self.cost,
            self.obstacles,
            self.rates
        )
    }
}

const XY: DofSet = DofSet {
    x: true,
    y: true,
    theta: false,
};
const THETA: DofSet = DofSet {
    x: false,
    y: false,
    theta: true,
};

fn random_dofs(rng: &mut ChaCha8Rng) -> DofSet {
    loop {
        let d = DofSet {
            x: rng.random_bool(0.5),
            y: rng.random_bool(0.5),
            theta: rng.random_bool(0.5),
        };
        if d.count() > 0 {
            return d;
        }
    }
}

/// Case `seed` of `family` (deterministic).
pub fn generate(family: Family, seed: u64) -> Case {
    let tag = Family::ALL.iter().position(|f| *f == family).unwrap() as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ tag);
    let scale = 10f64.powf(rng.random_range(-2.0..2.0));
    let n_t = rng.random_range(5..=40);
    let shape = ShapeKind::ALL[rng.random_range(0..ShapeKind::ALL.len())];
    let rng = &mut rng;
    let motion = match family {
        Family::FollowXyt => {
            let n_c = rng.random_range(1..=3);
            motions::follow(rng, shape, DofSet::ALL, n_c, n_t, scale)
        }
        Family::TranslateXy => {
            let n_c = rng.random_range(1..=2);
            motions::follow(rng, shape, XY, n_c, n_t, scale)
        }
        Family::Roll | Family::Slide | Family::Rock => {
            let rolling = match family {
                Family::Roll => Rolling::Roll,
                Family::Slide => Rolling::Slide,
                _ => Rolling::Rock,
            };
            let dofs = random_dofs(rng);
            motions::on_profile(rng, shape, rolling, dofs, n_t, scale)
        }
        Family::PivotOver => {
            let n_c = rng.random_range(2..=3);
            motions::follow(rng, shape, THETA, n_c, n_t, scale)
        }
        Family::TranslateOver => motions::follow(rng, shape, XY, 3, n_t, scale),
        Family::RollersOver => {
            let dofs = [
                THETA,
                DofSet {
                    x: true,
                    y: false,
                    theta: false,
                },
                DofSet {
                    x: false,
                    y: true,
                    theta: false,
                },
            ][rng.random_range(0..3)];
            motions::rollers(rng, shape, dofs, n_t, scale)
        }
    };
    finish(rng, family, seed, shape, scale, motion)
}

/// The effector-frame contact points and tangents of `motion` at its known poses.
fn effector_frame(m: &Motion, i: usize, k: usize) -> (Point2<f64>, Vector2<f64>) {
    let (o, e) = (m.object_poses[k], m.effector[k]);
    let c = m.contacts[k][i];
    let w = o.transform_point(&c.point_o);
    let d = o.transform_vector(&c.tangent_o);
    (
        e.inverse_transform_point(&w),
        e.inverse_transform_vector(&(d / d.norm())),
    )
}

fn rect(lo: Point2<f64>, hi: Point2<f64>) -> Polygon {
    Polygon::new(vec![
        lo,
        Point2::new(hi.x, lo.y),
        hi,
        Point2::new(lo.x, hi.y),
    ])
    .expect("a rectangle is simple")
}

/// Step lengths, cost, rates, obstacles; the known solution.
fn finish(
    rng: &mut ChaCha8Rng,
    family: Family,
    seed: u64,
    shape: ShapeKind,
    scale: f64,
    motion: Motion,
) -> Case {
    let n_t = motion.effector.len() - 1;
    let n_c = motion.contacts[0].len();
    let duration = rng.random_range(0.5..2.0);
    let h: Vec<f64> = (0..=n_t)
        .map(|_| duration / n_t as f64 * rng.random_range(0.7..1.3))
        .collect();
    let cost_name = COSTS[(seed % COSTS.len() as u64) as usize];
    let weight = rng.random_range(0.5..2.0);
    let cost = match cost_name {
        "proximity" => vec![CostKind::Proximity],
        "motion" => vec![CostKind::Motion {
            direction: {
                let a = rng.random_range(-PI..PI);
                Vector2::new(a.cos(), a.sin())
            },
        }],
        "path_length" => vec![CostKind::PathLength {
            contacts: if rng.random_bool(0.5) {
                None
            } else {
                Some(vec![0])
            },
        }],
        "constant" => vec![CostKind::Constant],
        _ => vec![],
    }
    .into_iter()
    .map(|kind| CostTerm { weight, kind })
    .collect();
    // J_d rewards distance: bounded only with rate limits and a fixed start.
    let proximity = cost_name == "proximity";
    let rates = proximity || rng.random_bool(0.4);
    let fix_start = proximity || rng.random_bool(0.8);
    let e = &motion.effector;
    let (mut speed, mut turn) = (0.0f64, 0.0f64);
    for k in 1..=n_t {
        speed = speed.max((e[k].translation() - e[k - 1].translation()).norm() / h[k]);
        turn = turn.max((e[k].theta - e[k - 1].theta).abs() / h[k]);
    }
    let (max_speed, max_turn_rate) = if rates {
        let speed = if speed > 0.0 { speed } else { scale / duration };
        let turn = if turn > 0.0 { turn } else { 1.0 / duration };
        (
            Some(speed * rng.random_range(1.05..1.6)),
            Some(turn * rng.random_range(1.05..1.6)),
        )
    } else {
        (None, None)
    };
    let surfaces: Vec<Vec<Point2<f64>>> = (0..n_c)
        .map(|i| (0..=n_t).map(|k| effector_frame(&motion, i, k).0).collect())
        .collect();
    // Obstacles beside the swept effector surfaces (every surface point carried by every
    // known pose), a random gap away.
    let n_obstacles = if rng.random_bool(0.5) {
        rng.random_range(1..=2)
    } else {
        0
    };
    let (mut lo, mut hi) = (
        Point2::new(f64::INFINITY, f64::INFINITY),
        Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for pose in e {
        for p in surfaces.iter().flatten() {
            let w = pose.transform_point(p);
            lo = Point2::new(lo.x.min(w.x), lo.y.min(w.y));
            hi = Point2::new(hi.x.max(w.x), hi.y.max(w.y));
        }
    }
    let first_side = rng.random_range(0..4);
    let obstacles: Vec<Polygon> = (0..n_obstacles)
        .map(|j| {
            let gap = scale * rng.random_range(0.05..0.5);
            let (l, h) = (
                lo - Vector2::new(scale, scale),
                hi + Vector2::new(scale, scale),
            );
            match (first_side + 2 * j) % 4 {
                0 => rect(
                    Point2::new(l.x, lo.y - gap - scale),
                    Point2::new(h.x, lo.y - gap),
                ),
                1 => rect(
                    Point2::new(hi.x + gap, l.y),
                    Point2::new(hi.x + gap + scale, h.y),
                ),
                2 => rect(
                    Point2::new(l.x, hi.y + gap),
                    Point2::new(h.x, hi.y + gap + scale),
                ),
                _ => rect(
                    Point2::new(lo.x - gap - scale, l.y),
                    Point2::new(lo.x - gap, h.y),
                ),
            }
        })
        .collect();
    let steps = (0..=n_t)
        .map(|k| Step {
            object: motion.object.clone(),
            pose: motion.object_poses[k],
            h: h[k],
            contacts: motion.contacts[k].clone(),
        })
        .collect();
    let problem = ContactProblem {
        name: Some(format!("{family}-{seed}")),
        effector: EffectorSpec {
            dofs: motion.dofs,
            start: e[0],
            fix_start,
            max_speed,
            max_turn_rate,
        },
        steps,
        obstacles,
        cost,
        solver: SolverSpec::default(),
    };
    // Path lengths: the least-squares solution of each continuity equation, exact where the
    // construction is (the check below is verify's).
    let path_length = (0..n_c)
        .map(|i| {
            (1..=n_t)
                .map(|k| {
                    let (p0, d0) = effector_frame(&motion, i, k - 1);
                    let (p1, d1) = effector_frame(&motion, i, k);
                    let m = 0.5 * (d0 + d1);
                    (p1 - p0).dot(&m) / m.norm_squared()
                })
                .collect()
        })
        .collect();
    let known = ContactSolution {
        kind: ContactKind::Contact,
        status: Status::Solved,
        termination: Termination::not_run(),
        residuals: Residuals::unknown("a known motion, built forward"),
        parameterization: None,
        reason: None,
        objective: f64::NAN,
        iterations: 0,
        linear_solver: None,
        seconds: 0.0,
        max_violation: 0.0,
        effector: e.clone(),
        path_length,
        surfaces: surfaces.clone(),
    };
    Case {
        family,
        seed,
        shape,
        scale,
        cost: cost_name,
        obstacles: n_obstacles,
        rates,
        problem,
        known,
    }
}

/// What a solve of a case gave.
#[derive(Debug, Clone)]
pub struct Run {
    pub status: Status,
    pub iterations: usize,
    /// Wall time of the solve.
    pub seconds: f64,
    /// CPU time of the solving thread (Linux; the wall time elsewhere): the figure that a
    /// loaded machine does not inflate.
    pub cpu_seconds: f64,
    /// `verify`'s max violation of the reported point (`NaN` on an error).
    pub max_violation: f64,
    /// `verify` passed at the problem's tolerance.
    pub verified: bool,
    /// Ipopt's own return code (`None` on an error).
    pub ipopt_status: Option<IpoptStatus>,
    pub error: Option<String>,
}

impl Run {
    /// Solved and verified.
    pub fn ok(&self) -> bool {
        self.status == Status::Solved && self.verified
    }
}

/// The CPU time this thread has run, seconds (`/proc/thread-self/schedstat`, nanoseconds).
fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// A clock of the solving thread's CPU time where the system gives one, else of wall time.
struct Clock {
    wall: Instant,
    cpu: Option<f64>,
}

impl Clock {
    fn start() -> Self {
        Self {
            wall: Instant::now(),
            cpu: thread_cpu_seconds(),
        }
    }

    fn wall(&self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    fn cpu(&self) -> f64 {
        match (self.cpu, thread_cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => self.wall(),
        }
    }
}

/// Solves `case` with the default options and verifies the result; with `cpu_limit` (seconds
/// of the thread's CPU time) an observer stops the solve at the first iteration past it
/// (status `interrupted`).
pub fn run(case: &Case, cpu_limit: Option<f64>) -> Run {
    let clock = Clock::start();
    let mut stop = |_: &IterationInfo| match cpu_limit {
        Some(limit) if clock.cpu() > limit => ObserverAction::Stop,
        _ => ObserverAction::Continue,
    };
    let observer: Option<&mut dyn Observer> = Some(&mut stop);
    let result =
        contact::solve_with_costs(&case.problem, &SolveOptions::default(), vec![], observer);
    let (seconds, cpu_seconds) = (clock.wall(), clock.cpu());
    match result {
        Ok(outcome) => {
            let s = outcome.solution;
            let check = verify::verify(&case.problem, &s).ok();
            Run {
                status: s.status,
                iterations: s.iterations,
                seconds,
                cpu_seconds,
                max_violation: check.map_or(f64::NAN, |v| v.max_violation()),
                verified: check.is_some_and(|v| v.passed_for(&case.problem)),
                ipopt_status: Some(outcome.ipopt_status),
                error: None,
            }
        }
        Err(e) => Run {
            status: Status::Failed,
            iterations: 0,
            seconds,
            cpu_seconds,
            max_violation: f64::NAN,
            verified: false,
            ipopt_status: None,
            error: Some(e.to_string()),
        },
    }
}

/// `verify` of the known motion.
pub fn check_known(case: &Case) -> verify::Verification {
    verify::verify(&case.problem, &case.known).expect("the known solution has the problem's sizes")
}
