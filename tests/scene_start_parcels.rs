//! The scene's d_max counts the parcels of the start time's files: a case whose parcels come only
//! from its start directory (a restart with the injectors removed) is coarse grained like the run
//! that injected them. `foam-cases/settling-bead` (a 14 mm bead in 10 mm cells) runs two steps and
//! writes the bead; a second case starts from that time with no injector.

mod common;

use std::path::Path;

fn edit(path: &Path, f: impl Fn(&str) -> String) {
    let s = std::fs::read_to_string(path).expect("read");
    std::fs::write(path, f(&s)).expect("write");
}

fn set_entry(text: &str, key: &str, value: &str) -> String {
    text.lines()
        .map(|l| {
            if l.split_whitespace().next() == Some(key) {
                format!("{key} {value};")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn parcels_from_the_start_files_only_are_smoothed() {
    let base = common::scratch("scene_start_parcels");
    let first = base.join("first");
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/settling-bead"),
        &first,
    );
    common::coarsefoam_ok(&["mesh"], &first);
    let control = first.join("system/controlDict");
    edit(&control, |s| {
        let s = set_entry(s, "endTime", "0.002");
        set_entry(&s, "writeInterval", "0.002")
    });
    let log = common::coarsefoam_ok(&["run"], &first);
    assert!(log.contains("coarse graining: needed"), "{log}");
    assert!(first.join("0.002/lagrangian/kinematicCloud").is_dir());

    // The same case from 0.002 with the bead from the files and no injector.
    let second = base.join("second");
    common::copy_tree(&first, &second);
    std::fs::remove_dir_all(second.join("0")).expect("rm 0");
    edit(&second.join("system/controlDict"), |s| {
        let s = set_entry(s, "startTime", "0.002");
        set_entry(&s, "endTime", "0.004")
    });
    edit(&second.join("constant/kinematicCloudProperties"), |s| {
        let a = s.find("    injectionModels").expect("injectionModels");
        let b = s.find("    dispersionModel").expect("dispersionModel");
        format!(
            "{}    injectionModels\n    {{\n    }}\n\n{}",
            &s[..a],
            &s[b..]
        )
    });
    let log = common::coarsefoam_ok(&["run"], &second);
    assert!(log.contains("0 injector(s)"), "{log}");
    assert!(
        log.contains("coarse graining: needed")
            && log.contains("Coarse graining: diffusion of theta"),
        "the start files' 14 mm bead in 10 mm cells is not smoothed:\n{log}"
    );
}
