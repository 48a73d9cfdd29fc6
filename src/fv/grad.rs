//! Cell gradients with the fvSchemes gradient schemes: `Gauss linear`, `leastSquares` and
//! `cellLimited <scheme> <k>` (minmod limiting of the face extrapolation against the neighbour
//! values, per component), as OpenFOAM v1912 computes them. Column `j` of a vector field's gradient
//! is the gradient of component `j` (`G_ij = d U_j / d x_i`, OpenFOAM's `fvc::grad(U)`).

use nalgebra::{Matrix3, Vector3};

use super::fvc;
use crate::case::schemes::GradScheme;
use crate::constants::SMALL;
use crate::field::{FieldValue, FvMesh, VolField};
use crate::foam::FoamResult;

type V3 = Vector3<f64>;

/// The least-squares vectors of a mesh: per internal face the owner's and the neighbour's vector
/// (1/m), per patch face the face cell's.
pub struct LeastSquares {
    own: Vec<V3>,
    nei: Vec<V3>,
    patch: Vec<Vec<V3>>,
}

impl LeastSquares {
    /// The vectors of `mesh`: each neighbour (internal faces: the other cell's centre; patches: the
    /// face centre along the face normal) weighted by `|S_f|/|d|^2` times the other side's linear
    /// weight (the owner's by `1 - w`, the neighbour's by `w`; patch faces by 1), through the
    /// inverse of the cell's sum of the weighted `d d` (v1912's weighting, checked against
    /// pimpleFoam); directions the mesh does not solve (2-D) are taken out of the inverse. Across
    /// a coupled (cyclic) face the neighbour is the cell on the other side (the delta to it moved
    /// across the pair), weighted by `1 - w` of this side, as an internal face's owner.
    pub fn new(mesh: &FvMesh) -> FoamResult<LeastSquares> {
        let mut dd = vec![Matrix3::<f64>::zeros(); mesh.n_cells];
        for f in 0..mesh.n_internal {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            let d = mesh.c[n] - mesh.c[o];
            let wdd = d * d.transpose() * (mesh.mag_sf[f] / d.norm_squared());
            let w = mesh.weights[f];
            dd[o] += wdd * (1.0 - w);
            dd[n] += wdd * w;
        }
        let deltas: Vec<Vec<V3>> = mesh
            .patches
            .iter()
            .map(|p| {
                (0..p.size)
                    .map(|i| {
                        if let Some(cp) = &p.coupling {
                            return cp.delta[i];
                        }
                        // The patch-normal part of face centre minus cell centre (fvPatch::delta).
                        let n = p.nf[i];
                        let c = mesh.c[p.face_cells[i] as usize];
                        n * n.dot(&(mesh.cf[p.start + i] - c))
                    })
                    .collect()
            })
            .collect();
        for (p, ds) in mesh.patches.iter().zip(&deltas) {
            for (i, (c, d)) in p.face_cells.iter().zip(ds).enumerate() {
                let m = match &p.coupling {
                    Some(cp) => (1.0 - cp.weights[i]) * mesh.mag_sf[p.start + i] / d.norm_squared(),
                    None => mesh.mag_sf[p.start + i] / d.norm_squared(),
                };
                dd[*c as usize] += d * d.transpose() * m;
            }
        }
        let inv: Vec<Matrix3<f64>> = dd
            .iter()
            .map(|m| {
                let mut m = *m;
                for k in 0..3 {
                    if !mesh.solution_d[k] {
                        m[(k, k)] += 1.0;
                    }
                }
                let mut i = m.try_inverse().unwrap_or_else(Matrix3::zeros);
                for k in 0..3 {
                    if !mesh.solution_d[k] {
                        i[(k, k)] -= 1.0;
                    }
                }
                i
            })
            .collect();
        let mut own = Vec::with_capacity(mesh.n_internal);
        let mut nei = Vec::with_capacity(mesh.n_internal);
        for f in 0..mesh.n_internal {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            let d = mesh.c[n] - mesh.c[o];
            let m = mesh.mag_sf[f] / d.norm_squared();
            let w = mesh.weights[f];
            own.push(inv[o] * d * ((1.0 - w) * m));
            nei.push(-(inv[n] * d * (w * m)));
        }
        let patch = mesh
            .patches
            .iter()
            .zip(&deltas)
            .map(|(p, ds)| {
                p.face_cells
                    .iter()
                    .zip(ds)
                    .enumerate()
                    .map(|(i, (c, d))| match &p.coupling {
                        Some(cp) => {
                            inv[*c as usize]
                                * d
                                * ((1.0 - cp.weights[i]) * mesh.mag_sf[p.start + i]
                                    / d.norm_squared())
                        }
                        None => {
                            inv[*c as usize]
                                * d
                                * (mesh.mag_sf[p.start + i] * (1.0 / d.norm_squared()))
                        }
                    })
                    .collect()
            })
            .collect();
        Ok(LeastSquares { own, nei, patch })
    }

    /// The least-squares gradient of component `d` of `vf` in each cell.
    pub fn component<T: FieldValue>(
        &self,
        mesh: &FvMesh,
        vf: &VolField<T>,
        d: usize,
        out: &mut Vec<V3>,
    ) {
        out.clear();
        out.resize(mesh.n_cells, V3::zeros());
        for f in 0..mesh.n_internal {
            let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
            let delta = vf.internal[n].cmpt(d) - vf.internal[o].cmpt(d);
            out[o] += self.own[f] * delta;
            out[n] -= self.nei[f] * delta;
        }
        for ((p, pf), ls) in mesh.patches.iter().zip(&vf.patches).zip(&self.patch) {
            for (i, c) in p.face_cells.iter().enumerate() {
                let c = *c as usize;
                // Across a coupled face, the neighbour cell's value (patchNeighbourField).
                let v = match &p.coupling {
                    Some(cp) => vf.internal[cp.nbr_cells[i] as usize].cmpt(d),
                    None => pf.value[i].cmpt(d),
                };
                out[c] += ls[i] * (v - vf.internal[c].cmpt(d));
            }
        }
    }
}

/// Limits the cell gradients `g` of component `d` of `vf` as `cellLimited` with coefficient `k`:
/// the face extrapolation from each cell may not leave the range of the values of the cell and its
/// face neighbours (widened by `(1/k - 1)` times the range), minmod over the faces.
fn limit<T: FieldValue>(mesh: &FvMesh, vf: &VolField<T>, d: usize, k: f64, g: &mut [V3]) {
    let x = |c: usize| vf.internal[c].cmpt(d);
    let mut max: Vec<f64> = (0..mesh.n_cells).map(x).collect();
    let mut min = max.clone();
    for f in 0..mesh.n_internal {
        let (o, n) = (mesh.owner[f] as usize, mesh.neighbour[f] as usize);
        max[o] = max[o].max(x(n));
        min[o] = min[o].min(x(n));
        max[n] = max[n].max(x(o));
        min[n] = min[n].min(x(o));
    }
    for (p, pf) in mesh.patches.iter().zip(&vf.patches) {
        for (i, c) in p.face_cells.iter().enumerate() {
            let c = *c as usize;
            // The neighbour cell's value across a coupled patch, else the patch value.
            let v = match &p.coupling {
                Some(cp) => x(cp.nbr_cells[i] as usize),
                None => pf.value[i].cmpt(d),
            };
            max[c] = max[c].max(v);
            min[c] = min[c].min(v);
        }
    }
    for c in 0..mesh.n_cells {
        max[c] -= x(c);
        min[c] -= x(c);
    }
    if k < 1.0 {
        let widen = 1.0 / k - 1.0;
        for c in 0..mesh.n_cells {
            let m = widen * (max[c] - min[c]);
            max[c] += m;
            min[c] -= m;
        }
    }
    let mut lim = vec![1.0f64; mesh.n_cells];
    let mut limit_face = |c: usize, cf: &V3, g: &[V3]| {
        let e = (cf - mesh.c[c]).dot(&g[c]);
        let r = if e > SMALL {
            max[c] / e
        } else if e < -SMALL {
            min[c] / e
        } else {
            1.0
        };
        lim[c] = lim[c].min(r);
    };
    for f in 0..mesh.n_internal {
        limit_face(mesh.owner[f] as usize, &mesh.cf[f], g);
        limit_face(mesh.neighbour[f] as usize, &mesh.cf[f], g);
    }
    for p in &mesh.patches {
        for (i, c) in p.face_cells.iter().enumerate() {
            limit_face(*c as usize, &mesh.cf[p.start + i], g);
        }
    }
    for (x, l) in g.iter_mut().zip(&lim) {
        *x *= *l;
    }
}

/// The cell gradient of component `d` of `vf` with `scheme`.
pub fn component<T: FieldValue>(
    mesh: &FvMesh,
    vf: &VolField<T>,
    d: usize,
    scheme: GradScheme,
    out: &mut Vec<V3>,
) -> FoamResult<()> {
    match scheme {
        GradScheme::GaussLinear => fvc::grad_component(mesh, vf, d, out),
        GradScheme::LeastSquares => LeastSquares::new(mesh)?.component(mesh, vf, d, out),
        GradScheme::CellLimited { least_squares, k } => {
            if least_squares {
                LeastSquares::new(mesh)?.component(mesh, vf, d, out);
            } else {
                fvc::grad_component(mesh, vf, d, out);
            }
            limit(mesh, vf, d, k, out);
        }
    }
    Ok(())
}

/// The cell gradient of a scalar field with `scheme` (`fvc::grad(p)`).
pub fn scalar(mesh: &FvMesh, p: &VolField<f64>, scheme: GradScheme) -> FoamResult<Vec<V3>> {
    let mut g = Vec::new();
    component(mesh, p, 0, scheme, &mut g)?;
    Ok(g)
}

/// The gradient of a vector field with `scheme`, cell and patch values; the patch values are the
/// face cells' gradients with the normal part replaced by the patch's normal gradient (as
/// [`fvc::grad_vector`] does for Gauss linear).
#[allow(clippy::type_complexity)]
pub fn vector(
    mesh: &FvMesh,
    u: &VolField<V3>,
    scheme: GradScheme,
) -> FoamResult<(Vec<Matrix3<f64>>, Vec<Vec<Matrix3<f64>>>)> {
    if scheme == GradScheme::GaussLinear {
        return Ok(fvc::grad_vector(mesh, u));
    }
    let ls = match scheme {
        GradScheme::LeastSquares
        | GradScheme::CellLimited {
            least_squares: true,
            ..
        } => Some(LeastSquares::new(mesh)?),
        _ => None,
    };
    let mut g = vec![Matrix3::zeros(); mesh.n_cells];
    let mut col = Vec::new();
    for d in 0..3 {
        match &ls {
            Some(ls) => ls.component(mesh, u, d, &mut col),
            None => fvc::grad_component(mesh, u, d, &mut col),
        }
        if let GradScheme::CellLimited { k, .. } = scheme {
            limit(mesh, u, d, k, &mut col);
        }
        for (m, v) in g.iter_mut().zip(&col) {
            m.set_column(d, v);
        }
    }
    let gb = fvc::grad_vector_boundary(mesh, u, &g);
    Ok((g, gb))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Bc;
    use crate::foam::Dims;
    use crate::mesh::Geometry;
    use crate::mesh::boxmesh::box_mesh;

    #[test]
    fn least_squares_is_exact_for_linear_fields_and_limiting_keeps_them() {
        let m = box_mesh([3, 2, 2], [1.5, 1.0, 2.0]);
        let fv = FvMesh::new(&m, &Geometry::new(&m));
        let f = |x: &V3| 2.0 * x.x + 3.0 * x.y - x.z;
        let mut p = VolField::uniform(
            &fv,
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
        let want = V3::new(2.0, 3.0, -1.0);
        for s in [
            GradScheme::LeastSquares,
            GradScheme::CellLimited {
                least_squares: true,
                k: 1.0,
            },
            GradScheme::CellLimited {
                least_squares: false,
                k: 1.0,
            },
        ] {
            for g in scalar(&fv, &p, s).unwrap() {
                assert!((g - want).norm() < 1e-12, "{s:?}: {g}");
            }
        }
        // A spike is limited: its neighbours' extrapolation may not pass the spike's value.
        p.internal[0] += 10.0;
        let g = scalar(
            &fv,
            &p,
            GradScheme::CellLimited {
                least_squares: false,
                k: 1.0,
            },
        )
        .unwrap();
        let raw = scalar(&fv, &p, GradScheme::GaussLinear).unwrap();
        assert!(g[0].norm() < raw[0].norm(), "{} vs {}", g[0], raw[0]);
    }
}
