//! Cases shared by the cloud tests (built from `foam-cases/` at test time).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use super::common;

/// gravity-box with a patch injector on the floor (10^4 parcels/s for `duration`, uniform 0.5-2 mm,
/// U0 (0 0 10) so that parcels reach the ceiling within 0.01 s) and escaping side walls and ceiling.
pub fn patch_case(name: &str, duration: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let dir = common::scratch(name);
    common::copy_tree(&src, &dir);
    let props = dir.join("constant/kinematicCloudProperties");
    let s = std::fs::read_to_string(&props).unwrap();
    let a = s.find("        model1\n        {").unwrap();
    let b = s.find("    dispersionModel").unwrap();
    let injector = format!(
        "        model1\n        {{\n            type patchInjection; patch floor; parcelBasisType fixed;\n            nParticle 1; SOI 0; duration {duration}; parcelsPerSecond 10000;\n            flowRateProfile constant 1; massTotal 1e-3; U0 (0.5 0.3 10);\n            sizeDistribution {{ type uniform; uniformDistribution {{ minValue 0.0005; maxValue 0.002; }} }}\n        }}\n    }}\n\n"
    );
    let s = format!("{}{}{}", &s[..a], injector, &s[b..]).replace(
        "            walls\n            {\n                type rebound;\n                e    1;",
        "            walls\n            {\n                type escape;\n                e    1;",
    );
    assert!(s.contains("type escape;"));
    std::fs::write(&props, s).unwrap();
    dir
}

/// Sets endTime, startFrom and the write format in controlDict.
pub fn control(case: &Path, end: &str, start_from: &str, format: &str) {
    let cd = case.join("system/controlDict");
    let text = std::fs::read_to_string(&cd).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let l = if line.starts_with("endTime ") {
            format!("endTime         {end};")
        } else if line.starts_with("startFrom ") {
            format!("startFrom       {start_from};")
        } else if line.starts_with("writeFormat ") {
            format!("writeFormat     {format};")
        } else {
            line.to_string()
        };
        out.push_str(&l);
        out.push('\n');
    }
    std::fs::write(&cd, out).unwrap();
}

pub fn our_mesh(case: &Path) {
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(case).unwrap();
    coarsefoam::mesh::write_polymesh(&case.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
}
