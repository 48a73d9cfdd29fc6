//! Parcels move in parallel (rayon), and the output does not depend on the number of threads:
//! runs with RAYON_NUM_THREADS=1 and 2 write byte-identical files. The cases have several
//! thousand parcels, so that the moves are split over several work items, and parcels escaping
//! through walls, so that the fate counters are summed across items. The written parcels are in
//! cell order.

mod cloud_cases;
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::files;

fn run_with_threads(case: &Path, threads: &str, compat: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_coarsefoam"));
    cmd.arg("run").arg("--quiet");
    if compat {
        cmd.args(["--compat", "v1912"]);
    }
    let out = cmd
        .arg(case)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `case` with 1 and 2 threads (in two copies) and compares all time directories byte for
/// byte; returns the number of files compared.
fn same_for_1_and_2_threads(case: &Path, name: &str, compat: bool) -> usize {
    let one = common::scratch(&format!("{name}-1"));
    let two = common::scratch(&format!("{name}-2"));
    common::copy_tree(case, &one);
    common::copy_tree(case, &two);
    run_with_threads(&one, "1", compat);
    run_with_threads(&two, "2", compat);
    let (fa, fb) = (files(&one), files(&two));
    assert_eq!(fa, fb, "{name}: the same files");
    let mut n = 0;
    for f in &fa {
        let (a, b) = (
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(two.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{name}: {} differs between 1 and 2 threads",
            f.display()
        );
        n += 1;
    }
    // Written in cell order; some time holds more parcels than one work item moves.
    let mut most = 0;
    for f in fa
        .iter()
        .filter(|f| f.ends_with("lagrangian/kinematicCloud/coordinates"))
    {
        let c = coarsefoam::foam::read_file(&one.join(f)).unwrap();
        let recs = c.items[0].as_list().unwrap().items();
        let cells: Vec<i64> = recs.chunks(4).map(|r| r[1].as_i64().unwrap()).collect();
        assert!(
            cells.windows(2).all(|w| w[0] <= w[1]),
            "{name}: {} not in cell order",
            f.display()
        );
        most = most.max(cells.len());
    }
    assert!(most > 2048, "{name}: at most {most} parcels");
    n
}

#[test]
fn many_parcels_same_files_for_one_and_two_threads() {
    // gravity-box with 5000 manual positions (fixed-seed LCG), 50 steps.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let case = common::scratch("threads-manual");
    common::copy_tree(&src, &case);
    let mut x: u64 = 12345;
    let mut r = || {
        x = (6364136223846793005u64
            .wrapping_mul(x)
            .wrapping_add(1442695040888963407))
            >> 1;
        0.005 + 0.09 * ((x >> 11) as f64 / (1u64 << 52) as f64)
    };
    let mut text = String::from(
        "FoamFile { version 2.0; format ascii; class vectorField; object kinematicCloudPositions; }\n5000\n(\n",
    );
    for _ in 0..5000 {
        text.push_str(&format!("({:.6} {:.6} {:.6})\n", r(), r(), r()));
    }
    text.push_str(")\n");
    std::fs::write(case.join("constant/kinematicCloudPositions"), text).unwrap();
    cloud_cases::control(&case, "0.05", "startTime", "ascii");
    cloud_cases::our_mesh(&case);
    let n = same_for_1_and_2_threads(&case, "threads-manual", false);
    println!("manual injection, 5000 parcels: {n} files identical");
}

#[test]
fn escaping_parcels_same_files_for_one_and_two_threads() {
    // Patch injection at 3e5 parcels/s (3000 parcels in 0.01 s) towards escaping walls, both modes.
    let case = cloud_cases::patch_case("threads-patch", "0.01");
    let props = case.join("constant/kinematicCloudProperties");
    let s = std::fs::read_to_string(&props)
        .unwrap()
        .replace("parcelsPerSecond 10000;", "parcelsPerSecond 300000;");
    std::fs::write(&props, s).unwrap();
    cloud_cases::control(&case, "0.02", "startTime", "ascii");
    cloud_cases::our_mesh(&case);
    for compat in [false, true] {
        let name = if compat {
            "threads-patch-v1912"
        } else {
            "threads-patch-default"
        };
        let n = same_for_1_and_2_threads(&case, name, compat);
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("{name}-1"))
            .join("0.02/uniform/lagrangian/kinematicCloud/kinematicCloudOutputProperties");
        let text = std::fs::read_to_string(out).unwrap();
        let f = coarsefoam::foam::parse_str(&text, None).unwrap();
        let added = f
            .body
            .dict("injectionModel")
            .unwrap()
            .dict("model1")
            .unwrap()
            .scalar("parcelsAddedTotal")
            .unwrap();
        let left = coarsefoam::cloud::parcels::Parcels::read(
            &PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
                .join(format!("{name}-1"))
                .join("0.02"),
            "kinematicCloud",
        )
        .unwrap()
        .len();
        println!("{name}: {n} files identical; {added} parcels added, {left} left at 0.02 s");
        assert!((left as f64) < added - 1000.0, "parcels must escape");
    }
}
