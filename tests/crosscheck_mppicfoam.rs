//! Cross-check with Debian's MPPICFoam (v1912): `foam-cases/gravity-box`, 1000 parcels under gravity
//! (no drag, one-way) bouncing in a walled box. In the v1912 compatibility mode, positions and
//! velocities after 1, 10 and 100 steps equal MPPICFoam's to 1e-9 relative.

mod common;

use std::path::Path;

use coarsefoam::cloud::motion::Mode;
use coarsefoam::compare::compare_cloud;
use coarsefoam::run::{RunOptions, run};

#[test]
fn gravity_box_equals_mppicfoam_step_for_step() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("foam-cases/gravity-box");
    let of = common::scratch("xcheck-gravity-mppicfoam");
    let cf = common::scratch("xcheck-gravity-coarsefoam");
    common::copy_tree(&src, &of);
    common::copy_tree(&src, &cf);
    common::foam_run_ok(&of, "blockMesh");
    common::foam_run_ok(&of, "MPPICFoam");
    // Our own mesh (byte-identical to blockMesh's after the banner, see tests/blockmesh_vs_openfoam).
    let m = coarsefoam::mesh::blockmesh::block_mesh_case(&cf).unwrap();
    coarsefoam::mesh::write_polymesh(&cf.join("constant/polyMesh"), &m, &Default::default())
        .unwrap();
    let opts = RunOptions {
        quiet: true,
        mode: Mode::V1912,
        ..Default::default()
    };
    run(&cf, &opts).unwrap();
    let mut bounced = false;
    for t in ["0.001", "0.01", "0.1"] {
        let d = compare_cloud(&of, &cf, "kinematicCloud", t).unwrap();
        println!(
            "{t}: {} parcels, max |dx|/L {:.3e}, max |dU|/Umax {:.3e}",
            d.matched, d.max_dx_rel, d.max_du_rel
        );
        assert_eq!((d.n_a, d.n_b, d.matched), (1000, 1000, 1000), "t = {t}");
        assert!(d.max_dx_rel < 1e-9 && d.max_du_rel < 1e-9, "t = {t}: {d:?}");
    }
    // The check covers wall bounces: some parcels' velocities are no longer U0 + g' t.
    let u = coarsefoam::foam::read_file(&of.join("0.1/lagrangian/kinematicCloud/U")).unwrap();
    let v = u.items[0].as_list().unwrap().to_tuples(3).unwrap();
    for c in v.chunks(3) {
        if (c[0] - 0.3).abs() > 1e-9 || (c[1] + 0.2).abs() > 1e-9 {
            bounced = true;
        }
    }
    assert!(
        bounced,
        "no parcel hit a side wall: the case does not test wall interaction"
    );
}
