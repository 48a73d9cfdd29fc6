//! Parcels on 2-D meshes (one cell thick, `empty` front and back) in the default mode: kept on the
//! centre plane with no out-of-plane velocity, never lost to the `empty` faces, and on the exact
//! parabola (projected on the plane) until the first wall contact. Wedge meshes are refused.

mod common;

use std::path::Path;

use coarsefoam::cloud::parcels::Parcels;
use coarsefoam::run::{RunOptions, run};

fn setup(name: &str) -> std::path::PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/box-2d");
    let dir = common::scratch(name);
    common::copy_tree(&src, &dir);
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&dir).unwrap();
    coarsefoam::mesh::write_polymesh(&dir.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    dir
}

#[test]
fn parcels_stay_on_the_centre_plane() {
    let dir = setup("cloud-2d-default");
    let quiet = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let s = run(&dir, &quiet).unwrap();
    assert_eq!(s.parcels, 200, "no parcel may be lost on a closed 2-D box");
    let g = 9.81 * (1.0 - 1.2 / 2600.0);
    for t in ["0.001", "0.01", "0.1"] {
        let tv: f64 = t.parse().unwrap();
        let p = Parcels::read(&dir.join(t), "kinematicCloud").unwrap();
        assert_eq!(p.len(), 200);
        let pos =
            coarsefoam::foam::read_file(&dir.join(t).join("lagrangian/kinematicCloud/positions"))
                .unwrap();
        let recs = pos.items[0].as_list().unwrap().items();
        assert_eq!(recs.len(), 400);
        for (i, r) in recs.chunks(2).enumerate() {
            let y = r[0].as_list().unwrap().to_scalars().unwrap()[1];
            assert_eq!(p.u[i].y, 0.0, "t = {t}: U_y");
            assert!((y - 0.005).abs() < 1e-12, "t = {t}: y = {y}");
        }
        // Before any wall contact (t = 0.001 s: at most 0.5 mm travelled, 5 mm from the walls)
        // every parcel is on its in-plane parabola, U = (0.3, 0, 0.5 - g' t).
        if t == "0.001" {
            for i in 0..p.len() {
                assert!((p.u[i].x - 0.3).abs() < 1e-12);
                assert!(
                    (p.u[i].z - (0.5 - g * tv)).abs() < 1e-12,
                    "U_z {}",
                    p.u[i].z
                );
            }
        }
    }
}

#[test]
fn wedge_meshes_are_refused() {
    let dir = setup("cloud-2d-wedge");
    let b = dir.join("constant/polyMesh/boundary");
    let text = std::fs::read_to_string(&b)
        .unwrap()
        .replace("empty", "wedge");
    std::fs::write(&b, text).unwrap();
    let quiet = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let e = run(&dir, &quiet).unwrap_err().to_string();
    assert!(e.contains("wedge") && e.contains("frontAndBack"), "{e}");
    assert!(
        !dir.join("0.001").exists(),
        "no time directory may be written"
    );
}
