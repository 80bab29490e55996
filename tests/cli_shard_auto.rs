//! `effopt solve --shard auto` through the binary: the shard comes from a Slurm array task's
//! or a Kubernetes Indexed Job's environment, the shards merge into the single-machine result,
//! and an environment that does not say which shard this is stops the solve before anything
//! is written (exit status 2, with how to fix it).

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

/// Every variable `--shard auto` reads, so that the tests do not see the environment they
/// themselves run in (a CI job can be a Slurm or Kubernetes job).
const SCHEDULER_VARS: [&str; 9] = [
    "SLURM_JOB_ID",
    "SLURM_ARRAY_JOB_ID",
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "EFFOPT_SHARD_COUNT",
];

/// `effopt solve PROBLEM --out OUT --shard SHARD` in the environment `env` alone (of the
/// scheduler variables).
fn solve(problem: &Path, out: &Path, shard: &str, env: &[(&str, &str)]) -> std::process::Output {
    let mut cmd = Command::cargo_bin("effopt").unwrap();
    for var in SCHEDULER_VARS {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied())
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-figures", "--jobs", "1", "--shard", shard])
        .output()
        .unwrap()
}

/// The first object of the torque-robust example, 2 runs, keep 1: one run per shard of 2.
fn tiny_problem(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string("problems/grasp-torque.toml").unwrap();
    let head = &text[..text.find("[[objects]]").unwrap()];
    let object = text.split("[[objects]]").nth(1).unwrap();
    let text = format!("{head}[[objects]]{object}")
        .replace("restarts = 20", "restarts = 2")
        .replace("keep = 5", "keep = 1");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A Slurm task of `--array=0-(count-1)`, as Slurm 22.05 sets it.
fn slurm_task(
    id: &'static str,
    count: &'static str,
    max: &'static str,
) -> Vec<(&'static str, &'static str)> {
    vec![
        ("SLURM_JOB_ID", "101"),
        ("SLURM_ARRAY_JOB_ID", "100"),
        ("SLURM_ARRAY_TASK_ID", id),
        ("SLURM_ARRAY_TASK_COUNT", count),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_MAX", max),
        ("SLURM_ARRAY_TASK_STEP", "1"),
    ]
}

#[test]
fn slurm_and_kubernetes_shards_merge_into_the_single_machine_result() {
    let dir = tempfile::tempdir().unwrap();
    let problem = tiny_problem(dir.path());
    let ok = |o: &std::process::Output| {
        assert!(matches!(o.status.code(), Some(0) | Some(3)), "{o:?}");
    };
    // Slurm: tasks 0 and 1 of --array=0-1.
    for id in ["0", "1"] {
        let out = dir.path().join(format!("slurm-{id}"));
        ok(&solve(&problem, &out, "auto", &slurm_task(id, "2", "1")));
        let shard = &json(&out.join("shard.json"))["shard"];
        assert_eq!(shard["index"].as_u64().unwrap().to_string(), id);
        assert_eq!(shard["count"], 2);
    }
    // Kubernetes: index 0 with the count from --shard auto/2, index 1 from EFFOPT_SHARD_COUNT.
    let k0 = dir.path().join("k8s-0");
    ok(&solve(
        &problem,
        &k0,
        "auto/2",
        &[("JOB_COMPLETION_INDEX", "0")],
    ));
    let k1 = dir.path().join("k8s-1");
    let env = [("JOB_COMPLETION_INDEX", "1"), ("EFFOPT_SHARD_COUNT", "2")];
    ok(&solve(&problem, &k1, "auto", &env));
    for (i, d) in [&k0, &k1].into_iter().enumerate() {
        assert_eq!(json(&d.join("shard.json"))["shard"]["index"], i);
    }
    // The whole multi-start on one machine, and the merges of both pairs of shards.
    let whole = dir.path().join("whole");
    let o = Command::cargo_bin("effopt")
        .unwrap()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(&whole)
        .args(["--quiet", "--no-figures", "--jobs", "1"])
        .output()
        .unwrap();
    ok(&o);
    let without_seconds = |p: &Path| {
        let mut v = json(p);
        v.as_object_mut().unwrap().remove("seconds");
        v
    };
    let expected = without_seconds(&whole.join("solution.json"));
    assert_eq!(expected["runs"], 2);
    for (name, a, b) in [("slurm", "slurm-0", "slurm-1"), ("k8s", "k8s-0", "k8s-1")] {
        let merged = dir.path().join(format!("{name}-merged"));
        Command::cargo_bin("effopt")
            .unwrap()
            .arg("merge")
            .arg(dir.path().join(a))
            .arg(dir.path().join(b))
            .arg("--out")
            .arg(&merged)
            .arg("--quiet")
            .assert()
            .success();
        assert_eq!(
            without_seconds(&merged.join("solution.json")),
            expected,
            "{name}"
        );
    }
}

/// Runs `--shard shard` in `env` and checks that it is refused with exit status 2, a message
/// containing every one of `says`, and nothing written.
fn refused(shard: &str, env: &[(&str, &str)], says: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let problem = tiny_problem(dir.path());
    let out = dir.path().join("out");
    let o = solve(&problem, &out, shard, env);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{env:?}: {stderr}");
    for s in says {
        assert!(stderr.contains(s), "{env:?}: `{s}` not in {stderr}");
    }
    assert!(!out.exists(), "{env:?}: something was written");
}

#[test]
fn an_environment_that_does_not_say_the_shard_is_refused_with_how_to_fix_it() {
    // No scheduler at all.
    refused(
        "auto",
        &[],
        &["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "I/N"],
    );
    // A Slurm job that is not an array job.
    refused(
        "auto",
        &[("SLURM_JOB_ID", "7")],
        &["not an array job", "--array"],
    );
    // --array=1-4: task ids are not shard indices.
    let one_based = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "4"),
        ("SLURM_ARRAY_TASK_STEP", "1"),
    ];
    refused(
        "auto",
        &one_based,
        &["--array=0-(N-1)", "EFFOPT_SHARD_COUNT"],
    );
    // --array=0-6:2
    let stepped = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_MAX", "6"),
        ("SLURM_ARRAY_TASK_STEP", "2"),
    ];
    refused("auto", &stepped, &["not 0-(N-1)"]);
    // The same with the count given: ids up to 6 are not shards of 4.
    refused(
        "auto/4",
        &stepped,
        &["SLURM_ARRAY_TASK_MAX=6", "not below the shard count 4"],
    );
    // Kubernetes without the count.
    refused(
        "auto",
        &[("JOB_COMPLETION_INDEX", "2")],
        &["EFFOPT_SHARD_COUNT", "auto/N"],
    );
    // An index past the count, two counts that disagree, and a count that is no number.
    refused(
        "auto",
        &[("JOB_COMPLETION_INDEX", "3"), ("EFFOPT_SHARD_COUNT", "3")],
        &["JOB_COMPLETION_INDEX=3"],
    );
    refused(
        "auto/4",
        &[("JOB_COMPLETION_INDEX", "0"), ("EFFOPT_SHARD_COUNT", "3")],
        &["contradicts"],
    );
    refused("auto/four", &[("JOB_COMPLETION_INDEX", "0")], &["four"]);
    // Both schedulers at once.
    let mut both = slurm_task("0", "2", "1");
    both.push(("JOB_COMPLETION_INDEX", "0"));
    refused("auto", &both, &["ambiguous"]);
}
