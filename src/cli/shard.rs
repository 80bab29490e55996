//! `--shard`: which slice of a grasp multi-start this process runs, given as `I/N` or read
//! from the scheduler's environment with `auto` (or `auto/N`, the count given).
//!
//! - Slurm job arrays: the shard index is the array task's id, `SLURM_ARRAY_TASK_ID`, and the
//!   count is the array's size (`SLURM_ARRAY_TASK_COUNT`, else `SLURM_ARRAY_TASK_MAX + 1`).
//!   Without a given count the array must be exactly `0-(N-1)`: any other array (starting
//!   above 0, with a step, a list, one task) is refused, because its task ids are not shard
//!   indices and a rerun of some shards (`--array=2`) cannot be told from a small array. With
//!   a given count (`auto/N` or `EFFOPT_SHARD_COUNT=N`) the task id is still the shard index
//!   and any array of ids below `N` is accepted: that is how one reruns a failed shard.
//! - Kubernetes Indexed Jobs: the index is `JOB_COMPLETION_INDEX`, and the count, which the
//!   pod's environment does not carry, is given (`auto/N` or `EFFOPT_SHARD_COUNT=N`).
//!
//! The environment is read while the arguments are parsed, so a refusal is a usage error
//! (exit status 2) that says how to fix it.

use effopt::grasp::multistart::ShardSpec;

/// The variable that gives the shard count to `--shard auto`.
pub const COUNT_VAR: &str = "EFFOPT_SHARD_COUNT";

/// Why `--shard auto` could not tell which shard this is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AutoShardError {
    /// Neither a Slurm array task nor a Kubernetes Indexed Job.
    #[error(
        "--shard auto found neither a Slurm array task (SLURM_ARRAY_TASK_ID) nor a Kubernetes \
         Indexed Job (JOB_COMPLETION_INDEX) in the environment; submit an array job \
         (sbatch --array=0-(N-1) for N shards) or give the shard as I/N"
    )]
    NoScheduler,
    /// A Slurm job that is not an array job.
    #[error(
        "--shard auto: Slurm job {0} is not an array job (no SLURM_ARRAY_TASK_ID); submit it \
         with sbatch --array=0-(N-1) for N shards, or give the shard as I/N"
    )]
    NotAnArray(String),
    /// Both schedulers' variables are set.
    #[error(
        "--shard auto: both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX are set, so the shard \
         is ambiguous; unset the one that does not belong to this job, or give the shard as I/N"
    )]
    Ambiguous,
    /// A variable that is not a non-negative integer.
    #[error("--shard auto: {var}={value:?} is not a non-negative integer")]
    NotANumber {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// The count given twice, differently.
    #[error("--shard auto/{flag} contradicts {COUNT_VAR}={env}; give the shard count once")]
    CountsDisagree {
        /// The count of `auto/N`.
        flag: usize,
        /// The count of the environment.
        env: usize,
    },
    /// A count of zero.
    #[error("--shard auto: the shard count must be at least 1, got 0")]
    ZeroCount,
    /// A Kubernetes index without a count.
    #[error(
        "--shard auto: JOB_COMPLETION_INDEX={0} gives the shard index but not the count; set \
         {COUNT_VAR} to the Job's completions (or give --shard auto/N)"
    )]
    NoCount(usize),
    /// A Slurm array task without anything to tell the array's size.
    #[error(
        "--shard auto: SLURM_ARRAY_TASK_ID={0} is set but neither SLURM_ARRAY_TASK_COUNT nor \
         SLURM_ARRAY_TASK_MAX; set {COUNT_VAR} (or give --shard auto/N)"
    )]
    NoArraySize(usize),
    /// A Slurm array that is not `0-(N-1)`, with no count given.
    #[error(
        "--shard auto: the Slurm array (task ids {min} to {max}, {count} tasks) is not \
         0-(N-1), so its task ids are not shard indices; submit --array=0-(N-1), or, to rerun \
         some shards of N, set {COUNT_VAR}=N (or give --shard auto/N)"
    )]
    NotZeroBased {
        /// `SLURM_ARRAY_TASK_MIN`.
        min: usize,
        /// `SLURM_ARRAY_TASK_MAX`.
        max: usize,
        /// The number of tasks.
        count: usize,
    },
    /// A one-task Slurm array with no count given.
    #[error(
        "--shard auto: the Slurm array has one task ({0}), which is either no sharding at all \
         or a rerun of one shard; to rerun shard {0} of N, set {COUNT_VAR}=N (or give --shard \
         auto/N); to run everything, drop --shard"
    )]
    OneTask(usize),
    /// An index at or past the count.
    #[error(
        "--shard auto: {var}={index} is not below the shard count {count}; the shard indices \
         are 0 to {count} - 1"
    )]
    IndexPastCount {
        /// The variable that gave the index (or the array's largest id).
        var: &'static str,
        /// Its value.
        index: usize,
        /// The shard count.
        count: usize,
    },
}

/// `--shard I/N` or `--shard auto[/N]` parsed, the environment read for `auto`.
pub fn parse_shard(s: &str) -> Result<ShardSpec, String> {
    let s = s.trim();
    let auto_count = if s == "auto" {
        Some(None)
    } else {
        s.strip_prefix("auto/").map(Some)
    };
    match auto_count {
        None => parse_fixed(s),
        Some(count) => {
            let count = count
                .map(|n| {
                    n.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("`{n}` is not a shard count (auto/N, N >= 1)"))
                })
                .transpose()?;
            from_environment(|var| std::env::var(var).ok(), count).map_err(|e| e.to_string())
        }
    }
}

/// `I/N`, `0 <= I < N`.
fn parse_fixed(s: &str) -> Result<ShardSpec, String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}` is not I/N (for example 0/4) nor auto"))?;
    let index: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("`{i}` is not a shard index"))?;
    let count: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` is not a shard count"))?;
    if count == 0 || index >= count {
        return Err(format!("shard {index}/{count}: need 0 <= I < N"));
    }
    Ok(ShardSpec { index, count })
}

/// The shard of this process from the environment `var` (a variable's value, `None` when
/// unset or empty), with the count of `auto/N` when given.
pub fn from_environment(
    var: impl Fn(&str) -> Option<String>,
    flag_count: Option<usize>,
) -> Result<ShardSpec, AutoShardError> {
    let var = |name: &str| var(name).filter(|v| !v.trim().is_empty());
    let number = |name: &'static str| -> Result<Option<usize>, AutoShardError> {
        var(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| AutoShardError::NotANumber {
                        var: name,
                        value: v.clone(),
                    })
            })
            .transpose()
    };
    let count = match (flag_count, number(COUNT_VAR)?) {
        (Some(flag), Some(env)) if flag != env => {
            return Err(AutoShardError::CountsDisagree { flag, env })
        }
        (Some(n), _) | (None, Some(n)) => Some(n),
        (None, None) => None,
    };
    if count == Some(0) {
        return Err(AutoShardError::ZeroCount);
    }
    let slurm = number("SLURM_ARRAY_TASK_ID")?;
    let kubernetes = number("JOB_COMPLETION_INDEX")?;
    match (slurm, kubernetes) {
        (Some(_), Some(_)) => Err(AutoShardError::Ambiguous),
        (Some(id), None) => slurm_array(id, count, number),
        (None, Some(index)) => {
            let count = count.ok_or(AutoShardError::NoCount(index))?;
            within("JOB_COMPLETION_INDEX", index, count)
        }
        (None, None) => Err(match var("SLURM_JOB_ID") {
            Some(job) => AutoShardError::NotAnArray(job),
            None => AutoShardError::NoScheduler,
        }),
    }
}

/// A Slurm array task's shard: its id, among the array's (or the given) count.
fn slurm_array(
    id: usize,
    count: Option<usize>,
    number: impl Fn(&'static str) -> Result<Option<usize>, AutoShardError>,
) -> Result<ShardSpec, AutoShardError> {
    let max = number("SLURM_ARRAY_TASK_MAX")?;
    if let Some(count) = count {
        // A rerun of some shards, or the whole array with the count spelled out: every id of
        // the array must be a shard index.
        if let Some(max) = max.filter(|&m| m >= count) {
            return Err(AutoShardError::IndexPastCount {
                var: "SLURM_ARRAY_TASK_MAX",
                index: max,
                count,
            });
        }
        return within("SLURM_ARRAY_TASK_ID", id, count);
    }
    let tasks = number("SLURM_ARRAY_TASK_COUNT")?;
    let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let (max, tasks) = match (max, tasks) {
        (Some(max), Some(tasks)) => (max, tasks),
        // Without the count, only a step of 1 makes max + 1 the number of tasks.
        (Some(max), None) => {
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
            let tasks = if step == 0 || max < min {
                0
            } else {
                (max - min) / step + 1
            };
            (max, tasks)
        }
        (None, Some(tasks)) => (min + tasks.saturating_sub(1), tasks),
        (None, None) => return Err(AutoShardError::NoArraySize(id)),
    };
    if tasks == 1 {
        return Err(AutoShardError::OneTask(id));
    }
    // Ids 0..=max, `max + 1` of them: exactly 0-(N-1) (a list with gaps has fewer tasks).
    if min != 0 || tasks != max + 1 {
        return Err(AutoShardError::NotZeroBased {
            min,
            max,
            count: tasks,
        });
    }
    within("SLURM_ARRAY_TASK_ID", id, tasks)
}

/// `index / count`, refused unless `index < count`.
fn within(var: &'static str, index: usize, count: usize) -> Result<ShardSpec, AutoShardError> {
    if index < count {
        Ok(ShardSpec { index, count })
    } else {
        Err(AutoShardError::IndexPastCount { var, index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| (*v).to_owned())
        }
    }

    fn shard(index: usize, count: usize) -> ShardSpec {
        ShardSpec { index, count }
    }

    /// What Slurm sets for a task of `--array=0-(n-1)`.
    fn array_task(id: &str, n: &str, max: &str) -> Vec<(&'static str, String)> {
        vec![
            ("SLURM_JOB_ID", "17".into()),
            ("SLURM_ARRAY_JOB_ID", "16".into()),
            ("SLURM_ARRAY_TASK_ID", id.into()),
            ("SLURM_ARRAY_TASK_COUNT", n.into()),
            ("SLURM_ARRAY_TASK_MIN", "0".into()),
            ("SLURM_ARRAY_TASK_MAX", max.into()),
            ("SLURM_ARRAY_TASK_STEP", "1".into()),
        ]
    }

    fn owned_env(pairs: Vec<(&'static str, String)>) -> impl Fn(&str) -> Option<String> {
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.clone())
        }
    }

    #[test]
    fn fixed_shards_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_shard("1/4"), Ok(shard(1, 4)));
        assert_eq!(parse_shard(" 0 / 1 "), Ok(shard(0, 1)));
        for bad in ["4/4", "0/0", "1", "a/2", "1/b", "-1/2", "auto/x", "auto/"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_zero_based_slurm_array_gives_its_task_id_and_size() {
        let e = owned_env(array_task("2", "4", "3"));
        assert_eq!(from_environment(&e, None), Ok(shard(2, 4)));
        // The same count spelled out agrees.
        assert_eq!(from_environment(&e, Some(4)), Ok(shard(2, 4)));
        // Without SLURM_ARRAY_TASK_COUNT (older Slurm): min, max and step.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "5"),
        ]);
        assert_eq!(from_environment(&e, None), Ok(shard(0, 6)));
    }

    #[test]
    fn slurm_arrays_whose_ids_are_not_shard_indices_are_refused() {
        // --array=1-4
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
        ]);
        let err = from_environment(&e, None).unwrap_err();
        assert_eq!(
            err,
            AutoShardError::NotZeroBased {
                min: 1,
                max: 4,
                count: 4
            }
        );
        assert!(err.to_string().contains("--array=0-(N-1)"), "{err}");
        // --array=0-6:2 (ids 0, 2, 4, 6)
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert!(matches!(
            from_environment(&e, None),
            Err(AutoShardError::NotZeroBased { .. })
        ));
        // The same without the count: the step says there are 4 tasks, not 7.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert!(matches!(
            from_environment(&e, None),
            Err(AutoShardError::NotZeroBased { .. })
        ));
        // --array=0,1,5 (a list with a gap)
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "5"),
        ]);
        assert!(matches!(
            from_environment(&e, None),
            Err(AutoShardError::NotZeroBased { .. })
        ));
        // --array=2: a rerun of shard 2, or no sharding? Refused without a count.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
        ]);
        assert_eq!(from_environment(&e, None), Err(AutoShardError::OneTask(2)));
        // Only the id.
        let e = env(&[("SLURM_ARRAY_TASK_ID", "2")]);
        assert_eq!(
            from_environment(&e, None),
            Err(AutoShardError::NoArraySize(2))
        );
    }

    #[test]
    fn a_given_count_reruns_some_shards_of_a_slurm_array() {
        // EFFOPT_SHARD_COUNT=4 sbatch --array=2 ...
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            (COUNT_VAR, "4"),
        ]);
        assert_eq!(from_environment(&e, None), Ok(shard(2, 4)));
        // auto/4 says the same.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]);
        assert_eq!(from_environment(&e, Some(4)), Ok(shard(3, 4)));
        // An array reaching past the count is refused in every task, not only the last.
        assert_eq!(
            from_environment(&e, Some(3)),
            Err(AutoShardError::IndexPastCount {
                var: "SLURM_ARRAY_TASK_MAX",
                index: 3,
                count: 3
            })
        );
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_count() {
        let e = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(from_environment(&e, None), Err(AutoShardError::NoCount(3)));
        assert_eq!(from_environment(&e, Some(5)), Ok(shard(3, 5)));
        let e = env(&[("JOB_COMPLETION_INDEX", "3"), (COUNT_VAR, "5")]);
        assert_eq!(from_environment(&e, None), Ok(shard(3, 5)));
        assert_eq!(
            from_environment(&e, Some(6)),
            Err(AutoShardError::CountsDisagree { flag: 6, env: 5 })
        );
        let e = env(&[("JOB_COMPLETION_INDEX", "5"), (COUNT_VAR, "5")]);
        assert!(matches!(
            from_environment(&e, None),
            Err(AutoShardError::IndexPastCount { index: 5, .. })
        ));
        let e = env(&[("JOB_COMPLETION_INDEX", "0"), (COUNT_VAR, "0")]);
        assert_eq!(from_environment(&e, None), Err(AutoShardError::ZeroCount));
    }

    #[test]
    fn no_scheduler_bad_numbers_and_two_schedulers_are_refused() {
        assert_eq!(
            from_environment(env(&[]), None),
            Err(AutoShardError::NoScheduler)
        );
        // Empty values count as unset.
        assert_eq!(
            from_environment(env(&[("SLURM_ARRAY_TASK_ID", " ")]), None),
            Err(AutoShardError::NoScheduler)
        );
        assert_eq!(
            from_environment(env(&[("SLURM_JOB_ID", "42")]), Some(4)),
            Err(AutoShardError::NotAnArray("42".into()))
        );
        assert_eq!(
            from_environment(env(&[("JOB_COMPLETION_INDEX", "-1")]), Some(4)),
            Err(AutoShardError::NotANumber {
                var: "JOB_COMPLETION_INDEX",
                value: "-1".into()
            })
        );
        assert!(matches!(
            from_environment(
                env(&[("SLURM_ARRAY_TASK_ID", "0"), (COUNT_VAR, "four")]),
                None
            ),
            Err(AutoShardError::NotANumber { var: COUNT_VAR, .. })
        ));
        let both = env(&[("SLURM_ARRAY_TASK_ID", "0"), ("JOB_COMPLETION_INDEX", "0")]);
        assert_eq!(
            from_environment(both, Some(2)),
            Err(AutoShardError::Ambiguous)
        );
    }

    proptest! {
        /// Every task of `--array=0-(n-1)` gets its own shard, and together they are all of
        /// them; with the count given, any single task id below it is that shard.
        #[test]
        fn array_tasks_are_exactly_the_shards(n in 2usize..200, extra in 0usize..50) {
            let max = (n - 1).to_string();
            let count = n.to_string();
            let mut seen = vec![false; n];
            for id in 0..n {
                let spec = from_environment(
                    owned_env(array_task(&id.to_string(), &count, &max)),
                    None,
                ).unwrap();
                prop_assert_eq!(spec.count, n);
                prop_assert!(!std::mem::replace(&mut seen[spec.index], true));
            }
            prop_assert!(seen.iter().all(|s| *s));
            let id = extra % n;
            let rerun = [
                ("SLURM_ARRAY_TASK_ID", id.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "1".to_owned()),
                ("SLURM_ARRAY_TASK_MIN", id.to_string()),
                ("SLURM_ARRAY_TASK_MAX", id.to_string()),
            ];
            let e = owned_env(rerun.to_vec());
            prop_assert_eq!(from_environment(&e, Some(n)), Ok(shard(id, n)));
            prop_assert!(from_environment(&e, Some(id)).is_err());
        }
    }
}
