//! Figures and exports from the command line: `effopt render PROBLEM SOLUTION --out DIR`,
//! `effopt export SOLUTION --format stl|dxf|svg`, and the figures `effopt solve` writes.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use effopt::contact::solution::ContactSolution;
use effopt::contact::ContactProblem;
use effopt::grasp::auto::resolve_recorded;
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::solution::GraspSolution;
use effopt::io::{load_problem, Problem};
use effopt::render::{
    self, check_jaws, effector_profile_until, jaw_profiles, ContactMotion, FigureOptions,
    GraspDesign, Profile, ProfileOptions, RenderError,
};

use super::solve::write_bytes_atomic;
use super::{outdir, Outcome};

/// When figure work must stop: on SIGINT, SIGTERM or SIGHUP once the solve's handlers are
/// installed, and past `--time-limit` counted from the start of the figures (the solve before
/// them had its own limit).
pub struct StopCheck {
    deadline: Option<Instant>,
}

impl StopCheck {
    /// A check for work that starts now, limited to `time_limit` if given. It installs no
    /// signal handler: in `render` and `export` a signal keeps its default action and ends
    /// the process (every write is atomic); after a solve, the solve's handlers are in place.
    pub fn new(time_limit: Option<Duration>) -> Self {
        Self {
            deadline: time_limit.map(|t| Instant::now() + t),
        }
    }

    /// True once a stop signal came or the time is up.
    pub fn stop(&self) -> bool {
        super::observe::interrupted() || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// The message of a profile that could not be made, saying which stop ended it.
fn profile_error(e: RenderError) -> String {
    match e {
        RenderError::Stopped(_) if super::observe::interrupted() => format!("{e} (interrupted)"),
        RenderError::Stopped(_) => format!("{e} (time limit)"),
        e => e.to_string(),
    }
}

/// A contact solution's motion and its effector profile, or the renderer's reason why not.
type MotionProfile = (
    ContactMotion,
    Result<(Profile, effopt::render::ProfileReport), RenderError>,
);

/// The motion of a contact solution, validated against `problem`, and its effector profile
/// (or the renderer's reason why not), stopping as `stop` says.
fn motion_and_profile(
    problem: &ContactProblem,
    solution: &ContactSolution,
    options: &ProfileOptions,
    stop: &StopCheck,
) -> Result<MotionProfile, String> {
    let motion = ContactMotion::from_solution(solution);
    motion.validate(problem).map_err(|e| e.to_string())?;
    let profile = effector_profile_until(problem, &motion, options, &|| stop.stop());
    Ok((motion, profile))
}

/// The effector profile of a contact solution and its check line.
fn contact_profile(
    problem: &ContactProblem,
    solution: &ContactSolution,
    thickness: Option<f64>,
    stop: &StopCheck,
) -> Result<(ContactMotion, Profile, String, bool), String> {
    let options = ProfileOptions {
        thickness,
        ..ProfileOptions::default()
    };
    let (motion, profile) = motion_and_profile(problem, solution, &options, stop)?;
    let (profile, report) = profile.map_err(profile_error)?;
    Ok((motion, profile, report.to_string(), report.passed()))
}

/// The contact figures written, and why the effector profile is missing from them when it is.
pub struct ContactFigures {
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Set when the figures were drawn without the effector profile: the point is not usable
    /// (`not_converged`, `infeasible`, ...) and no profile can be carved from it.
    pub no_profile: Option<String>,
}

/// Writes `world.svg`, `effector.svg` and `motion.svg` of a contact solution into `out`,
/// stopping as `stop` says. A point that is not usable (its status neither `solved` nor
/// `feasible`) may leave no effector profile (its snapshots can cover every backing band): its
/// figures are then drawn without one and [`ContactFigures::no_profile`] says why; for a usable
/// point that is an error.
pub fn write_contact_figures(
    problem: &ContactProblem,
    solution: &ContactSolution,
    out: &Path,
    stop: &StopCheck,
) -> Result<ContactFigures, String> {
    let (motion, profile) =
        motion_and_profile(problem, solution, &ProfileOptions::default(), stop)?;
    let (profile, no_profile) = match profile {
        Ok((profile, _)) => (Some(profile), None),
        Err(RenderError::EmptyProfile(why)) if !solution.status.is_usable() => (
            None,
            Some(format!(
                "no effector profile for a {} point: {why}",
                solution.status
            )),
        ),
        Err(e) => return Err(profile_error(e)),
    };
    let files = render::contact_figure_files(
        problem,
        &motion,
        profile.as_ref(),
        &FigureOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok(ContactFigures {
        files: write_files(out, files)?,
        no_profile,
    })
}

/// The design of a kept gripper as the renderer's input; `None` without jaw polygons.
fn design(s: &effopt::grasp::solution::GripperSolution) -> Option<GraspDesign> {
    Some(GraspDesign {
        cost: Some(s.cost),
        grasps: s.configurations(),
        jaws: s.jaws.clone()?,
    })
}

/// The kept designs of a grasp solution as the renderer's input: the leading complete ones
/// (incomplete designs rank last and have no jaws to draw), so that `grasp-N.svg` is always
/// `solutions[N - 1]`.
fn designs(solution: &GraspSolution) -> Vec<GraspDesign> {
    solution.solutions.iter().map_while(design).collect()
}

/// Writes `grasp-1.svg`, `grasp-2.svg`, ... (one per kept solution) into `out`.
pub fn write_grasp_figures(
    problem: &GraspProblem,
    solution: &GraspSolution,
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    // Objects in auto mode: each design is drawn with the contacts it chose.
    let mut files = Vec::new();
    for (r, (d, s)) in designs(solution)
        .iter()
        .zip(&solution.solutions)
        .enumerate()
    {
        let resolved = resolve_recorded(problem, &s.grasps)?;
        let figure = render::grasp_figure(&resolved, d, r, &FigureOptions::default())
            .map_err(|e| e.to_string())?;
        files.push((format!("grasp-{}.svg", r + 1), figure.svg));
    }
    write_files(out, files)
}

fn write_files(out: &Path, files: Vec<(String, String)>) -> Result<Vec<PathBuf>, String> {
    let mut written = Vec::with_capacity(files.len());
    for (name, text) in files {
        let path = out.join(name);
        write_bytes_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// Reads a solution file as `T`, or says why it cannot (with the line and column).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}:{}:{}: not a solution of this problem's kind: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })
}

/// Arguments of `effopt render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The problem file.
    problem: PathBuf,
    /// Its solution (`solution.json`).
    solution: PathBuf,
    /// Output folder for the SVG figures.
    #[arg(long, short)]
    out: PathBuf,
}

/// Renders the figures of an existing solution.
pub fn render_command(args: &RenderArgs) -> Outcome {
    let problem = match load_problem(&args.problem) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    enum Read {
        Contact(ContactSolution),
        Grasp(GraspSolution),
    }
    let read = match &problem {
        Problem::Contact(_) => read_json(&args.solution).map(Read::Contact),
        Problem::Grasp(_) => read_json(&args.solution).map(Read::Grasp),
        Problem::GraspQuality(_) => Err(format!(
            "{}: kind: grasp-quality files have no solution to render",
            args.problem.display()
        )),
    };
    let read = match read {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    // A solution of another problem with the same counts would be drawn without complaint:
    // its written numbers must be the ones this problem gives (the solution records no
    // problem name, so a renamed problem still renders).
    if let (Problem::Contact(p), Read::Contact(s)) = (&problem, &read) {
        let mismatches = match effopt::contact::verify::verify(p, s) {
            Ok(v) => {
                let mut m = super::verify::contact_number_mismatches(p, s, &v);
                // The written surface points are this problem's contact points seen from
                // the written poses, or the solution is of another object.
                // A length: the tolerance times the characteristic length.
                let tol = effopt::contact::scale::ContactScale::tolerance(p);
                if v.surfaces.is_nan() || v.surfaces > tol {
                    m.push(format!(
                        "its surface points are up to {:.3e} away from this problem's contact points",
                        v.surfaces
                    ));
                }
                m
            }
            Err(e) => vec![e.to_string()],
        };
        if !mismatches.is_empty() {
            eprintln!(
                "error: {} does not look like a solution of {}: {}; render a solution with the problem it was solved for (`effopt verify` shows every difference)",
                args.solution.display(),
                args.problem.display(),
                mismatches.join(", ")
            );
            return Outcome::InvalidInput;
        }
    }
    // The folder is held while the figures are written (as `effopt solve` holds its own).
    let _lock = match outdir::claim(&args.out) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::Error;
        }
    };
    let stop = StopCheck::new(None);
    let written = match (&problem, &read) {
        (Problem::Contact(p), Read::Contact(s)) => {
            write_contact_figures(p, s, &args.out, &stop).map(|f| (f.files, f.no_profile))
        }
        (Problem::Grasp(p), Read::Grasp(s)) => {
            write_grasp_figures(p, s, &args.out).map(|files| (files, None))
        }
        _ => Ok((Vec::new(), None)),
    };
    match written {
        Ok((paths, no_profile)) => {
            for p in paths {
                eprintln!("wrote {}", p.display());
            }
            if let Some(why) = no_profile {
                eprintln!("note: {why}");
            }
            Outcome::Success
        }
        Err(e) => {
            // The solution was read: what failed is making or writing a figure.
            eprintln!("error: {e}");
            Outcome::Error
        }
    }
}

/// One file to export: its path, bytes, the check's report line and whether the check passed.
type ExportFile = (PathBuf, Vec<u8>, String, bool);

/// Export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Binary STL, the profile extruded by `--depth` (3D printing).
    Stl,
    /// DXF R12 outline (laser or water-jet cutting).
    Dxf,
    /// SVG outline, 1 unit = 1 mm.
    Svg,
}

/// Arguments of `effopt export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The solution file (`solution.json`).
    solution: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    format: Format,
    /// Backing thickness behind the contact surfaces (contact solutions; default: 20% of the
    /// surfaces' size).
    #[arg(long)]
    thickness: Option<f64>,
    /// Extrusion depth of the STL.
    #[arg(long, default_value_t = 1.0)]
    depth: f64,
    /// The problem file (default: `problem.toml` or `problem.json` beside the solution).
    #[arg(long)]
    problem: Option<PathBuf>,
    /// Grasp solutions: which kept design to export, numbered as in `solution.json` and
    /// `grasp-N.svg` (1 = the best).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    rank: u64,
    /// Output: for a contact solution a file named `*.<ext>` (the format's extension, any
    /// case), or any other path as a folder (created when missing) that receives
    /// `profile.<ext>`; for a gripper a folder that receives `jaw-0.<ext>` and `jaw-1.<ext>`.
    /// Default: the solution's folder (`profile.<ext>` is a name no figure uses).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Export even when the solution's status (the best design's, for a gripper) is not
    /// `solved` or `feasible`.
    #[arg(long)]
    force: bool,
    /// The flags of [`EXPORT_GRASP_ONLY`] given on the command line (filled in after parsing).
    #[arg(skip)]
    pub given: Vec<String>,
}

/// The arguments (ids) of `effopt export` that apply to gripper solutions only.
pub const EXPORT_GRASP_ONLY: &[&str] = &["rank"];

fn encode(format: Format, profile: &Profile, depth: f64, title: &str) -> Result<Vec<u8>, String> {
    match format {
        Format::Stl => render::stl_binary(profile, depth).map_err(|e| e.to_string()),
        Format::Dxf => Ok(render::dxf(profile).into_bytes()),
        Format::Svg => Ok(render::svg_outline(profile, title).into_bytes()),
    }
}

fn extension(format: Format) -> &'static str {
    match format {
        Format::Stl => "stl",
        Format::Dxf => "dxf",
        Format::Svg => "svg",
    }
}

/// Where a contact solution's profile goes: `out` itself when its name ends in `.<ext>` (any
/// case) and it is not a folder already, else `profile.<ext>` inside the folder `out` (or `dir`, the solution's, without one).
fn profile_path(out: Option<&Path>, dir: &Path, ext: &str) -> PathBuf {
    match out {
        Some(o) if o.is_dir() => o.join(format!("profile.{ext}")),
        Some(o)
            if o.extension()
                .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case(ext)) =>
        {
            o.to_path_buf()
        }
        Some(o) => o.join(format!("profile.{ext}")),
        None => dir.join(format!("profile.{ext}")),
    }
}

/// Why an export is not written, and the exit outcome that says so.
struct ExportRefusal(String, Outcome);

impl From<String> for ExportRefusal {
    /// An input that cannot be used (exit status 2).
    fn from(e: String) -> Self {
        ExportRefusal(e, Outcome::InvalidInput)
    }
}

/// Refuses a solution that is not usable (exit status 3) unless `--force`.
fn refuse_unusable(args: &ExportArgs, status: effopt::nlp::Status) -> Result<(), ExportRefusal> {
    if status.is_usable() || args.force {
        return Ok(());
    }
    Err(ExportRefusal(
        format!(
            "{}: the solution's status is `{status}`, not `solved` or `feasible`: its design does not meet the problem's constraints; nothing exported (--force exports it anyway)",
            args.solution.display()
        ),
        Outcome::NoSolution,
    ))
}

/// Exports a manufacturable profile of a solution, after checking it against the object at
/// every step; exit 3 (the files still written) when the check fails.
pub fn export_command(args: &ExportArgs) -> Outcome {
    if let Some(t) = args.thickness {
        if !(t.is_finite() && t > 0.0) {
            eprintln!("error: --thickness must be a positive number, got {t}");
            return Outcome::InvalidInput;
        }
    }
    if !(args.depth.is_finite() && args.depth > 0.0) {
        eprintln!(
            "error: --depth must be a positive number, got {}",
            args.depth
        );
        return Outcome::InvalidInput;
    }
    let dir = args
        .solution
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let problem_path = args.problem.clone().or_else(|| {
        ["problem.toml", "problem.json"]
            .iter()
            .map(|n| dir.join(n))
            .find(|p| p.exists())
    });
    let Some(problem_path) = problem_path else {
        eprintln!(
            "error: {}: no problem.toml or problem.json beside the solution; pass --problem FILE",
            args.solution.display()
        );
        return Outcome::InvalidInput;
    };
    let problem = match load_problem(&problem_path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let ext = extension(args.format);
    if let (Problem::Contact(_), Some(flag)) = (&problem, args.given.first()) {
        eprintln!(
            "error: {}: {flag} applies to grasp problems only, and this is a contact problem; leave it out",
            problem_path.display()
        );
        return Outcome::InvalidInput;
    }
    // Notes on the exported design that its checks do not count (jaw interpenetration).
    let mut notes = Vec::new();
    let result: Result<Vec<ExportFile>, ExportRefusal> = match &problem {
        Problem::Contact(p) => read_json::<ContactSolution>(&args.solution)
            .map_err(ExportRefusal::from)
            .and_then(|s| {
                refuse_unusable(args, s.status)?;
                let stop = StopCheck::new(None);
                let (_, profile, report, passed) = contact_profile(p, &s, args.thickness, &stop)?;
                let title = p.name.clone().unwrap_or_else(|| "effector".into());
                let path = profile_path(args.out.as_deref(), dir, ext);
                Ok(vec![(
                    path,
                    encode(args.format, &profile, args.depth, &title)?,
                    report,
                    passed,
                )])
            }),
        Problem::Grasp(p) => read_json::<GraspSolution>(&args.solution)
            .map_err(ExportRefusal::from)
            .and_then(|s| {
                let index = usize::try_from(args.rank - 1).unwrap_or(usize::MAX);
                let kept = s.solutions.get(index).ok_or_else(|| {
                    format!(
                        "{}: --rank {}: the solution keeps {} designs",
                        args.solution.display(),
                        args.rank,
                        s.solutions.len()
                    )
                })?;
                refuse_unusable(args, kept.status)?;
                let design = design(kept).ok_or_else(|| {
                    format!(
                        "{}: design {} has no jaw polygons: {}",
                        args.solution.display(),
                        args.rank,
                        kept.reason.as_deref().unwrap_or("they could not be built")
                    )
                })?;
                let profiles = jaw_profiles(&design).map_err(|e| e.to_string())?;
                notes.extend(super::grasp::interpenetration_note(
                    p,
                    kept,
                    index + 1,
                    &super::grasp::settings(false, false).nlp,
                ));
                let p = &resolve_recorded(p, &kept.grasps)?;
                let reports = check_jaws(p, &design, None, 8).map_err(|e| e.to_string())?;
                let base = args.out.clone().unwrap_or_else(|| dir.to_path_buf());
                let mut files = Vec::new();
                for (j, (profile, report)) in profiles.iter().zip(reports.iter()).enumerate() {
                    let path = base.join(format!("jaw-{j}.{ext}"));
                    files.push((
                        path,
                        encode(args.format, profile, args.depth, &format!("jaw {j}"))?,
                        report.to_string(),
                        report.passed(),
                    ));
                }
                Ok(files)
            }),
        Problem::GraspQuality(_) => Err(ExportRefusal::from(format!(
            "{}: kind: grasp-quality files have nothing to export",
            problem_path.display()
        ))),
    };
    let files = match result {
        Ok(f) => f,
        Err(ExportRefusal(e, outcome)) => {
            eprintln!("error: {e}");
            return outcome;
        }
    };
    let mut outcome = Outcome::Success;
    let mut locks = Vec::new();
    for (path, bytes, report, passed) in files {
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        // The folder is held while the export is written (as `effopt solve` holds its own).
        if locks.is_empty() {
            match outdir::claim(parent) {
                Ok(l) => locks.push(l),
                Err(e) => {
                    eprintln!("error: {e}");
                    return Outcome::Error;
                }
            }
        }
        if let Err(e) = write_bytes_atomic(&path, &bytes) {
            eprintln!("error: {e}");
            return Outcome::Error;
        }
        outln!("{}: {report}", path.display());
        if !passed {
            outcome = Outcome::NoSolution;
        }
    }
    for n in notes {
        eprintln!("note: {n}");
    }
    outcome
}
