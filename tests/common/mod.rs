//! Shared helpers of the integration tests: where Debian's OpenFOAM and its tutorials are, and how to
//! run an OpenFOAM utility. A test that needs OpenFOAM fails (never skips) when it is missing: `.ci/run`
//! installs it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The tutorials of Debian's `openfoam-examples` package.
pub fn tutorials() -> PathBuf {
    let p = PathBuf::from("/usr/share/doc/openfoam-examples/examples");
    assert!(
        p.is_dir(),
        "{} missing: install Debian's openfoam-examples (`.ci/run` does)",
        p.display()
    );
    p
}

/// The OpenFOAM environment script.
pub fn bashrc() -> PathBuf {
    let p = PathBuf::from("/usr/share/openfoam/etc/bashrc");
    assert!(
        p.is_file(),
        "{} missing: install Debian's openfoam (`.ci/run` does)",
        p.display()
    );
    p
}

/// Runs `command` (a shell command line, e.g. `blockMesh` or `postProcess -func writeCellVolumes`) in
/// `case_dir` with OpenFOAM's environment. Returns the output; the caller checks the status.
pub fn foam_run(case_dir: &Path, command: &str) -> Output {
    let script = format!(
        "source {} >/dev/null 2>&1; cd '{}' && {}",
        bashrc().display(),
        case_dir.display(),
        command
    );
    Command::new("bash")
        .arg("-c")
        .arg(script)
        .output()
        .expect("bash must run")
}

/// Like [`foam_run`] but panics with the utility's output if it fails.
pub fn foam_run_ok(case_dir: &Path, command: &str) -> Output {
    let out = foam_run(case_dir, command);
    assert!(
        out.status.success(),
        "`{command}` failed in {}:\n{}\n{}",
        case_dir.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh scratch directory under the target directory (removed first if present).
pub fn scratch(name: &str) -> PathBuf {
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).expect("scratch dir");
    base
}

/// Copies a directory tree. A case of the project's `foam-cases/` is copied as its own files only
/// (`0/`, `constant/` without `polyMesh/`, `system/`), so that what a user's run left in the tree
/// (the README's main command writes the mesh, time directories and `VTK/` there) does not reach the
/// tests.
pub fn copy_tree(from: &Path, to: &Path) {
    let foam_cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases");
    let from_case = from
        .parent()
        .and_then(|p| p.canonicalize().ok())
        .is_some_and(|p| foam_cases.canonicalize().is_ok_and(|f| f == p));
    if from_case {
        std::fs::create_dir_all(to).expect("mkdir");
        for own in ["0", "system"] {
            if from.join(own).is_dir() {
                copy_all(&from.join(own), &to.join(own));
            }
        }
        let constant = from.join("constant");
        std::fs::create_dir_all(to.join("constant")).expect("mkdir constant");
        for e in std::fs::read_dir(&constant).expect("read constant/") {
            let e = e.expect("entry");
            if e.file_name() != "polyMesh" {
                let t = to.join("constant").join(e.file_name());
                if e.file_type().expect("file type").is_dir() {
                    copy_all(&e.path(), &t);
                } else {
                    std::fs::copy(e.path(), &t).expect("copy");
                }
            }
        }
        return;
    }
    copy_all(from, to);
}

/// Copies a directory tree, all of it.
fn copy_all(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir") {
        let e = e.expect("entry");
        let t = to.join(e.file_name());
        if e.file_type().expect("file type").is_dir() {
            copy_all(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), &t).expect("copy");
        }
    }
}

/// Runs `coarsefoam <args...> <case>` (the binary under test), whatever its exit status.
pub fn coarsefoam(args: &[&str], case: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coarsefoam"))
        .args(args)
        .arg(case)
        .output()
        .expect("coarsefoam runs")
}

/// Runs `coarsefoam <args...> <case>`, asserts that it succeeded (showing its error and the end of
/// its log otherwise) and returns its standard output.
pub fn coarsefoam_ok(args: &[&str], case: &Path) -> String {
    let out = coarsefoam(args, case);
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "coarsefoam {} {} failed: {}\n{}",
        args.join(" "),
        case.display(),
        String::from_utf8_lossy(&out.stderr),
        &log[log.len().saturating_sub(3000)..]
    );
    log
}

/// An openfoam-examples tutorial (`rel`, e.g. `lagrangian/MPPICFoam/Goldschmidt`) copied into `dir`,
/// gunzipped, with `seds` (file relative to the case, `sed -E` expression) applied, then meshed by
/// OpenFOAM's blockMesh.
pub fn tutorial_case(rel: &str, dir: &Path, seds: &[(&str, &str)]) {
    copy_tree(&tutorials().join(rel), dir);
    let mut script = String::from("find . -name '*.gz' -exec gunzip {} \\; && ");
    for (f, e) in seds {
        script.push_str(&format!("sed -E -i '{e}' {f} && "));
    }
    script.push_str("blockMesh > log.blockMesh 2>&1");
    foam_run_ok(dir, &script);
}

/// The project's gravity box (a cloud falling in still air) copied into a fresh scratch directory
/// `name`, its endTime set to `end_time` (its own is 0.1 s, steps of 1 ms), meshed.
pub fn gravity_box(name: &str, end_time: &str) -> PathBuf {
    let case = scratch(name);
    copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box"),
        &case,
    );
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd).expect("controlDict");
    assert!(
        text.contains("endTime         0.1;"),
        "gravity-box's endTime changed"
    );
    std::fs::write(
        &cd,
        text.replace(
            "endTime         0.1;",
            &format!("endTime         {end_time};"),
        ),
    )
    .expect("write controlDict");
    coarsefoam_ok(&["mesh"], &case);
    case
}

/// Replaces every line whose first word is `key` by `key value;` (same indentation).
pub fn set_key(text: &str, key: &str, value: &str) -> String {
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            let t = l.trim_start();
            if t.split_whitespace().next() == Some(key) {
                found = true;
                let indent = &l[..l.len() - t.len()];
                format!("{indent}{key} {value};")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(found, "no `{key}` line to edit");
    out.join("\n") + "\n"
}

/// Every file under `dir`, relative to it, sorted.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).expect("prefix").to_path_buf());
            }
        }
    }
    out.sort();
    out
}
