//! The finite-volume view of a mesh: face-based addressing in LDU order and the interpolation
//! geometry (weights, delta coefficients, non-orthogonal correction vectors) as OpenFOAM's
//! `surfaceInterpolation` defines them.

use nalgebra::Vector3;

use super::cyclic::{Coupling, couple};
use crate::linalg::LduAddressing;
use crate::mesh::{Geometry, PolyMesh};

/// One boundary patch as the finite-volume discretisation sees it.
#[derive(Clone, Debug)]
pub struct FvPatch {
    /// Patch name.
    pub name: String,
    /// The polyPatch type (`wall`, `patch`, `empty`, `symmetryPlane`, ...).
    pub kind: String,
    /// Groups the patch belongs to (`inGroups`), the patch type's own group not included.
    pub groups: Vec<String>,
    /// First mesh face.
    pub start: usize,
    /// Number of faces the fields hold: the polyPatch size, zero for `empty` patches.
    pub size: usize,
    /// Cell next to each face.
    pub face_cells: Vec<u32>,
    /// Unit normals (out of the domain).
    pub nf: Vec<Vector3<f64>>,
    /// `1/|n·(Cf - C)|` (1/m): OpenFOAM's boundary delta coefficients (ESI: patch-normal delta);
    /// `1/|d|` across a cyclic pair.
    pub delta_coeffs: Vec<f64>,
    /// The pairing and interpolation geometry of a `cyclic` patch (None for every other type).
    pub coupling: Option<Box<Coupling>>,
}

impl FvPatch {
    /// True for `empty` patches (no faces in any field).
    pub fn is_empty_patch(&self) -> bool {
        self.kind == "empty"
    }

    /// True for coupled (cyclic) patches, whose faces join two cells of the mesh.
    pub fn coupled(&self) -> bool {
        self.coupling.is_some()
    }
}

/// Mesh data for the discretisation; all arrays are computed once.
#[derive(Clone, Debug)]
pub struct FvMesh {
    /// Number of cells.
    pub n_cells: usize,
    /// Number of internal faces.
    pub n_internal: usize,
    /// Owner (lower) cell of every internal face.
    pub owner: Vec<u32>,
    /// Neighbour (upper) cell of every internal face.
    pub neighbour: Vec<u32>,
    /// Face area vectors of all faces (m^2).
    pub sf: Vec<Vector3<f64>>,
    /// Face area magnitudes of all faces (m^2).
    pub mag_sf: Vec<f64>,
    /// Face centres of all faces (m).
    pub cf: Vec<Vector3<f64>>,
    /// Cell centres (m).
    pub c: Vec<Vector3<f64>>,
    /// Cell volumes (m^3).
    pub v: Vec<f64>,
    /// Linear interpolation weight of the owner value at each internal face.
    pub weights: Vec<f64>,
    /// `1/|d|` at internal faces (1/m), d = C_neighbour - C_owner.
    pub delta_coeffs: Vec<f64>,
    /// `1/max(n·d, 0.05|d|)` at internal faces (1/m).
    pub non_orth_delta_coeffs: Vec<f64>,
    /// `n - d * nonOrthDeltaCoeff` at internal faces (zero on a non-coupled boundary).
    pub non_orth_corr: Vec<Vector3<f64>>,
    /// Boundary patches, in mesh order.
    pub patches: Vec<FvPatch>,
    /// Components that are solved: false for the direction normal to `empty` patches (2-D cases).
    pub solution_d: [bool; 3],
    /// LDU addressing of the internal faces, for the linear solvers.
    pub addr: LduAddressing,
}

impl FvMesh {
    /// The face areas (m^2) of patch `p`'s faces.
    pub fn patch_mag_sf(&self, p: &FvPatch) -> &[f64] {
        &self.mag_sf[p.start..p.start + p.size]
    }

    /// Builds the finite-volume data of a mesh, coupling its cyclic patches; an error if a cyclic
    /// pair does not match (see [`super::cyclic::couple`]).
    pub fn try_new(mesh: &PolyMesh, geom: &Geometry) -> crate::foam::FoamResult<FvMesh> {
        let mut fv = FvMesh::uncoupled(mesh, geom);
        for (pi, coupling) in couple(mesh, geom)? {
            // Across the pair the delta coefficient is 1/|d|.
            fv.patches[pi].delta_coeffs = coupling.delta.iter().map(|d| 1.0 / d.norm()).collect();
            fv.patches[pi].coupling = Some(Box::new(coupling));
        }
        Ok(fv)
    }

    /// Builds the finite-volume data of a mesh; cyclic patches are coupled when they match and left
    /// uncoupled otherwise (use [`FvMesh::try_new`] on meshes a user gave, to hear why).
    pub fn new(mesh: &PolyMesh, geom: &Geometry) -> FvMesh {
        FvMesh::try_new(mesh, geom).unwrap_or_else(|_| FvMesh::uncoupled(mesh, geom))
    }

    fn uncoupled(mesh: &PolyMesh, geom: &Geometry) -> FvMesh {
        let n_cells = mesh.n_cells();
        let n_internal = mesh.n_internal_faces();
        let owner: Vec<u32> = mesh.owner[..n_internal].iter().map(|&o| o as u32).collect();
        let neighbour: Vec<u32> = mesh.neighbour.iter().map(|&n| n as u32).collect();
        let sf = geom.face_areas.clone();
        let mag_sf = geom.face_mag_areas.clone();
        let cf = geom.face_centres.clone();
        let c = geom.cell_centres.clone();
        let mut weights = Vec::with_capacity(n_internal);
        let mut delta_coeffs = Vec::with_capacity(n_internal);
        let mut non_orth_delta_coeffs = Vec::with_capacity(n_internal);
        let mut non_orth_corr = Vec::with_capacity(n_internal);
        for f in 0..n_internal {
            let co = c[owner[f] as usize];
            let cn = c[neighbour[f] as usize];
            let s = sf[f];
            let sfd_own = s.dot(&(cf[f] - co)).abs();
            let sfd_nei = s.dot(&(cn - cf[f])).abs();
            weights.push(sfd_nei / (sfd_own + sfd_nei));
            let d = cn - co;
            delta_coeffs.push(1.0 / d.norm());
            let n = s / mag_sf[f];
            let nodc = 1.0 / n.dot(&d).max(0.05 * d.norm());
            non_orth_delta_coeffs.push(nodc);
            non_orth_corr.push(n - d * nodc);
        }
        let mut empty_dir = Vector3::zeros();
        let mut n_empty = 0;
        let patches = mesh
            .patches
            .iter()
            .map(|p| {
                let empty = p.kind == "empty";
                if empty && p.size > 0 {
                    n_empty += 1;
                    for f in p.start..p.start + p.size {
                        empty_dir += sf[f].abs();
                    }
                }
                let size = if empty { 0 } else { p.size };
                let faces = p.start..p.start + size;
                let face_cells = faces.clone().map(|f| mesh.owner[f] as u32).collect();
                let nf: Vec<Vector3<f64>> = faces.clone().map(|f| sf[f] / mag_sf[f]).collect();
                let delta_coeffs = faces
                    .clone()
                    .zip(&nf)
                    .map(|(f, n)| 1.0 / n.dot(&(cf[f] - c[mesh.owner[f]])).abs())
                    .collect();
                FvPatch {
                    name: p.name.clone(),
                    kind: p.kind.clone(),
                    groups: p.in_groups.clone(),
                    start: p.start,
                    size,
                    face_cells,
                    nf,
                    delta_coeffs,
                    coupling: None,
                }
            })
            .collect();
        let mut solution_d = [true; 3];
        if n_empty > 0 {
            let e = empty_dir / empty_dir.norm();
            for (d, s) in solution_d.iter_mut().enumerate() {
                *s = e[d] <= 1e-6;
            }
        }
        let addr = LduAddressing::new(n_cells, owner.clone(), neighbour.clone());
        FvMesh {
            addr,
            n_cells,
            n_internal,
            owner,
            neighbour,
            sf,
            mag_sf,
            cf,
            c,
            v: geom.cell_volumes.clone(),
            weights,
            delta_coeffs,
            non_orth_delta_coeffs,
            non_orth_corr,
            patches,
            solution_d,
        }
    }

    /// Index of the patch called `name`.
    pub fn patch_index(&self, name: &str) -> Option<usize> {
        self.patches.iter().position(|p| p.name == name)
    }

    /// Number of patch faces held by fields, over all patches.
    pub fn n_boundary_values(&self) -> usize {
        self.patches.iter().map(|p| p.size).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::boxmesh::box_mesh;

    #[test]
    fn uniform_box_geometry() {
        let m = box_mesh([3, 2, 1], [3.0, 1.0, 0.5]);
        let g = Geometry::new(&m);
        let fv = FvMesh::new(&m, &g);
        assert_eq!(fv.solution_d, [true, true, true]);
        assert_eq!(fv.n_cells, 6);
        // 2 x-faces per row * 2 rows + 3 y-faces = 7 internal faces.
        assert_eq!(fv.n_internal, 7);
        for f in 0..fv.n_internal {
            assert!((fv.weights[f] - 0.5).abs() < 1e-14);
            assert!((fv.delta_coeffs[f] - fv.non_orth_delta_coeffs[f]).abs() < 1e-12);
            assert!(fv.non_orth_corr[f].norm() < 1e-14);
        }
        // x-spacing 1 m, y-spacing 0.5 m: boundary deltas are half of those.
        let p = &fv.patches[0];
        assert_eq!(p.size, m.patches[0].size);
        for (i, n) in p.nf.iter().enumerate() {
            let half = if n.x.abs() > 0.5 { 0.5 } else { 0.25 };
            assert!((p.delta_coeffs[i] - 1.0 / half).abs() < 1e-12, "{i} {n:?}");
        }
    }
}
