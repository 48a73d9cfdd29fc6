//! Translational cyclic patches: the face-to-face pairing of a `cyclic` patch with its
//! `neighbourPatch`, and the interpolation geometry across the pair as OpenFOAM's `cyclicFvPatch`
//! defines it (weights from the two face-normal distances, the delta vector from the cell to the
//! neighbour cell moved across the pair, delta coefficients and non-orthogonal correction vectors).
//!
//! Face `i` of a cyclic patch is coupled to face `i` of its neighbour patch (the order blockMesh and
//! OpenFOAM's `cyclicPolyPatch` write); the pairing is checked, not searched: every pair must be
//! separated by the same vector (within `matchTolerance` of the face size) and have opposite areas.
//! Rotational cyclics are refused.

use nalgebra::Vector3;

use crate::foam::{FoamError, FoamResult};
use crate::mesh::{Geometry, PolyMesh};

type V3 = Vector3<f64>;

/// OpenFOAM's default `matchTolerance` of coupled patches (fraction of a face's size).
pub const DEFAULT_MATCH_TOLERANCE: f64 = 1e-4;

/// The coupling of one cyclic patch to its neighbour patch, face by face.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// Index of the neighbour patch.
    pub nbr_patch: usize,
    /// The cell on the other side of each face (the neighbour patch's face cell).
    pub nbr_cells: Vec<u32>,
    /// Linear interpolation weight of this side's cell at each face (`cyclicFvPatch::makeWeights`).
    pub weights: Vec<f64>,
    /// From this side's cell centre to the neighbour cell centre moved across the pair (m).
    pub delta: Vec<V3>,
    /// `1/max(n·d, 0.05|d|)` (1/m), the non-orthogonal delta coefficients.
    pub non_orth_delta_coeffs: Vec<f64>,
    /// `n - d * nonOrthDeltaCoeff`, the non-orthogonal correction vectors.
    pub non_orth_corr: Vec<V3>,
    /// The translation that carries this patch's faces onto the neighbour's (m).
    pub separation: V3,
}

impl Coupling {
    /// Interpolates a cell field onto face `i`: `w own + (1 - w) neighbour`.
    #[inline]
    pub fn interpolate<T: super::FieldValue>(&self, face_cell: u32, i: usize, cells: &[T]) -> T {
        let w = self.weights[i];
        cells[face_cell as usize] * w + cells[self.nbr_cells[i] as usize] * (1.0 - w)
    }
}

fn err(p: &crate::mesh::Patch, msg: String) -> FoamError {
    FoamError::msg(format!(
        "constant/polyMesh/boundary: cyclic patch '{}': {msg}",
        p.name
    ))
}

/// Pairs every `cyclic` patch of `mesh` with its `neighbourPatch`: the coupling of each, with the
/// patch's index, in patch order (the finite-volume patches store them, `field::FvMesh::try_new`).
pub fn couple(mesh: &PolyMesh, geom: &Geometry) -> FoamResult<Vec<(usize, Coupling)>> {
    let mut out = Vec::new();
    let c = &geom.cell_centres;
    let cf = &geom.face_centres;
    let sf = &geom.face_areas;
    let mag = &geom.face_mag_areas;
    for (pi, p) in mesh.patches.iter().enumerate() {
        if p.kind != "cyclic" {
            continue;
        }
        let nbr_name = p.extra.word("neighbourPatch").map_err(|_| {
            err(
                p,
                "no 'neighbourPatch' keyword (translational cyclics need the name of the \
                 matching patch)"
                    .into(),
            )
        })?;
        let ni = mesh
            .patches
            .iter()
            .position(|q| q.name == nbr_name)
            .ok_or_else(|| err(p, format!("neighbourPatch '{nbr_name}' is not a patch")))?;
        let q = &mesh.patches[ni];
        if q.kind != "cyclic" || q.extra.word("neighbourPatch").ok() != Some(p.name.as_str()) {
            return Err(err(
                p,
                format!(
                    "neighbourPatch '{nbr_name}' must be a cyclic patch whose neighbourPatch is \
                     '{}'",
                    p.name
                ),
            ));
        }
        if q.size != p.size {
            return Err(err(
                p,
                format!(
                    "{} faces, but its neighbour '{nbr_name}' has {}",
                    p.size, q.size
                ),
            ));
        }
        if let Ok(t) = p.extra.word("transform")
            && !matches!(
                t,
                "unknown" | "translational" | "noOrdering" | "coincidentFullMatch"
            )
        {
            return Err(err(
                p,
                format!(
                    "transform '{t}' is not supported; accepted: unknown, translational \
                     (rotational cyclics are not)"
                ),
            ));
        }
        let tol = p
            .extra
            .scalar("matchTolerance")
            .unwrap_or(DEFAULT_MATCH_TOLERANCE);
        let n = p.size;
        let mut coupling = Coupling {
            nbr_patch: ni,
            nbr_cells: Vec::with_capacity(n),
            weights: Vec::with_capacity(n),
            delta: Vec::with_capacity(n),
            non_orth_delta_coeffs: Vec::with_capacity(n),
            non_orth_corr: Vec::with_capacity(n),
            separation: V3::zeros(),
        };
        for i in 0..n {
            let (f, g) = (p.start + i, q.start + i);
            let sep = cf[g] - cf[f];
            if i == 0 {
                coupling.separation = sep;
            }
            let size = mag[f].sqrt();
            let opposite = (sf[f] + sf[g]).norm() <= tol * mag[f];
            if (sep - coupling.separation).norm() > tol * size || !opposite {
                return Err(err(
                    p,
                    format!(
                        "face {i} (centre {:?}) does not match face {i} of '{nbr_name}' (centre \
                         {:?}) by one translation and opposite areas within matchTolerance {tol}; \
                         only translational cyclics with faces in matching order are supported",
                        cf[f].as_slice(),
                        cf[g].as_slice()
                    ),
                ));
            }
            let (pa, pb) = (mesh.faces.get(f), mesh.faces.get(g));
            let m = pb.len();
            let points_match = pa.len() == m
                && pa.iter().enumerate().all(|(k, &a)| {
                    let b = pb[(m - k) % m];
                    (mesh.points[b] - mesh.points[a] - coupling.separation).norm() <= tol * size
                });
            if !points_match {
                return Err(err(
                    p,
                    format!(
                        "the points of face {i} do not match those of face {i} of '{nbr_name}'                          (the same points moved by {:?}, in reverse order from the first point);                          parcels and point interpolation across a cyclic pair need them to, as                          v1912's do (blockMesh orders cyclic faces so)",
                        coupling.separation.as_slice()
                    ),
                ));
            }
            coupling
                .weights
                .push(crate::mesh::coupled::weight(mesh, geom, f, g));
            coupling.nbr_cells.push(mesh.owner[g] as u32);
            let d = (cf[f] - c[mesh.owner[f]]) - (cf[g] - c[mesh.owner[g]]);
            let nf = sf[f] / mag[f];
            let nodc = 1.0 / nf.dot(&d).max(0.05 * d.norm());
            coupling.delta.push(d);
            coupling.non_orth_delta_coeffs.push(nodc);
            coupling.non_orth_corr.push(nf - d * nodc);
        }
        out.push((pi, coupling));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FvMesh;
    use crate::mesh::boxmesh::box_mesh;

    /// A 3 x 2 x 1 box of 3 m x 1 m x 1 m whose x = 0 and x = 3 faces form the cyclic pair
    /// `left`/`right` (faces in the same (y, z) order on both sides, `swap` exchanges the first two
    /// right faces), the rest `walls`; with `stretch` the last column is 0.5 m wide.
    fn periodic_box(stretch: bool, swap: bool) -> PolyMesh {
        let mut m = box_mesh([3, 2, 1], [3.0, 1.0, 1.0]);
        if stretch {
            for pt in m.points.iter_mut() {
                if (pt.x - 2.0).abs() < 1e-12 {
                    pt.x = 2.5;
                }
            }
        }
        let g = Geometry::new(&m);
        let ni = m.n_internal_faces();
        let (mut left, mut right, mut walls) = (vec![], vec![], vec![]);
        for f in ni..m.n_faces() {
            let x = g.face_centres[f].x;
            if x.abs() < 1e-12 {
                left.push(f);
            } else if (x - 3.0).abs() < 1e-12 {
                right.push(f);
            } else {
                walls.push(f);
            }
        }
        if swap {
            right.swap(0, 1);
        }
        let mut faces = crate::mesh::CompactLists::new();
        let mut owner = m.owner[..ni].to_vec();
        for f in 0..ni {
            faces.push(m.faces.get(f));
        }
        for &f in left.iter().chain(&right).chain(&walls) {
            faces.push(m.faces.get(f));
            owner.push(m.owner[f]);
        }
        let patch =
            |name: &str, kind: &str, start: usize, size: usize, extra: &str| crate::mesh::Patch {
                name: name.into(),
                kind: kind.into(),
                start,
                size,
                in_groups: vec![kind.into()],
                extra: crate::foam::parse_str(extra, None).unwrap().body,
            };
        let (nl, nr) = (left.len(), right.len());
        m.patches = vec![
            patch("left", "cyclic", ni, nl, "neighbourPatch right;"),
            patch("right", "cyclic", ni + nl, nr, "neighbourPatch left;"),
            patch("walls", "wall", ni + nl + nr, walls.len(), ""),
        ];
        m.faces = faces;
        m.owner = owner;
        m
    }

    #[test]
    fn weights_and_deltas_across_the_pair() {
        let m = periodic_box(true, false);
        let g = Geometry::new(&m);
        let fv = FvMesh::try_new(&m, &g).unwrap();
        let (l, r) = (&fv.patches[0], &fv.patches[1]);
        let (cl, cr) = (l.coupling.as_ref().unwrap(), r.coupling.as_ref().unwrap());
        assert_eq!(cl.nbr_patch, 1);
        assert_eq!(cr.nbr_patch, 0);
        assert_eq!(cl.separation, V3::new(3.0, 0.0, 0.0));
        for i in 0..l.size {
            // Left cells are 1 m wide (half-width 0.5), right cells 0.5 m (0.25): w = 0.25/0.75.
            assert!(
                (cl.weights[i] - 1.0 / 3.0).abs() < 1e-14,
                "{}",
                cl.weights[i]
            );
            assert!((cr.weights[i] - 2.0 / 3.0).abs() < 1e-14);
            assert!((cl.delta[i] - V3::new(-0.75, 0.0, 0.0)).norm() < 1e-14);
            assert!((cr.delta[i] + cl.delta[i]).norm() < 1e-14);
            assert!((l.delta_coeffs[i] - 1.0 / 0.75).abs() < 1e-13);
            assert!((cl.non_orth_delta_coeffs[i] - 1.0 / 0.75).abs() < 1e-13);
            assert!(cl.non_orth_corr[i].norm() < 1e-14);
            // The left cell's partner is the right column's cell in the same row.
            let (a, b) = (l.face_cells[i] as usize, cl.nbr_cells[i] as usize);
            assert!((fv.c[a].y - fv.c[b].y).abs() < 1e-14 && fv.c[b].x > 2.5);
        }
    }

    #[test]
    fn mismatched_faces_are_refused() {
        let m = periodic_box(false, true);
        let e = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap_err();
        assert!(
            e.to_string()
                .contains("face 1 (centre [0.0, 0.75, 0.5]) does not match face 1"),
            "{e}"
        );
        let mut m = periodic_box(false, false);
        m.patches[1].extra = crate::foam::parse_str("neighbourPatch walls;", None)
            .unwrap()
            .body;
        let e = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap_err();
        assert!(e.to_string().contains("must be a cyclic patch"), "{e}");
    }

    #[test]
    fn coupled_laplacian_wraps_around_and_its_flux_balances() {
        use crate::case::schemes::{Interp, LaplacianScheme, SnGrad};
        use crate::field::{Bc, VolField};
        use crate::foam::Dims;
        use crate::fv::fvm;
        let m = periodic_box(false, false);
        let fv = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap();
        let bcs = vec![Bc::Cyclic, Bc::Cyclic, Bc::ZeroGradient];
        let mut x = VolField::uniform(&fv, "T", Dims::Numeric(vec![0.0; 7]), 0.0, bcs);
        // 1, 4, 9 along each row (cells 1 m apart, faces 0.5 m^2, cells 0.5 m^3).
        for (v, c) in x.internal.iter_mut().zip(&fv.c) {
            *v = [1.0, 4.0, 9.0][c.x as usize];
        }
        x.correct_boundary_conditions(&fv);
        // Cyclic face values: the mean of the two cells (uniform mesh), 5 on both sides.
        assert!(x.patches[0].value.iter().all(|v| (*v - 5.0).abs() < 1e-14));
        assert!(x.patches[1].value.iter().all(|v| (*v - 5.0).abs() < 1e-14));
        let scheme = LaplacianScheme {
            gamma: Interp::Linear,
            sn_grad: SnGrad::Corrected,
            grad: crate::case::schemes::GradScheme::GaussLinear,
        };
        let mat = fvm::laplacian(&fv, fvm::Gamma::Uniform(1.0), &x, scheme).unwrap();
        // A x - H = (M x - b)/V: the periodic second difference sum(x_n - x_c) * 0.5 / 0.5.
        let (a, h) = (mat.a(&fv), mat.h(&fv, &x.internal));
        for c in 0..fv.n_cells {
            let want = [11.0, 2.0, -13.0][fv.c[c].x as usize];
            assert!((a[c] * x.internal[c] - h[c] - want).abs() < 1e-12, "{c}");
        }
        // Face fluxes on the pair: 0.5 * (9 - 1) out of the left face, the same into the right.
        let (_, fb) = mat.flux(&fv, &x);
        assert!(
            fb[0].iter().all(|f| (*f - 4.0).abs() < 1e-12),
            "{:?}",
            fb[0]
        );
        assert!(
            fb[1].iter().all(|f| (*f + 4.0).abs() < 1e-12),
            "{:?}",
            fb[1]
        );
    }

    #[test]
    fn a_cyclic_mesh_patch_takes_exactly_the_cyclic_condition() {
        let m = periodic_box(false, false);
        let fv = FvMesh::try_new(&m, &Geometry::new(&m)).unwrap();
        let dir = std::env::temp_dir().join(format!("cf-cyclic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("T");
        let head = "dimensions [0 0 0 1 0 0 0];\ninternalField uniform 1;\nboundaryField {\n";
        std::fs::write(
            &p,
            format!("{head}left {{ type zeroGradient; }} right {{ type cyclic; }} walls {{ type zeroGradient; }} }}\n"),
        )
        .unwrap();
        let e = crate::field::VolField::<f64>::read(&p, &fv)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'left'") && e.contains("exactly the 'cyclic'"),
            "{e}"
        );
        std::fs::write(
            &p,
            format!("{head}\"(left|right)\" {{ type cyclic; }} walls {{ type cyclic; }} }}\n"),
        )
        .unwrap();
        let e = crate::field::VolField::<f64>::read(&p, &fv)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'walls'"), "{e}");
    }
}
