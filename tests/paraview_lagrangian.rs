//! The thrown bead's output opens in ParaView: its OpenFOAM reader finds the parcel, and the position
//! and velocity it reads equal our files (to ParaView's single precision); so does the cloud block
//! of the `.pvd` collection that `coarsefoam vtk` writes.

mod common;

use std::path::Path;
use std::process::Command;

use coarsefoam::foam;
use coarsefoam::run::{RunOptions, run};

#[test]
fn paraview_reads_the_parcels() {
    let case = common::scratch("paraview-lagrangian");
    common::copy_tree(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/thrown-bead"),
        &case,
    );
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&case).unwrap();
    coarsefoam::mesh::write_polymesh(&case.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    run(
        &case,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let files = coarsefoam::vtk::export_case(&case, &Default::default()).unwrap();
    let pvd = case.join("VTK/paraview-lagrangian.pvd");
    assert!(files.contains(&pvd), "{files:?}");
    for time in ["0.1", "0.4"] {
        let dir = case.join(time).join("lagrangian/kinematicCloud");
        let pos = foam::read_file(&dir.join("positions")).unwrap();
        let recs = pos.items[0].as_list().unwrap().items();
        let p: Vec<Vec<f64>> = recs
            .chunks(2)
            .map(|r| r[0].as_list().unwrap().to_scalars().unwrap())
            .collect();
        let u = foam::read_file(&dir.join("U")).unwrap();
        let u = u.items[0].as_list().unwrap().to_tuples(3).unwrap();
        let u: Vec<Vec<f64>> = u.chunks(3).map(<[f64]>::to_vec).collect();
        let fmt = |v: &Vec<Vec<f64>>| {
            let rows: Vec<String> = v
                .iter()
                .map(|r| {
                    format!(
                        "[{}]",
                        r.iter()
                            .map(|x| format!("{x:e}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })
                .collect();
            format!("[{}]", rows.join(", "))
        };
        let expect = case.join(format!("expect-{time}.json"));
        std::fs::write(
            &expect,
            format!(
                "{{\"positions\": {}, \"U\": {}, \"rtol\": 1e-6}}",
                fmt(&p),
                fmt(&u)
            ),
        )
        .unwrap();
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/paraview-lagrangian.py");
        // Up to three tries while the virtual display itself fails ("bad X server connection").
        let mut tries = 0;
        let out = loop {
            let out = Command::new("xvfb-run")
                .args(["-a", "pvpython"])
                .arg(&script)
                .arg(&case)
                .arg(time)
                .arg(&expect)
                .arg(&pvd)
                .output()
                .expect("xvfb-run and pvpython must be installed (Debian paraview, xvfb; .ci/run installs them)");
            tries += 1;
            if tries == 3
                || !String::from_utf8_lossy(&out.stderr).contains("bad X server connection")
            {
                break out;
            }
        };
        let text = String::from_utf8_lossy(&out.stdout);
        println!("{time}: {text}");
        assert!(
            out.status.success(),
            "ParaView disagrees at {time}:\n{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("\"parcels\": 1"), "{text}");
        assert!(text.contains("\"vtk_parcels\": 1"), "{text}");
    }
}
