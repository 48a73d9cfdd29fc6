//! A polygon's centre and area normal, as OpenFOAM's `face` computes them (block faces and cyclic
//! pairs both use them).

use super::edges::V3;

/// Centre and area normal of a polygon, as OpenFOAM's face computes them.
pub(crate) fn face_centre_normal(p: &[V3]) -> (V3, V3) {
    let n = p.len();
    let mut c = V3::zeros();
    for q in p {
        c += q;
    }
    c /= n as f64;
    let mut sum_a = 0.0;
    let mut sum_ac = V3::zeros();
    let mut normal = V3::zeros();
    for i in 0..n {
        let next = p[(i + 1) % n];
        let cr = (p[i] - c).cross(&(next - c));
        let ta = cr.norm();
        sum_a += ta;
        sum_ac += ta * (p[i] + next + c);
        normal += 0.5 * (next - p[i]).cross(&(c - p[i]));
    }
    let centre = if sum_a > crate::constants::VSMALL {
        sum_ac / (3.0 * sum_a)
    } else {
        c
    };
    (centre, normal)
}
