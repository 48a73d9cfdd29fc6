//! The default mode's integration: each sub-step integrates dU/dt = A - bU exactly with the
//! coefficients at its start, moving the parcel along the matching exact trajectory (under
//! gravity alone, `s = U h + a h^2 / 2`, so a parcel lands exactly on its parabola); resting
//! contact with walls.

use nalgebra::Vector3;

use super::coeffs::Coeffs;
use super::sink::Sink;
use super::track::TrackStats;
use super::{Fates, Integrate, Motion, MoveState};
use crate::cloud::carrier::ParcelForces;

/// The default mode's integration.
pub struct Exact;

impl Integrate for Exact {
    /// Exact constant-acceleration sub-steps; a wall hit at a fraction of the chord is taken at that
    /// fraction of the sub-step. On a reduced mesh the velocity and acceleration are projected on the
    /// solution directions and the deviation from the centre plane is removed from each chord.
    fn free(
        &self,
        m: &Motion,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
    ) -> bool {
        let a = m.constrain_direction(m.accel(s.rho));
        let mut t = 0.0;
        let mut taken = 0usize;
        while dt - t > 1e-12 * dt {
            let Some(w0) = m.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let mut h = dt - t;
            let u = m.constrain_direction(s.u);
            if !s.active {
                s.age += h;
                break;
            }
            let l = m.cell_length[s.bary.cell];
            // Limit the sub-step so the chord crosses at most maxCo of a cell.
            for _ in 0..3 {
                let chord = u * h + 0.5 * h * h * a;
                let ls = chord.norm();
                if ls <= m.max_co * l {
                    break;
                }
                h *= m.max_co * l / ls;
            }
            let chord = u * h + 0.5 * h * h * a - m.deviation(&s.bary);
            let r = m.track_chord(&mut s.bary, chord, h / dt, stats);
            let done = if r == 0.0 { h } else { (1.0 - r) * h };
            t += done;
            s.age += done;
            s.u = u + a * done;
            if r > 0.0 && !m.hit_face(s, fates) {
                return false;
            }
            if m.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
    }

    /// The default mode with forces: each sub-step integrates dU/dt = A - bU exactly with the
    /// coefficients at the sub-step's start (carrier values where the parcel is), moving the parcel
    /// along the matching exact trajectory; the exchange is v1912's -massEff (dU - dU_nonCoupled)
    /// and h Sp, in the cell the sub-step started in.
    fn forced(
        &self,
        m: &Motion,
        pf: &ParcelForces,
        s: &mut MoveState,
        dt: f64,
        fates: &mut Fates,
        stats: &mut TrackStats,
        sink: &mut dyn Sink,
    ) -> bool {
        let mut t = 0.0;
        let mut taken = 0usize;
        // Walls the parcel rests on in this step (outward normals), and the run of sub-steps that
        // ended on a wall having done almost nothing.
        let mut contact = Contact::default();
        while dt - t > 1e-12 * dt {
            let Some(w0) = m.budget.begin_sub_step(&mut taken, stats) else {
                return true;
            };
            let mut h = dt - t;
            let mut k = m.coeffs(pf, &s.bary, m.constrain_direction(s.u), s.rho, s.d, sink);
            // Resting on a wall: the wall's reaction takes the acceleration's part into it (as a
            // non-coupled force: it is not exchanged with the carrier), and no velocity goes into
            // it; without this an inelastic bounce repeats ever smaller (Zeno) until the step's
            // sub-step budget is spent.
            let (u, reaction) = contact.project(m.constrain_direction(s.u), k.acp + k.ancp);
            k.ancp += reaction;
            let u = m.constrain_direction(u);
            let cell = s.bary.cell;
            let a = m.constrain_direction(k.acp + k.ancp);
            let b = k.bcp;
            if !s.active {
                // A stuck parcel keeps its place; v1912 still integrates its velocity.
                let (p1, _) = phi12(b * h);
                let du = (a - u * b) * (h * p1);
                s.u = u + du;
                m.exchange(pf, s, cell, du, k, h, sink);
                s.age += h;
                break;
            }
            let l = m.cell_length[cell];
            let chord_of = |h: f64, (p1, p2): (f64, f64)| u * (h * p1) + a * (h * h * p2);
            // phi12 of the sub-step is computed once per trial length and reused for the chord
            // and, when the whole sub-step is done, for the velocity (same arguments, same bits).
            let mut ph = phi12(b * h);
            let mut chord = chord_of(h, ph);
            for _ in 0..3 {
                let ls = chord.norm();
                if ls <= m.max_co * l {
                    break;
                }
                h *= m.max_co * l / ls;
                ph = phi12(b * h);
                chord = chord_of(h, ph);
            }
            let chord = chord - m.deviation(&s.bary);
            let r = m.track_chord(&mut s.bary, chord, h / dt, stats);
            let done = if r == 0.0 { h } else { (1.0 - r) * h };
            t += done;
            s.age += done;
            let p1 = if done == h { ph.0 } else { phi12(b * done).0 };
            let du = (a - u * b) * (done * p1);
            s.u = u + du;
            m.exchange(pf, s, cell, du, k, done, sink);
            if r > 0.0 {
                let wall = m.tracker.on_boundary_face(&s.bary).then(|| {
                    let n = m.tracker.tri_normal(&s.bary);
                    if n.dot(&chord) < 0.0 { -n } else { n }
                });
                if !m.hit_face(s, fates) {
                    return false;
                }
                if let Some(n) = wall
                    && s.active
                {
                    contact.hit(n, done <= RESTING * dt);
                }
            }
            if m.budget.end_sub_step(w0, stats) {
                return true;
            }
        }
        true
    }
}

impl Motion<'_, '_> {
    /// Adds the exchange of a default-mode sub-step of `h` (s) with velocity change `du`.
    #[allow(clippy::too_many_arguments)]
    fn exchange(
        &self,
        pf: &ParcelForces,
        s: &MoveState,
        cell: usize,
        du: Vector3<f64>,
        k: Coeffs,
        h: f64,
        sink: &mut dyn Sink,
    ) {
        if pf.coupled {
            let du_c = du - self.constrain_direction(k.ancp) * h;
            let du_trans = self.constrain_direction(-(du_c * k.mass_eff));
            sink.add(cell, du_trans * s.n_particle, s.n_particle * (h * k.sp));
        }
    }
}

/// A wall sub-step shorter than this fraction of the step counts towards resting contact.
const RESTING: f64 = 1e-3;

/// Consecutive short wall sub-steps after which a parcel rests on the wall for the rest of the step.
const RESTING_HITS: usize = 3;

/// The walls a parcel rests on during one step (default mode's forced move).
#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    /// Outward unit normals of the walls rested on (at most three).
    normals: [Option<Vector3<f64>>; 3],
    /// Consecutive wall hits after a sub-step shorter than [`RESTING`] of the step.
    short_hits: usize,
}

impl Contact {
    /// Records a wall hit of outward normal `n` after a sub-step that was `short`.
    fn hit(&mut self, n: Vector3<f64>, short: bool) {
        self.short_hits = if short { self.short_hits + 1 } else { 0 };
        if self.short_hits >= RESTING_HITS
            && !self
                .normals
                .iter()
                .flatten()
                .any(|m| m.dot(&n) > 1.0 - 1e-9)
            && let Some(slot) = self.normals.iter_mut().find(|m| m.is_none())
        {
            *slot = Some(n);
        }
    }

    /// The velocity `u` without its components into the walls rested on, and the reaction
    /// acceleration that cancels `a`'s components into them.
    fn project(&self, mut u: Vector3<f64>, a: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let mut reaction = Vector3::zeros();
        for n in self.normals.iter().flatten() {
            let un = u.dot(n);
            if un > 0.0 {
                u -= n * un;
            }
            let an = (a + reaction).dot(n);
            if an > 0.0 {
                reaction -= n * an;
            }
        }
        (u, reaction)
    }
}

/// phi1(x) = (1 - e^-x)/x and phi2(x) = (x - 1 + e^-x)/x^2, accurate for small x too: the exact
/// solution of dU/dt = A - bU over h is U + (A - bU) h phi1(bh), its displacement
/// U h phi1(bh) + A h^2 phi2(bh).
fn phi12(x: f64) -> (f64, f64) {
    if x.abs() < 1.0 {
        // The closed forms cancel for small x: sum the series (-x)^k / (k+1)! and / (k+2)!; 20
        // terms reach round-off below |x| = 1.
        phi12_series(x)
    } else {
        let e = -(-x).exp_m1();
        (e / x, (x - e) / (x * x))
    }
}

/// The two series of [`phi12`], lane by lane in one SSE2 register (x86_64): the same IEEE
/// operations as the scalar loop below, so the same bits, with half the divisions issued.
#[cfg(target_arch = "x86_64")]
#[inline]
fn phi12_series(x: f64) -> (f64, f64) {
    use std::arch::x86_64::{
        _mm_add_pd, _mm_div_pd, _mm_mul_pd, _mm_set_pd, _mm_set1_pd, _mm_setzero_pd, _mm_storeu_pd,
    };
    // SAFETY: SSE2 is part of the x86_64 baseline; the intrinsics only compute on registers and
    // the store writes two f64 into a local array of two.
    unsafe {
        let mx = _mm_set1_pd(-x);
        // Lane 0: phi1's series (t1, k + 2); lane 1: phi2's (t2, k + 3).
        let mut t = _mm_set_pd(0.5, 1.0);
        let mut s = _mm_setzero_pd();
        for k in 0..20 {
            s = _mm_add_pd(s, t);
            let kf = k as f64;
            t = _mm_mul_pd(t, _mm_div_pd(mx, _mm_set_pd(kf + 3.0, kf + 2.0)));
        }
        let mut out = [0.0; 2];
        _mm_storeu_pd(out.as_mut_ptr(), s);
        (out[0], out[1])
    }
}

/// The two series of [`phi12`], term by term.
#[cfg(not(target_arch = "x86_64"))]
fn phi12_series(x: f64) -> (f64, f64) {
    let (mut t1, mut t2) = (1.0, 0.5);
    let (mut s1, mut s2) = (0.0, 0.0);
    for k in 0..20 {
        s1 += t1;
        s2 += t2;
        t1 *= -x / (k as f64 + 2.0);
        t2 *= -x / (k as f64 + 3.0);
    }
    (s1, s2)
}

#[cfg(test)]
mod tests {
    use super::phi12;

    /// The series (SSE2 lanes on x86_64) gives the bits of the plain scalar loop.
    #[test]
    fn phi_series_is_the_scalar_loop() {
        for x in [0.0, 1e-12, -3e-7, 2.5e-4, 0.01, -0.3, 0.731, 0.999_999] {
            let (mut t1, mut t2) = (1.0, 0.5);
            let (mut s1, mut s2) = (0.0_f64, 0.0_f64);
            for k in 0..20 {
                s1 += t1;
                s2 += t2;
                t1 *= -x / (k as f64 + 2.0);
                t2 *= -x / (k as f64 + 3.0);
            }
            let (p1, p2) = super::phi12_series(x);
            assert_eq!(
                (p1.to_bits(), p2.to_bits()),
                (s1.to_bits(), s2.to_bits()),
                "x = {x}"
            );
        }
    }

    /// phi1, phi2 against accurate references (expm1; the alternating series of phi2 below 1),
    /// on both sides of the switch to the short series.
    #[test]
    fn phi_functions_match_accurate_references() {
        for x in [0.0, 1e-8, 1e-5, 0.99e-4, 1.01e-4, 1e-2, 0.5, 3.0, 40.0] {
            let (p1, p2) = phi12(x);
            let r1 = if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x };
            let r2 = if x <= 1.0 {
                // sum over k of (-x)^k / (k + 2)!
                let (mut term, mut sum) = (0.5, 0.0);
                for k in 0..40 {
                    sum += term;
                    term *= -x / (k as f64 + 3.0);
                }
                sum
            } else {
                (x - 1.0 + (-x).exp()) / (x * x)
            };
            assert!((p1 / r1 - 1.0).abs() < 1e-13, "phi1({x}) {p1} vs {r1}");
            assert!((p2 / r2 - 1.0).abs() < 1e-13, "phi2({x}) {p2} vs {r2}");
        }
    }
}
