//! No silent bad runs (issue 16): input that MPPICFoam refuses, or that cannot do what it asks, gives
//! an error naming the file (and keyword or cell), or a warning where OpenFOAM accepts it; each of
//! these ran to exit 0 without a word before (a72f71f).

mod cloud_cases;
mod common;

use std::path::{Path, PathBuf};

use cloud_cases::{control, our_mesh};
use coarsefoam::run::{RunOptions, RunSummary, run};

const COLUMN: &str = "/usr/share/doc/openfoam-examples/examples/lagrangian/MPPICFoam/column";

fn quiet() -> RunOptions {
    RunOptions {
        quiet: true,
        ..Default::default()
    }
}

/// The column tutorial, meshed, set to run to `end`.
fn column(name: &str, end: &str) -> PathBuf {
    let dir = common::scratch(name);
    common::copy_tree(Path::new(COLUMN), &dir);
    our_mesh(&dir);
    control(&dir, end, "startTime", "ascii");
    dir
}

fn edit(path: &Path, from: &str, to: &str) {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.contains(from), "{}: no '{from}'", path.display());
    std::fs::write(path, s.replacen(from, to, 1)).unwrap();
}

fn error_of(case: &Path) -> String {
    match run(case, &quiet()) {
        Ok(s) => panic!(
            "{}: ran {} steps, expected an error",
            case.display(),
            s.steps
        ),
        Err(e) => e.to_string(),
    }
}

fn ok(case: &Path) -> RunSummary {
    run(case, &quiet()).unwrap_or_else(|e| panic!("{}: {e}", case.display()))
}

#[test]
fn missing_gravity_is_refused() {
    let c = column("bad_runs_no_g", "0.0004");
    std::fs::remove_file(c.join("constant/g")).unwrap();
    let e = error_of(&c);
    assert!(
        e.contains("constant/g") && e.contains("cannot find file"),
        "{e}"
    );
    assert!(std::fs::read_dir(&c).unwrap().all(|d| {
        let n = d.unwrap().file_name();
        n.to_string_lossy()
            .parse::<f64>()
            .map_or(true, |t| t == 0.0)
    }));
}

#[test]
fn local_interaction_without_a_patch_is_refused() {
    let c = column("bad_runs_local_interaction", "0.0004");
    edit(
        &c.join("constant/kinematicCloudProperties"),
        "            top\n            {\n                type rebound;\n                e    1;\n                mu   0;\n            }\n",
        "",
    );
    let e = error_of(&c);
    assert!(
        e.contains("kinematicCloudProperties")
            && e.contains("localInteractionCoeffs.patches")
            && e.contains("top")
            && !e.contains("sides"),
        "{e}"
    );
}

#[test]
fn inverted_cell_is_refused_before_the_first_step() {
    let c = column("bad_runs_inverted", "0.0004");
    // Swap the heights of two point layers: the cell between them turns inside out.
    let mut m = coarsefoam::mesh::blockmesh::block_mesh_case(&c).unwrap();
    let mut zs: Vec<f64> = m.points.iter().map(|p| p.z).collect();
    zs.sort_by(f64::total_cmp);
    zs.dedup();
    let (z10, z11) = (zs[10], zs[11]);
    for p in &mut m.points {
        if p.z == z10 {
            p.z = z11;
        } else if p.z == z11 {
            p.z = z10;
        }
    }
    coarsefoam::mesh::write_polymesh(&c.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    let e = error_of(&c);
    assert!(
        e.contains("polyMesh") && e.contains("cell 10 ") && e.contains("negative volume"),
        "{e}"
    );
}

#[test]
fn end_time_not_after_start_time_says_so() {
    let c = column("bad_runs_end_time", "0");
    let s = ok(&c);
    assert_eq!(s.steps, 0);
    assert!(s.written.is_empty());
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("endTime 0 is not after the start time 0")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn fixed_basis_below_one_particle_warns() {
    let c = column("bad_runs_nparticle", "0.0004");
    edit(
        &c.join("constant/kinematicCloudProperties"),
        "nParticle       750;",
        "nParticle       0.5;",
    );
    let s = ok(&c);
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("kinematicCloudProperties:")
                && w.contains("'model1'")
                && w.contains("nParticle 0.5 is below minParticlesPerParcel 1")),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.parcels, 0, "v1912 discards every such parcel");
}

#[test]
fn volume_fraction_above_alpha_max_after_smoothing_stops_naming_the_cell() {
    // The settling bead (14 mm in 10 mm cells, PCM theta 1.44) in a 10 x 10 x 10 cell corner of its
    // tank, smoothed with a bandwidth far below the cell size: the bead's cell stays over-full.
    let dir = common::scratch("bad_runs_alpha_max");
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/settling-bead"),
        &dir,
    );
    let bm = dir.join("system/blockMeshDict");
    let s = std::fs::read_to_string(&bm).unwrap();
    let (a, b) = (s.find("vertices").unwrap(), s.find("blocks").unwrap());
    let s = format!(
        "{}vertices ((0.1 0.1 0.4) (0.2 0.1 0.4) (0.2 0.2 0.4) (0.1 0.2 0.4) (0.1 0.1 0.5) \
         (0.2 0.1 0.5) (0.2 0.2 0.5) (0.1 0.2 0.5));\n{}",
        &s[..a],
        &s[b..]
    )
    .replace("(30 30 50)", "(10 10 10)");
    std::fs::write(&bm, s).unwrap();
    edit(
        &dir.join("constant/kinematicCloudProperties"),
        "diffusionBandWidth 0.042;",
        "method diffusion; diffusionBandWidth 0.0001;",
    );
    our_mesh(&dir);
    control(&dir, "0.003", "startTime", "ascii");
    let e = error_of(&dir);
    assert!(
        e.contains("after coarse-graining smoothing")
            && e.contains("alphaMax = 0.9")
            && e.contains("cell "),
        "{e}"
    );
}
