//! The run's progress bar is drawn on a terminal (a pseudo-terminal made by util-linux `script`) and
//! never in a pipe, where standard error stays empty and the log is what it was without the bar.

mod common;

use std::process::Command;

#[test]
fn the_bar_is_drawn_on_a_terminal_and_not_in_a_pipe() {
    let bin = env!("CARGO_BIN_EXE_coarsefoam");
    let case = common::gravity_box("progress-pipe", "0.02");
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

    let case = common::gravity_box("progress-tty", "0.02");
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
