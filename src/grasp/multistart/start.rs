//! The start of a run (module docs of [`super`]): a QP-feasible orientation per object from
//! the contacts' normals, random edge positions where the file gives none, random vertical
//! stacking; every random number from [`run_rng`].

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{MultistartSettings, StartReport};
use crate::geometry::{rotation, Pose};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::nlp::{max_diameter, GraspSettings};
use crate::grasp::problem::GraspProblem;
use crate::grasp::qp::{GraspQp, Preload};

/// The random generator of run `run` of a problem with seed `seed`.
pub fn run_rng(seed: u64, run: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(run as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(b"effoptGr");
    ChaCha8Rng::from_seed(bytes)
}

/// A start: the NLP variables and how they were made.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Per-object configurations.
    pub grasps: Vec<ObjectGrasp>,
    /// The report.
    pub report: StartReport,
}

/// Where the candidate screen found an object's contacts QP-feasible
/// ([`crate::grasp::auto::Candidate`]): a start for an object whose contacts the program chose.
#[derive(Debug, Clone, PartialEq)]
pub struct StartHint {
    /// The orientation `theta_E - theta_O` of the screen.
    pub theta: f64,
    /// The edge positions of the screen, one per contact.
    pub t: Vec<f64>,
}

/// Largest random change of a hinted edge position (the screen's `t`).
const HINT_T_JITTER: f64 = 0.1;

/// Builds run `run`'s start (deterministic in `(problem.seed, run)`).
pub fn make_start(problem: &GraspProblem, run: usize, settings: &MultistartSettings) -> Start {
    make_start_from(problem, run, settings, &[])
}

/// As [`make_start`], with the screen's orientation and edge positions for the objects whose
/// `hints` entry is set (auto mode): the start's `t` is the screen's, each moved by at most
/// `0.1` at random, its orientation jittered around the screen's as around the normals' axis
/// otherwise; when no jittered attempt is QP-feasible, the screen's own orientation and `t`
/// (QP-feasible by the screen) are tried before random orientations.
pub fn make_start_from(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    hints: &[Option<StartHint>],
) -> Start {
    let mut rng = run_rng(problem.seed, run);
    let s = &settings.start;
    let diameter = max_diameter(problem);
    let mut attempts = Vec::new();
    let mut infeasible = Vec::new();
    // Per object: relative orientation phi = theta_E - theta_O and t.
    let mut phis = Vec::new();
    let mut ts = Vec::new();
    for (k, o) in problem.objects.iter().enumerate() {
        let hint = hints
            .get(k)
            .and_then(Option::as_ref)
            .filter(|h| h.t.len() == o.object.contacts.len());
        let mut t: Vec<f64> = o
            .object
            .contacts
            .iter()
            .zip(&o.t_given)
            .enumerate()
            .map(|(i, (c, &given))| match hint {
                // Within the edge margin's bounds [f, 1 - f] (f < 0.5, so lo < hi).
                _ if given => problem.clamp_t(c.t),
                Some(h) => problem.clamp_t(h.t[i] + HINT_T_JITTER * rng.random_range(-1.0..1.0)),
                None => {
                    let (lo, hi) = problem.t_bounds();
                    rng.random_range(lo.max(0.2)..hi.min(0.8))
                }
            })
            .collect();
        let phi0 = match hint {
            Some(h) => h.theta,
            None => {
                let mut axis = nalgebra::Vector2::zeros();
                for c in &o.object.contacts {
                    axis += o.object.inward_normal(c.edge) * c.jaw.closing_sign();
                }
                axis.y.atan2(axis.x)
            }
        };
        let mut qps = qps_of(problem, k, &settings.nlp);
        let feasible = |phi: f64, t: &[f64], qps: &mut [GraspQp]| {
            qps.iter_mut().all(|q| q.grasp_metric(phi, t).is_ok())
        };
        let mut found = None;
        let mut tries = 0;
        for a in 0..s.jitter_attempts {
            tries += 1;
            let scale = s.theta_jitter * (1.0 - a as f64 / s.jitter_attempts as f64);
            let phi = phi0 + scale * rng.random_range(-1.0..1.0);
            if feasible(phi, &t, &mut qps) {
                found = Some(phi);
                break;
            }
        }
        if let (None, Some(h)) = (found, hint) {
            tries += 1;
            if feasible(h.theta, &t, &mut qps) {
                found = Some(h.theta);
            } else {
                let screened: Vec<f64> = o
                    .object
                    .contacts
                    .iter()
                    .zip(&o.t_given)
                    .zip(&h.t)
                    .map(|((c, &given), &ht)| if given { c.t } else { ht })
                    .collect();
                if feasible(h.theta, &screened, &mut qps) {
                    found = Some(h.theta);
                    t = screened;
                }
            }
        }
        if found.is_none() {
            for _ in 0..s.random_attempts {
                tries += 1;
                let phi = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                if feasible(phi, &t, &mut qps) {
                    found = Some(phi);
                    break;
                }
            }
        }
        attempts.push(tries);
        if found.is_none() {
            infeasible.push(k);
        }
        phis.push(found.unwrap_or(phi0));
        ts.push(t);
    }
    // Vertical stacking in a random order with random gaps (E frame y axis).
    let n = problem.objects.len();
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
    let mut grasps: Vec<Option<ObjectGrasp>> = vec![None; n];
    let mut y = 0.0;
    for &k in &order {
        let o = &problem.objects[k];
        let r = rotation(phis[k]);
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for v in o.object.polygon.vertices() {
            let p = r * v.coords;
            xmin = xmin.min(p.x);
            xmax = xmax.max(p.x);
            ymin = ymin.min(p.y);
            ymax = ymax.max(p.y);
        }
        // Object origin in E: centred between the jaws, its bottom at the stack height y.
        let o_e = nalgebra::Vector2::new(-0.5 * (xmin + xmax), y - ymin);
        y += (ymax - ymin) + s.max_gap * diameter * rng.random::<f64>();
        let theta_e = o.pose.theta + phis[k];
        let p_e = o.pose.translation() - rotation(theta_e) * o_e;
        grasps[k] = Some(ObjectGrasp {
            effector: Pose::new(p_e.x, p_e.y, theta_e),
            opening: xmax - xmin,
            t: ts[k].clone(),
        });
    }
    // Centre the stack on the jaw frames' origins (where J_PC pulls the contacts).
    let mut grasps: Vec<ObjectGrasp> = grasps
        .into_iter()
        .map(|g| g.expect("every object placed"))
        .collect();
    for g in &mut grasps {
        let shift = rotation(g.effector.theta) * nalgebra::Vector2::new(0.0, 0.5 * y);
        g.effector.x += shift.x;
        g.effector.y += shift.y;
    }
    Start {
        grasps,
        report: StartReport {
            feasible: infeasible.is_empty(),
            attempts,
            infeasible_objects: infeasible,
        },
    }
}

fn qps_of(problem: &GraspProblem, k: usize, settings: &GraspSettings) -> Vec<GraspQp> {
    let o = &problem.objects[k].object;
    let mk = |p, w| GraspQp::new(o, problem.friction, p, w, &settings.qp).ok();
    let list = if problem.torque_robust {
        vec![
            mk(Preload::Free, [0.0, 0.0, 1.0]),
            mk(Preload::Free, [0.0, 0.0, -1.0]),
        ]
    } else {
        vec![mk(Preload::Fixed(problem.preload), problem.wrench)]
    };
    list.into_iter().flatten().collect()
}

/// With no external force to resist (torque-robust, or a zero wrench), jaw 1 must push back.
fn no_external_force(problem: &GraspProblem) -> bool {
    problem.torque_robust || (problem.wrench[0] == 0.0 && problem.wrench[1] == 0.0)
}

/// The largest push along `d` a contact with inward normal `n` can exert on the object, per
/// unit normal force: `n.d + mu |t.d|` (the force on the object is `c_n n + c_t t`).
fn reach(mu: f64, n: nalgebra::Vector2<f64>, d: nalgebra::Vector2<f64>) -> f64 {
    let tangent = nalgebra::Vector2::new(-n.y, n.x);
    n.dot(&d) + mu * tangent.dot(&d).abs()
}

/// The necessary cone condition at closing direction `phi` for object `k`
/// ([`orientation_diagnosis`]): some jaw-0 contact's cone reaches along `a`, and with no
/// external force some jaw-1 contact's along `-a`.
fn cones_allow(problem: &GraspProblem, k: usize, phi: f64) -> bool {
    let o = &problem.objects[k].object;
    let a = nalgebra::Vector2::new(phi.cos(), phi.sin());
    let pushes = |sign: f64| {
        o.contacts
            .iter()
            .filter(|c| c.jaw.closing_sign() == sign)
            .any(|c| reach(problem.friction, o.inward_normal(c.edge), a * sign) > 1e-12)
    };
    pushes(1.0) && (!no_external_force(problem) || pushes(-1.0))
}

/// Why no orientation of object `k` can be QP-feasible, from its contacts' normals and the
/// friction alone (the first two cases of [`orientation_diagnosis`], which hold for every edge
/// position `t`); `None` when the cones allow some orientation (or there is no object `k`).
/// Cheap (no QP): `effopt check` runs it on every hand-placed object.
pub fn cone_obstruction(problem: &GraspProblem, k: usize) -> Option<String> {
    let o = &problem.objects.get(k)?.object;
    let mu = problem.friction;
    let no_force = no_external_force(problem);
    let cones_allow = |phi: f64| cones_allow(problem, k, phi);
    let reach = |n, d| reach(mu, n, d);
    const SWEEP: usize = 720;
    let fine =
        |i: usize| -std::f64::consts::PI + std::f64::consts::TAU * i as f64 / (8 * SWEEP) as f64;
    if !(0..8 * SWEEP).any(|i| cones_allow(fine(i))) {
        return Some(format!(
            "no orientation can be feasible: no closing direction lets the jaws push within the \
             contacts' friction cones (mu = {mu})"
        ));
    }
    // Every contact's cone lies in the open half-plane `f.d > 0` when none can push along
    // `-d`: the least push along `d`, `n.d - mu |t.d|`, is `-reach(n, -d)`.
    let one_side = |phi: f64| {
        let d = nalgebra::Vector2::new(phi.cos(), phi.sin());
        o.contacts
            .iter()
            .all(|c| reach(o.inward_normal(c.edge), -d) < -1e-12)
    };
    if no_force {
        // The middle of the arc of such directions, not its first sampled edge: for both jaws
        // on one face that is the face's inward normal.
        let sides: Vec<bool> = (0..8 * SWEEP).map(|i| one_side(fine(i))).collect();
        if let Some(phi) = middle_of_longest_arc(&sides).map(|m| {
            let phi = -std::f64::consts::PI + std::f64::consts::TAU * m / (8 * SWEEP) as f64;
            // Back into [-pi, pi) after a run that wraps past pi.
            (phi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        }) {
            return Some(format!(
                "no orientation can be feasible: every contact's friction cone (mu = {mu}) pushes \
                 the object towards direction {phi:.4} rad, so the contact forces cannot balance; \
                 choose edges that face each other"
            ));
        }
    }
    None
}

/// Why object `k` has no QP-feasible start orientation with edge positions `t`, in words:
/// - "no orientation can be feasible" when no closing direction `a` satisfies the necessary
///   condition of the contacts' friction cones (jaw 0 must push along `a` with preload `F > 0`,
///   Eq. (3.1e), so some jaw-0 contact's cone `{n + s t : |s| <= mu}` must reach along `a`;
///   with no external force, jaw 1 must push back along `-a` in the same way); this holds
///   for every `t`, as the normals do not depend on it;
/// - "no orientation can be feasible" too when, with no external force, every contact's
///   friction cone lies in one open half-plane `{f : f.d > 0}`: the contact forces cannot then
///   sum to zero (Eq. (3.1b)) unless all vanish, which the preload forbids (both contacts on one
///   face, for any friction below the face's own tangent);
/// - otherwise a deterministic sweep of 720 orientations re-solves the grasp QPs at `t`: a
///   feasible one means only this start's random attempts failed; none means the cones allow
///   it but this `t` does not (other edge positions may).
pub fn orientation_diagnosis(
    problem: &GraspProblem,
    k: usize,
    t: &[f64],
    settings: &GraspSettings,
) -> String {
    if problem.objects.get(k).is_none() {
        return "no such object".to_owned();
    }
    if let Some(why) = cone_obstruction(problem, k) {
        return why;
    }
    const SWEEP: usize = 720;
    let angle = |i: usize| -std::f64::consts::PI + std::f64::consts::TAU * i as f64 / SWEEP as f64;
    let mut qps = qps_of(problem, k, settings);
    let feasible = (0..SWEEP).map(angle).find(|&phi| {
        cones_allow(problem, k, phi) && qps.iter_mut().all(|q| q.grasp_metric(phi, t).is_ok())
    });
    match feasible {
        Some(phi) => format!(
            "orientation {phi:.4} rad relative to the object is QP-feasible with this start's \
             t: only this start's attempts failed"
        ),
        None => format!(
            "none of {SWEEP} orientations is QP-feasible with this start's t = {t:?}; the \
             friction cones allow closing directions, so other edge positions may work"
        ),
    }
}

/// The middle, as a fractional index, of the longest circular run of `true` in `flags` (the
/// samples of a full turn); `None` when none is set.
fn middle_of_longest_arc(flags: &[bool]) -> Option<f64> {
    let n = flags.len();
    if !flags.iter().any(|&f| f) {
        return None;
    }
    if flags.iter().all(|&f| f) {
        return Some(0.0);
    }
    // Start just after a `false`, so that no run is cut in two by the wrap.
    let first_false = flags.iter().position(|&f| !f)?;
    let (mut best, mut run) = ((0usize, 0usize), None::<usize>);
    for j in 1..=n {
        let i = (first_false + j) % n;
        match (flags[i], run) {
            (true, None) => run = Some(j),
            (false, Some(start)) => {
                if j - start > best.1 {
                    best = (start, j - start);
                }
                run = None;
            }
            _ => {}
        }
    }
    let (start, len) = best;
    let middle = first_false as f64 + start as f64 + 0.5 * (len as f64 - 1.0);
    Some(middle.rem_euclid(n as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{parse_str, Format, Problem};

    #[test]
    fn the_middle_of_the_longest_arc_wraps_around() {
        assert_eq!(middle_of_longest_arc(&[false; 4]), None);
        assert_eq!(
            middle_of_longest_arc(&[false, true, true, true, false, true]),
            Some(2.0)
        );
        // The run 7, 0, 1 wraps: its middle is index 0.
        let wrapped = [true, true, false, true, false, false, false, true];
        assert_eq!(middle_of_longest_arc(&wrapped), Some(0.0));
    }

    fn square(contacts: &str, friction: f64) -> GraspProblem {
        let text = format!(
            "kind = \"grasp\"\nfriction = {friction}\n[[objects]]\n\
             polygon = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n\
             pose = [0.0, 0.0, 0.0]\ncontacts = [{contacts}]\n"
        );
        match parse_str(&text, Format::Toml, "t.toml".as_ref()) {
            Ok(Problem::Grasp(p)) => p,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_diagnosis_tells_impossible_cones_from_an_unlucky_start() {
        let settings = GraspSettings::default();
        // Opposite faces: the square grasp is feasible at phi = 0.
        let ok = square("{ edge = 3, jaw = 0 }, { edge = 1, jaw = 1 }", 0.3);
        let why = orientation_diagnosis(&ok, 0, &[0.5, 0.5], &settings);
        assert!(why.contains("only this start's attempts failed"), "{why}");
        // Both jaws on the same face without friction: jaw 0 pushes along +n only, jaw 1
        // along -a must also be +n: impossible.
        let same = square("{ edge = 0, jaw = 0 }, { edge = 0, jaw = 1 }", 0.0);
        let why = orientation_diagnosis(&same, 0, &[0.3, 0.7], &settings);
        assert!(why.contains("no orientation can be feasible"), "{why}");
        // With friction the jaws can push along the face, but both cones still lie above it:
        // the normal forces cannot balance.
        let same = square("{ edge = 0, jaw = 0 }, { edge = 0, jaw = 1 }", 0.5);
        let why = orientation_diagnosis(&same, 0, &[0.3, 0.7], &settings);
        assert!(why.contains("cannot balance"), "{why}");
        // ... and they push it along the bottom face's inward normal, +y (pi/2).
        assert!(why.contains("direction 1.5708 rad"), "{why}");
        // Adjacent faces with friction 0.5: the cones do not share an open half-plane only if
        // they span it; here they do share one, so the diagnosis names the imbalance.
        let adjacent = square("{ edge = 0, jaw = 0 }, { edge = 1, jaw = 1 }", 0.5);
        let why = orientation_diagnosis(&adjacent, 0, &[0.5, 0.5], &settings);
        assert!(why.contains("cannot balance"), "{why}");
    }
}
