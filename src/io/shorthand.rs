//! The motion shorthand of contact problems: `[object]`, `[motion]` and `[[contacts]]`, expanded
//! on read into the canonical `[[steps]]` (docs/problem-format.md, "Motion shorthand").
//!
//! The expansion produces raw steps, which then go through the same validation as a file's own
//! `[[steps]]`; [`Layout`] maps the expanded steps' field paths back to the fields the file has
//! (`object.polygon`, `motion.h[3]`, `contacts[1].t`), so errors point at what was written.
//!
//! Poses between keyframes `(T0, T1)` at steps `k0 < k1`, with `s = (k - k0) / (k1 - k0)`
//! (linear in the step index, not in time):
//! - `"se2"`: the constant twist `xi = log(T0^{-1} T1)`, `T(s) = T0 exp(s xi)`: a rotation about
//!   a fixed point, or a straight translation when the angles are equal;
//! - `"linear"`: `x`, `y` and `theta` each linear in `s`.
//!
//! The rotation of a keyframe pair is `theta1 - theta0` as written (not wrapped), so several
//! turns can be described.
//!
//! `rotate = { pivot, angle }` turns the pose `start` about the world point `pivot` by
//! `angle k / N_t` at step `k`.

use nalgebra::{Matrix2, Vector2};

use super::error::{one_of, FieldPath, Issue};
use super::raw::{RawContact, RawContactFile, RawH, RawKeyframe, RawMotion, RawStep, RawT};
use super::Limits;
use crate::geometry::pose::rotation;

const INTERPOLATIONS: [&str; 2] = ["se2", "linear"];

/// Where the validated steps' fields are in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Layout {
    /// The file's own `[[steps]]`.
    Steps,
    /// Expanded from the motion shorthand; `h_list` when `motion.h` is a list.
    Shorthand {
        /// `motion.h` is a list (one value per interval).
        h_list: bool,
    },
}

impl Layout {
    /// The list of steps as a whole.
    pub(crate) fn steps(self) -> FieldPath {
        match self {
            Layout::Steps => FieldPath::root().key("steps"),
            Layout::Shorthand { .. } => FieldPath::root().key("motion").key("steps"),
        }
    }

    /// Step `k` as a whole.
    pub(crate) fn step(self, k: usize) -> FieldPath {
        match self {
            Layout::Steps => FieldPath::root().key("steps").index(k),
            Layout::Shorthand { .. } => FieldPath::root().key("motion"),
        }
    }

    /// The object polygon of step `k`.
    pub(crate) fn object(self, k: usize) -> FieldPath {
        match self {
            Layout::Steps => self.step(k).key("object"),
            Layout::Shorthand { .. } => FieldPath::root().key("object").key("polygon"),
        }
    }

    /// The pose of step `k`.
    pub(crate) fn pose(self, k: usize) -> FieldPath {
        match self {
            Layout::Steps => self.step(k).key("pose"),
            Layout::Shorthand { .. } => FieldPath::root().key("motion"),
        }
    }

    /// The time step of step `k`.
    pub(crate) fn h(self, k: usize) -> FieldPath {
        match self {
            Layout::Steps => self.step(k).key("h"),
            Layout::Shorthand { h_list: false } => FieldPath::root().key("motion").key("h"),
            Layout::Shorthand { h_list: true } => FieldPath::root()
                .key("motion")
                .key("h")
                .index(k.saturating_sub(1)),
        }
    }

    /// The contact list of step `k`.
    pub(crate) fn contacts(self, k: usize) -> FieldPath {
        match self {
            Layout::Steps => self.step(k).key("contacts"),
            Layout::Shorthand { .. } => FieldPath::root().key("contacts"),
        }
    }

    /// Contact `i` of step `k`.
    pub(crate) fn contact(self, k: usize, i: usize) -> FieldPath {
        self.contacts(k).index(i)
    }

    /// The object of step `k` in words.
    pub(crate) fn object_name(self, k: usize) -> String {
        match self {
            Layout::Steps => format!("steps[{k}].object"),
            Layout::Shorthand { .. } => format!("the object at step {k}"),
        }
    }
}

/// The top-level keys of a contact file that choose its layout: `[[steps]]` or the shorthand.
pub(crate) const LAYOUT_KEYS: [&str; 4] = ["steps", "object", "motion", "contacts"];

/// The refusal of a file with both `[[steps]]` and shorthand fields (`shorthand` lists the
/// ones given, in the order of [`LAYOUT_KEYS`]), at the first shorthand field; `None` when
/// the layout is not mixed. Also asked when the file's structure fails to deserialize, so that
/// a stray `[[steps]]` in a shorthand file is reported as the mix it is, not as a step with
/// missing fields.
pub(crate) fn mixed_layout(steps: bool, shorthand: &[&str]) -> Option<Issue> {
    let first = shorthand.first().filter(|_| steps)?;
    let listed = shorthand
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ");
    Some(Issue::new(
        &FieldPath::root().key(first),
        format!(
            "the file has both `[[steps]]` and the motion shorthand ({listed}); the two \
             describe the same thing"
        ),
        "one of them: keep `[[steps]]` and remove `[object]`, `[motion]` and \
         `[[contacts]]`, or keep the shorthand and remove `[[steps]]` (`effopt expand` \
         writes the shorthand out as `[[steps]]`)",
    ))
}

/// The steps of a contact file: its own `[[steps]]`, or the expansion of the motion shorthand.
/// Mixing the two, or giving neither, is refused.
pub(crate) fn steps_of<'r>(
    raw: &'r RawContactFile,
    limits: &Limits,
) -> Result<(std::borrow::Cow<'r, [RawStep]>, Layout), Issue> {
    let root = FieldPath::root();
    let shorthand: Vec<&str> = [
        ("object", raw.object.is_some()),
        ("motion", raw.motion.is_some()),
        ("contacts", raw.contacts.is_some()),
    ]
    .iter()
    .filter(|(_, given)| *given)
    .map(|(k, _)| *k)
    .collect();
    if let Some(steps) = &raw.steps {
        if let Some(issue) = mixed_layout(true, &shorthand) {
            return Err(issue);
        }
        return Ok((std::borrow::Cow::Borrowed(steps), Layout::Steps));
    }
    let (Some(object), Some(motion), Some(contacts)) = (&raw.object, &raw.motion, &raw.contacts)
    else {
        if shorthand.is_empty() {
            return Err(Issue::new(
                &root.key("steps"),
                "the required field `steps` is missing (and there is no motion shorthand)",
                "the canonical `[[steps]]`, or the motion shorthand: `[object]`, `[motion]` and \
                 `[[contacts]]` (see docs/problem-format.md)",
            ));
        }
        let missing = [
            (
                "object",
                raw.object.is_none(),
                "[object] with polygon = ...",
            ),
            (
                "motion",
                raw.motion.is_none(),
                "[motion] with steps and keyframes or rotate",
            ),
            (
                "contacts",
                raw.contacts.is_none(),
                "[[contacts]] fixed on the object",
            ),
        ];
        let (key, _, what) = missing
            .iter()
            .find(|(_, m, _)| *m)
            .expect("some part is missing");
        return Err(Issue::new(
            &root.key(key),
            format!("the motion shorthand's `{key}` is missing"),
            format!("{what}: the shorthand needs `[object]`, `[motion]` and `[[contacts]]`"),
        ));
    };
    let mpath = root.key("motion");
    let n_t = intervals(motion, &mpath, limits)?;
    let hs = time_steps(motion.h.as_ref(), n_t, &mpath.key("h"))?;
    let poses = poses(motion, n_t, &mpath)?;
    let contacts_path = root.key("contacts");
    if contacts.is_empty() {
        return Err(Issue::new(
            &contacts_path,
            "the contact list is empty",
            "at least one [[contacts]] entry (N_c >= 1)",
        ));
    }
    if contacts.len() > limits.max_contacts_per_step {
        return Err(Issue::new(
            &contacts_path,
            format!(
                "{} contacts, more than the limit of {}",
                contacts.len(),
                limits.max_contacts_per_step
            ),
            format!(
                "at most {} contacts (Limits::max_contacts_per_step)",
                limits.max_contacts_per_step
            ),
        ));
    }
    let total = contacts.len().saturating_mul(n_t + 1);
    if total > limits.max_total_contacts {
        return Err(Issue::new(
            &contacts_path,
            format!("{total} contacts over all {} steps", n_t + 1),
            format!(
                "at most {} contacts in all (Limits::max_total_contacts)",
                limits.max_total_contacts
            ),
        ));
    }
    for (i, c) in contacts.iter().enumerate() {
        if let Some(RawT::Slide(s)) = c.t {
            let tpath = contacts_path.index(i).key("t");
            unit_interval(s.from, &tpath.key("from"))?;
            unit_interval(s.to, &tpath.key("to"))?;
        }
    }
    let steps = (0..=n_t)
        .map(|k| RawStep {
            object: (k == 0).then(|| object.polygon.clone()),
            pose: poses[k],
            h: Some(hs[k]),
            contacts: contacts.iter().map(|c| at_step(c, k, n_t)).collect(),
        })
        .collect();
    Ok((
        std::borrow::Cow::Owned(steps),
        Layout::Shorthand {
            h_list: matches!(motion.h, Some(RawH::List(_))),
        },
    ))
}

/// `N_t` from `motion.steps`, within `Limits::max_steps`.
fn intervals(motion: &RawMotion, mpath: &FieldPath, limits: &Limits) -> Result<usize, Issue> {
    let max = limits.max_steps.saturating_sub(1).max(1) as i64;
    if !(1..=max).contains(&motion.steps) {
        return Err(Issue::new(
            &mpath.key("steps"),
            format!("N_t = {} is out of range", motion.steps),
            format!(
                "the number of intervals N_t, from 1 to {max} (poses k = 0..N_t; \
                 Limits::max_steps = {})",
                limits.max_steps
            ),
        ));
    }
    Ok(motion.steps as usize)
}

fn unit_interval(t: f64, path: &FieldPath) -> Result<f64, Issue> {
    if (0.0..=1.0).contains(&t) {
        Ok(t)
    } else {
        Err(Issue::new(
            path,
            format!("t = {t} is outside the edge"),
            "a position t from 0 (vertex e) to 1 (vertex e + 1)",
        ))
    }
}

/// `h[k]`, `k = 0..=N_t`; step 0 (where h is unused) takes the first interval's value.
fn time_steps(h: Option<&RawH>, n_t: usize, path: &FieldPath) -> Result<Vec<f64>, Issue> {
    let positive = |v: f64, path: &FieldPath| {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(Issue::new(
                path,
                format!("time step h is {v}"),
                "a time step h > 0",
            ))
        }
    };
    match h {
        None => Ok(vec![1.0; n_t + 1]),
        Some(RawH::Every(v)) => Ok(vec![positive(*v, path)?; n_t + 1]),
        Some(RawH::List(list)) => {
            if list.len() != n_t {
                return Err(Issue::new(
                    path,
                    format!("{} time steps given for N_t = {n_t} intervals", list.len()),
                    format!("one number h, or a list of N_t = {n_t} time steps (k = 1..N_t)"),
                ));
            }
            let mut out = Vec::with_capacity(n_t + 1);
            for (i, v) in list.iter().enumerate() {
                out.push(positive(*v, &path.index(i))?);
            }
            out.insert(0, out[0]);
            Ok(out)
        }
    }
}

/// The object's pose at every step `k = 0..=N_t`.
fn poses(motion: &RawMotion, n_t: usize, mpath: &FieldPath) -> Result<Vec<[f64; 3]>, Issue> {
    match (&motion.keyframes, &motion.rotate) {
        (Some(_), Some(_)) => Err(Issue::new(
            &mpath.key("rotate"),
            "both `keyframes` and `rotate` are given",
            "one of them: `keyframes = [{ step, pose }, ...]` or `rotate = { pivot, angle }` \
             (with `start`)",
        )),
        (None, None) => Err(Issue::new(
            mpath,
            "the motion has neither `keyframes` nor `rotate`",
            "`keyframes = [{ step = 0, pose = [x, y, theta] }, ..., { step = N_t, pose = ... }]` \
             or `rotate = { pivot = [x, y], angle = a }`",
        )),
        (None, Some(r)) => {
            if motion.interpolation.is_some() {
                return Err(Issue::new(
                    &mpath.key("interpolation"),
                    "`interpolation` does not apply to `rotate`",
                    "`interpolation` only with `keyframes` (a rotation about a pivot is already \
                     a constant twist)",
                ));
            }
            let start = motion.start.unwrap_or([0.0; 3]);
            let pivot = Vector2::new(r.pivot[0], r.pivot[1]);
            let p0 = Vector2::new(start[0], start[1]);
            Ok((0..=n_t)
                .map(|k| {
                    let phi = r.angle * k as f64 / n_t as f64;
                    let p = pivot + rotation(phi) * (p0 - pivot);
                    [p.x, p.y, start[2] + phi]
                })
                .collect())
        }
        (Some(frames), None) => {
            if motion.start.is_some() {
                return Err(Issue::new(
                    &mpath.key("start"),
                    "`start` does not apply to `keyframes`",
                    "`start` only with `rotate`; with keyframes the pose at step 0 is the \
                     first keyframe's",
                ));
            }
            let ipath = mpath.key("interpolation");
            let se2 = match motion.interpolation.as_deref() {
                None | Some("se2") => true,
                Some("linear") => false,
                Some(other) => {
                    return Err(Issue::new(
                        &ipath,
                        format!("unknown interpolation `{other}`"),
                        one_of(other, &INTERPOLATIONS),
                    ))
                }
            };
            keyframe_poses(frames, n_t, se2, &mpath.key("keyframes"))
        }
    }
}

fn keyframe_poses(
    frames: &[RawKeyframe],
    n_t: usize,
    se2: bool,
    path: &FieldPath,
) -> Result<Vec<[f64; 3]>, Issue> {
    let cover = "keyframes at strictly increasing steps, the first at step 0 and the last at \
                 step N_t";
    if frames.len() < 2 {
        return Err(Issue::new(
            path,
            format!("{} keyframe(s) given", frames.len()),
            format!("at least 2 {cover} = {n_t}"),
        ));
    }
    if frames[0].step != 0 {
        return Err(Issue::new(
            &path.index(0).key("step"),
            format!("the first keyframe is at step {}", frames[0].step),
            format!("{cover} = {n_t}"),
        ));
    }
    for j in 1..frames.len() {
        if frames[j].step <= frames[j - 1].step {
            return Err(Issue::new(
                &path.index(j).key("step"),
                format!(
                    "keyframe {j} is at step {}, not after keyframe {}'s step {}",
                    frames[j].step,
                    j - 1,
                    frames[j - 1].step
                ),
                format!("{cover} = {n_t}"),
            ));
        }
    }
    let last = frames.len() - 1;
    if frames[last].step != n_t as i64 {
        return Err(Issue::new(
            &path.index(last).key("step"),
            format!("the last keyframe is at step {}", frames[last].step),
            format!("{cover} = {n_t} (motion.steps)"),
        ));
    }
    let mut out = Vec::with_capacity(n_t + 1);
    out.push(frames[0].pose);
    for j in 1..frames.len() {
        let (a, b) = (&frames[j - 1], &frames[j]);
        let (k0, k1) = (a.step as usize, b.step as usize);
        let twist = if se2 {
            Some(Twist::between(a.pose, b.pose).ok_or_else(|| {
                Issue::new(
                    &path.index(j).key("pose"),
                    format!(
                        "keyframes {} and {j} differ by whole turns ({:.6} rad) and a \
                         translation, which no constant twist joins",
                        j - 1,
                        b.pose[2] - a.pose[2]
                    ),
                    "an intermediate keyframe, or interpolation = \"linear\"",
                )
            })?)
        } else {
            None
        };
        for k in k0 + 1..k1 {
            let s = (k - k0) as f64 / (k1 - k0) as f64;
            out.push(match &twist {
                Some(t) => t.at(a.pose, s),
                None => std::array::from_fn(|c| a.pose[c] + s * (b.pose[c] - a.pose[c])),
            });
        }
        out.push(b.pose);
    }
    Ok(out)
}

/// `V(phi)`, the left Jacobian of SE(2): `exp([v, phi])` translates by `V(phi) v`.
fn left_jacobian(phi: f64) -> Matrix2<f64> {
    let (a, b) = if phi.abs() < 1e-4 {
        let p2 = phi * phi;
        (
            1.0 - p2 / 6.0 + p2 * p2 / 120.0,
            phi / 2.0 - phi * p2 / 24.0,
        )
    } else {
        (phi.sin() / phi, (1.0 - phi.cos()) / phi)
    };
    Matrix2::new(a, -b, b, a)
}

/// A constant twist `xi = log(T0^{-1} T1) = (v, phi)` in the frame of `T0`.
struct Twist {
    v: Vector2<f64>,
    phi: f64,
}

impl Twist {
    /// The twist from `t0` to `t1`; `None` when the rotation is a non-zero whole number of
    /// turns and there is a translation (`V(phi)` is singular there).
    fn between(t0: [f64; 3], t1: [f64; 3]) -> Option<Twist> {
        let phi = t1[2] - t0[2];
        let d = rotation(t0[2]).transpose() * Vector2::new(t1[0] - t0[0], t1[1] - t0[1]);
        if d == Vector2::zeros() {
            return Some(Twist { v: d, phi });
        }
        // V(phi) = rho R(beta) with rho = |2 sin(phi / 2) / phi|, zero at whole turns.
        let jac = left_jacobian(phi);
        if jac.determinant().sqrt() <= 1e-9 {
            return None;
        }
        Some(Twist {
            v: jac.try_inverse()? * d,
            phi,
        })
    }

    /// `T0 exp(s xi)`.
    fn at(&self, t0: [f64; 3], s: f64) -> [f64; 3] {
        let p = rotation(t0[2]) * (left_jacobian(s * self.phi) * (self.v * s));
        [t0[0] + p.x, t0[1] + p.y, t0[2] + s * self.phi]
    }
}

/// Contact `c` at step `k` of `n_t`: a sliding `t` becomes its value there.
fn at_step(c: &RawContact, k: usize, n_t: usize) -> RawContact {
    let mut out = c.clone();
    if let Some(RawT::Slide(s)) = c.t {
        let t = if k == n_t {
            s.to
        } else {
            s.from + (s.to - s.from) * k as f64 / n_t as f64
        };
        out.t = Some(RawT::At(t));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|c| (a[c] - b[c]).abs() < 1e-12)
    }

    #[test]
    fn a_constant_twist_turns_about_a_fixed_point() {
        // A quarter turn about the pivot (1, 0) of a frame at the origin.
        let t0 = [0.0, 0.0, 0.0];
        let t1 = [1.0, -1.0, std::f64::consts::FRAC_PI_2];
        let tw = Twist::between(t0, t1).unwrap();
        assert!(close(tw.at(t0, 1.0), t1));
        for s in [0.25, 0.5, 0.8] {
            let p = tw.at(t0, s);
            // The pivot stays where it is: R(theta) (pivot - p0) + p(s) = pivot (in the world).
            let pivot_in_0 = Vector2::new(1.0, 0.0);
            let w = rotation(p[2]) * pivot_in_0 + Vector2::new(p[0], p[1]);
            assert!((w - Vector2::new(1.0, 0.0)).norm() < 1e-12, "{s}: {w}");
        }
    }

    #[test]
    fn equal_angles_translate_straight_and_whole_turns_with_translation_are_refused() {
        let t0 = [1.0, 2.0, 0.3];
        let t1 = [3.0, -2.0, 0.3];
        let tw = Twist::between(t0, t1).unwrap();
        assert!(close(tw.at(t0, 0.5), [2.0, 0.0, 0.3]));
        assert!(Twist::between(t0, [3.0, -2.0, 0.3 + std::f64::consts::TAU]).is_none());
        // A whole turn in place is a twist.
        let turn = Twist::between(t0, [1.0, 2.0, 0.3 + std::f64::consts::TAU]).unwrap();
        assert!(close(
            turn.at(t0, 0.5),
            [1.0, 2.0, 0.3 + std::f64::consts::PI]
        ));
    }

    #[test]
    fn small_angles_use_the_series_continuously() {
        for phi in [1e-5, 0.99e-4, 1.01e-4, 1e-3] {
            let v = left_jacobian(phi);
            let exact = Matrix2::new(
                phi.sin() / phi,
                -(1.0 - phi.cos()) / phi,
                (1.0 - phi.cos()) / phi,
                phi.sin() / phi,
            );
            assert!((v - exact).norm() < 1e-10, "{phi}");
        }
    }
}
