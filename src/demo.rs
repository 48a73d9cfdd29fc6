//! `coarsefoam demo`: a shipped case written into a fresh directory, so a newcomer's first run never
//! touches the repository's `foam-cases/` (which the tests copy) and needs nothing but the binary.
//!
//! The case files are the repository's own (`foam-cases/<name>/`), compiled into the binary with
//! `include_str!`, so the demo a binary writes is the case it was built with. The command line
//! (`main.rs`) then meshes, runs and exports it; this module only writes the files and says where
//! the results are and how to open them.

use std::path::{Path, PathBuf};

use crate::foam::{FoamError, FoamResult};

/// A case shipped inside the binary: its name and its files (path inside the case, text).
pub struct ShippedCase {
    /// The directory name under `foam-cases/`.
    pub name: &'static str,
    /// One line on what it shows.
    pub about: &'static str,
    /// `(path relative to the case, contents)`.
    pub files: &'static [(&'static str, &'static str)],
}

/// `(path, include_str!(foam-cases/<case>/<path>))` for each listed path.
macro_rules! shipped_files {
    ($case:literal: $($path:literal),* $(,)?) => {
        &[$(($path, include_str!(concat!("../foam-cases/", $case, "/", $path)))),*]
    };
}

/// The cases `coarsefoam demo --case NAME` accepts.
pub const CASES: &[ShippedCase] = &[
    ShippedCase {
        name: "thrown-bead",
        about: "the paper's thrown bead: a 14 mm glass bead thrown at 0.5 m/s through still air \
                in a 0.5 x 0.3 x 0.6 m box of 90 000 cells, 0.5 s",
        files: shipped_files!("thrown-bead":
            "0/U.air",
            "0/p",
            "constant/g",
            "constant/kinematicCloudPositions",
            "constant/kinematicCloudProperties",
            "constant/transportProperties",
            "constant/turbulenceProperties.air",
            "system/blockMeshDict",
            "system/controlDict",
            "system/fvSchemes",
            "system/fvSolution",
        ),
    },
    ShippedCase {
        name: "settling-bead",
        about: "the paper's settling bead: a 14 mm glass bead falling through water with coarse \
                graining, two-way coupled, 0.6 s on 45 000 cells (a few minutes)",
        files: shipped_files!("settling-bead":
            "0/U.water",
            "0/p",
            "constant/g",
            "constant/kinematicCloudPositions",
            "constant/kinematicCloudProperties",
            "constant/transportProperties",
            "constant/turbulenceProperties.water",
            "system/blockMeshDict",
            "system/controlDict",
            "system/fvSchemes",
            "system/fvSolution",
        ),
    },
];

/// The shipped case called `name`, or an error listing the names accepted.
pub fn find(name: &str) -> FoamResult<&'static ShippedCase> {
    CASES.iter().find(|c| c.name == name).ok_or_else(|| {
        let names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
        FoamError::msg(format!(
            "demo case '{name}': unknown; accepted: {}",
            names.join(", ")
        ))
    })
}

/// The directory a demo writes to when none is given: `coarsefoam-demo/<case>` in the current
/// directory.
pub fn default_dir(case: &ShippedCase) -> PathBuf {
    Path::new("coarsefoam-demo").join(case.name)
}

/// Writes `case`'s files into `dir` (made, with its parents) and the empty `case.foam` ParaView's
/// OpenFOAM reader opens. A `dir` that exists and is not empty is refused, so that a demo never
/// mixes with, or overwrites, an earlier run or a user's case.
pub fn write_case(case: &ShippedCase, dir: &Path) -> FoamResult<()> {
    if let Ok(mut entries) = std::fs::read_dir(dir)
        && entries.next().is_some()
    {
        return Err(FoamError::file(
            dir,
            "exists and is not empty: the demo writes a fresh case (remove it, or give another \
             directory with --dir)",
        ));
    }
    for (rel, text) in case.files {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| FoamError::file(parent, e.to_string()))?;
        }
        std::fs::write(&path, text).map_err(|e| FoamError::file(&path, e.to_string()))?;
    }
    let foam = dir.join("case.foam");
    std::fs::write(&foam, "").map_err(|e| FoamError::file(&foam, e.to_string()))
}

/// What to tell the user once the demo has run: where the results are and how to open them.
pub fn how_to_open(case: &ShippedCase, dir: &Path, pvd: Option<&Path>) -> String {
    let mut s = format!(
        "\nDemo done: {} ({})\n  case and time directories: {}\n",
        case.name,
        case.about,
        dir.display()
    );
    s.push_str(&format!(
        "  ParaView, OpenFOAM reader: paraview {}\n    then tick lagrangian/kinematicCloud under \
         Mesh Regions (the parcels) and press Apply\n",
        dir.join("case.foam").display()
    ));
    if let Some(pvd) = pvd {
        s.push_str(&format!(
            "  ParaView, VTK files (mesh and parcels, a block each): paraview {}\n",
            pvd.display()
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_case_has_the_files_a_run_needs() {
        for c in CASES {
            for needed in [
                "system/controlDict",
                "system/blockMeshDict",
                "system/fvSchemes",
                "system/fvSolution",
                "constant/g",
                "constant/kinematicCloudProperties",
            ] {
                assert!(
                    c.files.iter().any(|(p, t)| *p == needed && !t.is_empty()),
                    "{}: {needed}",
                    c.name
                );
            }
        }
    }

    #[test]
    fn an_unknown_case_lists_the_accepted_names() {
        let e = find("nodule")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("thrown-bead") && e.contains("settling-bead"),
            "{e}"
        );
    }

    #[test]
    fn a_non_empty_directory_is_refused_and_left_alone() {
        let dir = std::env::temp_dir().join(format!("coarsefoam-demo-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).ok();
        std::fs::write(dir.join("mine"), "keep").ok();
        let e = write_case(&CASES[0], &dir).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("not empty")));
        assert_eq!(
            std::fs::read_to_string(dir.join("mine")).ok().as_deref(),
            Some("keep")
        );
        assert!(!dir.join("system").exists());
        std::fs::remove_file(dir.join("mine")).ok();
        write_case(&CASES[0], &dir).ok();
        assert!(dir.join("system/controlDict").is_file() && dir.join("case.foam").is_file());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
