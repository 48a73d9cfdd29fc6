//! Decomposed cases as Debian's OpenFOAM `decomposePar` writes them: every piece read with its
//! addressing, the pieces checked against each other and against the undecomposed mesh, and cell
//! values gathered back as `reconstructPar` does. Bad decompositions give errors naming the piece.

mod common;

use std::path::Path;

use coarsefoam::case::decomposed::numbered_processor_dirs;
use coarsefoam::mesh::Geometry;
use coarsefoam::mesh::decomposed::read_decomposed;
use coarsefoam::mesh::read_polymesh;

/// Writes a decomposeParDict of `n` pieces by `method` with `coeffs` (the inside of its coeffs
/// dictionary) and runs Debian's decomposePar.
fn decompose(dir: &Path, n: usize, method: &str, coeffs: &str) {
    std::fs::write(
        dir.join("system/decomposeParDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}\n\
             numberOfSubdomains {n};\nmethod {method};\ncoeffs {{ {coeffs} }}\n"
        ),
    )
    .unwrap();
    common::foam_run_ok(dir, "decomposePar -force > log.decomposePar 2>&1");
}

/// Reads the decomposition of `dir`, checks it and returns the largest relative difference of the
/// pieces' own cell volumes from the undecomposed mesh's, gathered back by cellProcAddressing.
fn check_case(dir: &Path, pieces: usize) -> f64 {
    let serial = read_polymesh(&dir.join("constant/polyMesh")).unwrap();
    let d = read_decomposed(dir).unwrap();
    assert_eq!(d.processors.len(), pieces);
    d.check().unwrap();
    d.check_against(&serial).unwrap();
    let (cells, imbalance) = d.balance();
    assert_eq!(cells.iter().sum::<usize>(), serial.n_cells());
    assert!(imbalance < 1.5, "{cells:?}");
    // Each piece has processor patches, and every one has its partner.
    assert!(d.processors.iter().all(|p| !p.processor_patches.is_empty()));
    let volumes: Vec<Vec<f64>> = d
        .processors
        .iter()
        .map(|p| Geometry::new(&p.mesh).cell_volumes)
        .collect();
    let gathered = d.reconstruct_cells(&volumes, serial.n_cells()).unwrap();
    let want = Geometry::new(&serial).cell_volumes;
    gathered
        .iter()
        .zip(&want)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn column_and_cavity_decompositions_fit_together_and_match_the_mesh() {
    let dir = common::scratch("decomposed_column");
    common::tutorial_case("lagrangian/MPPICFoam/column", &dir, &[]);
    decompose(&dir, 4, "simple", "n (1 1 4);");
    let dv = check_case(&dir, 4);
    assert!(dv < 1e-12, "column cell volumes {dv}");
    decompose(&dir, 3, "hierarchical", "n (1 1 3); order xyz;");
    let dv = check_case(&dir, 3);
    assert!(dv < 1e-12, "column hierarchical cell volumes {dv}");

    // Our 3-D cavity (20^3 cells) in 2 x 2 x 2 pieces: pieces meet along edges and corners too.
    let dir = common::scratch("decomposed_cavity3d");
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/cavity-3d"),
        &dir,
    );
    common::foam_run_ok(&dir, "blockMesh > log.blockMesh 2>&1");
    decompose(&dir, 8, "simple", "n (2 2 2);");
    let dv = check_case(&dir, 8);
    assert!(dv < 1e-12, "3-D cavity cell volumes {dv}");

    let dir = common::scratch("decomposed_cavity");
    common::tutorial_case("incompressible/icoFoam/cavity/cavity", &dir, &[]);
    decompose(&dir, 3, "simple", "n (3 1 1);");
    let dv = check_case(&dir, 3);
    assert!(dv < 1e-12, "cavity cell volumes {dv}");
}

#[test]
fn broken_decompositions_are_refused_naming_the_piece() {
    let base = common::scratch("decomposed_broken");
    common::tutorial_case("incompressible/icoFoam/cavity/cavity", &base, &[]);
    decompose(&base, 3, "simple", "n (3 1 1);");

    // A missing piece.
    let dir = common::scratch("decomposed_missing");
    common::copy_tree(&base, &dir);
    std::fs::remove_dir_all(dir.join("processor1")).unwrap();
    let e = numbered_processor_dirs(&dir).unwrap_err().to_string();
    assert!(e.contains("processor1 is missing"), "{e}");

    // A processor patch whose neighbour does not match.
    let dir = common::scratch("decomposed_neighbour");
    common::copy_tree(&base, &dir);
    let b = dir.join("processor0/constant/polyMesh/boundary");
    let text = std::fs::read_to_string(&b).unwrap();
    assert!(text.contains("neighbProcNo    1;"));
    std::fs::write(&b, text.replace("neighbProcNo    1;", "neighbProcNo    2;")).unwrap();
    let e = read_decomposed(&dir)
        .unwrap()
        .check()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("processor0") && e.contains("procBoundary0to1"),
        "{e}"
    );

    // An addressing file of the wrong length.
    let dir = common::scratch("decomposed_short");
    common::copy_tree(&base, &dir);
    let c = dir.join("processor2/constant/polyMesh/cellProcAddressing");
    let text = std::fs::read_to_string(&c).unwrap();
    let open = text.find("\n(\n").expect("an ASCII labelList");
    let head = &text[..text[..open].rfind('\n').expect("a count line")];
    let labels: Vec<&str> = text[open + 3..]
        .lines()
        .take_while(|l| l.trim() != ")")
        .collect();
    let short = labels.len() - 1;
    std::fs::write(
        &c,
        format!("{head}\n{short}\n(\n{}\n)\n", labels[..short].join("\n")),
    )
    .unwrap();
    let e = read_decomposed(&dir).unwrap_err().to_string();
    assert!(
        e.contains("processor2") && e.contains("cellProcAddressing"),
        "{e}"
    );
}
