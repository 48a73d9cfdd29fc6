//! The run's progress bar is drawn on a terminal (a pseudo-terminal made by util-linux `script`) and
//! never in a pipe, where standard error stays empty and the log is what it was without the bar.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// The gravity box (a cloud falling in still air), meshed, cut to 20 steps.
fn gravity_box(name: &str) -> PathBuf {
    let case = common::scratch(name);
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box"),
        &case,
    );
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd).unwrap();
    std::fs::write(
        &cd,
        text.replace("endTime         0.1;", "endTime         0.02;"),
    )
    .unwrap();
    common::coarsefoam_ok(&["mesh"], &case);
    case
}

#[test]
fn the_bar_is_drawn_on_a_terminal_and_not_in_a_pipe() {
    let bin = env!("CARGO_BIN_EXE_coarsefoam");
    let case = gravity_box("progress-pipe");
    let out = Command::new(bin)
        .args(["run", "--quiet"])
        .arg(&case)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert!(out.stdout.is_empty(), "--quiet prints no log");
    assert!(
        out.stderr.is_empty(),
        "a pipe gets no bar: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(case.join("0.02").is_dir());

    let case = gravity_box("progress-tty");
    let typescript = case.join("typescript");
    let out = Command::new("script")
        .args(["-q", "-e", "-c"])
        .arg(format!("{bin} run --quiet {}", case.display()))
        .arg(&typescript)
        .output()
        .expect("util-linux script (Debian bsdutils)");
    assert!(out.status.success(), "{out:?}");
    let shown = String::from_utf8_lossy(&std::fs::read(&typescript).unwrap()).into_owned();
    for part in [
        "% t = ",
        " s of 0.02, step ",
        "/s) | ",
        " elapsed, ",
        " left",
    ] {
        assert!(
            shown.contains(part),
            "no '{part}' on the terminal:\n{shown}"
        );
    }
    assert!(case.join("0.02").is_dir());
}
