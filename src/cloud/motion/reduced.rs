//! Reduced-dimension (2-D, 1-D) meshes: the solved directions and the centre plane parcels are
//! kept on.

use nalgebra::Vector3;

use crate::foam::{FoamError, FoamResult};
use crate::mesh::PolyMesh;

/// The solution directions of a reduced-dimension (2-D or 1-D) mesh, as v1912's `polyMesh::solutionD`
/// finds them, and the mesh centre plane parcels are kept on.
///
/// A direction is not solved when the summed component magnitudes of the `empty` patches' face area
/// vectors, normalised, exceed 1e-6 in it. v1912 then (`meshTools::constrainDirection`,
/// `constrainToMeshCentre`) zeroes that velocity component after every velocity update and at
/// injection, puts injected points on the centre plane, and subtracts each parcel's deviation from
/// that plane from its next displacement, so parcels never reach the `empty` faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reduced {
    /// True for each solved direction (x, y, z).
    pub solved: [bool; 3],
    /// Midpoint of the mesh's bounding box (m); its unsolved components are the centre plane.
    pub centre: Vector3<f64>,
}

impl Reduced {
    /// The reduced directions of `mesh`, `None` for a 3-D mesh. Wedge (axisymmetric) meshes are
    /// refused: v1912 stops with "Hitting a wedge patch should not be possible" when a parcel meets
    /// a wedge patch, and coarsefoam does not implement axisymmetric parcel tracking either.
    pub fn from_mesh(mesh: &PolyMesh) -> FoamResult<Option<Reduced>> {
        if let Some(p) = mesh.patches.iter().find(|p| p.kind == "wedge") {
            return Err(FoamError::msg(format!(
                "patch '{}' is a wedge: parcels on axisymmetric (wedge) meshes are not supported \
                 (v1912 stops when a parcel meets a wedge patch); use a 3-D sector or a 2-D planar \
                 mesh with empty front and back patches",
                p.name
            )));
        }
        let mut dir = Vector3::<f64>::zeros();
        let mut n_empty = 0;
        for p in mesh.patches.iter().filter(|p| p.kind == "empty") {
            n_empty += 1;
            for f in p.start..p.start + p.size {
                let pts = mesh.faces.get(f);
                // Face area vector: half the sum of the edge cross products (exact for planar faces).
                let mut a = Vector3::zeros();
                for (k, &i) in pts.iter().enumerate() {
                    let j = pts[(k + 1) % pts.len()];
                    a += mesh.points[i].cross(&mesh.points[j]);
                }
                dir += (0.5 * a).abs();
            }
        }
        let m = dir.norm();
        if n_empty == 0 || m == 0.0 {
            return Ok(None);
        }
        let solved = [0, 1, 2].map(|c| dir[c] / m <= 1e-6);
        if solved == [true; 3] {
            return Ok(None);
        }
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &mesh.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        Ok(Some(Reduced {
            solved,
            centre: 0.5 * (lo + hi),
        }))
    }

    /// Number of solved directions.
    pub fn n_solved(&self) -> usize {
        self.solved.iter().filter(|&&s| s).count()
    }

    /// `v` with its unsolved components set to zero (`constrainDirection`).
    pub fn constrain_direction(&self, mut v: Vector3<f64>) -> Vector3<f64> {
        for c in 0..3 {
            if !self.solved[c] {
                v[c] = 0.0;
            }
        }
        v
    }

    /// `x` (m) moved onto the centre plane (`constrainToMeshCentre`).
    pub fn constrain_to_centre(&self, mut x: Vector3<f64>) -> Vector3<f64> {
        for c in 0..3 {
            if !self.solved[c] {
                x[c] = self.centre[c];
            }
        }
        x
    }
}

/// OpenFOAM's constraint patch types (`polyPatch::constraintType`).
pub(super) fn is_constraint(kind: &str) -> bool {
    matches!(
        kind,
        "empty"
            | "symmetry"
            | "symmetryPlane"
            | "wedge"
            | "cyclic"
            | "cyclicAMI"
            | "cyclicACMI"
            | "cyclicSlip"
            | "processor"
            | "processorCyclic"
            | "nonuniformTransformCyclic"
    )
}
