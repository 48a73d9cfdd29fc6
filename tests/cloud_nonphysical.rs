//! A run whose cloud becomes non-physical stops with a message naming the cell and keeps the last
//! complete time directory. The rule (src/cloud/mppic/nonphysical.rs): theta above alphaMax in every cell
//! of a face-connected set of at least 4 cells. v1912's MPPICFoam has no such stop: it clips
//! alpha_c at 1 - alphaMax and goes on.

mod common;

use std::path::Path;

/// The column tutorial on a 2 x 2 x 40 mesh with gravity on, no MPPIC models (nothing holds the
/// falling parcels apart), alphaMax `alpha_max`, 0.06 s written every 0.01 s.
fn column(dir: &Path, alpha_max: &str) {
    common::copy_tree(
        &common::tutorials().join("lagrangian/MPPICFoam/column"),
        dir,
    );
    let script = format!(
        "find . -name '*.gz' -exec gunzip {{}} \\; && \
         sed -E -i 's|//gravity;|gravity;|; s/^( *)(packing|damping|isotropy)Model .*/\\1\\2Model none;/; \
         s/alphaMax +[0-9.]+;/alphaMax {alpha_max};/' constant/kinematicCloudProperties && \
         sed -E -i 's/^endTime .*/endTime 0.06;/; s/^writeInterval .*/writeInterval 0.01;/' \
         system/controlDict && sed -i 's/(1 1 40)/(2 2 40)/' system/blockMeshDict && \
         blockMesh > log.blockMesh 2>&1"
    );
    common::foam_run_ok(dir, &script);
}

#[test]
fn overpacked_bed_stops_the_run_keeping_the_last_time() {
    let case = common::scratch("nonphysical_overpacked").join("case");
    column(&case, "0.5");
    let out = common::coarsefoam(&["run"], &case);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run must stop:\n{err}");
    // The bottom layer (cells 0-3) packs first: step 204 (t = 0.0408) in release and debug builds
    // (step 202 before the symmetry-plane HbyA fix of session 4: the column's sides are symmetry;
    // step 194 with `sourceTerms.conservative true`, flow/coupling.rs).
    for w in [
        "Time = 0.0408",
        "cell 3 (centre (0.0046 0.0046 0.00374",
        "above alphaMax 0.5",
        "face-connected region of 4 cells",
        "time directories written so far are complete",
    ] {
        assert!(err.contains(w), "stderr lacks {w:?}:\n{err}");
    }
    let times = coarsefoam::case::list_times(&case).unwrap();
    let names: Vec<&str> = times.iter().map(|t| t.1.as_str()).collect();
    assert_eq!(names, ["0", "0.01", "0.02", "0.03", "0.04"]);
    // The last one is complete: carrier fields and the cloud.
    for f in [
        "U.air",
        "p",
        "phi.air",
        "alpha.air",
        "lagrangian/kinematicCloud/d",
    ] {
        assert!(case.join("0.04").join(f).is_file(), "0.04/{f} missing");
    }
}

#[test]
fn a_bed_below_alphamax_runs_to_the_end() {
    // The same fall with alphaMax 0.9: only the bottom layer goes above 0.5 in 0.06 s; the run ends.
    let case = common::scratch("nonphysical_below").join("case");
    column(&case, "0.9");
    let out = common::coarsefoam(&["run"], &case);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let times = coarsefoam::case::list_times(&case).unwrap();
    assert_eq!(times.last().unwrap().1, "0.06");
}
