//! Particle tracking on the unstructured mesh with OpenFOAM v1912's barycentric algorithm.
//!
//! A parcel lives in one tet of the decomposition of [`crate::mesh::tets`]: cell centre `A` plus one
//! triangle `(B, C, D)` of a face's fan. Its state is [`Bary`]: barycentric coordinates `(y0, y1, y2,
//! y3)` in that tet (`x = y0 A + y1 B + y2 C + y3 D`), the cell, the tet's face and fan index, the face
//! it stands on after a hit, and the step fraction done.
//!
//! A track inside a tet is linear in the coordinates: with `T` the matrix whose rows are the tet's four
//! (unnormalised, `detA`-scaled) inward face normals, a displacement `s` changes the coordinates by
//! `mu (s . T)`, `mu` running to `1 / detA`. The first tet face whose coordinate reaches zero stops the
//! step (`track_to_tri`). Tet faces 1-3 lead to the next tet of the same cell (`change_tet`, possibly
//! through another face of the cell: `change_face`); tet face 0 is the real mesh face, where
//! [`Tracker::track_to_face`] stops. The caller then crosses an internal face
//! ([`Tracker::cross_internal_face`], OpenFOAM's `changeCell`) or handles the patch. All of this follows
//! v1912's arithmetic operation by operation (the order of products and sums, the clamp of round-off
//! negatives, the 1.01 factor in negative-volume tets), so positions agree with MPPICFoam's to round-off.
//!
//! Beyond v1912: a track that makes no progress for [`STALL_RUN`] tet changes in a row (a displacement
//! parallel to a tet face through which round-off bounces it back and forth: v1912 loops forever there)
//! takes one step that ignores tet faces the displacement is parallel to within 1e-9, and a call gives
//! up its remaining displacement after [`MAX_TRI_STEPS`] tet steps; both are counted in
//! [`TrackStats`]. Until a bound is reached the arithmetic is v1912's; v1912 has no such bounds (no
//! track of the test suite reaches them).
//!
//! Everything is `&self`: one [`Tracker`] serves any number of threads, and a parcel's result depends
//! only on the parcel, so results are bit-identical for any thread count.

use nalgebra::Vector3;

use crate::constants::{ROOTVSMALL, SMALL, VGREAT};
use crate::mesh::addressing::cell_faces;
use crate::mesh::geometry::Geometry;
use crate::mesh::polymesh::{CompactLists, PolyMesh};
use crate::mesh::search::CellLocator;

/// OpenFOAM's `particle::negativeSpaceDisplacementFactor`: displacements in negative-volume tets are
/// scaled by this, so a parcel crossing inverted space leaves it.
pub const NEGATIVE_SPACE_FACTOR: f64 = 1.01;

/// Consecutive zero-progress tet changes after which a track takes one parallel-tolerant step.
pub const STALL_RUN: u32 = 64;

/// Tet steps after which one [`Tracker::track_to_face`] call gives up its remaining displacement.
pub const MAX_TRI_STEPS: u32 = 4096;

/// Relative size below which a tet-face component of the displacement counts as parallel in a
/// parallel-tolerant step.
const PARALLEL_TOL: f64 = 1e-9;

/// The tracking state of one parcel (OpenFOAM's `particle` topology and coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bary {
    /// Barycentric coordinates in the tet (dimensionless, sum 1): weights of the cell centre, the
    /// triangle's base point and its two other points.
    pub coords: [f64; 4],
    /// The cell.
    pub cell: usize,
    /// The face of `cell` whose fan holds the tet.
    pub tet_face: usize,
    /// The triangle of the fan, `1..n-1` for an `n`-point face.
    pub tet_pt: usize,
    /// The mesh face the parcel stands on after a track stopped there (OpenFOAM's `facei`, -1 = `None`).
    pub face: Option<usize>,
    /// Fraction of the time step done (dimensionless), advanced by the `fraction` given to the tracks.
    pub step_fraction: f64,
}

/// Counters of one caller's tracks (owned by the caller: no shared state between threads).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrackStats {
    /// Tet steps (`trackToStationaryTri` calls).
    pub tri_steps: u64,
    /// Parallel-tolerant steps taken after a stall (see the module doc).
    pub recoveries: u64,
    /// Calls that gave up their remaining displacement after [`MAX_TRI_STEPS`] tet steps.
    pub abandoned: u64,
    /// Sub-steps of the parcel moves (counted by the callers' sub-step loops).
    pub sub_steps: u64,
}

impl TrackStats {
    /// The tracking work done: tet steps plus sub-steps (the unit the move's work bound, budget.rs,
    /// counts in; track.rs knows nothing of the bound).
    #[inline]
    pub fn work(&self) -> u64 {
        self.tri_steps + self.sub_steps
    }
}

impl std::ops::AddAssign for TrackStats {
    fn add_assign(&mut self, o: TrackStats) {
        self.tri_steps += o.tri_steps;
        self.recoveries += o.recoveries;
        self.abandoned += o.abandoned;
        self.sub_steps += o.sub_steps;
    }
}

/// What a parcel meets on a boundary face during [`Tracker::move_by`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryHit {
    /// Patch index in `mesh.patches`.
    pub patch: usize,
    /// The boundary face.
    pub face: usize,
    /// Outward unit normal of the tet's face triangle (OpenFOAM's `patchData` normal).
    pub normal: Vector3<f64>,
    /// Displacement still to go (m).
    pub remaining: Vector3<f64>,
}

/// The caller's decision on a boundary hit in [`Tracker::move_by`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoundaryAction {
    /// Go on with this displacement (m) from the face, e.g. `specular(hit.remaining, hit.normal)`.
    Continue(Vector3<f64>),
    /// Stay on the face (stick, or the caller continues by itself).
    Stop,
    /// The parcel leaves the domain (escape, outlet).
    Remove,
}

/// How a [`Tracker::move_by`] ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MoveEnd {
    /// The whole displacement was done; the parcel is inside a tet (not on a face).
    Done,
    /// The callback said [`BoundaryAction::Stop`]; the parcel is on the face, `remaining` (m) not done.
    Stopped {
        /// Displacement not done (m).
        remaining: Vector3<f64>,
    },
    /// The callback said [`BoundaryAction::Remove`].
    Removed,
    /// More than `max_faces` faces were met; the parcel is valid (on its last face), `remaining` (m) not
    /// done.
    TooManyFaces {
        /// Displacement not done (m).
        remaining: Vector3<f64>,
    },
}

/// Specular reflection of `v` on a wall of unit normal `n`: `v - 2 (v.n) n` (any units).
pub fn specular(v: Vector3<f64>, n: Vector3<f64>) -> Vector3<f64> {
    v - 2.0 * v.dot(&n) * n
}

/// OpenFOAM's rebound on a static wall (`LocalInteraction`/`StandardWallInteraction`) of outward unit
/// normal `n`: the normal component of `u` (m/s), if it points out, is reversed and scaled by the
/// restitution `e`; then `mu` times the tangential part is removed.
pub fn rebound(u: Vector3<f64>, n: Vector3<f64>, e: f64, mu: f64) -> Vector3<f64> {
    let un = u.dot(&n);
    let ut = u - un * n;
    let mut v = u;
    if un > 0.0 {
        v -= (1.0 + e) * un * n;
    }
    v - mu * ut
}

#[inline(always)]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Rotates `(y1, y2, y3)` one place: forward gives `(y2, y3, y1)`, reverse `(y3, y1, y2)`.
#[inline(always)]
fn rotate(y: &mut [f64; 4], reverse: bool) {
    if reverse {
        let t = y[3];
        y[3] = y[2];
        y[2] = y[1];
        y[1] = t;
    } else {
        let t = y[1];
        y[1] = y[2];
        y[2] = y[3];
        y[3] = t;
    }
}

/// A mesh label or offset as the tracker's `u32`.
fn lbl(x: usize) -> u32 {
    u32::try_from(x).expect("the tracker takes meshes of at most 2^32 - 1 face points")
}

/// What tracking needs of a face, in one 16-byte record (four per cache line).
#[derive(Clone, Copy, Debug)]
struct FaceRec {
    /// Start of the face's points in `face_lbl` (the same order as `mesh.faces.data`).
    start: u32,
    /// Owner cell.
    owner: u32,
    /// Number of points.
    len: u32,
    /// Tet base point (index within the face).
    base: u32,
}

/// Particle tracker over one mesh: the tet decomposition, addressing and a point locator.
#[derive(Clone, Debug)]
pub struct Tracker<'m> {
    mesh: &'m PolyMesh,
    cell_centres: Vec<Vector3<f64>>,
    /// Unit normals of the boundary faces (`face_areas / |face_areas|`), for locate's fallback.
    boundary_normals: Vec<Vector3<f64>>,
    /// A length per cell (m): the cube root of its volume, for locate's tolerance.
    cell_lengths: Vec<f64>,
    base_pts: Vec<usize>,
    faces: Vec<FaceRec>,
    /// The mesh points as arrays (m).
    points: Vec<[f64; 3]>,
    /// Point labels of every face, face after face, as `u32` (for the edge search of a face change).
    face_lbl: Vec<u32>,
    /// Offsets of every cell's faces in `cell_face_lbl` (`u32` copy of `cell_faces`).
    cell_face_off: Vec<u32>,
    /// Faces of every cell (`u32` copy of `cell_faces`).
    cell_face_lbl: Vec<u32>,
    cell_faces: CompactLists,
    /// Patch of every boundary face (index `face - n_internal`).
    face_patch: Vec<u32>,
    /// The coupled face across a cyclic pair of every boundary face (index `face - n_internal`),
    /// `u32::MAX` off cyclic patches.
    coupled_face: Vec<u32>,
    n_internal: usize,
    locator: CellLocator<'m>,
}

impl<'m> Tracker<'m> {
    /// Builds the tracker of `mesh` with its `geom`etry: tet base points, cell faces and a locator.
    /// Labels are kept as `u32`: panics on a mesh with 2^32 or more face points (about 10^9 cells).
    pub fn new(mesh: &'m PolyMesh, geom: &Geometry) -> Tracker<'m> {
        let locator = CellLocator::new(mesh, geom);
        let n_internal = mesh.n_internal_faces();
        let nf = mesh.n_faces();
        let mut face_patch = vec![u32::MAX; nf - n_internal];
        for (pi, p) in mesh.patches.iter().enumerate() {
            for f in p.start..(p.start + p.size).min(nf) {
                if f >= n_internal {
                    face_patch[f - n_internal] = pi as u32;
                }
            }
        }
        let boundary_normals = (n_internal..nf)
            .map(|f| {
                let a = geom.face_areas[f];
                let m = a.norm();
                if m > ROOTVSMALL { a / m } else { a }
            })
            .collect();
        let base_pts = locator.base_points().to_vec();
        let faces = (0..nf)
            .map(|f| FaceRec {
                start: lbl(mesh.faces.offsets[f]),
                owner: lbl(mesh.owner[f]),
                len: lbl(mesh.faces.get(f).len()),
                base: lbl(base_pts[f]),
            })
            .collect();
        let points = mesh.points.iter().map(|x| [x.x, x.y, x.z]).collect();
        let face_lbl = mesh.faces.data.iter().map(|&p| lbl(p)).collect();
        let cf = cell_faces(mesh);
        let cell_face_off = cf.offsets.iter().map(|&o| lbl(o)).collect();
        let cell_face_lbl = cf.data.iter().map(|&f| lbl(f)).collect();
        let coupled_face = crate::mesh::coupled::coupled_faces(mesh)
            .into_iter()
            .map(|g| g.map_or(u32::MAX, lbl))
            .collect();
        Tracker {
            coupled_face,
            mesh,
            faces,
            points,
            face_lbl,
            cell_face_off,
            cell_face_lbl,
            cell_centres: geom.cell_centres.clone(),
            boundary_normals,
            cell_lengths: geom.cell_volumes.iter().map(|v| v.abs().cbrt()).collect(),
            base_pts,
            cell_faces: cf,
            face_patch,
            n_internal,
            locator,
        }
    }

    /// The face of `cell` other than `face` holding the edge `edge` (ordered outward from `cell`),
    /// and the tet point of its fan next to the edge.
    fn find_edge_face(&self, cell: usize, face: usize, edge: [u32; 2]) -> Option<(usize, usize)> {
        let (c0, c1) = (
            self.cell_face_off[cell] as usize,
            self.cell_face_off[cell + 1] as usize,
        );
        for &nf in &self.cell_face_lbl[c0..c1] {
            let nf = nf as usize;
            if nf == face {
                continue;
            }
            let r = self.faces[nf];
            let n = r.len as usize;
            let s = r.start as usize;
            let lbl = &self.face_lbl[s..s + n];
            let owned = r.owner as usize == cell;
            // The edge runs against the new face's own orientation on an owned face (both outward)
            // and along it on a neighboured one.
            let pos = (0..n).find(|&e| {
                let (p, q) = (lbl[e], lbl[if e + 1 == n { 0 } else { e + 1 }]);
                if owned {
                    p == edge[1] && q == edge[0]
                } else {
                    p == edge[0] && q == edge[1]
                }
            });
            let Some(e) = pos else { continue };
            let base = r.base as usize;
            // (e - base) mod n without a division: e + n - base is in 1..2n.
            let mut rel = e + n - base;
            if rel >= n {
                rel -= n;
            }
            return Some((nf, rel.clamp(1, n - 2)));
        }
        None
    }

    /// The mesh.
    pub fn mesh(&self) -> &'m PolyMesh {
        self.mesh
    }

    /// The point locator built with the tracker.
    pub fn locator(&self) -> &CellLocator<'m> {
        &self.locator
    }

    /// Per face, the tet base point (index within the face).
    pub fn base_points(&self) -> &[usize] {
        &self.base_pts
    }

    /// The faces of every cell (OpenFOAM's `cells()` order).
    pub fn cell_faces(&self) -> &CompactLists {
        &self.cell_faces
    }

    /// Indices in `face_lbl` of the tet's face triangle `(base, a, b)`, outward from
    /// `cell` (`faceTriIs`).
    #[inline(always)]
    fn tri_at(&self, cell: usize, face: usize, tet_pt: usize) -> [usize; 3] {
        let r = self.faces[face];
        let n = r.len as usize;
        let base = r.base as usize;
        let s = r.start as usize;
        // (tet_pt + base) mod n, both terms below n.
        let mut i1 = tet_pt + base;
        if i1 >= n {
            i1 -= n;
        }
        let mut i2 = if i1 + 1 == n { 0 } else { i1 + 1 };
        if r.owner as usize != cell {
            std::mem::swap(&mut i1, &mut i2);
        }
        [s + base, s + i1, s + i2]
    }

    /// Point labels of the tet's face triangle `(base, a, b)`, outward from `cell` (`faceTriIs`).
    #[inline(always)]
    fn tri(&self, cell: usize, face: usize, tet_pt: usize) -> [u32; 3] {
        let [i0, i1, i2] = self.tri_at(cell, face, tet_pt);
        [self.face_lbl[i0], self.face_lbl[i1], self.face_lbl[i2]]
    }

    /// The four vertices (cell centre, base, a, b) of the parcel's tet (m).
    pub fn tet_vertices(&self, b: &Bary) -> [Vector3<f64>; 4] {
        let [p0, p1, p2] = self.tri(b.cell, b.tet_face, b.tet_pt);
        let v = |p: u32| Vector3::from(self.points[p as usize]);
        [self.cell_centres[b.cell], v(p0), v(p1), v(p2)]
    }

    /// Hints the processor to fetch the mesh data of the parcel's tet into cache (a no-op off
    /// x86_64), in stages because each needs the previous one's data: stage 0 the cell centre and
    /// face record, stage 1 the face's point labels, stage 2 the points. A loop over
    /// parcels calls stage 0 some parcels ahead (e.g. 12), stage 1 nearer (8) and stage 2 nearest
    /// (4), so that the memory loads of several parcels overlap. It changes no result.
    #[inline]
    pub fn prefetch(&self, b: &Bary, stage: u8) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            // SAFETY: a prefetch is only a hint: it never faults and reads nothing into the program;
            // SSE is part of the x86_64 baseline.
            let hint = |p: *const u8| unsafe { _mm_prefetch::<_MM_HINT_T0>(p.cast::<i8>()) };
            let Some(r) = self.faces.get(b.tet_face) else {
                return;
            };
            match stage {
                0 => {
                    if let Some(c) = self.cell_centres.get(b.cell) {
                        hint(c.as_ptr().cast());
                    }
                    hint((r as *const FaceRec).cast());
                }
                1 => {
                    if let Some(p) = self.face_lbl.get(r.start as usize) {
                        hint((p as *const u32).cast());
                    }
                }
                _ => {
                    let s = r.start as usize;
                    if let Some(f) = self.face_lbl.get(s..s + r.len as usize) {
                        for &p in f {
                            if let Some(x) = self.points.get(p as usize) {
                                hint(x.as_ptr().cast());
                            }
                        }
                    }
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (b, stage);
    }

    /// The position of each parcel of `p` (m), after checking that its cell, tet face and tet point
    /// name a tet of the mesh (a file may say anything; `file` names it in the error).
    pub fn parcel_positions(
        &self,
        p: &crate::cloud::parcels::Parcels,
        file: &std::path::Path,
    ) -> crate::foam::FoamResult<Vec<Vector3<f64>>> {
        let mesh = self.mesh();
        let mut out = Vec::with_capacity(p.coords.len());
        for i in 0..p.coords.len() {
            let (cell, face, pt) = (p.cell[i], p.tet_face[i], p.tet_pt[i]);
            let bad =
                |what: String| crate::foam::FoamError::file(file, format!("parcel {i}: {what}"));
            if cell >= mesh.n_cells() {
                return Err(bad(format!(
                    "cell {cell} is not a cell of the mesh ({} cells)",
                    mesh.n_cells()
                )));
            }
            if face >= mesh.faces.len() {
                return Err(bad(format!(
                    "tet face {face} is not a face of the mesh ({} faces)",
                    mesh.faces.len()
                )));
            }
            let n = mesh.faces.get(face).len();
            if pt == 0 || pt + 1 >= n {
                return Err(bad(format!(
                    "tet point {pt} is not 1..{} of face {face}'s {n} points",
                    n.saturating_sub(2)
                )));
            }
            out.push(self.position(&Bary {
                coords: p.coords[i],
                cell,
                tet_face: face,
                tet_pt: pt,
                face: None,
                step_fraction: 0.0,
            }));
        }
        Ok(out)
    }

    /// Position of the parcel (m): `y0 A + y1 B + y2 C + y3 D` in v1912's order of operations.
    pub fn position(&self, b: &Bary) -> Vector3<f64> {
        let [a, p, c, d] = self.tet_vertices(b);
        let y = &b.coords;
        Vector3::new(
            a.x * y[0] + p.x * y[1] + c.x * y[2] + d.x * y[3],
            a.y * y[0] + p.y * y[1] + c.y * y[2] + d.y * y[3],
            a.z * y[0] + p.z * y[1] + c.z * y[2] + d.z * y[3],
        )
    }

    /// Patch index of boundary face `face`, `None` for an internal face (or a face in no patch).
    pub fn patch_of_face(&self, face: usize) -> Option<usize> {
        if face < self.n_internal {
            return None;
        }
        match self.face_patch.get(face - self.n_internal) {
            Some(&p) if p != u32::MAX => Some(p as usize),
            _ => None,
        }
    }

    /// The face coupled to boundary face `face` across its cyclic pair, `None` off cyclic patches.
    pub fn coupled_face(&self, face: usize) -> Option<usize> {
        let k = face.checked_sub(self.n_internal)?;
        match self.coupled_face.get(k) {
            Some(&g) if g != u32::MAX => Some(g as usize),
            _ => None,
        }
    }

    /// True if the parcel stands on a face of a cyclic pair.
    pub fn on_coupled_face(&self, b: &Bary) -> bool {
        b.face.and_then(|f| self.coupled_face(f)).is_some()
    }

    /// Moves the parcel standing on a cyclic face to the coupled face of the other side, as
    /// v1912's `particle::hitCyclicPatch` does for a translational pair: the coupled face becomes
    /// its face and tet face, its owner the cell, the fan triangle `n - 1 - tetPt` (the coupled
    /// face runs the other way round, its base point matching: `mesh::tets`), and the last two
    /// coordinates swap (the triangle's orientation flips with the cell). The position is then
    /// that of the coupled face's points: the old one moved by the pair's separation. Does nothing
    /// unless the parcel is on a cyclic face.
    pub fn cross_coupled_face(&self, b: &mut Bary) {
        let Some(g) = b.face.and_then(|f| self.coupled_face(f)) else {
            return;
        };
        let n = self.faces[g].len as usize;
        b.face = Some(g);
        b.tet_face = g;
        b.cell = self.faces[g].owner as usize;
        b.tet_pt = (n - 1)
            .saturating_sub(b.tet_pt)
            .clamp(1, n.saturating_sub(2).max(1));
        b.coords.swap(2, 3);
    }

    /// True if the parcel stands on an internal face.
    pub fn on_internal_face(&self, b: &Bary) -> bool {
        matches!(b.face, Some(f) if f < self.n_internal)
    }

    /// True if the parcel stands on a boundary face.
    pub fn on_boundary_face(&self, b: &Bary) -> bool {
        matches!(b.face, Some(f) if f >= self.n_internal)
    }

    /// Outward unit normal of the parcel's tet face triangle (`particle::normal`, `patchData`); zero
    /// for a degenerate triangle.
    pub fn tri_normal(&self, b: &Bary) -> Vector3<f64> {
        let [_, p, c, d] = self.tet_vertices(b);
        let n = 0.5 * (c - p).cross(&(d - p));
        let m = n.norm();
        if m < ROOTVSMALL {
            Vector3::zeros()
        } else {
            n / m
        }
    }

    /// The patch and outward unit triangle normal of the boundary face the parcel stands on.
    pub fn boundary_hit(&self, b: &Bary) -> Option<(usize, Vector3<f64>)> {
        let f = b.face?;
        let p = self.patch_of_face(f)?;
        Some((p, self.tri_normal(b)))
    }

    /// One step inside the current tet (`trackToStationaryTri`): moves along `x1` (m) until a tet face
    /// is reached or the displacement is done. Returns the fraction of `x1` not done and the tet face
    /// hit (0 = the mesh face, 1-3 = towards other tets of the cell).
    #[inline]
    fn track_to_tri(
        &self,
        b: &mut Bary,
        x1: &Vector3<f64>,
        fraction: f64,
        tolerant: bool,
    ) -> (f64, Option<usize>) {
        let [p0, p1, p2] = self.tri(b.cell, b.tet_face, b.tet_pt);
        let a = &self.cell_centres[b.cell];
        let pts = &self.points;
        let (pb, pc, pd) = (&pts[p0 as usize], &pts[p1 as usize], &pts[p2 as usize]);
        let a = &[a.x, a.y, a.z];
        let ab = sub(pb, a);
        let ac = sub(pc, a);
        let ad = sub(pd, a);
        let bc = sub(pc, pb);
        let bd = sub(pd, pb);
        let det = dot(&ab, &cross(&ac, &ad));
        let t = [
            cross(&bd, &bc),
            cross(&ac, &ad),
            cross(&ad, &ab),
            cross(&ab, &ac),
        ];
        let k = if det >= 0.0 {
            1.0
        } else {
            NEGATIVE_SPACE_FACTOR
        };
        let x = [k * x1.x, k * x1.y, k * x1.z];
        let tx = [
            dot(&x, &t[0]),
            dot(&x, &t[1]),
            dot(&x, &t[2]),
            dot(&x, &t[3]),
        ];
        let y0 = b.coords;
        let mut hit = None;
        let mut mu_h = if det.is_normal() && det <= 0.0 {
            VGREAT
        } else {
            1.0 / det
        };
        // A parallel-tolerant step skips faces whose component is round-off of the largest one.
        let floor = if tolerant {
            -PARALLEL_TOL * tx.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
        } else {
            0.0
        };
        for i in 0..4 {
            if tx[i].is_normal() && tx[i] < floor {
                let mu = -y0[i] / tx[i];
                if 0.0 <= mu && mu < mu_h {
                    hit = Some(i);
                    mu_h = mu;
                }
            }
        }
        let mut y = [
            y0[0] + mu_h * tx[0],
            y0[1] + mu_h * tx[1],
            y0[2] + mu_h * tx[2],
            y0[3] + mu_h * tx[3],
        ];
        // Round-off negatives are clamped; the coordinate of the face hit is exactly zero.
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = if Some(i) == hit { 0.0 } else { yi.max(0.0) };
        }
        if hit.is_none() {
            let s = y[0] + y[1] + y[2] + y[3];
            for yi in &mut y {
                *yi /= s;
            }
        }
        b.coords = y;
        b.step_fraction += fraction * mu_h * det;
        match hit {
            Some(_) => (1.0 - mu_h * det, hit),
            None => (0.0, None),
        }
    }

    /// Moves to the next tet of the cell through tet face `tri` (1-3) (`changeTet`).
    fn change_tet(&self, b: &mut Bary, tri: usize) {
        let r = self.faces[b.tet_face];
        let is_owner = r.owner as usize == b.cell;
        let last = r.len as usize - 2;
        // Faces 2 and 3 lead to the neighbouring triangle of the same fan unless the fan ends there.
        let (up, down) = if is_owner { (2, 3) } else { (3, 2) };
        if tri == up && b.tet_pt < last {
            b.coords.swap(2, 3);
            b.tet_pt += 1;
        } else if tri == down && b.tet_pt > 1 {
            b.coords.swap(2, 3);
            b.tet_pt -= 1;
        } else {
            self.change_face(b, tri);
        }
    }

    /// Moves to the tet of another face of the cell that shares the edge of tet face `tri`
    /// (`changeFace`), carrying the coordinates over.
    fn change_face(&self, b: &mut Bary, tri: usize) {
        let old = self.tri(b.cell, b.tet_face, b.tet_pt);
        let edge = match tri {
            1 => [old[1], old[2]],
            2 => [old[2], old[0]],
            _ => [old[0], old[1]],
        };
        let Some((nf, pt)) = self.find_edge_face(b.cell, b.tet_face, edge) else {
            // An open cell (broken mesh): stay in the tet; the caller's step bound ends the track.
            return;
        };
        b.tet_face = nf;
        b.tet_pt = pt;
        let in_edge = |p: u32| p == edge[0] || p == edge[1];
        if !in_edge(old[1]) {
            rotate(&mut b.coords, false);
        } else if !in_edge(old[2]) {
            rotate(&mut b.coords, true);
        }
        let new = self.tri(b.cell, b.tet_face, b.tet_pt);
        b.coords.swap(2, 3);
        if !in_edge(new[1]) {
            rotate(&mut b.coords, true);
        } else if !in_edge(new[2]) {
            rotate(&mut b.coords, false);
        }
    }

    /// Crosses the internal face the parcel stands on into the other cell (`changeCell`); does nothing
    /// unless the parcel is on an internal face.
    pub fn cross_internal_face(&self, b: &mut Bary) {
        if !self.on_internal_face(b) {
            return;
        }
        let f = b.tet_face;
        let own = self.mesh.owner[f];
        b.cell = if own == b.cell {
            self.mesh.neighbour[f]
        } else {
            own
        };
        b.coords.swap(2, 3);
    }

    /// `track_to_face` without counters.
    pub fn track_to_face(&self, b: &mut Bary, displacement: Vector3<f64>, fraction: f64) -> f64 {
        self.track_to_face_stats(b, displacement, fraction, &mut TrackStats::default())
    }

    /// Tracks the parcel along `displacement` (m) within its cell (`trackToFace`): stops on the first
    /// mesh face met (setting `b.face`) and returns the fraction of `displacement` not done, or 0 when
    /// it is all done (`b.face = None`). `fraction` is the step fraction the whole displacement stands
    /// for; `b.step_fraction` advances by the part done.
    pub fn track_to_face_stats(
        &self,
        b: &mut Bary,
        displacement: Vector3<f64>,
        fraction: f64,
        stats: &mut TrackStats,
    ) -> f64 {
        b.face = None;
        if !(displacement.x.is_finite() && displacement.y.is_finite() && displacement.z.is_finite())
        {
            stats.abandoned += 1;
            b.step_fraction += fraction;
            return 0.0;
        }
        let mut f = 1.0;
        let mut stalled = 0u32;
        let mut steps = 0u32;
        loop {
            steps += 1;
            stats.tri_steps += 1;
            let tolerant = stalled >= STALL_RUN;
            if tolerant {
                stats.recoveries += 1;
                stalled = 0;
            }
            let (r, hit) = self.track_to_tri(b, &(f * displacement), f * fraction, tolerant);
            f *= r;
            match hit {
                None => return 0.0,
                Some(0) => {
                    b.face = Some(b.tet_face);
                    return f;
                }
                Some(i) => {
                    if r == 1.0 {
                        stalled += 1;
                    } else {
                        stalled = 0;
                    }
                    if steps >= MAX_TRI_STEPS {
                        // The parcel is valid where it is; the rest of the step is dropped, and
                        // counted as done so that the caller's step-fraction loop ends.
                        stats.abandoned += 1;
                        b.step_fraction += f * fraction;
                        return 0.0;
                    }
                    self.change_tet(b, i);
                }
            }
        }
    }

    /// Tracks along `displacement` (m) across internal faces until it is done or a boundary face is
    /// met (`particle::track`); returns the fraction not done (0 when done, the parcel then inside a
    /// tet; otherwise the parcel is on the boundary face `b.face`).
    pub fn track(
        &self,
        b: &mut Bary,
        displacement: Vector3<f64>,
        fraction: f64,
        stats: &mut TrackStats,
    ) -> f64 {
        let mut f = self.track_to_face_stats(b, displacement, fraction, stats);
        while self.on_internal_face(b) {
            self.cross_internal_face(b);
            f *= self.track_to_face_stats(b, f * displacement, f * fraction, stats);
        }
        f
    }

    /// The state at (almost) the centre of `cell`, in its first tet (`locate`'s start): coordinates
    /// `(1 - 3 SMALL, SMALL, SMALL, SMALL)`, so the start is strictly inside one tet.
    pub fn centre_state(&self, cell: usize) -> Bary {
        Bary {
            coords: [1.0 - 3.0 * SMALL, SMALL, SMALL, SMALL],
            cell,
            tet_face: self.cell_faces.get(cell)[0],
            tet_pt: 1,
            face: None,
            step_fraction: 0.0,
        }
    }

    /// Locates the point `p` (m) (`particle::locate`): from the centre of `cell_hint` (or of the cell
    /// the locator finds) tracks to `p`. When that track meets the boundary it is redone as v1912
    /// does, tangential part first then normal part; the result is accepted if it lands within 1e-9
    /// of a cell length of `p`. Otherwise the locator's cell is tried (if it was not the start);
    /// `None` if `p` is outside the mesh.
    pub fn locate(&self, p: Vector3<f64>, cell_hint: Option<usize>) -> Option<Bary> {
        let n_cells = self.cell_centres.len();
        let first = match cell_hint {
            Some(c) if c < n_cells => c,
            _ => self.locator.find_cell(&p)?,
        };
        if let Some(b) = self.locate_from(p, first) {
            return Some(b);
        }
        let c = self.locator.find_cell(&p)?;
        if c == first {
            return None;
        }
        self.locate_from(p, c)
    }

    fn locate_from(&self, p: Vector3<f64>, cell: usize) -> Option<Bary> {
        let mut stats = TrackStats::default();
        let mut b = self.centre_state(cell);
        let start = self.position(&b);
        self.track(&mut b, p - start, 0.0, &mut stats);
        let Some(face) = b.face else {
            return Some(b);
        };
        // The straight path left the mesh: v1912 retracks the part tangential to the boundary face
        // first, then the normal part, from the exact centre.
        let n = self.boundary_normals[face - self.n_internal];
        let s = p - self.cell_centres[cell];
        let sn = s.dot(&n) * n;
        let st = s - sn;
        b = Bary {
            coords: [1.0, 0.0, 0.0, 0.0],
            ..self.centre_state(cell)
        };
        self.track(&mut b, st, 0.0, &mut stats);
        self.track(&mut b, sn, 0.0, &mut stats);
        let err = (self.position(&b) - p).norm();
        let tol = 1e-9 * (self.cell_lengths[b.cell] + s.norm());
        (err <= tol).then_some(b)
    }

    /// Moves the parcel by `displacement` (m) through any number of cells (OpenFOAM's `track` plus
    /// `hitFace`): internal faces are crossed, and on every boundary face `on_boundary` decides
    /// (e.g. a specular wall: `BoundaryAction::Continue(specular(hit.remaining, hit.normal))`, the
    /// caller reflecting its velocity likewise). `fraction` is the step fraction the displacement
    /// stands for. At most `max_faces` faces are met.
    pub fn move_by(
        &self,
        b: &mut Bary,
        displacement: Vector3<f64>,
        fraction: f64,
        max_faces: usize,
        stats: &mut TrackStats,
        mut on_boundary: impl FnMut(&Bary, BoundaryHit) -> BoundaryAction,
    ) -> MoveEnd {
        // The displacement still to go is f * d and its fraction f * frac, kept in that form (as v1912's
        // `track`) so that a path without boundary hits has v1912's round-off.
        let mut d = displacement;
        let mut frac = fraction;
        let mut f = 1.0;
        let mut faces = 0usize;
        loop {
            f *= self.track_to_face_stats(b, f * d, f * frac, stats);
            let Some(face) = b.face else {
                return MoveEnd::Done;
            };
            faces += 1;
            if faces > max_faces {
                return MoveEnd::TooManyFaces { remaining: f * d };
            }
            if face < self.n_internal {
                self.cross_internal_face(b);
                continue;
            }
            let hit = BoundaryHit {
                patch: self.patch_of_face(face).unwrap_or(usize::MAX),
                face,
                normal: self.tri_normal(b),
                remaining: f * d,
            };
            match on_boundary(b, hit) {
                BoundaryAction::Continue(nd) => {
                    d = nd;
                    frac *= f;
                    f = 1.0;
                }
                BoundaryAction::Stop => return MoveEnd::Stopped { remaining: f * d },
                BoundaryAction::Remove => return MoveEnd::Removed,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::boxmesh::box_mesh;

    fn close(a: Vector3<f64>, b: Vector3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    #[test]
    fn locate_and_position_in_a_cube() {
        let m = box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        let t = Tracker::new(&m, &g);
        let p = Vector3::new(0.8, 0.3, 0.6);
        let b = t.locate(p, None).expect("inside");
        assert_eq!(b.cell, 1 + 2 * 2);
        assert!(close(t.position(&b), p, 1e-15));
        assert!(b.coords.iter().all(|&y| y >= 0.0));
        // From a far hint the track crosses cells to the same cell.
        let b2 = t.locate(p, Some(2)).expect("inside");
        assert_eq!(b2.cell, 5);
        assert!(close(t.position(&b2), p, 1e-15));
        assert!(t.locate(Vector3::new(1.2, 0.5, 0.5), None).is_none());
        assert!(t.locate(Vector3::new(1.2, 0.5, 0.5), Some(0)).is_none());
    }

    #[test]
    fn track_across_cells_and_stop_at_the_wall() {
        let m = box_mesh([4, 1, 1], [4.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        let t = Tracker::new(&m, &g);
        let mut b = t.locate(Vector3::new(0.5, 0.25, 0.75), None).unwrap();
        let mut st = TrackStats::default();
        // 5 m in x from x = 0.5: the wall x = 4 is met after 3.5 m, 30% of the track left.
        let r = t.track(&mut b, Vector3::new(5.0, 0.0, 0.0), 1.0, &mut st);
        assert!((r - 0.3).abs() < 1e-14, "{r}");
        assert!((b.step_fraction - 0.7).abs() < 1e-14);
        assert_eq!(b.cell, 3);
        let (patch, n) = t.boundary_hit(&b).expect("on the wall");
        assert_eq!(patch, 0);
        assert!(close(n, Vector3::new(1.0, 0.0, 0.0), 1e-15));
        assert!(close(t.position(&b), Vector3::new(4.0, 0.25, 0.75), 1e-14));
    }

    #[test]
    fn specular_bounce_in_move_by() {
        let m = box_mesh([3, 3, 3], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        let t = Tracker::new(&m, &g);
        let mut b = t.locate(Vector3::new(0.5, 0.5, 0.5), None).unwrap();
        let mut st = TrackStats::default();
        let mut u = Vector3::new(0.9, 0.0, 0.0);
        // 0.5 to the wall x = 1, then 0.4 back: x = 0.6.
        let end = t.move_by(&mut b, u, 1.0, 100, &mut st, |_, h| {
            u = specular(u, h.normal);
            BoundaryAction::Continue(specular(h.remaining, h.normal))
        });
        assert_eq!(end, MoveEnd::Done);
        assert!(close(t.position(&b), Vector3::new(0.6, 0.5, 0.5), 1e-14));
        assert!(close(u, Vector3::new(-0.9, 0.0, 0.0), 0.0));
        assert!((b.step_fraction - 1.0).abs() < 1e-14);
    }

    #[test]
    fn rebound_restitution_and_friction() {
        let n = Vector3::new(0.0, 0.0, 1.0);
        let u = rebound(Vector3::new(1.0, 0.0, 2.0), n, 0.5, 0.1);
        assert!(close(u, Vector3::new(0.9, 0.0, -1.0), 1e-15));
        // Moving away from the wall: only friction.
        let u = rebound(Vector3::new(1.0, 0.0, -2.0), n, 0.5, 0.0);
        assert!(close(u, Vector3::new(1.0, 0.0, -2.0), 0.0));
    }
}
