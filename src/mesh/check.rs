//! A `checkMesh`-like report: statistics, cell shapes, patches and OpenFOAM's geometric checks with its
//! thresholds (v1912 `primitiveMeshCheck`): closedness 1e-6, aspect ratio 1000, non-orthogonality
//! 70 degrees (a warning; >= 90 degrees fails), skewness 4, positive face areas, volumes and pyramids.

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::Vector3;

use super::addressing::cell_faces;
use super::geometry::Geometry;
use super::polymesh::PolyMesh;
use crate::constants::{ROOTVSMALL, SMALL, VSMALL};

/// checkMesh's `closedThreshold_`.
pub const CLOSED_THRESHOLD: f64 = 1.0e-6;
/// checkMesh's `aspectThreshold_`.
pub const ASPECT_THRESHOLD: f64 = 1000.0;
/// checkMesh's `nonOrthThreshold_` (degrees).
pub const NON_ORTH_THRESHOLD: f64 = 70.0;
/// checkMesh's `skewThreshold_`.
pub const SKEW_THRESHOLD: f64 = 4.0;

/// Counts of cells by shape, as checkMesh's shape matchers count them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ShapeCounts {
    /// 6 quadrilateral faces, 8 points.
    pub hex: usize,
    /// 2 triangles and 3 quadrilaterals, 6 points.
    pub prism: usize,
    /// 2 triangles and 4 quadrilaterals, 7 points (a hex with one collapsed edge).
    pub wedge: usize,
    /// 1 quadrilateral and 4 triangles, 5 points.
    pub pyramid: usize,
    /// 2 triangles and 2 quadrilaterals, 5 points.
    pub tet_wedge: usize,
    /// 4 triangles, 4 points.
    pub tet: usize,
    /// Anything else.
    pub polyhedra: usize,
    /// Polyhedra by number of faces.
    pub polyhedra_by_faces: BTreeMap<usize, usize>,
}

/// One patch row of the report.
#[derive(Clone, Debug)]
pub struct PatchRow {
    /// Patch name.
    pub name: String,
    /// Number of faces.
    pub faces: usize,
    /// Number of distinct points.
    pub points: usize,
}

/// The result of [`check`].
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// Number of points.
    pub n_points: usize,
    /// Number of faces.
    pub n_faces: usize,
    /// Number of internal faces.
    pub n_internal_faces: usize,
    /// Number of cells.
    pub n_cells: usize,
    /// Average number of faces per cell.
    pub faces_per_cell: f64,
    /// Points used by no face.
    pub n_unused_points: usize,
    /// Faces that repeat a point.
    pub n_bad_face_vertices: usize,
    /// Internal faces out of OpenFOAM's upper-triangular order (owner < neighbour, and each cell's
    /// faces ordered by the neighbouring cell).
    pub n_upper_errors: usize,
    /// Boundary patches.
    pub patches: Vec<PatchRow>,
    /// Cell shapes.
    pub shapes: ShapeCounts,
    /// Bounding box lower corner (m).
    pub bb_min: Vector3<f64>,
    /// Bounding box upper corner (m).
    pub bb_max: Vector3<f64>,
    /// Geometric directions: +1 active, -1 knocked out by empty or wedge patches.
    pub geometric_d: [i32; 3],
    /// Solution directions: +1 active, -1 knocked out by empty patches.
    pub solution_d: [i32; 3],
    /// Sum of boundary area vectors over the sum of their magnitudes.
    pub boundary_openness: Vector3<f64>,
    /// Largest cell openness: per component |sum of face area vectors| / sum of |components|.
    pub max_cell_openness: f64,
    /// Cells with openness above [`CLOSED_THRESHOLD`].
    pub n_open_cells: usize,
    /// Largest aspect ratio.
    pub max_aspect_ratio: f64,
    /// Cells with aspect ratio above [`ASPECT_THRESHOLD`].
    pub n_high_aspect: usize,
    /// Smallest face area (m^2).
    pub min_face_area: f64,
    /// Largest face area (m^2).
    pub max_face_area: f64,
    /// Smallest cell volume (m^3).
    pub min_volume: f64,
    /// Largest cell volume (m^3).
    pub max_volume: f64,
    /// Sum of cell volumes (m^3).
    pub total_volume: f64,
    /// Largest non-orthogonality (degrees).
    pub max_non_orth: f64,
    /// Average non-orthogonality (degrees), from the average cosine as checkMesh does.
    pub avg_non_orth: f64,
    /// Faces above [`NON_ORTH_THRESHOLD`] but below 90 degrees.
    pub n_severe_non_orth: usize,
    /// Faces at or above 90 degrees.
    pub n_error_non_orth: usize,
    /// Faces with a wrong-signed pyramid volume.
    pub n_bad_pyramids: usize,
    /// Largest skewness.
    pub max_skewness: f64,
    /// Faces with skewness above [`SKEW_THRESHOLD`].
    pub n_skew: usize,
    /// Number of failed checks.
    pub n_failed: usize,
}

impl CheckReport {
    /// True when every check passed ("Mesh OK.").
    pub fn ok(&self) -> bool {
        self.n_failed == 0
    }
}

fn classify(mesh: &PolyMesh, faces: &[usize], seen: &mut [usize], stamp: usize) -> Option<u8> {
    let mut tris = 0;
    let mut quads = 0;
    let mut npts = 0;
    for &f in faces {
        let pts = mesh.faces.get(f);
        match pts.len() {
            3 => tris += 1,
            4 => quads += 1,
            _ => return None,
        }
        for &p in pts {
            if seen[p] != stamp {
                seen[p] = stamp;
                npts += 1;
            }
        }
    }
    // (triangles, quadrilaterals, points) identify OpenFOAM's shape models on valid cells.
    match (tris, quads, npts) {
        (0, 6, 8) => Some(0),
        (2, 3, 6) => Some(1),
        (2, 4, 7) => Some(2),
        (4, 1, 5) => Some(3),
        (2, 2, 5) => Some(4),
        (4, 0, 4) => Some(5),
        _ => None,
    }
}

/// Internal faces breaking the upper-triangular order: owner >= neighbour, or, within a cell, face labels
/// not increasing when its internal faces are sorted by the cell on the other side.
fn upper_triangular_errors(mesh: &PolyMesh, cf: &super::polymesh::CompactLists) -> usize {
    let ni = mesh.n_internal_faces();
    let mut bad: Vec<bool> = (0..ni)
        .map(|f| mesh.owner[f] >= mesh.neighbour[f])
        .collect();
    let mut nbr: Vec<(usize, usize)> = Vec::new();
    for c in 0..cf.len() {
        nbr.clear();
        for &f in cf.get(c) {
            if f < ni {
                let other = if mesh.owner[f] == c {
                    mesh.neighbour[f]
                } else {
                    mesh.owner[f]
                };
                nbr.push((other, f));
            }
        }
        nbr.sort();
        for w in nbr.windows(2) {
            if w[1].1 <= w[0].1 {
                bad[w[1].1] = true;
            }
        }
    }
    bad.iter().filter(|b| **b).count()
}

/// Whether a patch of type `kind` is coupled (cyclic, processor): checkMesh leaves it out of the
/// boundary checks, and a `localInteraction` list need not name it.
pub fn is_coupled(kind: &str) -> bool {
    matches!(
        kind,
        "cyclic" | "cyclicAMI" | "cyclicACMI" | "cyclicSlip" | "processor" | "processorCyclic"
    )
}

/// Face pyramids: the owner's apex must be behind face `f`, the neighbour's in front. Returns the
/// cell whose pyramid on `f` is inverted (the owner's first), if any.
fn inverted_pyramid(mesh: &PolyMesh, geom: &Geometry, f: usize) -> Option<usize> {
    let s = geom.face_areas[f];
    let fc = geom.face_centres[f];
    let own = mesh.owner[f];
    if s.dot(&(fc - geom.cell_centres[own])) / 3.0 < -SMALL {
        return Some(own);
    }
    let nei = *mesh.neighbour.get(f)?;
    (s.dot(&(geom.cell_centres[nei] - fc)) / 3.0 < -SMALL).then_some(nei)
}

/// Refuses a mesh that checkMesh fails as inverted before a run takes a step: a cell of zero or
/// negative volume ("Zero or negative cell volume detected"), or a face whose pyramid on a cell is
/// inverted ("Error in face pyramids: N faces are incorrectly oriented"). The error names the first
/// such cell, its centre, and how many cells or faces fail.
pub fn refuse_inverted(mesh: &PolyMesh, geom: &Geometry) -> Result<(), String> {
    let bad_cells: Vec<usize> = (0..mesh.n_cells())
        .filter(|&c| geom.cell_volumes[c] < VSMALL || geom.cell_volumes[c].is_nan())
        .collect();
    if let Some(&c) = bad_cells.first() {
        return Err(format!(
            "cell {c} (centre {}) has volume {}: {} cell(s) of zero or negative volume (checkMesh: \
             \"***Zero or negative cell volume detected\"); an inverted mesh is refused before the \
             first step",
            fmt_v(&geom.cell_centres[c]),
            fmt_g(geom.cell_volumes[c]),
            bad_cells.len()
        ));
    }
    let bad_faces: Vec<(usize, usize)> = (0..mesh.n_faces())
        .filter_map(|f| inverted_pyramid(mesh, geom, f).map(|c| (f, c)))
        .collect();
    if let Some(&(f, c)) = bad_faces.first() {
        return Err(format!(
            "cell {c} (centre {}): the pyramid of face {f} is inverted, {} face(s) in all \
             (checkMesh: \"***Error in face pyramids: {} faces are incorrectly oriented\"); an \
             inverted mesh is refused before the first step",
            fmt_v(&geom.cell_centres[c]),
            bad_faces.len(),
            bad_faces.len()
        ));
    }
    Ok(())
}

/// Runs the checks on `mesh` with its geometry.
pub fn check(mesh: &PolyMesh, geom: &Geometry) -> CheckReport {
    let nc = mesh.n_cells();
    let nf = mesh.n_faces();
    let ni = mesh.n_internal_faces();
    let cf = cell_faces(mesh);

    // Shapes.
    let mut shapes = ShapeCounts::default();
    let mut seen = vec![usize::MAX; mesh.n_points()];
    for c in 0..nc {
        match classify(mesh, cf.get(c), &mut seen, c) {
            Some(0) => shapes.hex += 1,
            Some(1) => shapes.prism += 1,
            Some(2) => shapes.wedge += 1,
            Some(3) => shapes.pyramid += 1,
            Some(4) => shapes.tet_wedge += 1,
            Some(5) => shapes.tet += 1,
            _ => {
                shapes.polyhedra += 1;
                *shapes
                    .polyhedra_by_faces
                    .entry(cf.get(c).len())
                    .or_default() += 1;
            }
        }
    }

    // Patches.
    let mut seen = vec![usize::MAX; mesh.n_points()];
    let patches = mesh
        .patches
        .iter()
        .enumerate()
        .map(|(pi, p)| {
            let mut n = 0;
            for f in p.start..p.start + p.size {
                for &q in mesh.faces.get(f) {
                    if seen[q] != pi {
                        seen[q] = pi;
                        n += 1;
                    }
                }
            }
            PatchRow {
                name: p.name.clone(),
                faces: p.size,
                points: n,
            }
        })
        .collect();

    let (mut bb_min, mut bb_max) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for p in &mesh.points {
        bb_min = bb_min.inf(p);
        bb_max = bb_max.sup(p);
    }
    if mesh.points.is_empty() {
        bb_min = Vector3::zeros();
        bb_max = Vector3::zeros();
    }

    // Directions knocked out by empty and wedge patches (polyMesh::calcDirections).
    let mut solution_d = [1i32; 3];
    let mut empty_dir = Vector3::zeros();
    let mut n_empty = 0;
    let mut wedge_dir = Vector3::<f64>::zeros();
    let mut n_wedge = 0;
    for p in &mesh.patches {
        let range = p.start..p.start + p.size;
        if p.kind == "empty" {
            n_empty += 1;
            for f in range {
                empty_dir += geom.face_areas[f].abs();
            }
        } else if p.kind == "wedge" {
            n_wedge += 1;
            let mut n = Vector3::zeros();
            for f in range.clone() {
                n += geom.face_areas[f] / (geom.face_mag_areas[f] + VSMALL);
            }
            let n = n / (n.norm() + VSMALL);
            // OpenFOAM's wedge centre normal keeps only the dominant direction.
            let cn = n.map(|x| x.signum() * (x.abs().max(0.5) - 0.5));
            wedge_dir += (cn / (cn.norm() + VSMALL)).abs();
        }
    }
    if n_empty > 0 {
        let e = empty_dir / empty_dir.norm();
        for d in 0..3 {
            if e[d] > 1e-6 {
                solution_d[d] = -1;
            }
        }
    }
    let mut geometric_d = solution_d;
    if n_wedge > 0 {
        let w = wedge_dir / wedge_dir.norm();
        for d in 0..3 {
            if w[d] > 1e-6 {
                geometric_d[d] = -1;
            }
        }
    }
    let n_dims = geometric_d.iter().filter(|&&d| d == 1).count();

    let mut n_failed = 0;

    // Topology: every point used, no repeated point in a face, faces in upper-triangular order.
    let mut used = vec![false; mesh.n_points()];
    let mut n_bad_face_vertices = 0;
    for f in mesh.faces.iter() {
        let mut bad = false;
        for (k, &p) in f.iter().enumerate() {
            used[p] = true;
            bad |= f[..k].contains(&p);
        }
        if bad {
            n_bad_face_vertices += 1;
        }
    }
    let n_unused_points = used.iter().filter(|u| !**u).count();
    let n_upper_errors = upper_triangular_errors(mesh, &cf);
    n_failed += usize::from(n_unused_points > 0)
        + usize::from(n_bad_face_vertices > 0)
        + usize::from(n_upper_errors > 0);

    // Boundary openness (coupled faces excluded).
    let mut sum_closed = Vector3::zeros();
    let mut sum_mag = 0.0;
    for p in mesh.patches.iter().filter(|p| !is_coupled(&p.kind)) {
        for f in p.start..p.start + p.size {
            sum_closed += geom.face_areas[f];
            sum_mag += geom.face_mag_areas[f];
        }
    }
    let boundary_openness = sum_closed / (sum_mag + VSMALL);
    if boundary_openness.abs().max() > CLOSED_THRESHOLD {
        n_failed += 1;
    }

    // Cell openness and aspect ratio.
    let mut sum_c = vec![Vector3::<f64>::zeros(); nc];
    let mut sum_m = vec![Vector3::<f64>::zeros(); nc];
    // Owner faces, then neighbour faces: OpenFOAM's summation order, so round-off matches too.
    for (f, &o) in mesh.owner.iter().enumerate() {
        sum_c[o] += geom.face_areas[f];
        sum_m[o] += geom.face_areas[f].abs();
    }
    for (f, &n) in mesh.neighbour.iter().enumerate() {
        sum_c[n] -= geom.face_areas[f];
        sum_m[n] += geom.face_areas[f].abs();
    }
    let mut max_cell_openness: f64 = 0.0;
    let mut n_open_cells = 0;
    let mut max_aspect_ratio: f64 = 0.0;
    let mut n_high_aspect = 0;
    for c in 0..nc {
        let mut open: f64 = 0.0;
        for d in 0..3 {
            open = open.max(sum_c[c][d].abs() / (sum_m[c][d] + ROOTVSMALL));
        }
        max_cell_openness = max_cell_openness.max(open);
        if open > CLOSED_THRESHOLD {
            n_open_cells += 1;
        }
        let (mut mn, mut mx) = (f64::MAX, f64::MIN);
        for d in 0..3 {
            if geometric_d[d] == 1 {
                mn = mn.min(sum_m[c][d]);
                mx = mx.max(sum_m[c][d]);
            }
        }
        let mut ar = if n_dims > 0 {
            mx / (mn + ROOTVSMALL)
        } else {
            1.0
        };
        if n_dims == 3 {
            let v = geom.cell_volumes[c].max(ROOTVSMALL);
            ar = ar.max(sum_m[c].sum() / 6.0 / v.powf(2.0 / 3.0));
        }
        max_aspect_ratio = max_aspect_ratio.max(ar);
        if ar > ASPECT_THRESHOLD {
            n_high_aspect += 1;
        }
    }
    if n_open_cells > 0 || n_high_aspect > 0 {
        n_failed += 1;
    }

    // Face areas and volumes.
    let min_face_area = geom.face_mag_areas.iter().copied().fold(f64::MAX, f64::min);
    let max_face_area = geom.face_mag_areas.iter().copied().fold(0.0, f64::max);
    if nf > 0 && min_face_area < VSMALL {
        n_failed += 1;
    }
    let min_volume = geom.cell_volumes.iter().copied().fold(f64::MAX, f64::min);
    let max_volume = geom.cell_volumes.iter().copied().fold(f64::MIN, f64::max);
    let total_volume: f64 = geom.cell_volumes.iter().sum();
    if nc > 0 && min_volume < VSMALL {
        n_failed += 1;
    }

    // Non-orthogonality of internal faces.
    let severe = NON_ORTH_THRESHOLD.to_radians().cos();
    let mut min_cos: f64 = 1.0;
    let mut sum_cos = 0.0;
    let mut n_severe_non_orth = 0;
    let mut n_error_non_orth = 0;
    for f in 0..ni {
        let d = geom.cell_centres[mesh.neighbour[f]] - geom.cell_centres[mesh.owner[f]];
        let s = geom.face_areas[f];
        let cos = d.dot(&s) / (d.norm() * s.norm() + VSMALL);
        if cos < severe {
            if cos > SMALL {
                n_severe_non_orth += 1;
            } else {
                n_error_non_orth += 1;
            }
        }
        min_cos = min_cos.min(cos);
        sum_cos += cos;
    }
    let deg = |c: f64| c.clamp(-1.0, 1.0).acos().to_degrees();
    let max_non_orth = if ni > 0 { deg(min_cos) } else { 0.0 };
    let avg_non_orth = if ni > 0 {
        deg(sum_cos / ni as f64)
    } else {
        0.0
    };
    if n_error_non_orth > 0 {
        n_failed += 1;
    }

    let n_bad_pyramids = (0..nf)
        .filter(|&f| inverted_pyramid(mesh, geom, f).is_some())
        .count();
    if n_bad_pyramids > 0 {
        n_failed += 1;
    }

    // Skewness.
    let mut max_skewness: f64 = 0.0;
    let mut n_skew = 0;
    for f in 0..nf {
        let s = geom.face_areas[f];
        let fc = geom.face_centres[f];
        let co = geom.cell_centres[mesh.owner[f]];
        let cpf = fc - co;
        let d = if f < ni {
            geom.cell_centres[mesh.neighbour[f]] - co
        } else {
            let n = s / (s.norm() + ROOTVSMALL);
            n * n.dot(&cpf)
        };
        let sv = cpf - (s.dot(&cpf) / (s.dot(&d) + ROOTVSMALL)) * d;
        let sv_hat = sv / (sv.norm() + ROOTVSMALL);
        // Boundary faces measure against a mirror cell: half the distance, so twice the floor.
        let floor = if f < ni { 0.2 } else { 0.4 };
        let mut fd = floor * d.norm() + ROOTVSMALL;
        for &p in mesh.faces.get(f) {
            fd = fd.max(sv_hat.dot(&(mesh.points[p] - fc)).abs());
        }
        let skew = sv.norm() / fd;
        max_skewness = max_skewness.max(skew);
        if skew > SKEW_THRESHOLD {
            n_skew += 1;
        }
    }
    if n_skew > 0 {
        n_failed += 1;
    }

    CheckReport {
        n_points: mesh.n_points(),
        n_faces: nf,
        n_internal_faces: ni,
        n_cells: nc,
        n_unused_points,
        n_bad_face_vertices,
        n_upper_errors,
        faces_per_cell: if nc > 0 {
            (2 * ni + (nf - ni)) as f64 / nc as f64
        } else {
            0.0
        },
        patches,
        shapes,
        bb_min,
        bb_max,
        geometric_d,
        solution_d,
        boundary_openness,
        max_cell_openness,
        n_open_cells,
        max_aspect_ratio,
        n_high_aspect,
        min_face_area: if nf > 0 { min_face_area } else { 0.0 },
        max_face_area,
        min_volume: if nc > 0 { min_volume } else { 0.0 },
        max_volume: if nc > 0 { max_volume } else { 0.0 },
        total_volume,
        max_non_orth,
        avg_non_orth,
        n_severe_non_orth,
        n_error_non_orth,
        n_bad_pyramids,
        max_skewness,
        n_skew,
        n_failed,
    }
}

/// A number as C++ streams print it by default (6 significant digits, `%g` style).
pub fn fmt_g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    // Rounding to 6 digits may carry into the next decade (999999.5 -> 1e+06).
    let r: f64 = format!("{:.5e}", x).parse().unwrap_or(x);
    let e = if r.abs() >= 10f64.powi(e + 1) {
        e + 1
    } else {
        e
    };
    if !(-4..6).contains(&e) {
        let s = format!("{:.5e}", x);
        let (m, ex) = s.split_once('e').unwrap_or((&s, "0"));
        let m = trim_zeros(m);
        let ex: i32 = ex.parse().unwrap_or(0);
        let sign = if ex < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", ex.abs())
    } else {
        let decimals = (5 - e).max(0) as usize;
        trim_zeros(&format!("{:.*}", decimals, x))
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

fn fmt_v(v: &Vector3<f64>) -> String {
    format!("({} {} {})", fmt_g(v.x), fmt_g(v.y), fmt_g(v.z))
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Mesh stats")?;
        writeln!(f, "    points:           {}", self.n_points)?;
        writeln!(f, "    faces:            {}", self.n_faces)?;
        writeln!(f, "    internal faces:   {}", self.n_internal_faces)?;
        writeln!(f, "    cells:            {}", self.n_cells)?;
        writeln!(f, "    faces per cell:   {}", fmt_g(self.faces_per_cell))?;
        writeln!(f, "    boundary patches: {}", self.patches.len())?;
        writeln!(f)?;
        let s = &self.shapes;
        writeln!(f, "Overall number of cells of each type:")?;
        writeln!(f, "    hexahedra:     {}", s.hex)?;
        writeln!(f, "    prisms:        {}", s.prism)?;
        writeln!(f, "    wedges:        {}", s.wedge)?;
        writeln!(f, "    pyramids:      {}", s.pyramid)?;
        writeln!(f, "    tet wedges:    {}", s.tet_wedge)?;
        writeln!(f, "    tetrahedra:    {}", s.tet)?;
        writeln!(f, "    polyhedra:     {}", s.polyhedra)?;
        if !s.polyhedra_by_faces.is_empty() {
            writeln!(f, "    Breakdown of polyhedra by number of faces:")?;
            writeln!(f, "        faces   number of cells")?;
            for (k, v) in &s.polyhedra_by_faces {
                writeln!(f, "        {k:>5}   {v}")?;
            }
        }
        writeln!(f)?;
        writeln!(f, "Checking topology...")?;
        if self.n_unused_points > 0 {
            writeln!(
                f,
                " ***Unused points found in the mesh, number unused by faces: {}",
                self.n_unused_points
            )?;
        } else {
            writeln!(f, "    Point usage OK.")?;
        }
        if self.n_upper_errors > 0 {
            writeln!(
                f,
                " ***Faces not in upper triangular order: {}",
                self.n_upper_errors
            )?;
        } else {
            writeln!(f, "    Upper triangular ordering OK.")?;
        }
        if self.n_bad_face_vertices > 0 {
            writeln!(
                f,
                " ***Faces with repeated points: {}",
                self.n_bad_face_vertices
            )?;
        } else {
            writeln!(f, "    Face vertices OK.")?;
        }
        writeln!(f)?;
        writeln!(f, "Checking patch topology...")?;
        writeln!(f, "    {:<20}{:<9}{:<9}", "Patch", "Faces", "Points")?;
        for p in &self.patches {
            writeln!(f, "    {:<20}{:<9}{:<9}", p.name, p.faces, p.points)?;
        }
        writeln!(f)?;
        writeln!(f, "Checking geometry...")?;
        writeln!(
            f,
            "    Overall domain bounding box {} {}",
            fmt_v(&self.bb_min),
            fmt_v(&self.bb_max)
        )?;
        let dirs = |d: &[i32; 3]| {
            (
                d.iter().filter(|&&x| x == 1).count(),
                d.map(|x| (x + 1) / 2),
            )
        };
        let (ng, g) = dirs(&self.geometric_d);
        let (ns, sd) = dirs(&self.solution_d);
        writeln!(
            f,
            "    Mesh has {ng} geometric (non-empty/wedge) directions ({} {} {})",
            g[0], g[1], g[2]
        )?;
        writeln!(
            f,
            "    Mesh has {ns} solution (non-empty) directions ({} {} {})",
            sd[0], sd[1], sd[2]
        )?;
        let ok = |bad: bool| if bad { "" } else { " OK." };
        let bo_bad = self.boundary_openness.abs().max() > CLOSED_THRESHOLD;
        if bo_bad {
            writeln!(
                f,
                " ***Boundary openness {} possible hole in boundary description.",
                fmt_v(&self.boundary_openness)
            )?;
        } else {
            writeln!(
                f,
                "    Boundary openness {} OK.",
                fmt_v(&self.boundary_openness)
            )?;
        }
        if self.n_open_cells > 0 {
            writeln!(
                f,
                " ***Open cells found, max cell openness: {}, number of open cells {}",
                fmt_g(self.max_cell_openness),
                self.n_open_cells
            )?;
        } else {
            writeln!(
                f,
                "    Max cell openness = {} OK.",
                fmt_g(self.max_cell_openness)
            )?;
        }
        if self.n_high_aspect > 0 {
            writeln!(
                f,
                " ***High aspect ratio cells found, Max aspect ratio: {}, number of cells {}",
                fmt_g(self.max_aspect_ratio),
                self.n_high_aspect
            )?;
        } else {
            writeln!(
                f,
                "    Max aspect ratio = {} OK.",
                fmt_g(self.max_aspect_ratio)
            )?;
        }
        let area_bad = self.n_faces > 0 && self.min_face_area < VSMALL;
        writeln!(
            f,
            "{}Minimum face area = {}. Maximum face area = {}.  Face area magnitudes{}",
            if area_bad { " ***" } else { "    " },
            fmt_g(self.min_face_area),
            fmt_g(self.max_face_area),
            if area_bad { " not positive." } else { " OK." }
        )?;
        let vol_bad = self.n_cells > 0 && self.min_volume < VSMALL;
        writeln!(
            f,
            "{}Min volume = {}. Max volume = {}.  Total volume = {}.  Cell volumes{}",
            if vol_bad { " ***" } else { "    " },
            fmt_g(self.min_volume),
            fmt_g(self.max_volume),
            fmt_g(self.total_volume),
            if vol_bad { " not positive." } else { " OK." }
        )?;
        writeln!(
            f,
            "    Mesh non-orthogonality Max: {} average: {}",
            fmt_g(self.max_non_orth),
            fmt_g(self.avg_non_orth)
        )?;
        if self.n_severe_non_orth > 0 {
            writeln!(
                f,
                "   *Number of severely non-orthogonal (> {} degrees) faces: {}.",
                fmt_g(NON_ORTH_THRESHOLD),
                self.n_severe_non_orth
            )?;
        }
        if self.n_error_non_orth > 0 {
            writeln!(
                f,
                " ***Number of non-orthogonality errors: {}.",
                self.n_error_non_orth
            )?;
        } else {
            writeln!(f, "    Non-orthogonality check OK.")?;
        }
        if self.n_bad_pyramids > 0 {
            writeln!(
                f,
                " ***Error in face pyramids: {} faces are incorrectly oriented.",
                self.n_bad_pyramids
            )?;
        } else {
            writeln!(f, "    Face pyramids OK.")?;
        }
        if self.n_skew > 0 {
            writeln!(
                f,
                " ***Max skewness = {}, {} highly skew faces detected which may impair the \
                 quality of the results",
                fmt_g(self.max_skewness),
                self.n_skew
            )?;
        } else {
            writeln!(
                f,
                "    Max skewness = {}{}",
                fmt_g(self.max_skewness),
                ok(false)
            )?;
        }
        writeln!(f)?;
        if self.ok() {
            writeln!(f, "Mesh OK.")
        } else {
            writeln!(f, "Failed {} mesh checks.", self.n_failed)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::geometry::tests::box_mesh;

    #[test]
    fn g_format() {
        assert_eq!(fmt_g(6.0), "6");
        assert_eq!(fmt_g(2.5e-5), "2.5e-05");
        assert_eq!(fmt_g(1.35525e-16), "1.35525e-16");
        assert_eq!(fmt_g(0.0001), "0.0001");
        assert_eq!(fmt_g(0.1), "0.1");
        assert_eq!(fmt_g(123456789.0), "1.23457e+08");
        assert_eq!(fmt_g(-8.47033e-18), "-8.47033e-18");
        assert_eq!(fmt_g(4.1), "4.1");
    }

    #[test]
    fn box_is_ok() {
        let m = box_mesh([3, 2, 2], [3.0, 2.0, 1.0]);
        let g = Geometry::new(&m);
        let r = check(&m, &g);
        assert!(r.ok(), "{r}");
        assert_eq!(r.shapes.hex, 12);
        assert_eq!(r.n_cells, 12);
        assert_eq!(r.faces_per_cell, 6.0);
        assert_eq!(r.min_volume, 0.5);
        assert_eq!(r.max_non_orth, 0.0);
        // Cells are 1 x 1 x 0.5: the x and y faces have area 0.5, the z faces 1.
        assert_eq!(r.max_aspect_ratio, 2.0);
        // 4 x 3 x 3 points, of which the 2 with i in 1..3, j = 1, k = 1 are interior.
        assert_eq!(r.patches[0].points, 36 - 2);
        let text = r.to_string();
        assert!(text.contains("    hexahedra:     12\n"), "{text}");
        assert!(text.ends_with("Mesh OK.\n"), "{text}");
    }

    #[test]
    fn inverted_cell_fails() {
        // Mirror the mesh's points: every face now points into its owner, so volumes go negative.
        let mut m = box_mesh([2, 1, 1], [1.0, 1.0, 1.0]);
        for p in &mut m.points {
            p.x = -p.x;
        }
        let g = Geometry::new(&m);
        let r = check(&m, &g);
        assert!(!r.ok());
        assert!(r.min_volume < 0.0);
        assert!(r.to_string().contains("Failed"));
        let e = refuse_inverted(&m, &g).unwrap_err();
        assert!(
            e.starts_with("cell 0 ") && e.contains("negative volume"),
            "{e}"
        );
        let ok = box_mesh([2, 1, 1], [1.0, 1.0, 1.0]);
        assert!(refuse_inverted(&ok, &Geometry::new(&ok)).is_ok());
    }
}
