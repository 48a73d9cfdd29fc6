//! Carrier fields at a parcel: OpenFOAM v1912's `volPointInterpolation` (cell values to mesh points)
//! and the `cell` and `cellPoint` interpolation schemes, on plain arrays.
//!
//! Fields come as cell values `&[T]` plus, per patch, the boundary-face values `&[&[T]]` (the carrier
//! solver's arrays), with `T` a scalar (`f64`) or a vector (`Vector3<f64>`): see [`FieldValue`].
//!
//! [`VolPointInterpolation`] is built once per mesh and reproduces v1912's construction:
//!
//! * a point that lies on no face of a *proper* patch (any patch that is neither `empty` nor coupled)
//!   takes the cell values of its cells with weights `1/|x_p - x_c|`, normalised by their sum;
//! * a point on a proper patch takes the boundary-face values of the proper faces around it, with
//!   weights `1/|x_p - x_f|` (face centres), normalised; `empty` and coupled faces do not count;
//! * then the constraint patches act, as `pointConstraints::constrain` does: first every patch in
//!   order "evaluates" its points (`symmetryPlane` and `symmetry`: `(v + (I - 2 n n) v) / 2` with the
//!   plane normal, resp. the patch's point normal; `wedge`: `(I - n n) v` with the normal of the
//!   patch's first point), then every point on the
//!   edge of a non-empty, non-coupled patch gets the combined constraint of the patches meeting there
//!   (one normal: `I - n n`; two independent ones: projection on their common line; three: zero), as
//!   `pointConstraint::applyConstraint` accumulates it. Scalars are not affected by constraints.
//!
//! * on a translational cyclic pair, a point and the coupled point of the other side (v1912's
//!   `cyclicPolyPatch::coupledPoints`, see [`crate::mesh::coupled`]) add each other's weight sums
//!   before the weights are normalised and each other's values after the interpolation
//!   (`addSeparated`), so both sides get the value from the cells (or proper faces) of both; the
//!   constraints come after.
//!
//! Not reproduced: processor patches (the other side is in another process's mesh).
//!
//! `cellPoint` at a parcel with barycentric coordinates `y` in the tet `(cell centre, f0, f1, f2)` of
//! [`crate::mesh::tets`] (v1912's `faceTriIs` order) is `y0 psi[cell] + y1 psi_p[f0] + y2 psi_p[f1] +
//! y3 psi_p[f2]`, with the point values `psi_p` from [`VolPointInterpolation`].

use std::collections::HashMap;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, Sub, SubAssign};

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::constants::{ROOTVSMALL, SMALL, VSMALL};
use crate::foam::{Dict, FoamError, FoamResult};
use crate::mesh::geometry::Geometry;
use crate::mesh::polymesh::PolyMesh;
use crate::mesh::tets::Tet;

use crate::cloud::motion::track::Bary;

/// A field value that can be interpolated and averaged: `f64` or `Vector3<f64>`, with its gradient
/// type (`Vector3<f64>` for a scalar, `Matrix3<f64>` with entry `(i, j) = d v_j / d x_i` for a vector,
/// OpenFOAM's layout).
pub trait FieldValue:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + DivAssign<f64>
    + 'static
{
    /// The gradient type.
    type Grad: Copy
        + Debug
        + PartialEq
        + Send
        + Sync
        + Add<Output = Self::Grad>
        + AddAssign
        + SubAssign
        + Mul<f64, Output = Self::Grad>
        + Div<f64, Output = Self::Grad>
        + DivAssign<f64>
        + 'static;
    /// Zero.
    fn zero() -> Self;
    /// The zero gradient.
    fn grad_zero() -> Self::Grad;
    /// `T & v`, OpenFOAM's `transform(T, v)`: the tensor applied to a vector, a scalar unchanged.
    fn transform(self, t: &Matrix3<f64>) -> Self;
    /// `a * v`: the outer product of a vector and a value (`a v` for a scalar, `a v^T` for a vector).
    fn outer(a: &Vector3<f64>, v: Self) -> Self::Grad;
    /// `v * d`: OpenFOAM's product of a value and a vector (`v d` for a scalar, `v d^T` for a vector).
    fn times_vector(v: Self, d: &Vector3<f64>) -> Self::Grad;
    /// The gradient with rows `x`, `y`, `z` (OpenFOAM's `TypeGrad(x, y, z)`).
    fn grad_rows(x: Self, y: Self, z: Self) -> Self::Grad;
    /// Row `i` of a gradient (OpenFOAM's `.x()`, `.y()`, `.z()`).
    fn grad_row(g: &Self::Grad, i: usize) -> Self;
    /// `T & G`: a tensor times a gradient.
    fn tensor_dot_grad(t: &Matrix3<f64>, g: &Self::Grad) -> Self::Grad;
    /// `G & d`: a gradient contracted with a vector (row `i` dotted with `d` gives component `i`).
    fn grad_dot(g: &Self::Grad, d: &Vector3<f64>) -> Self;
    /// Componentwise division by a scalar per field component (`*this /= w` of OpenFOAM's fields).
    fn div_scalar(self, w: f64) -> Self {
        self / w
    }
}

impl FieldValue for f64 {
    type Grad = Vector3<f64>;
    fn zero() -> Self {
        0.0
    }
    fn grad_zero() -> Vector3<f64> {
        Vector3::zeros()
    }
    fn transform(self, _t: &Matrix3<f64>) -> Self {
        self
    }
    fn outer(a: &Vector3<f64>, v: Self) -> Vector3<f64> {
        a * v
    }
    fn times_vector(v: Self, d: &Vector3<f64>) -> Vector3<f64> {
        d * v
    }
    fn grad_rows(x: Self, y: Self, z: Self) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }
    fn grad_row(g: &Vector3<f64>, i: usize) -> Self {
        g[i]
    }
    fn tensor_dot_grad(t: &Matrix3<f64>, g: &Vector3<f64>) -> Vector3<f64> {
        mat_vec(t, g)
    }
    fn grad_dot(g: &Vector3<f64>, d: &Vector3<f64>) -> Self {
        dot(g, d)
    }
}

impl FieldValue for Vector3<f64> {
    type Grad = Matrix3<f64>;
    fn zero() -> Self {
        Vector3::zeros()
    }
    fn grad_zero() -> Matrix3<f64> {
        Matrix3::zeros()
    }
    fn transform(self, t: &Matrix3<f64>) -> Self {
        mat_vec(t, &self)
    }
    fn outer(a: &Vector3<f64>, v: Self) -> Matrix3<f64> {
        Matrix3::new(
            a.x * v.x,
            a.x * v.y,
            a.x * v.z,
            a.y * v.x,
            a.y * v.y,
            a.y * v.z,
            a.z * v.x,
            a.z * v.y,
            a.z * v.z,
        )
    }
    fn times_vector(v: Self, d: &Vector3<f64>) -> Matrix3<f64> {
        <Vector3<f64> as FieldValue>::outer(&v, *d)
    }
    fn grad_rows(x: Self, y: Self, z: Self) -> Matrix3<f64> {
        Matrix3::new(x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z)
    }
    fn grad_row(g: &Matrix3<f64>, i: usize) -> Self {
        Vector3::new(g[(i, 0)], g[(i, 1)], g[(i, 2)])
    }
    fn tensor_dot_grad(t: &Matrix3<f64>, g: &Matrix3<f64>) -> Matrix3<f64> {
        mat_mat(t, g)
    }
    fn grad_dot(g: &Matrix3<f64>, d: &Vector3<f64>) -> Self {
        mat_vec(g, d)
    }
}

/// `a & b` in OpenFOAM's order of operations.
#[inline]
pub(crate) fn dot(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `T & v` (rows of `T` dotted with `v`) in OpenFOAM's order of operations.
#[inline]
pub(crate) fn mat_vec(t: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        t[(0, 0)] * v.x + t[(0, 1)] * v.y + t[(0, 2)] * v.z,
        t[(1, 0)] * v.x + t[(1, 1)] * v.y + t[(1, 2)] * v.z,
        t[(2, 0)] * v.x + t[(2, 1)] * v.y + t[(2, 2)] * v.z,
    )
}

/// `A & B` (matrix product) in OpenFOAM's order of operations.
#[inline]
pub(crate) fn mat_mat(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

/// `n n` (OpenFOAM's `sqr(n)`).
#[inline]
fn sqr(n: &Vector3<f64>) -> Matrix3<f64> {
    <Vector3<f64> as FieldValue>::outer(n, *n)
}

/// `|v|` as OpenFOAM's `mag`: the square root of `v & v`.
#[inline]
pub(crate) fn mag(v: &Vector3<f64>) -> f64 {
    dot(v, v).sqrt()
}

/// Area vector of a face as OpenFOAM's `face::areaNormal` computes it (m^2): a triangle directly,
/// any other face as the sum of the triangles from each edge to the average of its points.
pub fn face_area_normal(pts: &[Vector3<f64>], f: &[usize]) -> Vector3<f64> {
    let n = f.len();
    let tri = |a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>| 0.5 * (b - a).cross(&(c - a));
    if n == 3 {
        return tri(&pts[f[0]], &pts[f[1]], &pts[f[2]]);
    }
    let mut centre = Vector3::zeros();
    for &p in f {
        centre += pts[p];
    }
    centre /= n as f64;
    let mut s = Vector3::zeros();
    for i in 0..n {
        let next = pts[f[(i + 1) % n]];
        s += tri(&pts[f[i]], &next, &centre);
    }
    s
}

/// Unit normal of a face as OpenFOAM's `face::unitNormal` (zero for a degenerate face).
pub fn face_unit_normal(pts: &[Vector3<f64>], f: &[usize]) -> Vector3<f64> {
    let n = face_area_normal(pts, f);
    let s = mag(&n);
    if s < ROOTVSMALL {
        Vector3::zeros()
    } else {
        n / s
    }
}

/// The three point labels of a parcel's tet face triangle, outward from its cell (`faceTriIs`), for a
/// mesh and its tet base points.
#[derive(Clone, Debug)]
pub struct TetTris<'m> {
    mesh: &'m PolyMesh,
    base_pts: Vec<usize>,
}

impl<'m> TetTris<'m> {
    /// From the mesh and its base points (e.g. `Tracker::base_points`).
    pub fn new(mesh: &'m PolyMesh, base_pts: &[usize]) -> Self {
        TetTris {
            mesh,
            base_pts: base_pts.to_vec(),
        }
    }

    /// The mesh.
    pub fn mesh(&self) -> &'m PolyMesh {
        self.mesh
    }

    /// The base point of every face (index within the face).
    pub fn base_points(&self) -> &[usize] {
        &self.base_pts
    }

    /// Point labels `(base, a, b)` of the triangle of tet `(cell, face, tet_pt)`.
    #[inline]
    pub fn tri(&self, cell: usize, face: usize, tet_pt: usize) -> [usize; 3] {
        Tet { cell, face, tet_pt }.face_tri(self.mesh, &self.base_pts)
    }

    /// Point labels of the parcel's tet triangle.
    #[inline]
    pub fn tri_of(&self, b: &Bary) -> [usize; 3] {
        self.tri(b.cell, b.tet_face, b.tet_pt)
    }
}

/// What a constraint patch does to its points when the point field is evaluated.
#[derive(Clone, Debug)]
enum Evaluate {
    /// `(v + (I - 2 n n) v) / 2` with one tensor per point (symmetryPlane, symmetry).
    Reflect {
        points: Vec<usize>,
        tensors: Vec<Matrix3<f64>>,
    },
    /// `(I - n n) v` (wedge).
    Project {
        points: Vec<usize>,
        tensor: Matrix3<f64>,
    },
}

/// OpenFOAM's `pointConstraint`: the number of constraint directions and the direction that
/// describes them (the normal for one, the free line for two).
#[derive(Clone, Copy, Debug, PartialEq)]
struct PointConstraint {
    n: u8,
    dir: Vector3<f64>,
}

impl PointConstraint {
    const NONE: PointConstraint = PointConstraint {
        n: 0,
        dir: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Adds a plane constraint of normal `cd` (`pointConstraint::applyConstraint`).
    fn apply(&mut self, cd: &Vector3<f64>) {
        match self.n {
            0 => {
                self.n = 1;
                self.dir = *cd;
            }
            1 => {
                // A second normal constrains the point to the line along both planes, unless it is
                // (nearly) the same plane.
                let pn = cd.cross(&self.dir);
                let m = mag(&pn);
                if m > 1e-3 {
                    self.n = 2;
                    self.dir = pn / m;
                }
            }
            2 if dot(cd, &self.dir).abs() > 1e-3 => {
                self.n = 3;
                self.dir = Vector3::zeros();
            }
            _ => {}
        }
    }

    /// The tensor that applies the constraint (`constraintTransformation`).
    fn tensor(&self) -> Matrix3<f64> {
        match self.n {
            0 => Matrix3::identity(),
            1 => Matrix3::identity() - sqr(&self.dir),
            2 => sqr(&self.dir),
            _ => Matrix3::zeros(),
        }
    }
}

/// True for patch types whose faces hold no values of their own for point interpolation (OpenFOAM's
/// coupled patches).
pub fn is_coupled_kind(kind: &str) -> bool {
    matches!(
        kind,
        "cyclic" | "cyclicAMI" | "cyclicACMI" | "cyclicSlip" | "processor" | "processorCyclic"
    )
}

/// volPointInterpolation of one mesh: the weights and constraints, computed once (see the module
/// documentation).
#[derive(Clone, Debug)]
pub struct VolPointInterpolation {
    n_points: usize,
    n_internal_faces: usize,
    n_cells: usize,
    /// Patch sizes, to check the boundary arrays given.
    patch_sizes: Vec<usize>,
    /// True for proper patches (their face values are used).
    patch_proper: Vec<bool>,
    /// Patch (index) and offset within it of every boundary face.
    bface_patch: Vec<(u32, u32)>,
    /// True for points on a face of a proper patch.
    is_patch_point: Vec<bool>,
    /// Per point, the start of its weights in `src`/`w` (cells for other points, boundary faces for
    /// patch points).
    offsets: Vec<usize>,
    /// Cell label (other points) or mesh face label (patch points).
    src: Vec<usize>,
    /// Normalised weights.
    w: Vec<f64>,
    evaluate: Vec<Evaluate>,
    corner_points: Vec<usize>,
    corner_tensors: Vec<Matrix3<f64>>,
    /// Per owner-side cyclic patch, in patch order, its coupled point pairs (this side, other
    /// side): see [`add_separated`].
    separated: Vec<Vec<(u32, u32)>>,
}

/// v1912's `volPointInterpolation::addSeparated` on one processor: patch after patch, each
/// owner-side cyclic patch adds to each of its points the value of the coupled point on the other
/// side and the other side the value of this one, both read before the patch's additions
/// (`cyclicPointPatchField::swapAddSeparated`), so both end with the sum; a point of two pairs (an
/// edge of a box periodic in two directions) sums its whole group through the second pair.
fn add_separated<T: FieldValue>(separated: &[Vec<(u32, u32)>], v: &mut [T]) {
    for pairs in separated {
        for &(a, b) in pairs {
            let (a, b) = (a as usize, b as usize);
            let (va, vb) = (v[a], v[b]);
            v[a] = va + vb;
            v[b] = vb + va;
        }
    }
}

/// The per-patch data v1912's point patches compute from their faces: point list, point normals and
/// edge points.
struct PatchPoints {
    /// Mesh points of the patch, in order of first appearance.
    points: Vec<usize>,
    /// Unit point normals (normalised sum of the unit normals of the patch faces at the point).
    normals: Vec<Vector3<f64>>,
    /// Local indices of the points on the patch's boundary edges (edges with one patch face).
    edge_points: Vec<usize>,
    /// Unit normals of the patch faces.
    face_normals: Vec<Vector3<f64>>,
}

fn patch_points(mesh: &PolyMesh, start: usize, size: usize) -> PatchPoints {
    let mut local: HashMap<usize, usize> = HashMap::new();
    let mut points = Vec::new();
    let mut face_normals = Vec::with_capacity(size);
    let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
    for fi in start..start + size {
        let f = mesh.faces.get(fi);
        for &p in f {
            local.entry(p).or_insert_with(|| {
                points.push(p);
                points.len() - 1
            });
        }
        for i in 0..f.len() {
            let (a, b) = (f[i], f[(i + 1) % f.len()]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
        face_normals.push(face_unit_normal(&mesh.points, f));
    }
    let mut sums = vec![Vector3::<f64>::zeros(); points.len()];
    // Point faces in increasing face order, as PrimitivePatch::pointFaces lists them.
    for (k, fi) in (start..start + size).enumerate() {
        for &p in mesh.faces.get(fi) {
            sums[local[&p]] += face_normals[k];
        }
    }
    let normals = sums.iter().map(|s| s / (mag(s) + VSMALL)).collect();
    let mut on_edge = vec![false; points.len()];
    for (&(a, b), &count) in &edges {
        if count == 1 {
            on_edge[local[&a]] = true;
            on_edge[local[&b]] = true;
        }
    }
    let edge_points = (0..points.len()).filter(|&i| on_edge[i]).collect();
    PatchPoints {
        points,
        normals,
        edge_points,
        face_normals,
    }
}

/// The plane normal of a symmetryPlane patch: the average of its face unit normals; an error, as
/// v1912 gives, if a face deviates from it (|n - n_f|^2 > SMALL).
fn plane_normal(name: &str, kind: &str, face_normals: &[Vector3<f64>]) -> FoamResult<Vector3<f64>> {
    let mut n = Vector3::zeros();
    for f in face_normals {
        n += f;
    }
    if !face_normals.is_empty() {
        n /= face_normals.len() as f64;
    }
    if kind == "symmetryPlane" {
        for (i, f) in face_normals.iter().enumerate() {
            if (n - f).norm_squared() > SMALL {
                return Err(FoamError::msg(format!(
                    "symmetryPlane patch '{name}' is not planar: face {i} has normal ({} {} {}), the \
                     patch average is ({} {} {}); use type symmetry for a curved patch",
                    f.x, f.y, f.z, n.x, n.y, n.z
                )));
            }
        }
    }
    Ok(n)
}

impl VolPointInterpolation {
    /// Builds the weights and constraints of `mesh` with its `geom`etry; an error for a
    /// `symmetryPlane` patch that is not planar (as v1912).
    pub fn new(mesh: &PolyMesh, geom: &Geometry) -> FoamResult<VolPointInterpolation> {
        let np = mesh.n_points();
        let ni = mesh.n_internal_faces();
        let nf = mesh.n_faces();
        let proper = |kind: &str| kind != "empty" && !is_coupled_kind(kind);

        let mut bface_patch = vec![(u32::MAX, 0u32); nf - ni];
        let mut is_proper_face = vec![false; nf - ni];
        let mut is_patch_point = vec![false; np];
        for (pi, p) in mesh.patches.iter().enumerate() {
            for (k, fi) in (p.start..p.start + p.size).enumerate() {
                if fi < ni || fi >= nf {
                    return Err(FoamError::msg(format!(
                        "patch '{}' faces {}..{} are not boundary faces ({ni}..{nf})",
                        p.name,
                        p.start,
                        p.start + p.size
                    )));
                }
                bface_patch[fi - ni] = (pi as u32, k as u32);
                if proper(&p.kind) {
                    is_proper_face[fi - ni] = true;
                    for &pt in mesh.faces.get(fi) {
                        is_patch_point[pt] = true;
                    }
                }
            }
        }

        // Boundary point-faces (increasing face order) of the patch points.
        let mut point_bfaces: Vec<Vec<usize>> = vec![Vec::new(); np];
        for fi in ni..nf {
            if is_proper_face[fi - ni] {
                for &pt in mesh.faces.get(fi) {
                    point_bfaces[pt].push(fi);
                }
            }
        }
        let point_cells = crate::mesh::addressing::point_cells(mesh);

        let mut offsets = Vec::with_capacity(np + 1);
        let mut src = Vec::new();
        let mut w = Vec::new();
        offsets.push(0);
        let cc = &geom.cell_centres;
        let fc = &geom.face_centres;
        let mut sums = vec![0.0; np];
        for (pt, x) in mesh.points.iter().enumerate() {
            let sum = &mut sums[pt];
            if is_patch_point[pt] {
                for &fi in &point_bfaces[pt] {
                    let wi = 1.0 / mag(&(x - fc[fi]));
                    *sum += wi;
                    src.push(fi);
                    w.push(wi);
                }
            } else {
                for &c in point_cells.get(pt) {
                    let wi = 1.0 / mag(&(x - cc[c]));
                    *sum += wi;
                    src.push(c);
                    w.push(wi);
                }
            }
            offsets.push(src.len());
        }
        // The sums of a point on a cyclic pair include the other side's (v1912's addSeparated of
        // sumWeights), then every weight is normalised by its point's sum.
        let separated: Vec<Vec<(u32, u32)>> = crate::mesh::coupled::owner_point_pairs(mesh)
            .into_iter()
            .map(|(_, pairs)| {
                pairs
                    .into_iter()
                    .map(|(a, b)| (a as u32, b as u32))
                    .collect()
            })
            .collect();
        add_separated(&separated, &mut sums);
        for (pt, sum) in sums.iter().enumerate() {
            for wi in &mut w[offsets[pt]..offsets[pt + 1]] {
                *wi /= sum;
            }
        }

        // Constraint patches: the evaluation step, patch by patch, then the combined constraints of
        // the points on the edges of every non-empty, non-coupled patch.
        let mut evaluate = Vec::new();
        let mut constraint_of: HashMap<usize, usize> = HashMap::new();
        let mut constraints: Vec<(usize, PointConstraint)> = Vec::new();
        for p in &mesh.patches {
            if !proper(&p.kind) {
                continue;
            }
            let pp = patch_points(mesh, p.start, p.size);
            // The normal each point's constraint uses: the plane normal (symmetryPlane) or the
            // patch's point normal (symmetry, wedge).
            let normal_of: Box<dyn Fn(usize) -> Vector3<f64>> = match p.kind.as_str() {
                "symmetryPlane" => {
                    let n = plane_normal(&p.name, &p.kind, &pp.face_normals)?;
                    evaluate.push(Evaluate::Reflect {
                        points: pp.points.clone(),
                        tensors: vec![Matrix3::identity() - 2.0 * sqr(&n); pp.points.len()],
                    });
                    Box::new(move |_| n)
                }
                "symmetry" => {
                    evaluate.push(Evaluate::Reflect {
                        points: pp.points.clone(),
                        tensors: pp
                            .normals
                            .iter()
                            .map(|n| Matrix3::identity() - 2.0 * sqr(n))
                            .collect(),
                    });
                    let normals = pp.normals.clone();
                    Box::new(move |i| normals[i])
                }
                "wedge" if !pp.points.is_empty() => {
                    // v1912 projects every wedge point with the normal of the patch's first point,
                    // so that the wedge stays exactly flat.
                    evaluate.push(Evaluate::Project {
                        points: pp.points.clone(),
                        tensor: Matrix3::identity() - sqr(&pp.normals[0]),
                    });
                    let normals = pp.normals.clone();
                    Box::new(move |i| normals[i])
                }
                // Walls and plain patches neither evaluate nor constrain their points.
                _ => continue,
            };
            for &i in &pp.edge_points {
                let pt = pp.points[i];
                let k = *constraint_of.entry(pt).or_insert_with(|| {
                    constraints.push((pt, PointConstraint::NONE));
                    constraints.len() - 1
                });
                constraints[k].1.apply(&normal_of(i));
            }
        }
        let (corner_points, corner_tensors) = constraints
            .iter()
            .filter(|(_, c)| c.n != 0)
            .map(|(pt, c)| (*pt, c.tensor()))
            .unzip();

        Ok(VolPointInterpolation {
            n_points: np,
            n_internal_faces: ni,
            n_cells: geom.n_cells(),
            patch_sizes: mesh.patches.iter().map(|p| p.size).collect(),
            patch_proper: mesh.patches.iter().map(|p| proper(&p.kind)).collect(),
            bface_patch,
            is_patch_point,
            offsets,
            src,
            w,
            evaluate,
            corner_points,
            corner_tensors,
            separated,
        })
    }

    /// Number of mesh points.
    pub fn n_points(&self) -> usize {
        self.n_points
    }

    /// True if point `p` lies on a face of a proper (non-empty, non-coupled) patch, so that its value
    /// comes from boundary-face values.
    pub fn is_patch_point(&self, p: usize) -> bool {
        self.is_patch_point[p]
    }

    /// The sources (cells, or mesh faces for patch points) and normalised weights of point `p`.
    pub fn weights(&self, p: usize) -> (&[usize], &[f64]) {
        let r = self.offsets[p]..self.offsets[p + 1];
        (&self.src[r.clone()], &self.w[r])
    }

    /// Point values of the field with cell values `cells` and boundary-face values `patches` (one
    /// slice per patch, in patch order; an `empty` or coupled patch may give an empty slice), into
    /// `out` (one per point). An error if the sizes do not match the mesh.
    pub fn interpolate<T: FieldValue>(
        &self,
        cells: &[T],
        patches: &[&[T]],
        out: &mut [T],
    ) -> FoamResult<()> {
        if out.len() != self.n_points {
            return Err(FoamError::msg(format!(
                "point interpolation: {} point values for {} points",
                out.len(),
                self.n_points
            )));
        }
        if patches.len() != self.patch_sizes.len() {
            return Err(FoamError::msg(format!(
                "point interpolation: values for {} patches, the mesh has {}",
                patches.len(),
                self.patch_sizes.len()
            )));
        }
        for (i, (v, &n)) in patches.iter().zip(&self.patch_sizes).enumerate() {
            // An empty or coupled patch may come without values: they are never read.
            let may_skip = v.is_empty() && !self.patch_proper[i];
            if v.len() != n && !may_skip {
                return Err(FoamError::msg(format!(
                    "point interpolation: patch {i} has {} values for {n} faces",
                    v.len()
                )));
            }
        }
        if cells.len() != self.n_cells {
            return Err(FoamError::msg(format!(
                "point interpolation: {} cell values for {} cells",
                cells.len(),
                self.n_cells
            )));
        }
        let ni = self.n_internal_faces;
        out.par_iter_mut()
            .with_min_len(4096)
            .enumerate()
            .for_each(|(p, o)| {
                let (src, w) = self.weights(p);
                let mut v = T::zero();
                if self.is_patch_point[p] {
                    for (&f, &wi) in src.iter().zip(w) {
                        let (pi, k) = self.bface_patch[f - ni];
                        v += patches[pi as usize][k as usize] * wi;
                    }
                } else {
                    for (&c, &wi) in src.iter().zip(w) {
                        v += cells[c] * wi;
                    }
                }
                *o = v;
            });
        add_separated(&self.separated, out);
        self.constrain(out);
        Ok(())
    }

    /// The constraint step (`pointConstraints::constrain` without fixed-value override).
    fn constrain<T: FieldValue>(&self, out: &mut [T]) {
        for e in &self.evaluate {
            match e {
                Evaluate::Reflect { points, tensors } => {
                    for (&p, t) in points.iter().zip(tensors) {
                        let v = out[p];
                        out[p] = (v + v.transform(t)) / 2.0;
                    }
                }
                Evaluate::Project { points, tensor } => {
                    for &p in points {
                        out[p] = out[p].transform(tensor);
                    }
                }
            }
        }
        for (&p, t) in self.corner_points.iter().zip(&self.corner_tensors) {
            out[p] = out[p].transform(t);
        }
    }
}

/// The value at a parcel by `cellPoint`: `y0 cells[cell] + y1 points[f0] + y2 points[f1] + y3
/// points[f2]`, in v1912's order of operations.
#[inline]
pub fn cell_point<T: FieldValue>(tris: &TetTris, cells: &[T], points: &[T], b: &Bary) -> T {
    let [p0, p1, p2] = tris.tri_of(b);
    let y = &b.coords;
    cells[b.cell] * y[0] + points[p0] * y[1] + points[p1] * y[2] + points[p2] * y[3]
}

/// The value at a parcel by `scheme`; `points` is only read by `cellPoint`.
#[inline]
pub fn interpolate_at<T: FieldValue>(
    scheme: Interpolation,
    tris: &TetTris,
    cells: &[T],
    points: &[T],
    b: &Bary,
) -> T {
    match scheme {
        Interpolation::Cell => cells[b.cell],
        Interpolation::CellPoint => cell_point(tris, cells, points, b),
    }
}

/// Interpolation schemes v1912 knows (`interpolation::New`); the first two are implemented.
pub const SCHEME_NAMES: &[&str] = &[
    "cell",
    "cellPoint",
    "cellPointFace",
    "cellPatchConstrained",
    "cellPointWallModified",
    "pointMVC",
];

/// How a carrier field is interpolated to a parcel (`interpolationSchemes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the parcel's cell.
    Cell,
    /// Linear in the parcel's tet from the cell-centre and point values.
    CellPoint,
}

/// `solution.interpolationSchemes` of a cloud: the scheme of every carrier field, typed once.
#[derive(Clone, Debug, Default)]
pub struct InterpolationSchemes {
    /// Field name and scheme, in file order.
    pub schemes: Vec<(String, Interpolation)>,
    /// Where the dictionary was read, for errors about missing fields.
    pos: crate::foam::Pos,
}

impl InterpolationSchemes {
    /// Reads the `interpolationSchemes` dictionary (`rho.air cell; U.air cellPoint;`). An unknown or
    /// unimplemented scheme is an error at its entry listing the accepted ones.
    pub fn read(dict: &Dict) -> FoamResult<InterpolationSchemes> {
        let mut schemes = Vec::new();
        for e in &dict.entries {
            let field = e.key.as_str();
            let word = match e.stream() {
                Ok([it]) => it.as_word(),
                _ => None,
            };
            let s = match word {
                Some("cell") => Interpolation::Cell,
                Some("cellPoint") => Interpolation::CellPoint,
                Some(w) if SCHEME_NAMES.contains(&w) => {
                    return Err(FoamError::at(
                        &e.pos,
                        format!(
                            "interpolation scheme '{w}' for '{field}' is not implemented; accepted: \
                             cell, cellPoint"
                        ),
                    ));
                }
                Some(w) => {
                    return Err(FoamError::at(
                        &e.pos,
                        format!(
                            "unknown interpolation scheme '{w}' for '{field}'; accepted: cell, \
                             cellPoint"
                        ),
                    ));
                }
                None => {
                    return Err(FoamError::at(
                        &e.pos,
                        format!(
                            "'{field}' must name one interpolation scheme (cell or cellPoint), e.g. \
                             `{field} cellPoint;`"
                        ),
                    ));
                }
            };
            schemes.push((field.to_string(), s));
        }
        Ok(InterpolationSchemes {
            schemes,
            pos: dict.pos.clone(),
        })
    }

    /// The scheme of `field`: an error naming the dictionary if it has no entry (v1912 stops too).
    pub fn get(&self, field: &str) -> FoamResult<Interpolation> {
        self.schemes
            .iter()
            .find(|(f, _)| f == field)
            .map(|(_, s)| *s)
            .ok_or_else(|| {
                FoamError::at(
                    &self.pos,
                    format!(
                        "interpolationSchemes has no entry for '{field}'; add e.g. `{field} cell;` \
                         (accepted schemes: cell, cellPoint)"
                    ),
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::parse_str;
    use crate::mesh::addressing::cell_faces;
    use crate::mesh::boxmesh::box_mesh;
    use crate::mesh::tets::{cell_tets, tet_base_points};

    fn skewed_mesh() -> PolyMesh {
        let mut m = box_mesh([3, 3, 2], [1.0, 1.2, 0.8]);
        for p in &mut m.points {
            let (x, y, z) = (p.x, p.y, p.z);
            // Grading plus shear keeps every face planar (tets and face pyramids agree).
            p.x = x * x + 0.3 * y + 0.1 * z;
            p.y = y + 0.2 * z;
            p.z = z * (1.0 + 0.5 * z);
        }
        m
    }

    fn lin(x: &Vector3<f64>) -> f64 {
        1.5 + 2.0 * x.x - 3.0 * x.y + 0.5 * x.z
    }

    fn bary(t: &Tet, y: [f64; 4]) -> Bary {
        Bary {
            coords: y,
            cell: t.cell,
            tet_face: t.face,
            tet_pt: t.tet_pt,
            face: None,
            step_fraction: 0.0,
        }
    }

    fn tet_pos(m: &PolyMesh, g: &Geometry, tris: &TetTris, b: &Bary) -> Vector3<f64> {
        let [p0, p1, p2] = tris.tri_of(b);
        g.cell_centres[b.cell] * b.coords[0]
            + m.points[p0] * b.coords[1]
            + m.points[p1] * b.coords[2]
            + m.points[p2] * b.coords[3]
    }

    #[test]
    fn cell_point_reproduces_linear_fields_in_every_tet() {
        let m = skewed_mesh();
        let g = Geometry::new(&m);
        let base = tet_base_points(&m, &g);
        let tris = TetTris::new(&m, &base);
        let cf = cell_faces(&m);
        let cells: Vec<f64> = g.cell_centres.iter().map(lin).collect();
        let points: Vec<f64> = m.points.iter().map(lin).collect();
        let ys = [
            [0.25, 0.25, 0.25, 0.25],
            [0.7, 0.1, 0.1, 0.1],
            [0.05, 0.6, 0.3, 0.05],
            [0.1, 0.2, 0.3, 0.4],
        ];
        let mut n = 0;
        for c in 0..m.n_cells() {
            for t in cell_tets(&m, &cf, c) {
                for y in ys {
                    let b = bary(&t, y);
                    let x = tet_pos(&m, &g, &tris, &b);
                    let v = cell_point(&tris, &cells, &points, &b);
                    assert!(
                        (v - lin(&x)).abs() < 1e-13,
                        "cell {c} {t:?}: {v} vs {}",
                        lin(&x)
                    );
                    n += 1;
                }
            }
        }
        assert_eq!(n, 18 * 12 * 4);
    }

    #[test]
    fn cell_point_is_continuous_across_tet_faces() {
        // A non-linear cell field through volPointInterpolation: the two tets on either side of a
        // mesh face (owner and neighbour views of one triangle) and the two tets of one cell that
        // share an edge from the centre give equal values on the common triangle.
        let m = skewed_mesh();
        let g = Geometry::new(&m);
        let base = tet_base_points(&m, &g);
        let tris = TetTris::new(&m, &base);
        let vpi = VolPointInterpolation::new(&m, &g).expect("weights");
        let cells: Vec<Vector3<f64>> = g
            .cell_centres
            .iter()
            .map(|x| Vector3::new((3.0 * x.x).sin(), x.y * x.y, (x.x * x.z).exp()))
            .collect();
        let wall: Vec<Vector3<f64>> = (0..m.patches[0].size)
            .map(|k| {
                let x = g.face_centres[m.patches[0].start + k];
                Vector3::new(x.y, 0.0, -x.z)
            })
            .collect();
        let mut points = vec![Vector3::zeros(); m.n_points()];
        vpi.interpolate(&cells, &[&wall], &mut points)
            .expect("interpolate");
        let ni = m.n_internal_faces();
        let mut checked = 0;
        for f in 0..ni {
            let n = m.faces.get(f).len();
            for tet_pt in 1..n - 1 {
                let to = Tet {
                    cell: m.owner[f],
                    face: f,
                    tet_pt,
                };
                let tn = Tet {
                    cell: m.neighbour[f],
                    ..to
                };
                let [a0, a1, a2] = tris.tri(to.cell, f, tet_pt);
                let [b0, b1, b2] = tris.tri(tn.cell, f, tet_pt);
                // The neighbour sees the triangle with its last two points swapped.
                assert_eq!([a0, a1, a2], [b0, b2, b1]);
                let (u, v) = (0.3, 0.5);
                let vo = cell_point(&tris, &cells, &points, &bary(&to, [0.0, 1.0 - u - v, u, v]));
                let vn = cell_point(&tris, &cells, &points, &bary(&tn, [0.0, 1.0 - u - v, v, u]));
                assert!((vo - vn).norm() < 1e-14, "face {f}: {vo} vs {vn}");
                checked += 1;
            }
        }
        assert!(checked > 0);
        // Inside a cell: tets (f, 1) and (f, 2) of a quad share the edge (centre, base, f[base+2]).
        let cf = cell_faces(&m);
        for c in 0..m.n_cells() {
            for &f in cf.get(c) {
                let t1 = Tet {
                    cell: c,
                    face: f,
                    tet_pt: 1,
                };
                let t2 = Tet { tet_pt: 2, ..t1 };
                let [a0, a1, a2] = tris.tri(c, f, 1);
                let [b0, b1, b2] = tris.tri(c, f, 2);
                assert_eq!(a0, b0);
                let (s, t) = (0.4, 0.35);
                // The shared point is a2 = b1 for the owner, a1 = b2 for the neighbour.
                let (ya, yb) = if a2 == b1 {
                    ([s, t, 0.0, 1.0 - s - t], [s, t, 1.0 - s - t, 0.0])
                } else {
                    assert_eq!(a1, b2);
                    ([s, t, 1.0 - s - t, 0.0], [s, t, 0.0, 1.0 - s - t])
                };
                let va = cell_point(&tris, &cells, &points, &bary(&t1, ya));
                let vb = cell_point(&tris, &cells, &points, &bary(&t2, yb));
                assert!((va - vb).norm() < 1e-14, "cell {c} face {f}: {va} vs {vb}");
            }
        }
    }

    #[test]
    fn inverse_distance_weights_by_hand() {
        // Two cells of 1 x 1 x 1 in a row with an empty patch all round: every point is "internal".
        let mut m = box_mesh([2, 1, 1], [2.0, 1.0, 1.0]);
        m.patches[0].kind = "empty".into();
        let g = Geometry::new(&m);
        let vpi = VolPointInterpolation::new(&m, &g).expect("weights");
        // Point 1 = (1, 0, 0) is at the same distance from both centres; point 0 sees one cell.
        let (src, w) = vpi.weights(1);
        assert_eq!(src, &[0, 1]);
        assert_eq!(w, &[0.5, 0.5]);
        assert_eq!(vpi.weights(0), (&[0usize][..], &[1.0][..]));
        let mut out = vec![0.0; m.n_points()];
        vpi.interpolate(&[2.0, 4.0], &[&[]], &mut out)
            .expect("interpolate");
        assert_eq!(out[0], 2.0);
        assert_eq!(out[1], 3.0);
        assert_eq!(out[2], 4.0);
    }

    #[test]
    fn wall_points_take_face_values() {
        // One cube: each corner touches three wall faces at equal distances, so it takes their mean.
        let m = box_mesh([1, 1, 1], [1.0, 1.0, 1.0]);
        let g = Geometry::new(&m);
        let vpi = VolPointInterpolation::new(&m, &g).expect("weights");
        let faces: Vec<f64> = (0..6).map(|k| k as f64).collect();
        let mut out = vec![0.0; 8];
        vpi.interpolate(&[100.0], &[&faces], &mut out)
            .expect("interpolate");
        for (p, v) in out.iter().enumerate() {
            let (src, _) = vpi.weights(p);
            let mean = src
                .iter()
                .map(|&f| faces[f - m.n_internal_faces()])
                .sum::<f64>()
                / 3.0;
            assert!((v - mean).abs() < 1e-15, "point {p}: {v} vs {mean}");
        }
    }

    #[test]
    fn point_constraint_combines_like_v1912() {
        let mut c = PointConstraint::NONE;
        c.apply(&Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(c.n, 1);
        // The same plane again changes nothing.
        c.apply(&Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(c.n, 1);
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(v.transform(&c.tensor()), Vector3::new(1.0, 2.0, 0.0));
        c.apply(&Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(c.n, 2);
        // Free along x only.
        assert_eq!(v.transform(&c.tensor()), Vector3::new(1.0, 0.0, 0.0));
        c.apply(&Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(c.n, 3);
        assert_eq!(v.transform(&c.tensor()), Vector3::zeros());
    }

    #[test]
    fn schemes_reader() {
        let f =
            parse_str("s { rho.air cell; U.air cellPoint; mu.air cell; }", None).expect("parse");
        let d = f.body.dict("s").expect("dict");
        let s = InterpolationSchemes::read(d).expect("read");
        assert_eq!(s.get("U.air").expect("U"), Interpolation::CellPoint);
        assert_eq!(s.get("rho.air").expect("rho"), Interpolation::Cell);
        let e = s.get("p").expect_err("missing").to_string();
        assert!(e.contains("'p'") && e.contains("cellPoint"), "{e}");
        for (src, want) in [
            ("s { U.air cellPointFace; }", "not implemented"),
            (
                "s { U.air linear; }",
                "unknown interpolation scheme 'linear'",
            ),
            ("s { U.air; }", "must name one"),
        ] {
            let f = parse_str(src, None).expect("parse");
            let e = InterpolationSchemes::read(f.body.dict("s").expect("dict"))
                .expect_err(src)
                .to_string();
            assert!(
                e.contains(want) && e.contains("accepted") || e.contains(want),
                "{e}"
            );
            assert!(e.contains("cellPoint"), "{e}");
        }
    }
}
