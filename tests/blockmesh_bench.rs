//! Timing of our blockMesh against Debian's on a 100 x 100 x 100 cube (1e6 cells). Not a pass/fail
//! test: run it with `cargo test --release --test blockmesh_bench -- --ignored --nocapture`.
//! Debian's time includes writing the mesh (binary); ours is generation only, as the polyMesh writer
//! lives in another module.

mod common;

use std::time::Instant;

use coarsefoam::mesh::blockmesh::block_mesh;

const DICT: &str = "FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }\n\
convertToMeters 1;\n\
vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));\n\
blocks (hex (0 1 2 3 4 5 6 7) (100 100 100) simpleGrading (1 2 0.5));\n\
edges ();\n\
boundary (walls { type wall; faces ((0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2)); } \
ends { type patch; faces ((0 3 2 1) (4 5 6 7)); });\n\
mergePatchPairs ();\n";

const CONTROL: &str = "FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }\n\
application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;\n\
writeControl timeStep; writeInterval 1; writeFormat binary; writePrecision 17; writeCompression off;\n";

#[test]
#[ignore = "benchmark: cargo test --release --test blockmesh_bench -- --ignored --nocapture"]
fn cube_1e6_cells_vs_debian_blockmesh() {
    let dir = common::scratch("blockmesh-bench");
    std::fs::create_dir_all(dir.join("system")).expect("mkdir");
    std::fs::write(dir.join("system/blockMeshDict"), DICT).expect("write");
    std::fs::write(dir.join("system/controlDict"), CONTROL).expect("write");
    let body = coarsefoam::foam::parse_str(DICT, None).expect("parse").body;

    let t = Instant::now();
    let out = common::foam_run_ok(&dir, "blockMesh");
    let theirs = t.elapsed().as_secs_f64();
    drop(out);

    let mut best = f64::MAX;
    let mut cells = 0;
    for _ in 0..3 {
        let t = Instant::now();
        let m = block_mesh(&body).expect("cube");
        best = best.min(t.elapsed().as_secs_f64());
        cells = m.n_cells();
    }
    assert_eq!(cells, 1_000_000);
    println!(
        "1e6-cell cube: ours (generation, best of 3) {best:.3} s; Debian blockMesh (generation + binary write) \
         {theirs:.3} s; ratio {:.2}",
        theirs / best
    );
}
