//! Ordering of cyclic patch pairs. After generating the mesh, v1912's blockMesh renumbers the faces
//! of the second patch of every cyclic pair so that face `i` of the neighbour patch matches face `i`
//! of the owner patch, and rotates each so that its first point matches the owner face's first point
//! (polyTopoChange with cyclicPolyPatch::order). This reproduces it for `transform unknown`: the
//! transform is guessed from the largest faces (a rotation if the patches are not parallel, else a
//! translation between the patches' mean points).

use nalgebra::Matrix3;

use super::edges::V3;
use crate::constants::SMALL;

fn centre_normal(points: &[V3], f: &[usize; 4]) -> (V3, V3) {
    let p: Vec<V3> = f.iter().map(|&i| points[i]).collect();
    super::face::face_centre_normal(&p)
}

/// The rotation taking unit vector `a` onto unit vector `b` (OpenFOAM's rotationTensor).
fn rotation_tensor(a: &V3, b: &V3) -> Matrix3<f64> {
    let s = a.dot(b);
    let n3 = a.cross(b);
    let m = n3.norm_squared();
    if m > SMALL {
        Matrix3::identity() * s
            + (1.0 - s) * (n3 * n3.transpose()) / m
            + (b * a.transpose() - a * b.transpose())
    } else if s < 0.0 {
        Matrix3::identity() + 2.0 * a * b.transpose()
    } else {
        Matrix3::identity()
    }
}

fn largest(points: &[V3], faces: &[[usize; 4]]) -> usize {
    let mut best = (f64::MIN, 0);
    for (i, f) in faces.iter().enumerate() {
        let a = centre_normal(points, f).1.norm();
        if a > best.0 {
            best = (a, i);
        }
    }
    best.1
}

fn mean_point(points: &[V3], faces: &[[usize; 4]]) -> V3 {
    let mut seen = std::collections::HashSet::new();
    let mut s = V3::zeros();
    for f in faces {
        for &p in f {
            if seen.insert(p) {
                s += points[p];
            }
        }
    }
    s / seen.len().max(1) as f64
}

/// Reorders and rotates the faces `[start1, start1 + n)` (the neighbour patch) to match the owner
/// patch faces `[start0, start0 + n)`; `owner` is permuted alongside.
pub fn order_pair(
    points: &[V3],
    faces: &mut [[usize; 4]],
    owner: &mut [usize],
    (start0, n0): (usize, usize),
    (start1, n1): (usize, usize),
    match_tol: f64,
) -> Result<(), String> {
    if n1 == 0 && n0 == 0 {
        return Ok(());
    }
    if n0 != n1 {
        return Err(format!("the two halves have {n0} and {n1} faces"));
    }
    let pp0: Vec<[usize; 4]> = faces[start0..start0 + n0].to_vec();
    let pp1: Vec<[usize; 4]> = faces[start1..start1 + n1].to_vec();
    let mut c0: Vec<V3> = pp0.iter().map(|f| centre_normal(points, f).0).collect();
    let c1: Vec<V3> = pp1.iter().map(|f| centre_normal(points, f).0).collect();
    let mut anchors: Vec<V3> = pp0.iter().map(|f| points[f[0]]).collect();

    let n0v = centre_normal(points, &pp0[largest(points, &pp0)])
        .1
        .normalize();
    let n1v = -centre_normal(points, &pp1[largest(points, &pp1)])
        .1
        .normalize();
    if n0v.dot(&n1v).abs() < 1.0 - match_tol {
        let r = rotation_tensor(&n0v, &(-n1v));
        c0.iter_mut().for_each(|c| *c = r * *c);
        anchors.iter_mut().for_each(|c| *c = r * *c);
    } else {
        let d = mean_point(points, &pp1) - mean_point(points, &pp0);
        c0.iter_mut().for_each(|c| *c += d);
        anchors.iter_mut().for_each(|c| *c += d);
    }
    let tols: Vec<f64> = pp1
        .iter()
        .zip(&c1)
        .map(|(f, c)| {
            let mut len_sq = f64::MIN;
            let mut cmpt = f64::MIN;
            for &p in f {
                len_sq = len_sq.max((points[p] - c).norm_squared());
                cmpt = cmpt.max(points[p].abs().max());
            }
            match_tol * SMALL.max((SMALL * cmpt).max(len_sq.sqrt()))
        })
        .collect();

    let mut new_faces = vec![[usize::MAX; 4]; n1];
    let mut new_owner = vec![usize::MAX; n1];
    for (i, f) in pp1.iter().enumerate() {
        let mut best = (f64::MAX, usize::MAX);
        for (j, c) in c0.iter().enumerate() {
            let d = (c1[i] - c).norm_squared();
            if d <= tols[i] * tols[i] && d < best.0 {
                best = (d, j);
            }
        }
        let j = best.1;
        if j == usize::MAX || new_owner[j] != usize::MAX {
            return Err(format!(
                "face {i} of the neighbour patch matches no face of the owner patch"
            ));
        }
        // Rotate so the point nearest the owner face's first point comes first.
        let mut a = (f64::MAX, 0usize);
        for (k, &p) in f.iter().enumerate() {
            let d = (anchors[j] - points[p]).norm_squared();
            if d < a.0 {
                a = (d, k);
            }
        }
        if a.0.sqrt() > tols[i] {
            return Err(format!(
                "face {i} of the neighbour patch has no point matching its partner's first point"
            ));
        }
        let mut g = [0usize; 4];
        for k in 0..4 {
            g[k] = f[(a.1 + k) % 4];
        }
        new_faces[j] = g;
        new_owner[j] = owner[start1 + i];
    }
    faces[start1..start1 + n1].copy_from_slice(&new_faces);
    owner[start1..start1 + n1].copy_from_slice(&new_owner);
    Ok(())
}
