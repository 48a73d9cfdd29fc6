//! Forward-Euler pseudo-time integration of d(phi)/d(tau) = laplacian(phi) over any pseudo-time
//! interval, on the whole mesh or only where the field lives.
//!
//! Each sub-step is one face loop with dtau <= V / (2 sum k) in every cell, so that every cell keeps at
//! least half of its own value: a convex combination of neighbours (bounded, no odd-even mode), and the
//! total sum(phi V) is kept to round-off because every face flux is added to one cell and taken from the
//! other. On a uniform grid each sub-step adds exactly 2 dtau to the kernel's variance per direction.
//!
//! Few coarse particles in a large mesh should not pay for the whole mesh: while the cells whose value
//! exceeds [`LIVE_FRACTION`] of the field's largest value are fewer than [`LOCAL_LIMIT`] of the mesh,
//! a sub-step visits only the faces of those *live* cells. A face between two cells that are not live
//! carries no flux in that sub-step, so a value below the threshold stays where it arrived instead of
//! spreading further; nothing is lost (the flux form is kept), and the kernel's tails beyond 1e-12 of its
//! peak are cut. The local and the whole-mesh sub-steps add the face fluxes in different orders, so the
//! two give the same field to round-off, not bit for bit; which one runs depends only on the field.

use crate::field::FvMesh;

/// A cell is live while its |value| exceeds this fraction of the field's largest |value| at the start
/// of the integration.
pub const LIVE_FRACTION: f64 = 1e-12;

/// The local sub-step is taken while the live cells are fewer than this fraction of the mesh. A local
/// sub-step costs about four times a whole-mesh one per cell visited; `cargo bench --bench smoothing`
/// (bench/smoothing.txt) found 0.15 as fast as the whole mesh on the settling bead's tank, where the
/// kernel reaches most cells, and 6x faster on a long box.
pub const LOCAL_LIMIT: f64 = 0.15;

/// The face data and scratch of the explicit integration on one mesh.
#[derive(Clone, Debug)]
pub(super) struct Explicit {
    owner: Vec<u32>,
    neighbour: Vec<u32>,
    /// Coefficient k of each internal face.
    k: Vec<f64>,
    /// The cyclic faces: cell, cell across, k.
    coupled: Vec<(u32, u32, f64)>,
    /// Cell volumes (m^3).
    v: Vec<f64>,
    /// The largest stable sub-step V / (2 sum k) over the cells (m^2).
    dtau_max: f64,
    /// The sub-step `dtau_over_v` was made for, and dtau / V per cell (1/m).
    cached_dtau: f64,
    dtau_over_v: Vec<f64>,
    /// Each cell's neighbours, compressed by cell: (cell across, k of this side's faces, k of the
    /// other side's faces towards this cell); the local sub-step's addressing.
    start: Vec<u32>,
    across: Vec<(u32, f64, f64)>,
    delta: Vec<f64>,
    /// [`LOCAL_LIMIT`], or 0 to take the whole-mesh sub-step always (tests).
    local_limit: f64,
    /// The live threshold of the current integration.
    floor: f64,
    live: Vec<u32>,
    is_live: Vec<bool>,
    touched: Vec<u32>,
    is_touched: Vec<bool>,
}

/// The face coefficients k = |Sf| / max(n.d, 0.05|d|) of the internal faces and of the cyclic patches'
/// faces (cell, cell across, k).
pub(super) fn coefficients(mesh: &FvMesh) -> (Vec<f64>, Vec<(u32, u32, f64)>) {
    let k = (0..mesh.n_internal)
        .map(|f| mesh.mag_sf[f] * mesh.non_orth_delta_coeffs[f])
        .collect();
    let mut coupled = Vec::new();
    for p in &mesh.patches {
        let Some(c) = &p.coupling else { continue };
        for ((&cell, &nbr), (a, d)) in p
            .face_cells
            .iter()
            .zip(&c.nbr_cells)
            .zip(mesh.patch_mag_sf(p).iter().zip(&c.non_orth_delta_coeffs))
        {
            coupled.push((cell, nbr, a * d));
        }
    }
    (k, coupled)
}

/// sum k per cell over its internal and cyclic faces.
pub(super) fn sum_k(mesh: &FvMesh, k: &[f64], coupled: &[(u32, u32, f64)]) -> Vec<f64> {
    let mut s = vec![0.0; mesh.n_cells];
    for (f, &kf) in k.iter().enumerate() {
        s[mesh.owner[f] as usize] += kf;
        s[mesh.neighbour[f] as usize] += kf;
    }
    for &(cell, _, kf) in coupled {
        s[cell as usize] += kf;
    }
    s
}

/// The largest stable sub-step min V / (2 sum k) (m^2); infinite on a mesh without faces.
pub(super) fn dtau_max(mesh: &FvMesh, k: &[f64], coupled: &[(u32, u32, f64)]) -> f64 {
    mesh.v
        .iter()
        .zip(&sum_k(mesh, k, coupled))
        .filter(|(_, s)| **s > 0.0)
        .map(|(v, s)| v / (2.0 * s))
        .fold(f64::INFINITY, f64::min)
}

/// Each cell's neighbours (cell across, sum of k over the faces between them) in ascending order of the
/// cell across: internal faces in both directions, cyclic faces from their own cell's side.
pub(super) fn neighbours(
    mesh: &FvMesh,
    k: &[f64],
    coupled: &[(u32, u32, f64)],
) -> Vec<Vec<(u32, f64)>> {
    let mut nb: Vec<Vec<(u32, f64)>> = vec![Vec::new(); mesh.n_cells];
    for (f, &kf) in k.iter().enumerate() {
        nb[mesh.owner[f] as usize].push((mesh.neighbour[f], kf));
        nb[mesh.neighbour[f] as usize].push((mesh.owner[f], kf));
    }
    for &(cell, nbr, kf) in coupled {
        nb[cell as usize].push((nbr, kf));
    }
    for list in &mut nb {
        list.sort_by_key(|e| e.0);
        list.dedup_by(|later, first| {
            let same = later.0 == first.0;
            if same {
                first.1 += later.1;
            }
            same
        });
    }
    nb
}

impl Explicit {
    pub(super) fn new(mesh: &FvMesh) -> Self {
        let (k, coupled) = coefficients(mesh);
        let n = mesh.n_cells;
        let nb = neighbours(mesh, &k, &coupled);
        let mut start = Vec::with_capacity(n + 1);
        let mut across = Vec::new();
        start.push(0u32);
        for (c, list) in nb.iter().enumerate() {
            for &(other, k_here) in list {
                // The other side's coefficient towards c (equal to k_here for internal faces).
                let k_there = nb[other as usize]
                    .binary_search_by_key(&(c as u32), |e| e.0)
                    .map_or(k_here, |i| nb[other as usize][i].1);
                across.push((other, k_here, k_there));
            }
            start.push(across.len() as u32);
        }
        Explicit {
            dtau_max: dtau_max(mesh, &k, &coupled),
            owner: mesh.owner.clone(),
            neighbour: mesh.neighbour.clone(),
            k,
            coupled,
            v: mesh.v.clone(),
            cached_dtau: f64::NAN,
            dtau_over_v: vec![0.0; n],
            start,
            across,
            delta: vec![0.0; n],
            local_limit: LOCAL_LIMIT,
            floor: 0.0,
            live: Vec::new(),
            is_live: vec![false; n],
            touched: Vec::new(),
            is_touched: vec![false; n],
        }
    }

    /// Every sub-step visits the whole mesh from now on.
    pub(super) fn set_whole_mesh_only(&mut self) {
        self.local_limit = 0.0;
    }

    /// The sub-steps needed to integrate over pseudo time `t` (m^2).
    pub(super) fn substeps(&self, t: f64) -> usize {
        if self.dtau_max.is_finite() && t > 0.0 {
            ((t / self.dtau_max).ceil() as usize).max(1)
        } else {
            1
        }
    }

    /// Integrates `phi` over pseudo time `t` (m^2) in [`Explicit::substeps`] equal sub-steps.
    pub(super) fn advance(&mut self, phi: &mut [f64], t: f64) {
        if t <= 0.0 {
            return;
        }
        let substeps = self.substeps(t);
        let dtau = t / substeps as f64;
        if dtau.to_bits() != self.cached_dtau.to_bits() {
            for (s, v) in self.dtau_over_v.iter_mut().zip(&self.v) {
                *s = dtau / v;
            }
            self.cached_dtau = dtau;
        }
        let mut local = self.start_live(phi);
        for _ in 0..substeps {
            if local {
                self.local_substep(phi);
                local = (self.live.len() as f64) < self.local_limit * phi.len() as f64;
                if !local {
                    self.clear_live();
                }
            } else {
                self.mesh_substep(phi);
            }
        }
        if local {
            self.clear_live();
        } else {
            // The local sub-step adds into `delta` and expects it zero outside the live cells.
            self.delta.fill(0.0);
        }
    }

    /// Marks the live cells of `phi`; whether the local sub-step pays.
    fn start_live(&mut self, phi: &[f64]) -> bool {
        let max = phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        self.floor = LIVE_FRACTION * max;
        let limit = self.local_limit * phi.len() as f64;
        self.live.clear();
        for (c, x) in phi.iter().enumerate() {
            if x.abs() > self.floor {
                if self.live.len() as f64 >= limit {
                    self.clear_live();
                    return false;
                }
                self.live.push(c as u32);
                self.is_live[c] = true;
            }
        }
        true
    }

    fn clear_live(&mut self) {
        for &c in &self.live {
            self.is_live[c as usize] = false;
        }
        self.live.clear();
    }

    /// One sub-step over every face.
    fn mesh_substep(&mut self, phi: &mut [f64]) {
        let delta = &mut self.delta;
        delta.fill(0.0);
        for ((&o, &n), &kf) in self.owner.iter().zip(&self.neighbour).zip(&self.k) {
            let flux = kf * (phi[n as usize] - phi[o as usize]);
            delta[o as usize] += flux;
            delta[n as usize] -= flux;
        }
        for &(c, nbr, kf) in &self.coupled {
            delta[c as usize] += kf * (phi[nbr as usize] - phi[c as usize]);
        }
        for ((p, d), s) in phi.iter_mut().zip(delta.iter()).zip(&self.dtau_over_v) {
            *p += d * s;
        }
    }

    /// One sub-step over the faces of the live cells. Each live cell takes the flux through its own
    /// faces; a neighbour that is not live takes its side of that face from the live cell (it does
    /// not visit its faces itself), and becomes live once its value exceeds the threshold.
    fn local_substep(&mut self, phi: &mut [f64]) {
        self.touched.clear();
        for &c in &self.live {
            let c = c as usize;
            let (a, b) = (self.start[c] as usize, self.start[c + 1] as usize);
            for &(n, k_here, k_there) in &self.across[a..b] {
                let n = n as usize;
                self.delta[c] += k_here * (phi[n] - phi[c]);
                if !self.is_live[n] {
                    self.delta[n] += k_there * (phi[c] - phi[n]);
                    if !self.is_touched[n] {
                        self.is_touched[n] = true;
                        self.touched.push(n as u32);
                    }
                }
            }
        }
        for &c in &self.live {
            let c = c as usize;
            phi[c] += self.delta[c] * self.dtau_over_v[c];
            self.delta[c] = 0.0;
        }
        for i in 0..self.touched.len() {
            let c = self.touched[i] as usize;
            phi[c] += self.delta[c] * self.dtau_over_v[c];
            self.delta[c] = 0.0;
            self.is_touched[c] = false;
            if phi[c].abs() > self.floor {
                self.is_live[c] = true;
                self.live.push(c as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coarse::test_box as fv;

    #[test]
    fn local_substeps_give_the_whole_mesh_result_and_keep_the_total() {
        // A long box (200 x 16 x 16 cells of 10 mm) with two deposits near one end, smoothed to
        // b = 30 mm (3 (b/dx)^2 = 27 sub-steps, 28 by round-off): the live cells stay a few per cent
        // of the mesh, and the result differs from the whole-mesh sub-steps' only below the live
        // threshold (values that did not spread further), the totals being the same.
        let mesh = fv([200, 16, 16], [2.0, 0.16, 0.16]);
        let mut phi = vec![0.0; mesh.n_cells];
        let cell = |i: usize, j: usize, k: usize| i + 200 * (j + 16 * k);
        phi[cell(5, 8, 8)] = 1.44;
        phi[cell(0, 0, 15)] = 0.3;
        let t = 0.03f64.powi(2) / 4.0;
        let mut whole = phi.clone();
        let mut e = Explicit::new(&mesh);
        assert!((27..=28).contains(&e.substeps(t)), "{}", e.substeps(t));
        e.local_limit = 0.0;
        e.advance(&mut whole, t);
        let mut e = Explicit::new(&mesh);
        e.advance(&mut phi, t);
        let total = |f: &[f64]| -> f64 { f.iter().zip(&mesh.v).map(|(p, v)| p * v).sum() };
        let before = (1.44 + 0.3) * 1e-6;
        assert!(((total(&phi) - before) / before).abs() < 1e-14);
        assert!(((total(&whole) - before) / before).abs() < 1e-14);
        let max = whole.iter().cloned().fold(0.0, f64::max);
        let diff = phi
            .iter()
            .zip(&whole)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            diff < LIVE_FRACTION * 1.44 && diff < 1e-10 * max,
            "local vs whole mesh {diff} (max {max})"
        );
        // The far end was never reached; the cells that were are a tenth of the mesh, fewer than the
        // whole-mesh sub-steps reach (every cell within 28 of a deposit).
        let reached = phi.iter().filter(|&&x| x != 0.0).count();
        let reached_whole = whole.iter().filter(|&&x| x != 0.0).count();
        assert!(reached < mesh.n_cells / 8, "{reached} cells reached");
        assert!(reached < reached_whole, "{reached} vs {reached_whole}");
        assert!((0..mesh.n_cells).all(|c| c % 200 < 40 || phi[c] == 0.0));
        assert!(phi.iter().all(|&x| x >= 0.0));
    }

    #[test]
    fn a_field_everywhere_takes_the_whole_mesh_substep() {
        let mesh = fv([10, 4, 4], [0.1, 0.04, 0.04]);
        let mut phi: Vec<f64> = (0..mesh.n_cells).map(|c| 1.0 + (c % 7) as f64).collect();
        let mut e = Explicit::new(&mesh);
        assert!(!e.start_live(&phi));
        assert!(e.live.is_empty() && e.is_live.iter().all(|l| !l));
        let mut whole = phi.clone();
        e.advance(&mut phi, 1e-4);
        e.local_limit = 0.0;
        e.advance(&mut whole, 1e-4);
        assert_eq!(phi, whole);
    }

    #[test]
    fn a_local_integration_after_a_whole_mesh_one_keeps_the_total() {
        // The same integration object used for a field everywhere (whole-mesh sub-steps), then for
        // a single deposit (local sub-steps): nothing of the first is left in the second.
        let mesh = fv([60, 8, 8], [0.6, 0.08, 0.08]);
        let mut e = Explicit::new(&mesh);
        let mut everywhere: Vec<f64> = (0..mesh.n_cells).map(|c| (c % 5) as f64).collect();
        e.advance(&mut everywhere, 4e-4);
        let mut one = vec![0.0; mesh.n_cells];
        one[3 + 60 * (4 + 8 * 4)] = 1.0;
        e.advance(&mut one, 4e-4);
        let total: f64 = one.iter().sum();
        assert!((total - 1.0).abs() < 1e-13, "{total}");
        assert!(one.iter().all(|&x| x >= 0.0));
    }
}
