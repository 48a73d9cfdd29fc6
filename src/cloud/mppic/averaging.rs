//! MPPIC averaging methods of OpenFOAM v1912 (`solution.averagingMethod`): `basic`, `dual` and
//! `moment`. Parcels deposit a quantity at their tet position ([`Average::add`]); the average is then
//! interpolated back to parcels with its gradient ([`Average::interpolate`],
//! [`Average::interpolate_grad`]).
//!
//! | method   | storage                         | add (value `q`, barycentric `y`, cell `c`)                  |
//! |----------|---------------------------------|-------------------------------------------------------------|
//! | `basic`  | one value per cell              | `cell[c] += q / V_c`                                        |
//! | `dual`   | per cell and per mesh point     | `cell[c] += y0 q / (V_c / 4)`, `pt[f_k] += y_k q / (V_k / 4)` |
//! | `moment` | per cell: mean and 3 moments    | `data += q/V_c`, `data_i += q/V_c + (S (q/V_c) d)_i`        |
//!
//! `V_k` is the dual volume of point `k` (the sum of the volumes of all tets having `k` on their face
//! triangle); `d = (x_p - x_c) / s` with `s = cbrt(V_c) / 2`, and `S` the inverse of the cell's second
//! moment tensor of `d`, integrated over the cell's tets with a 4-point rule. `basic`'s gradient is
//! Gauss linear of the cell values with zero-gradient patches (symmetry patches reflect vectors, wedge
//! patches rotate them, empty patches are skipped), recomputed by every [`Average::average`] call, as v1912 does; `dual`'s is the
//! gradient of the linear interpolant inside the tet; `moment`'s the first moments over `s`.
//!
//! Every operation follows v1912's arithmetic, including two oddities that are kept: in
//! [`Average::average_by`] `basic`'s gradient is updated before the division by the weight, and for a
//! vector quantity `moment` stores `(S q)_i d` where a per-component moment would be `q_j (S d)_i`.
//! Deposits are sequential in the caller's order (deterministic). Across translational cyclic pairs
//! the averages couple as v1912's do: `basic`'s gradient takes the linear interpolate of the two
//! cells on a cyclic face (the patch field v1912's zeroGradient field gets there), `dual` sums its
//! point values and dual volumes over each group of coupled points (`syncPointData`); `moment` is
//! per cell. Processor patches are plain boundaries.
//!
//! Dictionary: `solution { averagingMethod dual; }` in `constant/<cloud>Properties`.

use nalgebra::{Matrix3, Vector3};

use crate::constants::SMALL;
use crate::foam::{Dict, FoamError, FoamResult};
use crate::mesh::addressing::cell_faces;
use crate::mesh::geometry::Geometry;
use crate::mesh::polymesh::PolyMesh;
use crate::mesh::tets::{cell_tets, tet_volume};

use crate::cloud::carrier::interpolation::{FieldValue, TetTris, face_unit_normal, mat_vec};
use crate::cloud::motion::track::Bary;

/// The averaging methods v1912 offers.
pub const AVERAGING_NAMES: &[&str] = &["basic", "dual", "moment"];

/// An averaging method (`averagingMethod`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AveragingKind {
    /// One value per cell.
    Basic,
    /// Cell and point values, linear in each tet.
    Dual,
    /// Cell mean and first moments, linear in each cell.
    Moment,
}

impl AveragingKind {
    /// The method named `name` (OpenFOAM's type name), `None` if unknown.
    pub fn from_name(name: &str) -> Option<AveragingKind> {
        match name {
            "basic" => Some(AveragingKind::Basic),
            "dual" => Some(AveragingKind::Dual),
            "moment" => Some(AveragingKind::Moment),
            _ => None,
        }
    }

    /// Reads `averagingMethod` from a cloud's `solution` dictionary: an error at the entry (or the
    /// dictionary, if it is missing) that lists the accepted names.
    pub fn read(solution: &Dict) -> FoamResult<AveragingKind> {
        let Some(e) = solution.get("averagingMethod") else {
            return Err(FoamError::at(
                &solution.pos,
                format!(
                    "an MPPIC cloud needs `averagingMethod` in its solution dictionary; accepted: {}",
                    AVERAGING_NAMES.join(", ")
                ),
            ));
        };
        let w = solution.word("averagingMethod")?;
        AveragingKind::from_name(w).ok_or_else(|| {
            FoamError::at(
                &e.pos,
                format!(
                    "unknown averagingMethod '{w}'; accepted: {}",
                    AVERAGING_NAMES.join(", ")
                ),
            )
        })
    }

    /// Number of value arrays an average of this kind holds.
    pub fn n_fields(self) -> usize {
        match self {
            AveragingKind::Basic => 1,
            AveragingKind::Dual => 2,
            AveragingKind::Moment => 4,
        }
    }
}

/// How a boundary face enters `basic`'s Gauss gradient.
#[derive(Clone, Copy, Debug)]
enum FaceRule {
    /// The cell value (zeroGradient).
    Cell,
    /// `(v + (I - 2 n n) v) / 2` (symmetry, symmetryPlane): the cell value for scalars.
    Reflect(Matrix3<f64>),
    /// `R v` with the wedge's rotation from its centre plane (wedge): the cell value for scalars.
    Rotate(Matrix3<f64>),
    /// `w v + (1 - w) v_n` with the cell across a cyclic pair (`cyclic`: the coupled patch field
    /// v1912's zeroGradient field takes there, linearly interpolated by the pair's weight).
    Coupled(f64, usize),
}

/// The rotation tensor taking unit vector `n1` to unit vector `n2` (OpenFOAM's `rotationTensor`):
/// identity for equal vectors, a reflection through `n1`'s plane for opposite ones.
pub fn rotation_tensor(n1: &Vector3<f64>, n2: &Vector3<f64>) -> Matrix3<f64> {
    let s = crate::cloud::carrier::interpolation::dot(n1, n2);
    let n3 = n1.cross(n2);
    let m = crate::cloud::carrier::interpolation::dot(&n3, &n3);
    let outer = |a: &Vector3<f64>, b: &Vector3<f64>| <Vector3<f64> as FieldValue>::outer(a, *b);
    if m > SMALL {
        Matrix3::identity() * s + outer(&n3, &n3) * (1.0 - s) / m + (outer(n2, n1) - outer(n1, n2))
    } else if s < 0.0 {
        Matrix3::identity() - outer(n1, n1) * 2.0
    } else {
        Matrix3::identity()
    }
}

/// A wedge patch's face rotation (`wedgePolyPatch::faceT`) from its average face normal `n`: from
/// the coordinate plane the wedge leans away from to the wedge plane.
pub fn wedge_face_rotation(n: &Vector3<f64>) -> Matrix3<f64> {
    let sign = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
    let c = Vector3::new(
        sign(n.x) * (n.x.abs().max(0.5) - 0.5),
        sign(n.y) * (n.y.abs().max(0.5) - 0.5),
        sign(n.z) * (n.z.abs().max(0.5) - 0.5),
    );
    let m = crate::cloud::carrier::interpolation::mag(&c);
    let c = if m > 0.0 { c / m } else { c };
    rotation_tensor(&c, n)
}

/// The per-mesh data of the averaging methods, computed once and shared by all averages of a cloud.
#[derive(Clone, Debug)]
pub struct AveragingMesh<'m> {
    kind: AveragingKind,
    tris: TetTris<'m>,
    cell_centres: Vec<Vector3<f64>>,
    cell_volumes: Vec<f64>,
    /// `dual`: dual volume per point (m^3).
    dual_volumes: Vec<f64>,
    /// `dual`: (point, cell, volume of the cell's tets having the point on their face triangle),
    /// by cell then point: a point's dual volume is the sum of its entries.
    point_cells: Vec<(u32, u32, f64)>,
    /// `moment`: inverse second-moment tensor per cell.
    transform: Vec<Matrix3<f64>>,
    /// `moment`: half the cube root of the cell volume (m).
    scale: Vec<f64>,
    /// `basic`: linear interpolation factors of the internal faces (owner side).
    weights: Vec<f64>,
    /// `basic`: face area vectors (m^2).
    face_areas: Vec<Vector3<f64>>,
    /// `basic`: boundary faces in patch order with their cell and rule (empty patches left out).
    boundary: Vec<(usize, usize, FaceRule)>,
    /// `dual`: the groups of points that are one point across cyclic pairs, summed by
    /// [`AveragingMesh::sync_points`].
    point_groups: crate::mesh::CompactLists,
    /// v1912's sums of the radius and frequency averages over cyclic pairs
    /// ([`crate::compat::Quirks::coupled_average_resync`]).
    resync: bool,
}

/// OpenFOAM's `surfaceInterpolation::weights()` of one internal face: `|S.(C_N - C_f)| / (|S.(C_f -
/// C_P)| + |S.(C_N - C_f)|)`, the owner's share of linear interpolation.
pub fn linear_weight(
    sf: &Vector3<f64>,
    cf: &Vector3<f64>,
    c_own: &Vector3<f64>,
    c_nei: &Vector3<f64>,
) -> f64 {
    let dot = crate::cloud::carrier::interpolation::dot;
    let sfd_own = dot(sf, &(cf - c_own)).abs();
    let sfd_nei = dot(sf, &(c_nei - cf)).abs();
    sfd_nei / (sfd_own + sfd_nei)
}

/// `det` of a symmetric tensor in OpenFOAM's order of operations.
fn det_symm(s: &Matrix3<f64>) -> f64 {
    let (xx, xy, xz, yy, yz, zz) = (
        s[(0, 0)],
        s[(0, 1)],
        s[(0, 2)],
        s[(1, 1)],
        s[(1, 2)],
        s[(2, 2)],
    );
    xx * yy * zz + xy * yz * xz + xz * xy * yz - xx * yz * yz - xy * xy * zz - xz * yy * xz
}

/// Inverse of a symmetric tensor by cofactors over the determinant.
fn inv_symm(s: &Matrix3<f64>) -> Matrix3<f64> {
    let (xx, xy, xz, yy, yz, zz) = (
        s[(0, 0)],
        s[(0, 1)],
        s[(0, 2)],
        s[(1, 1)],
        s[(1, 2)],
        s[(2, 2)],
    );
    let d = det_symm(s);
    let axx = (yy * zz - yz * yz) / d;
    let axy = (xz * yz - xy * zz) / d;
    let axz = (xy * yz - xz * yy) / d;
    let ayy = (xx * zz - xz * xz) / d;
    let ayz = (xy * xz - xx * yz) / d;
    let azz = (xx * yy - xy * xy) / d;
    Matrix3::new(axx, axy, axz, axy, ayy, ayz, axz, ayz, azz)
}

/// Inverse of a general tensor by cofactors over the determinant.
fn inv(t: &Matrix3<f64>) -> Matrix3<f64> {
    let (xx, xy, xz) = (t[(0, 0)], t[(0, 1)], t[(0, 2)]);
    let (yx, yy, yz) = (t[(1, 0)], t[(1, 1)], t[(1, 2)]);
    let (zx, zy, zz) = (t[(2, 0)], t[(2, 1)], t[(2, 2)]);
    let d = xx * yy * zz + xy * yz * zx + xz * yx * zy - xx * yz * zy - xy * yx * zz - xz * yy * zx;
    Matrix3::new(
        (yy * zz - zy * yz) / d,
        (xz * zy - xy * zz) / d,
        (xy * yz - xz * yy) / d,
        (zx * yz - yx * zz) / d,
        (xx * zz - xz * zx) / d,
        (yx * xz - xx * yz) / d,
        (yx * zy - yy * zx) / d,
        (xy * zx - xx * zy) / d,
        (xx * yy - yx * xy) / d,
    )
}

/// The tensor with rows `a`, `b`, `c`.
fn rows(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z)
}

/// Quadrature rule of `moment`'s second-moment tensor: weight and barycentric position of the face
/// triangle's three points (4-point degree-2 rule on the tet).
const MOMENT_QUAD_W: f64 = 1.0 / 24.0;
const MOMENT_QUAD_B: f64 = 0.5854101966249685;
const MOMENT_QUAD_C: f64 = 0.1381966011250105;

impl<'m> AveragingMesh<'m> {
    /// The per-mesh data of method `kind` for `mesh` with its `geom`etry and tet `base_pts` (those of
    /// the tracker, `Tracker::base_points`).
    pub fn new(
        kind: AveragingKind,
        mesh: &'m PolyMesh,
        geom: &Geometry,
        base_pts: &[usize],
    ) -> FoamResult<AveragingMesh<'m>> {
        let tris = TetTris::new(mesh, base_pts);
        let nc = geom.n_cells();
        let cf = cell_faces(mesh);
        let cc = &geom.cell_centres;
        let mut out = AveragingMesh {
            kind,
            tris,
            cell_centres: cc.clone(),
            cell_volumes: geom.cell_volumes.clone(),
            dual_volumes: Vec::new(),
            point_cells: Vec::new(),
            transform: Vec::new(),
            scale: Vec::new(),
            weights: Vec::new(),
            face_areas: Vec::new(),
            boundary: Vec::new(),
            point_groups: crate::mesh::CompactLists::new(),
            resync: false,
        };
        match kind {
            AveragingKind::Dual => {
                let mut vd = vec![0.0; mesh.n_points()];
                let mut own: Vec<(u32, f64)> = Vec::new();
                for (c, x) in cc.iter().enumerate() {
                    own.clear();
                    for t in cell_tets(mesh, &cf, c) {
                        let tri = out.tris.tri(c, t.face, t.tet_pt);
                        let p = |k: usize| &mesh.points[tri[k]];
                        let v = tet_volume(x, p(0), p(1), p(2));
                        for k in tri {
                            vd[k] += v;
                            own.push((k as u32, v));
                        }
                    }
                    own.sort_by_key(|e| e.0);
                    for (k, v) in own.iter().copied() {
                        match out.point_cells.last_mut() {
                            Some(last) if last.0 == k && last.1 == c as u32 => last.2 += v,
                            _ => out.point_cells.push((k, c as u32, v)),
                        }
                    }
                }
                // v1912 syncs the dual volumes over coupled points (syncPointData, plusEqOp).
                out.point_groups = crate::mesh::coupled::point_groups(mesh);
                out.sync_points(&mut vd);
                out.dual_volumes = vd;
            }
            AveragingKind::Moment => {
                let (b, c) = (MOMENT_QUAD_B, MOMENT_QUAD_C);
                let xq = [
                    Vector3::new(b, c, c),
                    Vector3::new(c, b, c),
                    Vector3::new(c, c, b),
                    Vector3::new(c, c, c),
                ];
                out.scale = geom.cell_volumes.iter().map(|v| 0.5 * v.cbrt()).collect();
                out.transform = Vec::with_capacity(nc);
                for (ci, &x) in cc.iter().enumerate() {
                    let mut a = Matrix3::<f64>::zeros();
                    for t in cell_tets(mesh, &cf, ci) {
                        let tri = out.tris.tri(ci, t.face, t.tet_pt);
                        let p = |k: usize| mesh.points[tri[k]];
                        // Columns: the triangle's points relative to the centre.
                        let tt = rows(p(0) - x, p(1) - x, p(2) - x).transpose();
                        let vt = tet_volume(&x, &p(0), &p(1), &p(2));
                        let v = 6.0 * vt / geom.cell_volumes[ci];
                        let mut s = Matrix3::<f64>::zeros();
                        for x in &xq {
                            let d = mat_vec(&tt, x) / out.scale[ci];
                            s += <Vector3<f64> as FieldValue>::outer(&d, d) * MOMENT_QUAD_W;
                        }
                        a += s * v;
                    }
                    out.transform.push(inv_symm(&a));
                }
            }
            AveragingKind::Basic => {
                let ni = mesh.n_internal_faces();
                out.weights = (0..ni)
                    .map(|f| {
                        linear_weight(
                            &geom.face_areas[f],
                            &geom.face_centres[f],
                            &cc[mesh.owner[f]],
                            &cc[mesh.neighbour[f]],
                        )
                    })
                    .collect();
                out.face_areas = geom.face_areas.clone();
                let coupled = crate::mesh::coupled::coupled_faces(mesh);
                for p in &mesh.patches {
                    if p.kind == "empty" {
                        continue;
                    }
                    let plane = if (p.kind == "symmetryPlane" || p.kind == "wedge") && p.size > 0 {
                        let mut n = Vector3::zeros();
                        for f in p.start..p.start + p.size {
                            n += face_unit_normal(&mesh.points, mesh.faces.get(f));
                        }
                        Some(n / p.size as f64)
                    } else {
                        None
                    };
                    for f in p.start..p.start + p.size {
                        let across = coupled.get(f.wrapping_sub(ni)).copied().flatten();
                        let rule = match (p.kind.as_str(), plane) {
                            ("cyclic", _) if across.is_some() => {
                                let g = across.unwrap_or(f);
                                let w = crate::mesh::coupled::weight(mesh, geom, f, g);
                                FaceRule::Coupled(w, mesh.owner[g])
                            }
                            ("symmetryPlane", Some(n)) => Self::reflect(&n),
                            ("wedge", Some(n)) => FaceRule::Rotate(wedge_face_rotation(&n)),
                            ("symmetry", _) => {
                                let n = geom.face_areas[f] / geom.face_mag_areas[f];
                                Self::reflect(&n)
                            }
                            _ => FaceRule::Cell,
                        };
                        out.boundary.push((f, mesh.owner[f], rule));
                    }
                }
            }
        }
        Ok(out)
    }

    /// `dual`: every point of a group of coupled points (see [`crate::mesh::coupled`]) takes the
    /// group's sum, as v1912's `globalMeshData::syncPointData` with `plusEqOp` (the first point
    /// of the group taking the others in increasing order: bits equal to v1912's for pairs, within
    /// round-off for larger groups whose order v1912's global point numbering decides).
    pub fn sync_points<T: FieldValue>(&self, v: &mut [T]) {
        for g in self.point_groups.iter() {
            let mut sum = v[g[0]];
            for &p in &g[1..] {
                sum += v[p];
            }
            for &p in g {
                v[p] = sum;
            }
        }
    }

    fn reflect(n: &Vector3<f64>) -> FaceRule {
        let nn = <Vector3<f64> as FieldValue>::outer(n, *n);
        FaceRule::Reflect(Matrix3::identity() - nn * 2.0)
    }

    /// Takes the run's v1912 behaviours (only [`crate::compat::Quirks::coupled_average_resync`]
    /// is read here).
    pub fn set_quirks(&mut self, q: &crate::compat::Quirks) {
        self.resync = q.coupled_average_resync;
    }

    /// True if the radius and frequency averages sum over cyclic pairs as v1912's do
    /// ([`crate::compat::Quirks::coupled_average_resync`]).
    pub fn resyncs(&self) -> bool {
        self.resync
    }

    /// The method.
    pub fn kind(&self) -> AveragingKind {
        self.kind
    }

    /// The face triangles of the tets.
    pub fn tris(&self) -> &TetTris<'m> {
        &self.tris
    }

    /// `dual`: the dual volume of every point (m^3); empty for the other methods.
    pub fn dual_volumes(&self) -> &[f64] {
        &self.dual_volumes
    }

    /// `moment`: `x_p - x_c` of a parcel in v1912's order of operations (m).
    #[inline]
    fn delta(&self, b: &Bary, tri: &[usize; 3]) -> Vector3<f64> {
        let pts = &self.tris.mesh().points;
        let y = &b.coords;
        self.cell_centres[b.cell] * (y[0] - 1.0)
            + pts[tri[0]] * y[1]
            + pts[tri[1]] * y[2]
            + pts[tri[2]] * y[3]
    }
}

/// One averaged quantity (a volume fraction, a mass-weighted velocity, ...) of value type `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Average<T: FieldValue> {
    kind: AveragingKind,
    /// `basic`: [cells]; `dual`: [cells, points]; `moment`: [mean, x, y, z moments] per cell.
    fields: Vec<Vec<T>>,
    /// `basic`: the cell gradients of the last `average` call.
    grad: Vec<T::Grad>,
}

impl<T: FieldValue> Average<T> {
    /// A zero average on the mesh of `am`.
    pub fn new(am: &AveragingMesh) -> Average<T> {
        let nc = am.cell_volumes.len();
        let np = am.tris.mesh().n_points();
        let fields = match am.kind {
            AveragingKind::Basic => vec![vec![T::zero(); nc]],
            AveragingKind::Dual => vec![vec![T::zero(); nc], vec![T::zero(); np]],
            AveragingKind::Moment => vec![vec![T::zero(); nc]; 4],
        };
        let grad = match am.kind {
            AveragingKind::Basic => vec![T::grad_zero(); nc],
            _ => Vec::new(),
        };
        Average {
            kind: am.kind,
            fields,
            grad,
        }
    }

    /// Sets every value (and `basic`'s gradient) to zero.
    pub fn reset(&mut self) {
        for f in &mut self.fields {
            f.fill(T::zero());
        }
        self.grad.fill(T::grad_zero());
    }

    /// Makes this average a copy of `other` (same method and mesh), reusing its storage.
    pub fn copy_from(&mut self, other: &Average<T>) {
        self.kind = other.kind;
        self.fields.clone_from(&other.fields);
        self.grad.clone_from(&other.grad);
    }

    /// The value arrays (see [`Average`]'s fields).
    pub fn fields(&self) -> &[Vec<T>] {
        &self.fields
    }

    /// The value arrays, to be changed in place (v1912's `FieldField` operations).
    pub fn fields_mut(&mut self) -> &mut [Vec<T>] {
        &mut self.fields
    }

    /// The cell values (v1912's `primitiveField()`: `basic` and `dual` cell values, `moment` means).
    pub fn cell_values(&self) -> &[T] {
        &self.fields[0]
    }

    /// Deposits `value` at the parcel `b` (in its tet).
    #[inline]
    pub fn add(&mut self, am: &AveragingMesh, b: &Bary, value: T) {
        let tri = self.tri_of(am, b);
        self.add_in(am, b, &tri, value);
    }

    /// The tet triangle `add`/`interpolate` read for parcel `b` (`[0; 3]` for `basic`, which
    /// reads none): callers that deposit several values at one parcel look it up once.
    #[inline]
    pub fn tri_of(&self, am: &AveragingMesh, b: &Bary) -> [usize; 3] {
        if self.kind == AveragingKind::Basic {
            [0; 3]
        } else {
            am.tris.tri_of(b)
        }
    }

    /// [`Average::add`] with the parcel's triangle `tri` from [`Average::tri_of`].
    #[inline(always)]
    pub fn add_in(&mut self, am: &AveragingMesh, b: &Bary, tri: &[usize; 3], value: T) {
        self.deposit(am).add(b, tri, value);
    }

    /// A view for a run of deposits (the arrays taken out of the average once, not at every
    /// deposit): [`Deposit::add`] is [`Average::add_in`].
    #[inline(always)]
    pub fn deposit<'a, 'm>(&'a mut self, am: &'a AveragingMesh<'m>) -> Deposit<'a, 'm, T> {
        let mut it = self.fields.iter_mut();
        let mut next = || it.next().map_or(&mut [][..], |v| &mut v[..]);
        let f = [next(), next(), next(), next()];
        Deposit {
            am,
            kind: self.kind,
            cell_volumes: &am.cell_volumes,
            dual_volumes: &am.dual_volumes,
            f,
        }
    }

    /// A view for a run of interpolations: [`Values::at`] is [`Average::interpolate_in`].
    #[inline(always)]
    pub fn values<'a, 'm>(&'a self, am: &'a AveragingMesh<'m>) -> Values<'a, 'm, T> {
        let f = |k: usize| self.fields.get(k).map_or(&[][..], |v| &v[..]);
        Values {
            am,
            kind: self.kind,
            f: [f(0), f(1), f(2), f(3)],
        }
    }

    /// Replaces the average by the cell field `cells` (e.g. a smoothed volume fraction): `basic`
    /// takes the cell values (and their gradient), `dual` the cell values and at each point the
    /// mean of the cells around it weighted by their share of its dual volume. `moment` has no
    /// such form: an error.
    pub fn set_from_cells(&mut self, am: &AveragingMesh, cells: &[T]) -> Result<(), String> {
        if cells.len() != self.fields[0].len() {
            return Err(format!(
                "{} cell values for an average of {} cells",
                cells.len(),
                self.fields[0].len()
            ));
        }
        match self.kind {
            AveragingKind::Basic => {
                self.fields[0].copy_from_slice(cells);
                self.update_grad(am);
            }
            AveragingKind::Dual => {
                self.fields[0].copy_from_slice(cells);
                let pts = &mut self.fields[1];
                pts.fill(T::zero());
                for &(k, c, v) in &am.point_cells {
                    pts[k as usize] += cells[c as usize] * v;
                }
                // The cells on both sides of a cyclic pair, over the synced dual volume.
                am.sync_points(pts);
                for (x, &vd) in pts.iter_mut().zip(&am.dual_volumes) {
                    if vd > 0.0 {
                        *x = x.div_scalar(vd);
                    }
                }
            }
            AveragingKind::Moment => {
                return Err(
                    "averagingMethod moment cannot take a smoothed volume fraction; accepted with \
                     coarse graining: basic, dual"
                        .into(),
                );
            }
        }
        Ok(())
    }

    /// Finishes the deposits (`average()`): `basic` recomputes its gradient, `dual` sums its point
    /// values over cyclic pairs (v1912's `syncDualData`); `moment` has nothing to do on one
    /// processor.
    pub fn average(&mut self, am: &AveragingMesh) {
        match self.kind {
            AveragingKind::Basic => self.update_grad(am),
            AveragingKind::Dual => am.sync_points(&mut self.fields[1]),
            AveragingKind::Moment => {}
        }
    }

    /// Finishes values assigned from other averages value by value (v1912's `operator=`, e.g.
    /// the stress or time-scale average from the volume average): `basic` recomputes its
    /// gradient; nothing is summed over cyclic pairs again (the values already hold both sides').
    pub fn assigned(&mut self, am: &AveragingMesh) {
        if self.kind == AveragingKind::Basic {
            self.update_grad(am);
        }
    }

    /// `average(weight)`: as [`Average::average`], then every array divided by the matching array
    /// of `weight`, bounded below by `SMALL`. For `moment` each moment array is divided by the
    /// weight's moment array (v1912's `FieldField` division): where the weight's linear
    /// extrapolation is not positive the divisor is `SMALL` and the moment becomes very large.
    pub fn average_by(&mut self, am: &AveragingMesh, weight: &Average<f64>) {
        self.average(am);
        for (f, w) in self.fields.iter_mut().zip(&weight.fields) {
            for (v, &wi) in f.iter_mut().zip(w) {
                *v = v.div_scalar(wi.max(SMALL));
            }
        }
    }

    /// [`Average::average_by`] for an average whose values were assigned from summed ones
    /// ([`Average::assigned`] instead of [`Average::average`]): nothing is summed again.
    pub fn assigned_by(&mut self, am: &AveragingMesh, weight: &Average<f64>) {
        self.assigned(am);
        for (f, w) in self.fields.iter_mut().zip(&weight.fields) {
            for (v, &wi) in f.iter_mut().zip(w) {
                *v = v.div_scalar(wi.max(SMALL));
            }
        }
    }

    /// Divides every array by the matching array of `other`, with no bound (v1912's `FieldField`
    /// `/=`, e.g. `rhoAverage /= massAverage`).
    pub fn div_assign(&mut self, other: &Average<f64>) {
        for (f, w) in self.fields.iter_mut().zip(&other.fields) {
            for (v, &wi) in f.iter_mut().zip(w) {
                *v = v.div_scalar(wi);
            }
        }
    }

    /// The average at the parcel `b`.
    #[inline]
    pub fn interpolate(&self, am: &AveragingMesh, b: &Bary) -> T {
        let tri = self.tri_of(am, b);
        self.interpolate_in(am, b, &tri)
    }

    /// [`Average::interpolate`] with the parcel's triangle `tri` from [`Average::tri_of`].
    #[inline(always)]
    pub fn interpolate_in(&self, am: &AveragingMesh, b: &Bary, tri: &[usize; 3]) -> T {
        self.values(am).at(b, tri)
    }

    /// The gradient of the average at the parcel `b` (value units per m).
    #[inline]
    pub fn interpolate_grad(&self, am: &AveragingMesh, b: &Bary) -> T::Grad {
        let c = b.cell;
        match self.kind {
            AveragingKind::Basic => self.grad[c],
            AveragingKind::Dual => {
                let tri = am.tris.tri_of(b);
                let pts = &am.tris.mesh().points;
                let cc = am.cell_centres[c];
                let t = inv(&rows(pts[tri[0]] - cc, pts[tri[1]] - cc, pts[tri[2]] - cc));
                // Minus the columns of T summed: the gradient's cell-value coefficient.
                let col = |j: usize| Vector3::new(t[(0, j)], t[(1, j)], t[(2, j)]);
                let tv = -col(0) - col(1) - col(2);
                let d = &self.fields[1];
                let s = T::grad_rows(d[tri[0]], d[tri[1]], d[tri[2]]);
                T::tensor_dot_grad(&t, &s) + T::outer(&tv, self.fields[0][c])
            }
            AveragingKind::Moment => self.moment_rows(c) / am.scale[c],
        }
    }

    /// `moment`: the gradient-like rows `(data_x - data, data_y - data, data_z - data)` of cell `c`.
    #[inline]
    fn moment_rows(&self, c: usize) -> T::Grad {
        let d = self.fields[0][c];
        T::grad_rows(
            self.fields[1][c] - d,
            self.fields[2][c] - d,
            self.fields[3][c] - d,
        )
    }

    /// `basic`'s Gauss linear gradient of the cell values with zero-gradient boundaries.
    fn update_grad(&mut self, am: &AveragingMesh) {
        let mesh = am.tris.mesh();
        let data = &self.fields[0];
        let g = &mut self.grad;
        g.fill(T::grad_zero());
        for (f, &w) in am.weights.iter().enumerate() {
            let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
            let vf = (data[o] - data[n]) * w + data[n];
            let sv = T::outer(&am.face_areas[f], vf);
            g[o] += sv;
            g[n] -= sv;
        }
        for &(f, c, rule) in &am.boundary {
            let v = data[c];
            let vf = match rule {
                FaceRule::Cell => v,
                FaceRule::Reflect(t) => (v + v.transform(&t)) / 2.0,
                FaceRule::Rotate(t) => v.transform(&t),
                FaceRule::Coupled(w, n) => v * w + data[n] * (1.0 - w),
            };
            g[c] += T::outer(&am.face_areas[f], vf);
        }
        for (gc, &v) in g.iter_mut().zip(&am.cell_volumes) {
            *gc /= v;
        }
    }
}

/// An [`Average`]'s arrays borrowed for a run of deposits ([`Average::deposit`]).
pub struct Deposit<'a, 'm, T: FieldValue> {
    am: &'a AveragingMesh<'m>,
    kind: AveragingKind,
    cell_volumes: &'a [f64],
    dual_volumes: &'a [f64],
    /// The average's value arrays (unused ones empty).
    f: [&'a mut [T]; 4],
}

impl<T: FieldValue> Deposit<'_, '_, T> {
    /// Deposits `value` at the parcel `b` with its tet triangle `tri` ([`Average::add_in`]).
    #[inline(always)]
    pub fn add(&mut self, b: &Bary, tri: &[usize; 3], value: T) {
        let c = b.cell;
        match self.kind {
            AveragingKind::Basic => {
                self.f[0][c] += value / self.cell_volumes[c];
            }
            AveragingKind::Dual => {
                let y = &b.coords;
                self.f[0][c] += value * y[0] / (0.25 * self.cell_volumes[c]);
                for k in 0..3 {
                    let p = tri[k];
                    self.f[1][p] += value * y[k + 1] / (0.25 * self.dual_volumes[p]);
                }
            }
            AveragingKind::Moment => {
                let am = self.am;
                let delta = am.delta(b, tri);
                let v = value / self.cell_volumes[c];
                // v * delta / scale: OpenFOAM's Type * vector product.
                let m = T::times_vector(v, &delta) / am.scale[c];
                let dv = T::tensor_dot_grad(&am.transform[c], &m);
                self.f[0][c] += v;
                for i in 0..3 {
                    self.f[i + 1][c] += v + T::grad_row(&dv, i);
                }
            }
        }
    }
}

/// An [`Average`]'s arrays borrowed for a run of interpolations ([`Average::values`]).
pub struct Values<'a, 'm, T: FieldValue> {
    am: &'a AveragingMesh<'m>,
    kind: AveragingKind,
    /// The average's value arrays (unused ones empty).
    f: [&'a [T]; 4],
}

impl<T: FieldValue> Values<'_, '_, T> {
    /// The average at the parcel `b` with its tet triangle `tri` ([`Average::interpolate_in`]).
    #[inline(always)]
    pub fn at(&self, b: &Bary, tri: &[usize; 3]) -> T {
        let c = b.cell;
        match self.kind {
            AveragingKind::Basic => self.f[0][c],
            AveragingKind::Dual => {
                let y = &b.coords;
                let d = self.f[1];
                self.f[0][c] * y[0] + d[tri[0]] * y[1] + d[tri[1]] * y[2] + d[tri[2]] * y[3]
            }
            AveragingKind::Moment => {
                let am = self.am;
                let delta = am.delta(b, tri);
                let d = self.f[0][c];
                let g = T::grad_rows(self.f[1][c] - d, self.f[2][c] - d, self.f[3][c] - d);
                d + T::grad_dot(&g, &(delta / am.scale[c]))
            }
        }
    }
}

/// Resets `out`, deposits `values[i]` at `parcels[i]` in order, then calls [`Average::average`].
pub fn deposit_all<T: FieldValue>(
    am: &AveragingMesh,
    parcels: &[Bary],
    values: &[T],
    out: &mut Average<T>,
) {
    out.reset();
    for (b, &v) in parcels.iter().zip(values) {
        out.add(am, b, v);
    }
    out.average(am);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::parse_str;

    #[test]
    fn inverses() {
        let s = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let e = (inv_symm(&s) * s - Matrix3::identity()).abs().max();
        assert!(e < 1e-15, "{e}");
        let t = Matrix3::new(1.0, 2.0, 0.0, 0.5, 3.0, 1.0, -1.0, 0.2, 2.0);
        let e = (inv(&t) * t - Matrix3::identity()).abs().max();
        assert!(e < 1e-15, "{e}");
    }

    #[test]
    fn linear_weight_of_a_graded_pair() {
        // Face at x = 1 between centres at 0.5 and 2: the owner's share is 1 / 1.5.
        let w = linear_weight(
            &Vector3::new(2.0, 0.0, 0.0),
            &Vector3::new(1.0, 0.3, 0.0),
            &Vector3::new(0.5, 0.3, 0.0),
            &Vector3::new(2.0, 0.3, 0.0),
        );
        assert_eq!(w, 1.0 / 1.5);
    }

    #[test]
    fn reader() {
        let ok = parse_str("solution { averagingMethod moment; }", None).expect("parse");
        let k = AveragingKind::read(ok.body.dict("solution").expect("d")).expect("read");
        assert_eq!(k, AveragingKind::Moment);
        for (src, want) in [
            ("solution { }", "needs `averagingMethod`"),
            (
                "solution { averagingMethod tri; }",
                "unknown averagingMethod 'tri'",
            ),
        ] {
            let f = parse_str(src, None).expect("parse");
            let e = AveragingKind::read(f.body.dict("solution").expect("d"))
                .expect_err(src)
                .to_string();
            assert!(e.contains(want) && e.contains("basic, dual, moment"), "{e}");
        }
    }
}
