//! Output folders: one effopt at a time writes into a folder, and an earlier problem's outputs
//! never stay beside a new problem's.
//!
//! - **Lock.** A command that writes into a folder first takes an exclusive advisory lock
//!   (`flock`) on `DIR/.effopt.lock` and writes its pid there. A second command that finds the
//!   lock held is refused (exit status 1) with a message naming the lock file and the pid that
//!   holds it. The lock goes with the process (also when it is killed), so a lock file left
//!   behind is never stale: the next command takes it. The file itself is left in place
//!   (removing it would let a third process lock a new file while the second still holds the
//!   old one).
//! - **Earlier outputs.** `effopt solve` removes, before it writes anything, the files effopt
//!   itself writes ([`is_own_output`]: `solution.json`, `shard.json`, `problem.toml` /
//!   `problem.json`, the figures, the exports, and temporary files of an interrupted write).
//!   Any other file in the folder is left untouched, and so is a folder that bears one of
//!   those names (a later write onto it fails and is reported).

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file's name inside an output folder.
pub const LOCK_FILE: &str = ".effopt.lock";

/// An output folder held by this process; the lock is released when this is dropped (or the
/// process ends).
#[derive(Debug)]
pub struct OutputLock {
    _file: File,
}

/// Creates `dir` when missing and takes its lock.
///
/// # Errors
/// A message naming the folder (it cannot be created), or the lock file and the pid of the
/// process that holds it.
pub fn claim(dir: &Path) -> Result<OutputLock, String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the output folder {}: {e}", dir.display()))?;
    let path = dir.join(LOCK_FILE);
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| format!("cannot open the lock file {}: {e}", path.display()))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut text = String::new();
            let _ = file.read_to_string(&mut text);
            let holder = match text.trim().parse::<u32>() {
                Ok(pid) => format!("pid {pid}"),
                Err(_) => "a process that has not written its pid yet".to_owned(),
            };
            return Err(format!(
                "{} is in use by another effopt ({holder} holds the lock {}); wait for it to end or choose another output folder",
                dir.display(),
                path.display()
            ));
        }
        Err(std::fs::TryLockError::Error(e)) => {
            return Err(format!("cannot lock {}: {e}", path.display()));
        }
    }
    let pid = std::process::id();
    file.set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "{pid}"))
        .and_then(|()| file.flush())
        .map_err(|e| format!("cannot write the lock file {}: {e}", path.display()))?;
    Ok(OutputLock { _file: file })
}

/// Whether `name` is a file effopt writes into an output folder: `solution.json`,
/// `shard.json`, `problem.toml`, `problem.json`, the contact figures (`world.svg`,
/// `effector.svg`, `motion.svg`), the grasp figures (`grasp-N.svg`), the exports
/// (`profile.*`, `jaw-0.*`, `jaw-1.*` as STL, DXF or SVG) and the temporary files of an
/// atomic write (`.effopt-*.tmp`).
pub fn is_own_output(name: &str) -> bool {
    const FIXED: [&str; 7] = [
        "solution.json",
        "shard.json",
        "problem.toml",
        "problem.json",
        "world.svg",
        "effector.svg",
        "motion.svg",
    ];
    if FIXED.contains(&name) {
        return true;
    }
    if let Some(n) = name
        .strip_prefix("grasp-")
        .and_then(|r| r.strip_suffix(".svg"))
    {
        return !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit());
    }
    if let Some((stem, ext)) = name.rsplit_once('.') {
        if matches!(stem, "profile" | "jaw-0" | "jaw-1") && matches!(ext, "stl" | "dxf" | "svg") {
            return true;
        }
    }
    name.starts_with(".effopt-") && name.ends_with(".tmp")
}

/// Removes effopt's own outputs ([`is_own_output`]) from `dir` (held through an
/// [`OutputLock`]); returns the paths removed. Folders and other files stay.
///
/// # Errors
/// A message naming the folder or the file that could not be removed.
pub fn remove_earlier_outputs(dir: &Path, _lock: &OutputLock) -> Result<Vec<PathBuf>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut removed = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if !is_own_output(name) {
            continue;
        }
        let path = entry.path();
        let is_dir = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
        if is_dir {
            continue;
        }
        match std::fs::remove_file(&path) {
            Ok(()) => removed.push(path),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(format!(
                    "cannot remove the earlier output {}: {e}",
                    path.display()
                ))
            }
        }
    }
    removed.sort();
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_outputs_are_recognised_and_nothing_else() {
        for name in [
            "solution.json",
            "problem.toml",
            "grasp-1.svg",
            "grasp-12.svg",
            "profile.stl",
            "jaw-1.dxf",
            ".effopt-abc123.tmp",
        ] {
            assert!(is_own_output(name), "{name}");
        }
        for name in [
            "notes.txt",
            "grasp-.svg",
            "grasp-1a.svg",
            "profile.png",
            "jaw-2.stl",
            "solution.json.bak",
            ".effopt.lock",
            "problem.yaml",
        ] {
            assert!(!is_own_output(name), "{name}");
        }
    }

    #[test]
    fn a_second_claim_is_refused_while_the_first_holds_and_taken_after() {
        let dir = tempfile::tempdir().unwrap();
        let first = claim(dir.path()).unwrap();
        let e = claim(dir.path()).unwrap_err();
        assert!(e.contains(LOCK_FILE), "{e}");
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(first);
        claim(dir.path()).unwrap();
    }

    #[test]
    fn earlier_outputs_go_and_other_files_and_folders_stay() {
        let dir = tempfile::tempdir().unwrap();
        let lock = claim(dir.path()).unwrap();
        for name in ["solution.json", "grasp-7.svg", "notes.txt"] {
            std::fs::write(dir.path().join(name), "x").unwrap();
        }
        std::fs::create_dir(dir.path().join("world.svg")).unwrap();
        let removed = remove_earlier_outputs(dir.path(), &lock).unwrap();
        assert_eq!(removed.len(), 2, "{removed:?}");
        assert!(dir.path().join("notes.txt").exists());
        assert!(dir.path().join("world.svg").is_dir());
        assert!(dir.path().join(LOCK_FILE).exists());
    }
}
