//! blockMesh on small hand-written dictionaries: a good cube and an arc block, and bad inputs whose
//! errors must name the file, line and column of the offending entry and say what is wrong.

use std::path::PathBuf;

use coarsefoam::foam::Dict;
use coarsefoam::mesh::blockmesh::block_mesh;

/// Writes `text` as a blockMeshDict and parses it.
fn dict(name: &str, text: &str) -> (PathBuf, Dict) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("blockmesh-errors");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    let body = coarsefoam::foam::read_file(&path).expect("parse").body;
    (path, body)
}

const CUBE: &str = "vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));\n";

fn expect_error(name: &str, text: &str, line: u32, words: &[&str]) {
    let (path, d) = dict(name, text);
    let e = block_mesh(&d).expect_err("must be refused");
    let msg = e.to_string();
    let prefix = format!("{}:{line}:", path.display());
    assert!(
        msg.starts_with(&prefix),
        "error must start with {prefix}: {msg}"
    );
    assert!(e.col > 0, "no column: {msg}");
    for w in words {
        assert!(msg.contains(w), "error must mention {w:?}: {msg}");
    }
}

#[test]
fn unit_cube_counts() {
    let (_, d) = dict(
        "cube",
        &format!(
            "convertToMeters 2;\n{CUBE}blocks (hex (0 1 2 3 4 5 6 7) (2 3 4) simpleGrading (1 1 1));\n\
             boundary (walls {{ type wall; faces ((0 4 7 3) (1 2 6 5)); }});\n"
        ),
    );
    let m = block_mesh(&d).expect("cube");
    assert_eq!(m.points.len(), 3 * 4 * 5);
    assert_eq!(m.n_cells(), 24);
    // Internal faces: (2-1)*3*4 + 2*(3-1)*4 + 2*3*(4-1).
    assert_eq!(m.neighbour.len(), 12 + 16 + 18);
    assert_eq!(m.patches.len(), 2);
    assert_eq!(
        (m.patches[0].name.as_str(), m.patches[0].size),
        ("walls", 24)
    );
    assert_eq!(m.patches[0].in_groups, vec!["wall".to_string()]);
    assert_eq!(
        (m.patches[1].name.as_str(), m.patches[1].kind.as_str()),
        ("defaultFaces", "empty")
    );
    assert_eq!(m.patches[1].start, 46 + 24);
    assert_eq!(m.patches[1].size, 2 * 8 + 2 * 6);
    // Scaled by convertToMeters.
    let max = m
        .points
        .iter()
        .fold(0.0f64, |a, p| a.max(p.x).max(p.y).max(p.z));
    assert!((max - 2.0).abs() < 1e-14, "{max}");
}

#[test]
fn arc_edge_points_lie_on_the_circle() {
    // A quarter-annulus block: inner radius 1, outer radius 2, arcs on the curved sides.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let text = format!(
        "vertices ((1 0 0) (2 0 0) (0 2 0) (0 1 0) (1 0 1) (2 0 1) (0 2 1) (0 1 1));\n\
         blocks (hex (0 1 2 3 4 5 6 7) (3 8 1) simpleGrading (1 1 1));\n\
         edges (arc 1 2 ({a} {a} 0) arc 5 6 ({a} {a} 1) arc 0 3 ({s} {s} 0) arc 4 7 ({s} {s} 1));\n",
        a = 2.0 * s
    );
    let (_, d) = dict("arc", &text);
    let m = block_mesh(&d).expect("arc block");
    for p in &m.points {
        let r = (p.x * p.x + p.y * p.y).sqrt();
        // Radial lines are straight between the arcs: every point has 1 <= r <= 2, and the
        // points on the arcs are exactly on the circles.
        assert!(r > 1.0 - 1e-12 && r < 2.0 + 1e-12, "{p}");
    }
    let on_outer = m
        .points
        .iter()
        .filter(|p| ((p.x * p.x + p.y * p.y).sqrt() - 2.0).abs() < 1e-12)
        .count();
    assert_eq!(on_outer, 2 * 9);
}

#[test]
fn flat_block_is_refused() {
    let text = "vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 0) (1 0 0) (1 1 0) (0 1 0));\n\
                blocks\n(\n    hex (0 1 2 3 4 5 6 7) (1 1 1) simpleGrading (1 1 1)\n);\n";
    expect_error("flat", text, 2, &["block 0", "zero or negative volume"]);
}

#[test]
fn inside_out_block_is_refused() {
    let text = format!("{CUBE}blocks (hex (4 5 6 7 0 1 2 3) (1 1 1) simpleGrading (1 1 1));\n");
    expect_error("insideout", &text, 2, &["block 0", "inside-out"]);
}

#[test]
fn collapsed_block_is_refused() {
    let text = format!("{CUBE}blocks (hex (0 1 2 3 4 5 5 4) (1 1 1) simpleGrading (1 1 1));\n");
    expect_error("collapsed", &text, 2, &["block 0", "degenerate"]);
}

#[test]
fn wrong_vertex_count_is_refused() {
    let text = format!("{CUBE}\n\nblocks (hex (0 1 2 3 4 5 6) (1 1 1) simpleGrading (1 1 1));\n");
    expect_error("count", &text, 4, &["8 vertex labels, found 7"]);
}

#[test]
fn vertex_out_of_range_is_refused() {
    let text = format!("{CUBE}blocks (hex (0 1 2 3 4 5 6 8) (1 1 1) simpleGrading (1 1 1));\n");
    expect_error("range", &text, 2, &["vertex label 8 out of range 0..7"]);
}

#[test]
fn unknown_edge_type_is_refused() {
    let text = format!(
        "{CUBE}blocks (hex (0 1 2 3 4 5 6 7) (1 1 1) simpleGrading (1 1 1));\n\
         edges\n(\n    wiggle 0 1 (0.5 0.1 0)\n);\n"
    );
    expect_error("edge", &text, 3, &["unknown edge type 'wiggle'", "arc"]);
}

#[test]
fn merge_patch_pairs_is_refused() {
    let text = format!(
        "{CUBE}blocks (hex (0 1 2 3 4 5 6 7) (1 1 1) simpleGrading (1 1 1));\n\
         boundary (a {{ type patch; faces ((0 4 7 3)); }} b {{ type patch; faces ((1 2 6 5)); }});\n\
         mergePatchPairs ((a b));\n"
    );
    expect_error("merge", &text, 4, &["mergePatchPairs", "not supported"]);
}

#[test]
fn non_hex_block_is_refused() {
    let text = format!("{CUBE}blocks (prism (0 1 2 3 4 5) (1 1 1) simpleGrading (1 1 1));\n");
    expect_error("prism", &text, 2, &["prism", "only hex"]);
}

#[test]
fn internal_patch_face_is_refused() {
    let text = "vertices ((0 0 0) (1 0 0) (2 0 0) (0 1 0) (1 1 0) (2 1 0) (0 0 1) (1 0 1) (2 0 1) (0 1 1) (1 1 1) (2 1 1));\n\
                blocks (hex (0 1 4 3 6 7 10 9) (1 1 1) simpleGrading (1 1 1) hex (1 2 5 4 7 8 11 10) (1 1 1) simpleGrading (1 1 1));\n\
                boundary\n(\n    mid { type patch; faces ((1 4 10 7)); }\n);\n";
    expect_error("internal", text, 3, &["'mid'", "internal face"]);
}
