//! Which sparse symmetric indefinite solver Ipopt factorizes its KKT systems with.
//!
//! Debian's Ipopt 3.11 ships MUMPS and a run-time loader for the HSL routines: with
//! `linear_solver = ma27` it opens `libhsl.so` and looks up MA27's entry points. effopt builds
//! its own `libhsl.so` (the `effopt-ldl` crate, `ffi/ldl/`): MA27's interface over an LDLᵀ
//! with 1 × 1 and 2 × 2 pivots (one dense front for small systems, a multifrontal
//! factorization above), which on the small KKT systems of the Chapter-2 examples costs a
//! fraction of MUMPS's fixed per-call overhead.
//!
//! Before the first solve that wants it, [`select`] loads that library by its path with
//! `RTLD_GLOBAL` (its SONAME is `libhsl.so`, so Ipopt's own `dlopen("libhsl.so")` then finds
//! the library already in the process). Where it looks, in order: the file named by
//! `EFFOPT_LIBHSL` when that variable is set (and nowhere else then); else `libhsl.so` in the
//! `deps/` folder beside the executable, beside it, and the same in its parent folder (cargo's `target/release/`
//! layout for binaries, tests and examples). When it cannot be loaded, the solve falls back to
//! MUMPS and [`Selection::fallback`] says why.
//!
//! [`Choice::Auto`] is the default: MUMPS for KKT systems of at most [`AUTO_MUMPS_MAX_ROWS`]
//! rows, the LDLᵀ above (where MUMPS is several times slower per iteration and a factorization
//! of it cannot be interrupted, docs/linear-solver.md); [`Choice::Mumps`] and [`Choice::Ldl`]
//! ask for one of them at every size.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::OnceLock;

use crate::nlp::options::{OptionValue, SolverOptions};

/// The linear solver a solve runs with, written `"mumps"` or `"ldl"` in result files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// MUMPS, Ipopt's built-in solver in Debian's package.
    Mumps,
    /// effopt's Bunch–Kaufman LDLᵀ through Ipopt's MA27 interface (`ffi/ldl/`).
    Ldl,
}

impl LinearSolver {
    /// The name written in outputs: `mumps` or `ldl`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mumps => "mumps",
            Self::Ldl => "ldl",
        }
    }
}

/// What the user asked for. The default is [`Choice::Auto`]: MUMPS on the small systems, where
/// the two solvers' rounding sends Ipopt down different paths on the non-smooth contact
/// problems and MUMPS's have solved more of the generated family; the LDLᵀ on the large ones,
/// where MUMPS is several times slower per iteration and cannot be stopped inside a
/// factorization (docs/benchmarks.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Choice {
    /// MUMPS for KKT systems of at most [`AUTO_MUMPS_MAX_ROWS`] rows, the LDLᵀ above.
    #[default]
    Auto,
    /// MUMPS always.
    Mumps,
    /// The LDLᵀ always (MUMPS only when the library cannot be loaded).
    Ldl,
}

impl Choice {
    /// The name `--linear-solver` takes: `auto`, `mumps` or `ldl`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Mumps => "mumps",
            Self::Ldl => "ldl",
        }
    }
}

impl std::str::FromStr for Choice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "mumps" => Ok(Self::Mumps),
            "ldl" => Ok(Self::Ldl),
            _ => Err(format!(
                "unknown linear solver `{s}` (expected auto, mumps or ldl)"
            )),
        }
    }
}

/// Largest KKT system (rows, `n + 2m`) [`Choice::Auto`] gives MUMPS; above it takes the LDLᵀ.
/// Measured on the generator's square slide (2026-12-17, docs/benchmarks.md): at `N_t` = 50
/// and 100 (about 6 000-10 000 and 12 000-21 000 rows) MUMPS reached a 150 s time limit after
/// 119 and 88 iterations (45 and 59 CPU-s) where the LDLᵀ solved in 70 and 171 (0.44 and 2.6
/// CPU-s); at 200 a MUMPS run did not stop at its limit (a factorization is not interrupted)
/// while the LDLᵀ polls the stop per pivot. Every example (at most about 4 000 rows), the
/// generated contact family and the grasp problems stay below it, with MUMPS as before.
pub const AUTO_MUMPS_MAX_ROWS: usize = 10_000;

/// [`DEFAULT`] before any [`set_default`].
const UNSET: u8 = u8::MAX;

static DEFAULT: AtomicU8 = AtomicU8::new(UNSET);

/// The environment variable [`default_choice`] reads when [`set_default`] was not called:
/// `auto`, `mumps` or `ldl` (the CLI sets it for its grasp worker processes; benches and tests
/// of the library can be run with either solver through it).
pub const CHOICE_VAR: &str = "EFFOPT_LINEAR_SOLVER";

/// Sets the process-wide choice used by solves whose options name none (the CLI's
/// `--linear-solver`).
pub fn set_default(choice: Choice) {
    DEFAULT.store(
        match choice {
            Choice::Mumps => 0,
            Choice::Auto => 1,
            Choice::Ldl => 2,
        },
        Ordering::Relaxed,
    );
}

/// The process-wide choice: [`set_default`]'s, else [`CHOICE_VAR`]'s when it names one, else
/// [`Choice::Auto`].
pub fn default_choice() -> Choice {
    choice_of(DEFAULT.load(Ordering::Relaxed), || {
        std::env::var(CHOICE_VAR).ok()
    })
}

/// [`default_choice`] for the stored state `state`, with `var` the environment variable's value.
fn choice_of(state: u8, var: impl FnOnce() -> Option<String>) -> Choice {
    match state {
        0 => Choice::Mumps,
        2 => Choice::Ldl,
        UNSET => var().and_then(|v| v.parse().ok()).unwrap_or_default(),
        _ => Choice::Auto,
    }
}

/// The outcome of [`select`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Selection {
    /// The solver the solve runs with.
    pub solver: LinearSolver,
    /// Why the LDLᵀ was wanted but MUMPS is used (the library could not be loaded).
    pub fallback: Option<String>,
}

/// Rows of Ipopt's full-space KKT system for `n` variables and `m` constraints, at most:
/// x, the slacks of inequalities and the multipliers of all constraints (n + 2m).
pub fn kkt_rows(n: usize, m: usize) -> usize {
    n + 2 * m
}

/// Chooses the linear solver for a KKT system of `rows` rows, loading the LDLᵀ library the
/// first time it is wanted.
pub fn select(choice: Choice, rows: usize) -> Selection {
    let wanted = match choice {
        Choice::Mumps => false,
        Choice::Ldl => true,
        Choice::Auto => rows > AUTO_MUMPS_MAX_ROWS,
    };
    if !wanted {
        return Selection {
            solver: LinearSolver::Mumps,
            fallback: None,
        };
    }
    match load() {
        Ok(_) => Selection {
            solver: LinearSolver::Ldl,
            fallback: None,
        },
        Err(e) => Selection {
            solver: LinearSolver::Mumps,
            fallback: Some(e.clone()),
        },
    }
}

/// The selection for a solve with `options` of a KKT system of `rows` rows: an Ipopt option
/// `linear_solver` among the user's entries decides (`ma27` loads the library, anything else is
/// reported as MUMPS); else [`SolverOptions::linear_solver_choice`], else [`default_choice`].
pub(crate) fn resolve(options: &SolverOptions, rows: usize) -> Selection {
    let explicit = options.entries().iter().rev().find_map(|(k, v)| match v {
        OptionValue::Str(s) if k == "linear_solver" => Some(s.as_str()),
        _ => None,
    });
    match explicit {
        Some("ma27") => select(Choice::Ldl, rows),
        Some(_) => select(Choice::Mumps, rows),
        None => select(
            options
                .linear_solver_choice()
                .unwrap_or_else(default_choice),
            rows,
        ),
    }
}

/// Ipopt's `ma27_pivtol` with the LDLᵀ: the threshold `u` (MA27's `CNTL(1)`) of the sparse
/// path's pivot tests, a 1 × 1 pivot passing when `|a_kk| >= u max_i |a_ik|`. Ipopt's default,
/// 1e-8, accepts pivots that let the factors grow by up to 1e8 per step, and on the contact
/// examples the runs then depended on the rounding: over the Chapter-2 examples (2026-12-17,
/// docs/benchmarks.md) 1e-4 took 979 Ipopt iterations against 2083 with 1e-8 (MUMPS: 1276),
/// and the square slide was solved in 88 instead of ending feasible after 1177. 1e-4 is also
/// Ipopt's default `ma27_pivtolmax`, the most Ipopt raises it to when it asks for a more
/// accurate solve. The dense path (Bunch–Kaufman, `α ≈ 0.64`) is stricter than any `u` Ipopt
/// uses and does not read it.
pub const LDL_PIVTOL: f64 = 1e-4;

/// The Ipopt options that select `solver`. With MA27, `linear_system_scaling = none` (Ipopt's
/// default there is MC19, which the library does not provide) and `ma27_pivtol =`
/// [`LDL_PIVTOL`]. Options the caller sets come after these and win.
pub fn ipopt_options(solver: LinearSolver) -> Vec<(String, OptionValue)> {
    match solver {
        LinearSolver::Mumps => vec![("linear_solver".into(), OptionValue::Str("mumps".into()))],
        LinearSolver::Ldl => vec![
            ("linear_solver".into(), OptionValue::Str("ma27".into())),
            (
                "linear_system_scaling".into(),
                OptionValue::Str("none".into()),
            ),
            ("ma27_pivtol".into(), OptionValue::Num(LDL_PIVTOL)),
        ],
    }
}

/// Why MUMPS stands in for the LDLᵀ that `choice` may want (the library could not be
/// loaded), or `None` when nothing stands in.
pub fn fallback_note(choice: Choice) -> Option<String> {
    match choice {
        Choice::Mumps => None,
        Choice::Auto | Choice::Ldl => load().as_ref().err().cloned(),
    }
}

/// Where [`load`] looks for the library, in order.
pub fn candidates() -> Vec<PathBuf> {
    if let Some(path) = std::env::var_os("EFFOPT_LIBHSL") {
        return vec![PathBuf::from(path)];
    }
    let Ok(exe) = std::env::current_exe() else {
        return Vec::new();
    };
    let Some(dir) = exe.parent() else {
        return Vec::new();
    };
    let mut dirs: Vec<&Path> = vec![dir];
    if let Some(parent) = dir.parent() {
        dirs.push(parent);
    }
    let mut out = Vec::new();
    for d in dirs {
        // deps/ first: cargo rebuilds it there on every build, while the copy beside the
        // executable is refreshed only when the library crate itself is built.
        out.push(d.join("deps").join("libhsl.so"));
        out.push(d.join("libhsl.so"));
    }
    out
}

extern "C" {
    fn dlopen(filename: *const c_char, flags: c_int) -> *mut c_void;
    fn dlerror() -> *mut c_char;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
}

/// The handle [`load`] got, as an address (0 before a successful load).
static HANDLE: AtomicUsize = AtomicUsize::new(0);
const RTLD_NOW: c_int = 0x2;
const RTLD_GLOBAL: c_int = 0x100;

/// Loads the LDLᵀ library once per process; the path it was loaded from, or why it could not
/// be. The library stays loaded for the life of the process (Ipopt keeps its own handle).
pub fn load() -> &'static Result<PathBuf, String> {
    static LOADED: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    LOADED.get_or_init(|| {
        let mut errors = Vec::new();
        for path in candidates() {
            if !path.is_file() {
                errors.push(format!("{}: no such file", path.display()));
                continue;
            }
            let Some(c_path) = path.to_str().and_then(|s| CString::new(s).ok()) else {
                errors.push(format!("{}: not a valid C string", path.display()));
                continue;
            };
            // SAFETY: a NUL-terminated path; dlopen runs the library's initializers, and the
            // library (ffi/ldl) has none beyond Rust's. The handle is deliberately never
            // closed: Ipopt's loader holds its own, and Ipopt may call into it at any time.
            let handle = unsafe { dlopen(c_path.as_ptr(), RTLD_NOW | RTLD_GLOBAL) };
            if handle.is_null() {
                // SAFETY: dlerror returns a NUL-terminated string owned by libc, or NULL.
                let msg = unsafe {
                    let e = dlerror();
                    if e.is_null() {
                        "unknown error".to_owned()
                    } else {
                        CStr::from_ptr(e).to_string_lossy().into_owned()
                    }
                };
                errors.push(msg);
                continue;
            }
            HANDLE.store(handle as usize, Ordering::Release);
            return Ok(path);
        }
        Err(format!(
            "the LDL^T library libhsl.so could not be loaded ({}); using MUMPS",
            if errors.is_empty() {
                "no place to look".to_owned()
            } else {
                errors.join("; ")
            }
        ))
    })
}

/// The LDLᵀ library's process-wide counts of its factorizations (`ffi/ldl/src/counters.rs`),
/// for measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LdlCounters {
    /// Factorizations on the dense path.
    pub dense: u64,
    /// Factorizations on the sparse path.
    pub sparse: u64,
    /// Nanoseconds spent factorizing (`ma27bd_`), both paths.
    pub nanos: u64,
    /// Pivots delayed on the sparse path, summed over its factorizations.
    pub delayed: u64,
    /// Largest front of any sparse factorization, rows.
    pub max_front: u64,
    /// Pivot orders computed from the values (one per structure on the sparse path).
    pub orders: u64,
    /// Largest order factorized.
    pub max_order: u64,
}

impl LdlCounters {
    /// Factorizations on either path.
    pub fn factorizations(&self) -> u64 {
        self.dense + self.sparse
    }

    /// The counts since `before` (the largest front and order are not differences).
    pub fn since(&self, before: &LdlCounters) -> LdlCounters {
        LdlCounters {
            dense: self.dense - before.dense,
            sparse: self.sparse - before.sparse,
            nanos: self.nanos - before.nanos,
            delayed: self.delayed - before.delayed,
            orders: self.orders - before.orders,
            ..*self
        }
    }
}

/// The counts of the loaded LDLᵀ library, or `None` when it is not loaded (or lacks them).
pub fn ldl_counters() -> Option<LdlCounters> {
    let handle = HANDLE.load(Ordering::Acquire);
    if handle == 0 {
        return None;
    }
    // SAFETY: a handle dlopen returned and that is never closed, and a NUL-terminated name.
    let f = unsafe { dlsym(handle as *mut c_void, c"effopt_ldl_counters".as_ptr()) };
    if f.is_null() {
        return None;
    }
    // SAFETY: the symbol is ffi/ldl's `effopt_ldl_counters(out: *mut u64, len: usize) ->
    // usize`, which writes at most `len` counts.
    let read: unsafe extern "C" fn(*mut u64, usize) -> usize = unsafe { std::mem::transmute(f) };
    let mut c = [0u64; 7];
    // SAFETY: `c` holds 7 writable u64.
    unsafe { read(c.as_mut_ptr(), c.len()) };
    Some(LdlCounters {
        dense: c[0],
        sparse: c[1],
        nanos: c[2],
        delayed: c[3],
        max_front: c[4],
        orders: c[5],
        max_order: c[6],
    })
}

/// The stop hook the LDLᵀ library polls inside a factorization (`ffi/ldl/src/stop.rs`): called
/// with its data pointer, nonzero to stop.
pub(crate) type LdlStopHook = unsafe extern "C" fn(data: *mut c_void) -> c_int;

/// Sets (or with `None` clears) the LDLᵀ library's stop hook for the calling thread; false when
/// the library is not loaded or has no hook.
///
/// # Safety
/// Until cleared on this thread, `hook` must be callable with `data` at any time and must not
/// unwind.
pub(crate) unsafe fn set_ldl_stop_hook(hook: Option<LdlStopHook>, data: *mut c_void) -> bool {
    let handle = HANDLE.load(Ordering::Acquire);
    if handle == 0 {
        return false;
    }
    // SAFETY: a handle dlopen returned and that is never closed, and a NUL-terminated name.
    let f = unsafe { dlsym(handle as *mut c_void, c"effopt_ldl_set_stop".as_ptr()) };
    if f.is_null() {
        return false;
    }
    // SAFETY: the symbol is ffi/ldl's `effopt_ldl_set_stop(hook: Option<StopHook>, data:
    // *mut c_void)`, StopHook being `unsafe extern "C" fn(*mut c_void) -> c_int`.
    let set: unsafe extern "C" fn(Option<LdlStopHook>, *mut c_void) =
        unsafe { std::mem::transmute(f) };
    // SAFETY: the caller's contract is the library's.
    unsafe { set(hook, data) };
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_choice_reads_the_variable_only_when_unset() {
        let var = |v: &'static str| move || Some(v.to_owned());
        assert_eq!(choice_of(UNSET, var("ldl")), Choice::Ldl);
        assert_eq!(choice_of(UNSET, var("auto")), Choice::Auto);
        assert_eq!(choice_of(UNSET, var("pardiso")), Choice::Auto);
        assert_eq!(choice_of(UNSET, || None), Choice::Auto);
        assert_eq!(choice_of(UNSET, var("mumps")), Choice::Mumps);
        assert_eq!(choice_of(1, var("mumps")), Choice::Auto);
        assert_eq!(choice_of(0, var("ldl")), Choice::Mumps);
        assert_eq!(choice_of(2, var("mumps")), Choice::Ldl);
    }

    #[test]
    fn auto_takes_the_ldl_for_large_systems_only() {
        assert_eq!(
            select(Choice::Mumps, 10),
            Selection {
                solver: LinearSolver::Mumps,
                fallback: None
            }
        );
        assert_eq!(
            select(Choice::Auto, AUTO_MUMPS_MAX_ROWS).solver,
            LinearSolver::Mumps
        );
        let s = select(Choice::Auto, AUTO_MUMPS_MAX_ROWS + 1);
        // Either the library loaded or the fallback says why.
        assert_eq!(s.solver == LinearSolver::Ldl, s.fallback.is_none());
    }

    #[test]
    fn solver_names_round_trip_through_json() {
        for s in [LinearSolver::Mumps, LinearSolver::Ldl] {
            let text = serde_json::to_string(&s).unwrap();
            assert_eq!(text, format!("\"{}\"", s.name()));
            assert_eq!(serde_json::from_str::<LinearSolver>(&text).unwrap(), s);
        }
    }

    #[test]
    fn ma27_options_name_the_pivot_tolerance_within_ipopts_bounds() {
        let o = ipopt_options(LinearSolver::Ldl);
        let pivtol = o.iter().find_map(|(k, v)| match v {
            OptionValue::Num(x) if k == "ma27_pivtol" => Some(*x),
            _ => None,
        });
        // Ipopt requires 0 < ma27_pivtol <= ma27_pivtolmax (default 1e-4) < 1.
        assert_eq!(pivtol, Some(LDL_PIVTOL));
        const { assert!(LDL_PIVTOL > 0.0 && LDL_PIVTOL <= 1e-4) };
        assert!(ipopt_options(LinearSolver::Mumps)
            .iter()
            .all(|(k, _)| !k.starts_with("ma27")));
    }

    #[test]
    fn choices_parse() {
        assert_eq!("ldl".parse::<Choice>(), Ok(Choice::Ldl));
        assert_eq!("mumps".parse::<Choice>(), Ok(Choice::Mumps));
        assert_eq!("auto".parse::<Choice>(), Ok(Choice::Auto));
        assert!("ma57".parse::<Choice>().is_err());
    }
}
