//! `#includeEtc "caseDicts/setConstraintTypes"` in field files (issue 15): its entries for constraint
//! types the mesh does not have (`cyclic`, `wedge`, ...) are ignored as OpenFOAM ignores them, and
//! those it has resolve by patch group (a constraint patch is in the group of its type). On the
//! installed pimpleFoam/laminar/planarContraction tutorial: `centreline` (symmetryPlane) and
//! `frontAndBack` (empty) get their conditions from the included entries, `walls` (type wall) its
//! condition from the entry `wall` (its group).

mod common;

use coarsefoam::field::{FvMesh, VolField};
use coarsefoam::mesh::{Geometry, read_polymesh};
use nalgebra::Vector3;

#[test]
fn planar_contraction_fields_read_with_set_constraint_types() {
    let case = common::scratch("field-constraint-types");
    common::copy_tree(
        &common::tutorials().join("incompressible/pimpleFoam/laminar/planarContraction"),
        &case,
    );
    common::coarsefoam_ok(&["mesh"], &case);
    let pm = read_polymesh(&case.join("constant/polyMesh")).unwrap();
    let mesh = FvMesh::new(&pm, &Geometry::new(&pm));
    let u =
        VolField::<Vector3<f64>>::read(&case.join("0/U"), &mesh).unwrap_or_else(|e| panic!("{e}"));
    let p = VolField::<f64>::read(&case.join("0/p"), &mesh).unwrap_or_else(|e| panic!("{e}"));
    let types = |names: Vec<&'static str>| {
        mesh.patches
            .iter()
            .map(|m| m.name.clone())
            .zip(names)
            .map(|(n, t)| format!("{n}:{t}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let ut = types(u.patches.iter().map(|pf| pf.bc.type_name()).collect());
    let pt = types(p.patches.iter().map(|pf| pf.bc.type_name()).collect());
    assert_eq!(
        ut,
        "inlet:fixedValue walls:fixedValue outlet:zeroGradient centreline:symmetryPlane frontAndBack:empty"
    );
    assert_eq!(
        pt,
        "inlet:zeroGradient walls:zeroGradient outlet:fixedValue centreline:symmetryPlane frontAndBack:empty"
    );
}
