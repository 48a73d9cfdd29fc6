//! Explicit operators: they return fields (OpenFOAM's `fvc`). Face loops go over the owner and
//! neighbour arrays once, with no allocation per face.

use nalgebra::{Matrix3, Vector3};

use crate::constants::SMALL;
use crate::field::{FieldValue, FvMesh, SurfaceField, VolField};
use crate::foam::Dims;

/// The linear face values of cell values `cells` on a patch: the cells on both sides of a cyclic
/// patch (as OpenFOAM's linear scheme on coupled patches), else `None` (the patch values count).
pub fn coupled_face_values<T: FieldValue>(
    p: &crate::field::FvPatch,
    cells: &[T],
) -> Option<Vec<T>> {
    let cp = p.coupling.as_ref()?;
    Some(
        p.face_cells
            .iter()
            .enumerate()
            .map(|(i, c)| cp.interpolate(*c, i, cells))
            .collect(),
    )
}

/// Linear face values of a cell field: internal faces, and the patch values on patches (the
/// interpolated cells on cyclic patches).
pub fn interpolate<T: FieldValue>(mesh: &FvMesh, vf: &VolField<T>) -> (Vec<T>, Vec<Vec<T>>) {
    let fi = (0..mesh.n_internal)
        .map(|f| {
            let w = mesh.weights[f];
            vf.internal[mesh.owner[f] as usize] * w
                + vf.internal[mesh.neighbour[f] as usize] * (1.0 - w)
        })
        .collect();
    let fb = mesh
        .patches
        .iter()
        .zip(&vf.patches)
        .map(|(p, pf)| coupled_face_values(p, &vf.internal).unwrap_or_else(|| pf.value.clone()))
        .collect();
    (fi, fb)
}

/// Linear face values of a scalar cell field as a (non-oriented) surface field.
pub fn interpolate_scalar(mesh: &FvMesh, vf: &VolField<f64>, name: &str) -> SurfaceField {
    let (internal, patches) = interpolate(mesh, vf);
    SurfaceField {
        name: name.to_string(),
        dims: vf.dims.clone(),
        oriented: false,
        internal,
        patches,
    }
}

/// The volumetric flux of a vector field through the faces, `U_f · S_f` with linear `U_f`
/// (`fvc::flux(U)`), named `name`.
pub fn flux(mesh: &FvMesh, u: &VolField<Vector3<f64>>, name: &str) -> SurfaceField {
    let internal = (0..mesh.n_internal)
        .map(|f| {
            let w = mesh.weights[f];
            let uf = u.internal[mesh.owner[f] as usize] * w
                + u.internal[mesh.neighbour[f] as usize] * (1.0 - w);
            uf.dot(&mesh.sf[f])
        })
        .collect();
    let patches = mesh
        .patches
        .iter()
        .zip(&u.patches)
        .map(|(p, pf)| {
            let coupled = coupled_face_values(p, &u.internal);
            coupled
                .as_ref()
                .unwrap_or(&pf.value)
                .iter()
                .enumerate()
                .map(|(i, v)| v.dot(&mesh.sf[p.start + i]))
                .collect()
        })
        .collect();
    SurfaceField {
        name: name.to_string(),
        dims: Dims::Numeric(vec![0.0, 3.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
        oriented: true,
        internal,
        patches,
    }
}

/// Sum of face values into cells, outflow positive, divided by the volume (`fvc::div(phi)`,
/// OpenFOAM's `surfaceIntegrate`).
pub fn div(mesh: &FvMesh, phi: &SurfaceField, out: &mut Vec<f64>) {
    out.clear();
    out.resize(mesh.n_cells, 0.0);
    for f in 0..mesh.n_internal {
        out[mesh.owner[f] as usize] += phi.internal[f];
        out[mesh.neighbour[f] as usize] -= phi.internal[f];
    }
    for (p, v) in mesh.patches.iter().zip(&phi.patches) {
        for (c, x) in p.face_cells.iter().zip(v) {
            out[*c as usize] += x;
        }
    }
    for (o, v) in out.iter_mut().zip(&mesh.v) {
        *o /= v;
    }
}

/// Sum of `|phi|` over each cell's faces, not divided by the volume (`fvc::surfaceSum(mag(phi))`).
pub fn surface_sum_mag(mesh: &FvMesh, phi: &SurfaceField) -> Vec<f64> {
    let mut out = vec![0.0; mesh.n_cells];
    for f in 0..mesh.n_internal {
        let m = phi.internal[f].abs();
        out[mesh.owner[f] as usize] += m;
        out[mesh.neighbour[f] as usize] += m;
    }
    for (p, v) in mesh.patches.iter().zip(&phi.patches) {
        for (c, x) in p.face_cells.iter().zip(v) {
            out[*c as usize] += x.abs();
        }
    }
    out
}

/// Gauss gradient with linear face values of component `d` of a field, cell values only (1/m times
/// the field's units).
pub fn grad_component<T: FieldValue>(
    mesh: &FvMesh,
    vf: &VolField<T>,
    d: usize,
    out: &mut Vec<Vector3<f64>>,
) {
    out.clear();
    out.resize(mesh.n_cells, Vector3::zeros());
    for f in 0..mesh.n_internal {
        let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
        let w = mesh.weights[f];
        let vf_f = w * vf.internal[o].cmpt(d) + (1.0 - w) * vf.internal[n].cmpt(d);
        let s = mesh.sf[f] * vf_f;
        out[o] += s;
        out[n] -= s;
    }
    for (p, pf) in mesh.patches.iter().zip(&vf.patches) {
        let coupled = coupled_face_values(p, &vf.internal);
        let values = coupled.as_ref().unwrap_or(&pf.value);
        for (i, (c, x)) in p.face_cells.iter().zip(values).enumerate() {
            out[*c as usize] += mesh.sf[p.start + i] * x.cmpt(d);
        }
    }
    for (g, v) in out.iter_mut().zip(&mesh.v) {
        *g /= *v;
    }
}

/// Gauss linear gradient of a scalar field, cell values (`fvc::grad(p)`).
pub fn grad(mesh: &FvMesh, p: &VolField<f64>) -> Vec<Vector3<f64>> {
    let mut g = Vec::new();
    grad_component(mesh, p, 0, &mut g);
    g
}

/// ESI v1912's `fvc::ddtCorr(U, phi)` for Euler: `ddtCouplingCoeff * (phi_old - U_old_f·S_f)/dt`,
/// with the coefficient `1 - min(|phiCorr|/(|phi_old| + SMALL), 1)`, zero on patches where U fixes
/// the value.
pub fn ddt_corr(
    mesh: &FvMesh,
    u_old: &VolField<Vector3<f64>>,
    phi_old: &SurfaceField,
    dt: f64,
) -> SurfaceField {
    let r_dt = 1.0 / dt;
    let fu = flux(mesh, u_old, "ddtCorr");
    let corr = |phi: f64, fluxu: f64| {
        let pc = phi - fluxu;
        let coeff = 1.0 - (pc.abs() / (phi.abs() + SMALL)).min(1.0);
        coeff * r_dt * pc
    };
    let internal = phi_old
        .internal
        .iter()
        .zip(&fu.internal)
        .map(|(p, f)| corr(*p, *f))
        .collect();
    let patches = phi_old
        .patches
        .iter()
        .zip(&fu.patches)
        .zip(&u_old.patches)
        .map(|((p, f), up)| {
            if up.bc.fixes_value() {
                vec![0.0; p.len()]
            } else {
                p.iter().zip(f).map(|(p, f)| corr(*p, *f)).collect()
            }
        })
        .collect();
    SurfaceField {
        name: format!("ddtCorr({},{})", u_old.name, phi_old.name),
        dims: phi_old.dims.clone(),
        oriented: true,
        internal,
        patches,
    }
}

/// The cell vector whose face projections best fit a face field (`fvc::reconstruct`):
/// `(sum n_f S_f)^-1 · sum n_f phi_f` over each cell's faces, `n_f` the unit normal. Directions that
/// are not solved (2-D) get a unit diagonal so the sum stays invertible.
pub fn reconstruct(mesh: &FvMesh, fi: &[f64], fb: &[Vec<f64>]) -> Vec<Vector3<f64>> {
    let mut t = vec![Matrix3::zeros(); mesh.n_cells];
    let mut v = vec![Vector3::zeros(); mesh.n_cells];
    for f in 0..mesh.n_internal {
        let n = mesh.sf[f] / mesh.mag_sf[f];
        let nn = n * mesh.sf[f].transpose();
        let nv = n * fi[f];
        for c in [mesh.owner[f] as usize, mesh.neighbour[f] as usize] {
            t[c] += nn;
            v[c] += nv;
        }
    }
    for (p, pb) in mesh.patches.iter().zip(fb) {
        for (i, (c, x)) in p.face_cells.iter().zip(pb).enumerate() {
            let s = mesh.sf[p.start + i];
            let n = s / mesh.mag_sf[p.start + i];
            t[*c as usize] += n * s.transpose();
            v[*c as usize] += n * *x;
        }
    }
    t.iter()
        .zip(&v)
        .map(|(t, v)| {
            let mut t = *t;
            for d in 0..3 {
                if !mesh.solution_d[d] {
                    t[(d, d)] += 1.0;
                }
            }
            t.try_inverse().map_or(Vector3::zeros(), |inv| inv * v)
        })
        .collect()
}

/// Gauss linear gradient of a vector field, `G_ij = d U_j / d x_i` (`fvc::grad(U)`): cell values and
/// patch values. A patch value is the face cell's gradient with its normal part replaced by the
/// patch's normal gradient (OpenFOAM's `gaussGrad::correctBoundaryConditions`).
pub fn grad_vector(
    mesh: &FvMesh,
    u: &VolField<Vector3<f64>>,
) -> (Vec<Matrix3<f64>>, Vec<Vec<Matrix3<f64>>>) {
    let mut g = vec![Matrix3::zeros(); mesh.n_cells];
    for f in 0..mesh.n_internal {
        let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
        let w = mesh.weights[f];
        let uf = u.internal[o] * w + u.internal[n] * (1.0 - w);
        let t = mesh.sf[f] * uf.transpose();
        g[o] += t;
        g[n] -= t;
    }
    for (p, pf) in mesh.patches.iter().zip(&u.patches) {
        let coupled = coupled_face_values(p, &u.internal);
        let values = coupled.as_ref().unwrap_or(&pf.value);
        for (i, (c, x)) in p.face_cells.iter().zip(values).enumerate() {
            g[*c as usize] += mesh.sf[p.start + i] * x.transpose();
        }
    }
    for (gc, v) in g.iter_mut().zip(&mesh.v) {
        *gc /= *v;
    }
    let gb = grad_vector_boundary(mesh, u, &g);
    (g, gb)
}

/// The patch values of a vector field's gradient from its cell values `g`: on each face the face
/// cell's gradient with the normal part replaced by the patch's normal gradient (OpenFOAM's
/// `gaussGrad::correctBoundaryConditions`); coupled patches interpolate the cells on both sides.
pub fn grad_vector_boundary(
    mesh: &FvMesh,
    u: &VolField<Vector3<f64>>,
    g: &[Matrix3<f64>],
) -> Vec<Vec<Matrix3<f64>>> {
    let mut sn = Vec::new();
    mesh.patches
        .iter()
        .zip(&u.patches)
        .map(|(p, pf)| {
            // Coupled patches keep the interpolated cell gradients (OpenFOAM corrects the normal
            // part on the other patches only).
            if let Some(cp) = &p.coupling {
                return p
                    .face_cells
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let w = cp.weights[i];
                        g[*c as usize] * w + g[cp.nbr_cells[i] as usize] * (1.0 - w)
                    })
                    .collect();
            }
            pf.sn_grad(p, &u.internal, &mut sn);
            // OpenFOAM's gradient field takes the patch's constraint type on symmetry patches,
            // so its face value there is the cell gradient reflected half-way, (G + R G R)/2 with
            // R = I - 2 n n, before the normal part is corrected: the tangential derivatives of
            // the normal velocity vanish on the plane.
            let symmetry = matches!(p.kind.as_str(), "symmetry" | "symmetryPlane");
            p.face_cells
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let n = p.nf[i];
                    let gi = if symmetry {
                        let r = Matrix3::identity() - n * n.transpose() * 2.0;
                        (g[*c as usize] + r * g[*c as usize] * r.transpose()) * 0.5
                    } else {
                        g[*c as usize]
                    };
                    let ng = gi.transpose() * n;
                    gi + n * (sn[i] - ng).transpose()
                })
                .collect()
        })
        .collect()
}

/// `dev2(A) = A - (2/3) tr(A) I`.
pub fn dev2(a: &Matrix3<f64>) -> Matrix3<f64> {
    a - Matrix3::identity() * ((2.0 / 3.0) * a.trace())
}

/// Gauss linear divergence of a tensor field given by cell and patch values: the face vector is
/// `S_f · T_f` (`(S·T)_j = S_i T_ij`), summed into cells over the volume (`fvc::div(T)`).
pub fn div_tensor(
    mesh: &FvMesh,
    t: &[Matrix3<f64>],
    tb: &[Vec<Matrix3<f64>>],
) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros(); mesh.n_cells];
    for f in 0..mesh.n_internal {
        let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
        let w = mesh.weights[f];
        let tf = t[o] * w + t[n] * (1.0 - w);
        let v = tf.transpose() * mesh.sf[f];
        out[o] += v;
        out[n] -= v;
    }
    for (p, pb) in mesh.patches.iter().zip(tb) {
        for (i, (c, x)) in p.face_cells.iter().zip(pb).enumerate() {
            let x = match &p.coupling {
                Some(cp) => {
                    let w = cp.weights[i];
                    t[*c as usize] * w + t[cp.nbr_cells[i] as usize] * (1.0 - w)
                }
                None => *x,
            };
            out[*c as usize] += x.transpose() * mesh.sf[p.start + i];
        }
    }
    for (o, v) in out.iter_mut().zip(&mesh.v) {
        *o /= *v;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Bc;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    fn linear_field(fv: &FvMesh) -> VolField<f64> {
        // p = 2x + 3y - z: Gauss linear is exact for a linear field on a uniform box.
        let f = |x: &Vector3<f64>| 2.0 * x.x + 3.0 * x.y - x.z;
        let mut p = VolField::uniform(
            fv,
            "p",
            Dims::Numeric(vec![0.0; 7]),
            0.0,
            vec![Bc::Calculated],
        );
        for (v, c) in p.internal.iter_mut().zip(&fv.c) {
            *v = f(c);
        }
        for (i, v) in p.patches[0].value.iter_mut().enumerate() {
            *v = f(&fv.cf[fv.patches[0].start + i]);
        }
        p
    }

    #[test]
    fn gauss_gradient_of_a_linear_field_is_exact() {
        let m = box_mesh([3, 2, 2], [1.5, 1.0, 2.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let g = grad(&fv, &linear_field(&fv));
        for x in g {
            assert!((x - Vector3::new(2.0, 3.0, -1.0)).norm() < 1e-12, "{x:?}");
        }
    }

    #[test]
    fn divergence_of_a_uniform_flux_is_zero_and_sums_to_the_boundary() {
        let m = box_mesh([3, 2, 1], [1.5, 1.0, 2.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let u = VolField::uniform(
            &fv,
            "U",
            Dims::Numeric(vec![0.0; 7]),
            Vector3::new(1.0, -2.0, 0.5),
            vec![Bc::FixedValue],
        );
        let phi = flux(&fv, &u, "phi");
        let mut d = Vec::new();
        div(&fv, &phi, &mut d);
        for x in d {
            assert!(x.abs() < 1e-12);
        }
        // ddtCorr of a flux consistent with U is zero.
        let c = ddt_corr(&fv, &u, &phi, 0.1);
        assert!(c.internal.iter().all(|x| x.abs() < 1e-12));
    }

    #[test]
    fn vector_gradient_of_a_linear_field_is_exact_inside_and_on_patches() {
        let m = box_mesh([3, 2, 2], [1.5, 1.0, 2.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        // U = A x with G = grad U = A^T.
        let a = Matrix3::new(1.0, 2.0, 0.0, -1.0, 0.5, 3.0, 0.0, 1.0, -2.0);
        let mut u = VolField::uniform(
            &fv,
            "U",
            Dims::Numeric(vec![0.0; 7]),
            Vector3::zeros(),
            vec![Bc::FixedValue],
        );
        for (v, c) in u.internal.iter_mut().zip(&fv.c) {
            *v = a * c;
        }
        for (i, v) in u.patches[0].value.iter_mut().enumerate() {
            *v = a * fv.cf[fv.patches[0].start + i];
        }
        let (g, gb) = grad_vector(&fv, &u);
        for x in g.iter().chain(gb[0].iter()) {
            assert!((x - a.transpose()).norm() < 1e-12, "{x}");
        }
        // div(dev2(T(grad U))) of a linear field is zero.
        let t: Vec<_> = g.iter().map(|x| dev2(&x.transpose())).collect();
        let tb: Vec<Vec<_>> = gb
            .iter()
            .map(|p| p.iter().map(|x| dev2(&x.transpose())).collect())
            .collect();
        for d in div_tensor(&fv, &t, &tb) {
            assert!(d.norm() < 1e-11, "{d}");
        }
    }

    #[test]
    fn reconstruct_recovers_a_uniform_vector_from_its_fluxes() {
        let m = box_mesh([3, 2, 2], [1.5, 1.0, 2.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let u = Vector3::new(0.3, -1.0, 2.0);
        let fi: Vec<f64> = (0..fv.n_internal).map(|f| u.dot(&fv.sf[f])).collect();
        let fb: Vec<Vec<f64>> = fv
            .patches
            .iter()
            .map(|p| (0..p.size).map(|i| u.dot(&fv.sf[p.start + i])).collect())
            .collect();
        for x in reconstruct(&fv, &fi, &fb) {
            assert!((x - u).norm() < 1e-12, "{x}");
        }
    }
}
