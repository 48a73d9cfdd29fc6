//! Crash = stop (issue 16), reduced: the column tutorial writing every step is killed with SIGKILL
//! three times (each time as soon as another time directory has appeared, so each kill lands in
//! the middle of the run), restarted each time with `startFrom latestTime`, and finished; every
//! time directory of the killed run, the final one included, is byte-identical to the
//! uninterrupted run's. The 30 random kills: `scripts/kill-restart`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const COLUMN: &str = "/usr/share/doc/openfoam-examples/examples/lagrangian/MPPICFoam/column";
const STEPS: usize = 16;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_coarsefoam")
}

fn set(case: &Path, key: &str, value: &str) {
    let p = case.join("system/controlDict");
    let text = std::fs::read_to_string(&p).unwrap();
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.split_whitespace().next() == Some(key) {
                format!("{key} {value};")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&p, out.join("\n")).unwrap();
}

/// Time directories (not `0`), sorted by time.
fn times(case: &Path) -> Vec<String> {
    let mut v: Vec<(f64, String)> = std::fs::read_dir(case)
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.parse::<f64>().ok().filter(|t| *t > 0.0).map(|t| (t, n))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().map(|x| x.1).collect()
}

fn files(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir.join(rel)).unwrap() {
        let e = e.unwrap();
        let r = rel.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            files(dir, &r, out);
        } else {
            out.push(r);
        }
    }
}

fn same_dir(a: &Path, b: &Path) -> bool {
    let (mut fa, mut fb) = (Vec::new(), Vec::new());
    files(a, Path::new(""), &mut fa);
    files(b, Path::new(""), &mut fb);
    fa.sort();
    fb.sort();
    fa == fb
        && fa
            .iter()
            .all(|f| std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap())
}

fn run(case: &Path) {
    let st = Command::new(bin())
        .args(["run", case.to_str().unwrap(), "--quiet"])
        .status()
        .unwrap();
    assert!(st.success(), "run of {}", case.display());
}

#[test]
fn three_kills_restart_to_the_same_run() {
    let base = common::scratch("kill_restart");
    let src = base.join("src");
    common::copy_tree(Path::new(COLUMN), &src);
    let st = Command::new(bin())
        .args(["mesh", src.to_str().unwrap()])
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    set(&src, "startFrom", "latestTime");
    set(&src, "writeControl", "timeStep");
    set(&src, "writeInterval", "1");
    set(&src, "endTime", &format!("{}", STEPS as f64 * 2e-4));
    let (a, b) = (base.join("a"), base.join("b"));
    common::copy_tree(&src, &a);
    common::copy_tree(&src, &b);
    run(&a);
    let full = times(&a);
    assert_eq!(full.len(), STEPS, "{full:?}");
    let mut mid_run = 0;
    for k in 1..=3 {
        let n0 = times(&b).len();
        let mut child = Command::new(bin())
            .args(["run", b.to_str().unwrap(), "--quiet"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        // Kill as soon as another directory is there (or after the run ended, which fails below).
        while times(&b).len() < n0 + 1 + k && t0.elapsed() < Duration::from_secs(120) {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            mid_run += 1;
        }
        child.wait().unwrap();
    }
    assert_eq!(mid_run, 3, "every kill must land before the run's end");
    assert!(times(&b).len() < STEPS, "the kills left steps to do");
    run(&b);
    let killed = times(&b);
    assert_eq!(killed, full);
    for t in &full {
        assert!(
            same_dir(&a.join(t), &b.join(t)),
            "time {t} differs after the kills"
        );
    }
}
