//! A whole `coarsefoam run` of a large cloud: foam-cases/gravity-box (10^3 cells) with its 1000
//! manual positions replaced by 10^5 (fixed-seed generator), 50 steps, written only at the end, in
//! the default mode and in `--compat v1912`, on 1 and 2 threads. A benchmark, not a test: it prints
//! parcel-steps per second, the time spent moving and sorting by cell, and checks that 1 and 2
//! threads write the same parcels (`cargo bench --bench cloud_run`; `CLOUD_BENCH_PARCELS` changes the
//! parcel count).

use std::path::{Path, PathBuf};
use std::time::Instant;

use coarsefoam::cloud::motion::Mode;
use coarsefoam::run::{RunOptions, run};

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = to.join(e.file_name());
        if e.path().is_dir() {
            copy_tree(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

fn make_case(dir: &Path, n: usize) {
    let _ = std::fs::remove_dir_all(dir);
    copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box"),
        dir,
    );
    let mut x: u64 = 12345;
    let mut r = || {
        x = 6364136223846793005u64
            .wrapping_mul(x)
            .wrapping_add(1442695040888963407);
        0.005 + 0.09 * ((x >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut text = format!(
        "FoamFile {{ version 2.0; format ascii; class vectorField; object kinematicCloudPositions; }}\n{n}\n(\n"
    );
    for _ in 0..n {
        text.push_str(&format!("({:.6} {:.6} {:.6})\n", r(), r(), r()));
    }
    text.push_str(")\n");
    std::fs::write(dir.join("constant/kinematicCloudPositions"), text).unwrap();
    let cd = dir.join("system/controlDict");
    let c = std::fs::read_to_string(&cd)
        .unwrap()
        .replace("endTime         0.1;", "endTime         0.05;")
        .replace("writeInterval   1;", "writeInterval   1000;")
        .replace("writeFormat     ascii;", "writeFormat     binary;");
    std::fs::write(&cd, c).unwrap();
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(dir).unwrap();
    coarsefoam::mesh::write_polymesh(&dir.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
}

fn main() {
    let n: usize = std::env::var("CLOUD_BENCH_PARCELS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let base = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cloud-run-bench");
    println!("gravity-box, {n} parcels, 50 steps, 1000 cells");
    println!(
        "{:<10} {:>7} {:>9} {:>9} {:>9} {:>13} {:>8}",
        "mode", "threads", "run (s)", "move (s)", "sort (s)", "parcel-steps/s", "sort %"
    );
    println!("(sort every k steps: \"default/k\")");
    for (mode, label, sort_every) in [
        (Mode::Accurate, "default", 1),
        (Mode::Accurate, "default/10", 10),
        (Mode::V1912, "v1912", 1),
    ] {
        let mut written = Vec::new();
        for threads in [1usize, 2] {
            let dir = base.join(format!("{}-{threads}", label.replace('/', "-")));
            make_case(&dir, n);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let opts = RunOptions {
                mode,
                quiet: true,
                sort_every,
                ..Default::default()
            };
            let t0 = Instant::now();
            let s = pool.install(|| run(&dir, &opts)).unwrap();
            let wall = t0.elapsed().as_secs_f64();
            println!(
                "{:<10} {:>7} {:>9.3} {:>9.3} {:>9.4} {:>13.3e} {:>7.2}%",
                label,
                threads,
                wall,
                s.move_seconds,
                s.sort_seconds,
                s.parcel_steps as f64 / s.move_seconds,
                100.0 * s.sort_seconds / s.move_seconds
            );
            written.push(
                std::fs::read(dir.join("0.05/lagrangian/kinematicCloud/coordinates")).unwrap(),
            );
        }
        assert!(
            written[0] == written[1],
            "{label}: 1 and 2 threads wrote different parcels"
        );
    }
}
