//! A decomposed case (`processor*` directories, as decomposePar writes them) is refused with the
//! reason until parallel runs exist (issue 15), and so is one of its processor directories.

mod common;

use std::path::Path;

#[test]
fn a_decomposed_case_is_refused_not_run_serially() {
    let case = common::scratch("decomposed-case");
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box"),
        &case,
    );
    common::coarsefoam_ok(&["mesh"], &case);
    for p in ["processor0", "processor1"] {
        common::copy_tree(&case.join("constant"), &case.join(p).join("constant"));
        common::copy_tree(&case.join("0"), &case.join(p).join("0"));
    }
    let out = common::coarsefoam(&["run"], &case);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a decomposed case must be refused");
    assert!(
        err.contains("the case is decomposed (2 processor directories, processor0 ... processor1)")
            && err.contains("parallel runs are not implemented"),
        "{err}"
    );
    let times = coarsefoam::case::list_times(&case).unwrap();
    assert!(
        times.iter().all(|(_, n)| n == "0"),
        "no time written: {times:?}"
    );

    let out = common::coarsefoam(&["run"], &case.join("processor0"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("'processor0' is a processor directory of the decomposed case"),
        "{err}"
    );
    assert!(!err.contains("controlDict"), "{err}");
}
