//! The riser report (issue 14): what a riser engineer reads from a run's time directories.
//!
//! For each written time from `from` on: the in-situ concentration C of each size class (solid
//! volume of its parcels over the pipe's volume), its superficial velocity q (solid volume flux per
//! pipe area, the parcels' volume-weighted axial velocity times C), the mean solids velocity
//! u_s = q / C, the water's superficial and interstitial velocities (from `alpha.<phase>` and
//! `U.<phase>`), the mixture velocity U_m = q_water + sum q, the delivered concentration C_del = q / U_m
//! and the slip ratio C / C_del; the driving pressure gradient of a `meanVelocityForce`
//! (`<time>/uniform/<name>Properties`, kinematic) as -dp/dz = rho_c G (or, with `log`, its mean
//! over every time step of the run's log: it fluctuates from step to step); the wall shear stress
//! of the carrier, tau_w = rho_c alpha_c (nu + nut_w) U_t / y at each wall face (alpha_c and the wall
//! function's nut on the face, the cell's tangential velocity along the axis, y the cell centre's
//! distance to the face: the stress the momentum equation applies); and the mixture momentum balance of a periodic
//! section, -dp/dz - rho_m g = 4 tau_w / D_h, with rho_m from the in-situ C. The time means are the
//! ratios of the time-averaged fluxes and volumes. The axis is the flow direction, against gravity.
//!
//! The formulas assume a straight pipe along the axis (A = V / L, D_h = 4 V / wall area) and the
//! DPMFoam/MPPICFoam form of the carrier, in which the fluid's weight is part of the momentum
//! equation, so that a periodic section's driving gradient carries the mixture's weight too.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;

use crate::case::{Carrier, Case, list_times, read_g};
use crate::cloud::forces::{Drag, Particle};
use crate::cloud::motion::track::Tracker;
use crate::cloud::parcels::Parcels;
use crate::cloud::settings::{CloudSettings, Force};
use crate::field::read_values;
use crate::foam::{self, FoamError, FoamResult};
use crate::fv::options::FvOptions;
use crate::mesh::{Geometry, PolyMesh, read_polymesh};

/// What the report covers.
#[derive(Clone, Debug)]
pub struct RiserOptions {
    /// The first time included (s).
    pub from: f64,
    /// Size-class edges (m), increasing: class k holds `edges[k] <= d < edges[k + 1]`.
    pub edges: Vec<f64>,
    /// The cloud's name.
    pub cloud: String,
    /// Axial sections for the concentration profile.
    pub sections: usize,
    /// The run's log: the driving gradient of every time step (meanVelocityForce's "Pressure
    /// gradient source" lines), averaged over the steps from `from` on.
    pub log: Option<std::path::PathBuf>,
}

impl Default for RiserOptions {
    fn default() -> Self {
        RiserOptions {
            from: 0.0,
            edges: [1.0, 3.0, 8.0, 13.0, 18.0, 24.0, 30.0]
                .iter()
                .map(|d| d * 1e-3)
                .collect(),
            cloud: "kinematicCloud".into(),
            sections: 10,
            log: None,
        }
    }
}

/// One size class at one time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClassFigures {
    /// Parcels in the class.
    pub parcels: usize,
    /// Solid volume (m^3).
    pub volume: f64,
    /// Solid volume times axial velocity (m^4/s).
    pub volume_flux: f64,
    /// Solid volume times the slip against the water of the parcel's cell, U_w(cell) - u_p along
    /// the axis (m^4/s).
    pub volume_slip: f64,
    /// Solid volume times the slip at which the case's drag law carries the particle's buoyant
    /// weight in its cell's water fraction (m^4/s; 0 without a drag law).
    pub volume_slip_law: f64,
}

impl ClassFigures {
    /// The class's volume-weighted slip against the water of the parcels' cells (m/s).
    pub fn local_slip(&self) -> f64 {
        self.volume_slip / self.volume
    }

    /// The class's volume-weighted drag-law slip (m/s).
    pub fn law_slip(&self) -> f64 {
        self.volume_slip_law / self.volume
    }
}

/// The figures of one written time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Time (s).
    pub time: f64,
    /// Per size class.
    pub classes: Vec<ClassFigures>,
    /// Solid volume outside every class (m^3).
    pub unclassified: f64,
    /// The water's volume, sum alpha_c V (m^3).
    pub water_volume: f64,
    /// The water's volume flux, sum alpha_c U V (m^4/s).
    pub water_flux: f64,
    /// The kinematic driving gradient G (m/s^2), if the case has a meanVelocityForce.
    pub grad_p: Option<f64>,
    /// Area-weighted mean wall shear stress along the axis (Pa).
    pub tau_w: f64,
    /// Solid volume per axial section (m^3).
    pub sections: Vec<f64>,
    /// Solid mass density of the parcels, volume-weighted (kg/m^3).
    pub rho_p: f64,
}

/// The pipe and its fluid.
#[derive(Clone, Debug)]
pub struct Pipe {
    /// Volume (m^3).
    pub volume: f64,
    /// Length along the axis (m).
    pub length: f64,
    /// Wetted wall area (m^2).
    pub wall_area: f64,
    /// Flow direction (unit, against gravity).
    pub axis: Vector3<f64>,
    /// |g| (m/s^2).
    pub g: f64,
    /// The water: phase name, density (kg/m^3), kinematic viscosity (m^2/s).
    pub carrier: Carrier,
    /// The case's fvOptions: the meanVelocityForce whose written gradient is -dp/dz / rho.
    pub options: FvOptions,
    /// The cloud's drag law, if the case has a cloud with one.
    pub drag: Option<Drag>,
    /// Axial coordinate of the pipe's start (m).
    pub start: f64,
}

impl Pipe {
    /// Cross-section area (m^2).
    pub fn area(&self) -> f64 {
        self.volume / self.length
    }

    /// Hydraulic diameter 4 A / P (m).
    pub fn hydraulic_diameter(&self) -> f64 {
        4.0 * self.volume / self.wall_area
    }
}

/// The driving gradient averaged over every time step of a log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepGradient {
    /// Mean kinematic gradient G (m/s^2).
    pub mean: f64,
    /// Standard error of the mean from ten consecutive blocks of steps (m/s^2).
    pub stderr: f64,
    /// Steps averaged.
    pub steps: usize,
}

/// The report: the pipe, the class edges and every snapshot.
#[derive(Clone, Debug)]
pub struct RiserReport {
    /// The pipe.
    pub pipe: Pipe,
    /// Class edges (m).
    pub edges: Vec<f64>,
    /// Snapshots in time order.
    pub snapshots: Vec<Snapshot>,
    /// The step-averaged driving gradient, if a log was given.
    pub step_gradient: Option<StepGradient>,
}

/// Derived figures (of one snapshot or of the time means).
#[derive(Clone, Debug, PartialEq)]
pub struct Derived {
    /// In-situ concentration per class and in all.
    pub c: Vec<f64>,
    /// Total in-situ concentration.
    pub c_total: f64,
    /// Superficial solids velocity per class (m/s).
    pub q: Vec<f64>,
    /// Superficial water velocity (m/s).
    pub q_water: f64,
    /// Interstitial water velocity (m/s).
    pub u_water: f64,
    /// Mixture velocity (m/s).
    pub u_m: f64,
    /// Delivered concentration per class and in all.
    pub c_del: Vec<f64>,
    /// Total delivered concentration.
    pub c_del_total: f64,
    /// Mixture density from the in-situ C (kg/m^3).
    pub rho_m: f64,
    /// -dp/dz = rho_c G (Pa/m), if driven.
    pub dpdz: Option<f64>,
    /// Mean wall shear (Pa).
    pub tau_w: f64,
}

impl Derived {
    /// Mean solids velocity of class k (m/s; NaN for an empty class).
    pub fn u_s(&self, k: usize) -> f64 {
        self.q[k] / self.c[k]
    }

    /// Slip ratio C / C_del of class k.
    pub fn slip_ratio(&self, k: usize) -> f64 {
        self.c[k] / self.c_del[k]
    }
}

impl RiserReport {
    /// Derived figures of a snapshot (or of a mean snapshot).
    pub fn derive(&self, s: &Snapshot) -> Derived {
        let v = self.pipe.volume;
        let c: Vec<f64> = s.classes.iter().map(|k| k.volume / v).collect();
        let q: Vec<f64> = s.classes.iter().map(|k| k.volume_flux / v).collect();
        let c_total = c.iter().sum::<f64>() + s.unclassified / v;
        let q_water = s.water_flux / v;
        let u_water = s.water_flux / s.water_volume;
        let u_m = q_water + q.iter().sum::<f64>();
        let c_del: Vec<f64> = q.iter().map(|q| q / u_m).collect();
        let c_del_total = c_del.iter().sum();
        let rho_m = self.pipe.carrier.rho * (1.0 - c_total) + s.rho_p * c_total;
        Derived {
            c,
            c_total,
            q,
            q_water,
            u_water,
            u_m,
            c_del,
            c_del_total,
            rho_m,
            dpdz: s.grad_p.map(|g| self.pipe.carrier.rho * g),
            tau_w: s.tau_w,
        }
    }

    /// The time mean of the snapshots (volumes, fluxes, gradient and shear averaged).
    pub fn mean(&self) -> Option<Snapshot> {
        let n = self.snapshots.len();
        if n == 0 {
            return None;
        }
        let f = 1.0 / n as f64;
        let first = &self.snapshots[0];
        let mut m = Snapshot {
            time: self.snapshots[n - 1].time,
            classes: vec![ClassFigures::default(); first.classes.len()],
            unclassified: 0.0,
            water_volume: 0.0,
            water_flux: 0.0,
            // The mean over the times that have one.
            grad_p: {
                let g: Vec<f64> = self.snapshots.iter().filter_map(|s| s.grad_p).collect();
                (!g.is_empty()).then(|| g.iter().sum::<f64>() / g.len() as f64)
            },
            tau_w: 0.0,
            sections: vec![0.0; first.sections.len()],
            rho_p: 0.0,
        };
        let mut solid = 0.0;
        for s in &self.snapshots {
            for (a, b) in m.classes.iter_mut().zip(&s.classes) {
                a.parcels += b.parcels;
                a.volume += f * b.volume;
                a.volume_flux += f * b.volume_flux;
                a.volume_slip += f * b.volume_slip;
                a.volume_slip_law += f * b.volume_slip_law;
            }
            m.unclassified += f * s.unclassified;
            m.water_volume += f * s.water_volume;
            m.water_flux += f * s.water_flux;
            m.tau_w += f * s.tau_w;
            for (a, b) in m.sections.iter_mut().zip(&s.sections) {
                *a += f * b;
            }
            let vs: f64 = s.classes.iter().map(|k| k.volume).sum::<f64>() + s.unclassified;
            m.rho_p += s.rho_p * vs;
            solid += vs;
        }
        for a in &mut m.classes {
            a.parcels /= n;
        }
        m.rho_p = if solid > 0.0 { m.rho_p / solid } else { 0.0 };
        Some(m)
    }

    /// The report as Markdown: the pipe, the time-mean table per size class, the mixture balance,
    /// the axial profile and one line per snapshot.
    pub fn markdown(&self) -> String {
        let mut o = String::new();
        let p = &self.pipe;
        let _ = writeln!(
            o,
            "Pipe: volume {:.6e} m3, length {:.4} m, section {:.6e} m2, hydraulic diameter {:.5} m; \
             water {} kg/m3, nu {:.3e} m2/s; |g| {} m/s2.",
            p.volume,
            p.length,
            p.area(),
            p.hydraulic_diameter(),
            p.carrier.rho,
            p.carrier.nu,
            p.g
        );
        let Some(mean) = self.mean() else {
            o.push_str("\nNo written time in the range.\n");
            return o;
        };
        let d = self.derive(&mean);
        let (t0, t1) = (self.snapshots.first().map_or(0.0, |s| s.time), mean.time);
        let _ = writeln!(
            o,
            "\nTime mean over {} written times, t = {t0} to {t1} s.\n",
            self.snapshots.len()
        );
        let any = mean.classes.iter().any(|k| k.parcels > 0);
        if any {
            o.push_str(
            "| size class (mm) | parcels | in-situ C (%) | delivered C_del (%) | C / C_del | u_s (m/s) | slip u_w - u_s (m/s) | local slip (m/s) | drag-law slip (m/s) |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
            for k in (0..mean.classes.len()).filter(|&k| mean.classes[k].parcels > 0) {
                let _ = writeln!(
                    o,
                    "| {:.0}-{:.0} | {} | {:.3} | {:.3} | {:.3} | {:.4} | {:.4} | {:.4} | {} |",
                    self.edges[k] * 1e3,
                    self.edges[k + 1] * 1e3,
                    mean.classes[k].parcels,
                    100.0 * d.c[k],
                    100.0 * d.c_del[k],
                    d.slip_ratio(k),
                    d.u_s(k),
                    d.u_water - d.u_s(k),
                    mean.classes[k].local_slip(),
                    match self.pipe.drag {
                        Some(_) => format!("{:.4}", mean.classes[k].law_slip()),
                        None => "-".into(),
                    }
                );
            }
            let all = mean
                .classes
                .iter()
                .fold(ClassFigures::default(), |a, k| ClassFigures {
                    volume: a.volume + k.volume,
                    volume_slip: a.volume_slip + k.volume_slip,
                    volume_slip_law: a.volume_slip_law + k.volume_slip_law,
                    ..a
                });
            let _ = writeln!(
                o,
                "| all | {} | {:.3} | {:.3} | {:.3} | {:.4} | {:.4} | {:.4} | {} |",
                mean.classes.iter().map(|k| k.parcels).sum::<usize>(),
                100.0 * d.c_total,
                100.0 * d.c_del_total,
                d.c_total / d.c_del_total,
                d.q.iter().sum::<f64>() / d.c_total,
                d.u_water - d.q.iter().sum::<f64>() / d.c_total,
                all.local_slip(),
                match self.pipe.drag {
                    Some(_) => format!("{:.4}", all.law_slip()),
                    None => "-".into(),
                }
            );
            if self.pipe.drag.is_some() {
                o.push_str(
                    "\nLocal slip: U_w of the parcel's cell minus u_p, along the axis, \
                     volume-weighted. Drag-law slip: the relative velocity at which the case's drag \
                     law carries the particle's buoyant weight in its cell's water fraction \
                     (hindered settling at the local concentration), volume-weighted.\n",
                );
            }
        } else {
            o.push_str("No parcels: the single-phase flow.\n");
        }
        let _ = writeln!(
            o,
            "\nWater: superficial {:.4} m/s, interstitial {:.4} m/s; mixture velocity U_m {:.4} m/s; \
             mixture density {:.2} kg/m3.",
            d.q_water, d.u_water, d.u_m, d.rho_m
        );
        let dh = p.hydraulic_diameter();
        let re_h = d.u_m * dh / p.carrier.nu;
        let _ = writeln!(
            o,
            "Re_h = U_m D_h / nu_water = {re_h:.4e}; smooth-pipe Colebrook friction factor at Re_h: {:.5}.",
            colebrook(re_h)
        );
        let shear = 4.0 * d.tau_w / dh;
        let dpdz = match self.step_gradient {
            Some(sg) => {
                let _ = writeln!(
                    o,
                    "\n-dp/dz = rho_c G from the log: the mean of {} time steps, {:.2} +- {:.2} Pa/m \
                     (standard error of ten blocks); the written times alone give {}.",
                    sg.steps,
                    p.carrier.rho * sg.mean,
                    p.carrier.rho * sg.stderr,
                    d.dpdz
                        .map_or("none".to_string(), |x| format!("{x:.2} Pa/m"))
                );
                Some(p.carrier.rho * sg.mean)
            }
            None => d.dpdz,
        };
        match dpdz {
            Some(dpdz) => {
                let friction = dpdz - d.rho_m * p.g;
                let _ = writeln!(
                    o,
                    "\n| -dp/dz (Pa/m) | rho_m g (Pa/m) | -dp/dz - rho_m g (Pa/m) | 4 tau_w / D_h (Pa/m) | \
                     balance | tau_w (Pa) | i_m = -dp/dz / (rho_w g) | friction factor f |\n\
                     |---|---|---|---|---|---|---|---|\n\
                     | {:.2} | {:.2} | {:.2} | {:.2} | {:+.2} % | {:.3} | {:.4} | {:.5} |",
                    dpdz,
                    d.rho_m * p.g,
                    friction,
                    shear,
                    100.0 * (friction / shear - 1.0),
                    d.tau_w,
                    dpdz / (p.carrier.rho * p.g),
                    8.0 * d.tau_w / (d.rho_m * d.u_m * d.u_m)
                );
            }
            None => {
                let _ = writeln!(
                    o,
                    "\nNo driving gradient (no meanVelocityForce state); tau_w {:.3} Pa, 4 tau_w / D_h {:.2} Pa/m.",
                    d.tau_w, shear
                );
            }
        }
        if !mean.sections.is_empty() {
            o.push_str("\nIn-situ C along the pipe (time mean, all sizes):\n\n| section (m) | C (%) |\n|---|---|\n");
            let n = mean.sections.len();
            let dv = p.volume / n as f64;
            for (i, v) in mean.sections.iter().enumerate() {
                let a = p.start + p.length * i as f64 / n as f64;
                let b = p.start + p.length * (i + 1) as f64 / n as f64;
                let _ = writeln!(o, "| {a:.3}-{b:.3} | {:.3} |", 100.0 * v / dv);
            }
        }
        o.push_str(
            "\nPer written time:\n\n| t (s) | C (%) | C_del (%) | U_m (m/s) | u_w (m/s) | -dp/dz (Pa/m) | tau_w (Pa) |\n\
             |---|---|---|---|---|---|---|\n",
        );
        for s in &self.snapshots {
            let d = self.derive(s);
            let _ = writeln!(
                o,
                "| {} | {:.3} | {:.3} | {:.4} | {:.4} | {} | {:.3} |",
                s.time,
                100.0 * d.c_total,
                100.0 * d.c_del_total,
                d.u_m,
                d.u_water,
                d.dpdz.map_or("-".to_string(), |x| format!("{x:.2}")),
                d.tau_w
            );
        }
        o
    }

    /// One CSV row per snapshot and class: time, class bounds (mm), C, C_del, u_s, slip ratio, and the
    /// snapshot's U_m, u_water, -dp/dz, tau_w.
    pub fn csv(&self) -> String {
        let mut o = String::from(
            "time,d_min_mm,d_max_mm,parcels,C,C_del,u_s,slip_ratio,U_m,u_water,dpdz,tau_w\n",
        );
        for s in &self.snapshots {
            let d = self.derive(s);
            for k in 0..s.classes.len() {
                let _ = writeln!(
                    o,
                    "{},{},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{:.9e}",
                    s.time,
                    self.edges[k] * 1e3,
                    self.edges[k + 1] * 1e3,
                    s.classes[k].parcels,
                    d.c[k],
                    d.c_del[k],
                    d.u_s(k),
                    d.slip_ratio(k),
                    d.u_m,
                    d.u_water,
                    d.dpdz.map_or(String::new(), |x| format!("{x:.9e}")),
                    d.tau_w
                );
            }
        }
        o
    }
}

/// The Colebrook friction factor of a smooth pipe at Reynolds number `re`
/// (1/sqrt(f) = -2 log10(2.51 / (Re sqrt(f))), iterated to a fixed point).
pub fn colebrook(re: f64) -> f64 {
    let mut f: f64 = 0.02;
    for _ in 0..100 {
        f = (-2.0 * (2.51 / (re * f.sqrt())).log10()).powi(-2);
    }
    f
}

/// Reads the written times of `case` from `opts.from` on and computes their figures.
pub fn riser_report(case: &Path, opts: &RiserOptions) -> FoamResult<RiserReport> {
    if opts.edges.len() < 2
        || opts
            .edges
            .windows(2)
            .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
        || opts.edges[0] < 0.0
    {
        return Err(FoamError::msg(format!(
            "riser-report: size-class edges must be at least two increasing non-negative \
             diameters, found {:?} (m)",
            opts.edges
        )));
    }
    let mesh = read_polymesh(&case.join("constant/polyMesh"))?;
    let geom = Geometry::new(&mesh);
    let pipe = read_pipe(case, &opts.cloud, &mesh, &geom)?;
    let tracker = Tracker::new(&mesh, &geom);
    let mut snapshots = Vec::new();
    for (t, name) in list_times(case)? {
        // Time 0 is the initial condition, not a result.
        if t < opts.from || t == 0.0 {
            continue;
        }
        snapshots.push(snapshot(
            case, &name, t, &mesh, &geom, &tracker, &pipe, opts,
        )?);
    }
    let last = snapshots.last().map_or(f64::INFINITY, |s| s.time);
    let step_gradient = match &opts.log {
        Some(path) => Some(step_gradient(path, opts.from, last)?),
        None => None,
    };
    Ok(RiserReport {
        pipe,
        edges: opts.edges.clone(),
        snapshots,
        step_gradient,
    })
}

/// The driving gradient of each time step in `from..=to` of a solver log (the last "Pressure
/// gradient source: ..., pressure gradient = G" line after each "Time = t" line), averaged.
pub fn step_gradient(log: &Path, from: f64, to: f64) -> FoamResult<StepGradient> {
    let text = std::fs::read_to_string(log)
        .map_err(|e| FoamError::file(log, format!("cannot read the log: {e}")))?;
    let mut steps: Vec<(f64, f64)> = Vec::new();
    let mut time: Option<f64> = None;
    for line in text.lines() {
        if let Some(t) = line.strip_prefix("Time = ") {
            time = t.trim().parse().ok();
        } else if let (Some(t), Some(rest)) = (time, line.split("pressure gradient = ").nth(1))
            && line.starts_with("Pressure gradient source")
            && let Ok(g) = rest.trim().parse::<f64>()
        {
            match steps.last_mut() {
                Some(last) if last.0 == t => last.1 = g,
                _ => steps.push((t, g)),
            }
        }
    }
    let g: Vec<f64> = steps
        .iter()
        .filter(|(t, _)| *t >= from && *t <= to)
        .map(|(_, g)| *g)
        .collect();
    if g.len() < 10 {
        return Err(FoamError::file(
            log,
            format!(
                "riser-report: {} time steps with a meanVelocityForce gradient between {from} and \
                 {to} s; at least 10 are needed",
                g.len()
            ),
        ));
    }
    let mean = g.iter().sum::<f64>() / g.len() as f64;
    let block = g.len() / 10;
    let blocks: Vec<f64> = (0..10)
        .map(|b| g[b * block..(b + 1) * block].iter().sum::<f64>() / block as f64)
        .collect();
    let bm = blocks.iter().sum::<f64>() / 10.0;
    let var = blocks.iter().map(|x| (x - bm).powi(2)).sum::<f64>() / 9.0;
    Ok(StepGradient {
        mean,
        stderr: (var / 10.0).sqrt(),
        steps: g.len(),
    })
}

fn read_pipe(case: &Path, cloud: &str, mesh: &PolyMesh, geom: &Geometry) -> FoamResult<Pipe> {
    let the_case = Case::read(case)?;
    let g = read_g(case)?;
    let (axis, g_mag) = if g.norm() > 0.0 {
        (-g / g.norm(), g.norm())
    } else {
        (Vector3::z(), 0.0)
    };
    let (lo, hi) = mesh
        .points
        .iter()
        .map(|x| x.dot(&axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
            (a.min(z), b.max(z))
        });
    let wall_area: f64 = mesh
        .patches
        .iter()
        .filter(|p| p.kind == "wall")
        .flat_map(|p| p.start..p.start + p.size)
        .map(|f| geom.face_mag_areas[f])
        .sum();
    if wall_area <= 0.0 {
        return Err(FoamError::msg(format!(
            "riser-report: {}: the mesh has no wall patch",
            case.display()
        )));
    }
    Ok(Pipe {
        volume: geom.cell_volumes.iter().sum(),
        length: hi - lo,
        wall_area,
        axis,
        g: g_mag,
        carrier: Carrier::read(case)?,
        options: FvOptions::read(&the_case)?,
        drag: read_drag(&the_case, cloud)?,
        start: lo,
    })
}

/// The drag law of `cloud`'s properties, if the case has that cloud and the law.
fn read_drag(case: &Case, cloud: &str) -> FoamResult<Option<Drag>> {
    if !case
        .root
        .join(format!("constant/{cloud}Properties"))
        .is_file()
    {
        return Ok(None);
    }
    let settings = CloudSettings::read(case, cloud)?;
    Ok(settings.forces.into_iter().find_map(|f| match f {
        Force::Drag(d) => Some(d),
        _ => None,
    }))
}

/// The relative velocity (m/s) at which `drag` on a particle of diameter `d` and density `rho_p`
/// in water of fraction `alpha_c` equals its buoyant weight (bisection; the drag grows with the
/// relative velocity).
pub fn drag_law_slip(
    drag: &Drag,
    d: f64,
    rho_p: f64,
    water: &Carrier,
    alpha_c: f64,
    g: f64,
) -> f64 {
    let mass = rho_p * std::f64::consts::PI / 6.0 * d * d * d;
    let weight = mass * g * (1.0 - water.rho / rho_p);
    let mu = water.rho * water.nu;
    let force = |u: f64| {
        let x = Particle {
            mass,
            d,
            rho_p,
            re: water.rho * u * d / mu,
            mu_c: mu,
            alpha_c,
            rho_c: water.rho,
        };
        drag.sp(&x) * u
    };
    if weight.is_nan() || weight <= 0.0 {
        return 0.0;
    }
    let mut hi = 1e-3;
    while force(hi) < weight && hi < 1e3 {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if force(mid) < weight {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A cell field's internal values, if its file exists.
fn cell_values<T: crate::field::FieldValue>(
    dir: &Path,
    name: &str,
    n: usize,
) -> FoamResult<Option<(Vec<T>, foam::Dict)>> {
    let path = dir.join(name);
    if !path.exists() && !dir.join(format!("{name}.gz")).exists() {
        return Ok(None);
    }
    let f = foam::read_file(&path)?;
    let v = read_values::<T>(&f.body, "internalField", n)?;
    Ok(Some((v, f.body)))
}

#[allow(clippy::too_many_arguments)]
fn snapshot(
    case: &Path,
    name: &str,
    time: f64,
    mesh: &PolyMesh,
    geom: &Geometry,
    tracker: &Tracker,
    pipe: &Pipe,
    opts: &RiserOptions,
) -> FoamResult<Snapshot> {
    let dir = case.join(name);
    let n = mesh.n_cells();
    let u_name = pipe.carrier.field("U");
    let (u, _) = cell_values::<Vector3<f64>>(&dir, &u_name, n)?.ok_or_else(|| {
        FoamError::file(
            &dir.join(&u_name),
            "riser-report: the velocity field is missing",
        )
    })?;
    let alpha_file = cell_values::<f64>(&dir, &pipe.carrier.field("alpha"), n)?;
    let alpha = alpha_file
        .as_ref()
        .map(|(a, _)| a.clone())
        .unwrap_or_else(|| vec![1.0; n]);
    let nut_wall = cell_values::<f64>(&dir, &pipe.carrier.field("nut"), n)?.map(|(_, d)| d);
    let mut water_volume = 0.0;
    let mut water_flux = 0.0;
    for c in 0..n {
        let v = geom.cell_volumes[c];
        water_volume += alpha[c] * v;
        water_flux += alpha[c] * u[c].dot(&pipe.axis) * v;
    }
    // The wall shear along the axis, area-weighted over the wall faces.
    let mut shear = 0.0;
    let mut area = 0.0;
    // A field's values on patch `p` where its file gives them, else `fallback` per face.
    let patch_values = |d: Option<&foam::Dict>,
                        p: &crate::mesh::Patch,
                        fallback: &dyn Fn(usize) -> f64|
     -> FoamResult<Vec<f64>> {
        if let Some(d) = d {
            let bf = d.dict("boundaryField")?;
            if let Some(pd) = bf.dict(&p.name).ok().filter(|pd| pd.get("value").is_some()) {
                return read_values::<f64>(pd, "value", p.size);
            }
        }
        Ok((0..p.size).map(fallback).collect())
    };
    for p in mesh.patches.iter().filter(|p| p.kind == "wall") {
        // The face values the wall's stress uses: nut's wall-function value and the volume
        // fraction's face value (the cell's where the file has none).
        let nut = patch_values(nut_wall.as_ref(), p, &|_| 0.0)?;
        let alpha_w = patch_values(alpha_file.as_ref().map(|(_, d)| d), p, &|i| {
            alpha[mesh.owner[p.start + i]]
        })?;
        for i in 0..p.size {
            let f = p.start + i;
            let c = mesh.owner[f];
            let a = geom.face_mag_areas[f];
            let nrm = geom.face_areas[f] / a;
            let y = nrm.dot(&(geom.face_centres[f] - geom.cell_centres[c]));
            let ut = u[c] - nrm * u[c].dot(&nrm);
            let tau =
                pipe.carrier.rho * alpha_w[i] * (pipe.carrier.nu + nut[i]) * ut.dot(&pipe.axis) / y;
            shear += tau * a;
            area += a;
        }
    }
    let parcels = Parcels::read(&dir, &opts.cloud)?;
    let xs = tracker.parcel_positions(
        &parcels,
        &dir.join("lagrangian").join(&opts.cloud).join("coordinates"),
    )?;
    let n_class = opts.edges.len() - 1;
    let mut classes = vec![ClassFigures::default(); n_class];
    let mut unclassified = 0.0;
    let mut sections = vec![0.0; opts.sections];
    let mut rho_v = 0.0;
    let mut solid = 0.0;
    for (i, x) in xs.iter().enumerate() {
        let d = parcels.d[i];
        let vol = parcels.n_particle[i] * std::f64::consts::PI / 6.0 * d * d * d;
        let w = parcels.u[i].dot(&pipe.axis);
        let cell = parcels.cell[i];
        match opts.edges.windows(2).position(|e| d >= e[0] && d < e[1]) {
            Some(k) => {
                classes[k].parcels += 1;
                classes[k].volume += vol;
                classes[k].volume_flux += vol * w;
                classes[k].volume_slip += vol * (u[cell].dot(&pipe.axis) - w);
                if let Some(drag) = &pipe.drag {
                    let law =
                        drag_law_slip(drag, d, parcels.rho[i], &pipe.carrier, alpha[cell], pipe.g);
                    classes[k].volume_slip_law += vol * law;
                }
            }
            None => unclassified += vol,
        }
        rho_v += parcels.rho[i] * vol;
        solid += vol;
        if opts.sections > 0 {
            let s = ((x.dot(&pipe.axis) - pipe.start) / pipe.length * opts.sections as f64)
                .floor()
                .clamp(0.0, (opts.sections - 1) as f64) as usize;
            sections[s] += vol;
        }
    }
    Ok(Snapshot {
        time,
        classes,
        unclassified,
        water_volume,
        water_flux,
        grad_p: pipe
            .options
            .written_gradients(&dir)?
            .first()
            .copied()
            .flatten(),
        tau_w: if area > 0.0 { shear / area } else { 0.0 },
        sections,
        rho_p: if solid > 0.0 { rho_v / solid } else { 0.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In the Newton regime (Re > 1000) sphereDrag's CdRe is 0.424 Re: the drag is
    /// 0.424 (1/2) rho_c u^2 (pi d^2 / 4), so the terminal velocity has a closed form.
    #[test]
    fn drag_law_slip_of_a_sphere_in_the_newton_regime_is_the_closed_form() {
        let water = Carrier {
            phase: Some("water".into()),
            rho: 1025.0,
            nu: 1.05e-6,
        };
        let (d, rho_p, g) = (0.027, 2000.0, 9.81);
        let buoyant = (rho_p - water.rho) * std::f64::consts::PI / 6.0 * d * d * d * g;
        let closed =
            (buoyant / (0.424 * 0.5 * water.rho * std::f64::consts::PI / 4.0 * d * d)).sqrt();
        let got = drag_law_slip(&Drag::Sphere, d, rho_p, &water, 1.0, g);
        assert!(closed * d / water.nu > 1000.0);
        assert!((got - closed).abs() < 1e-9 * closed, "{got} vs {closed}");
        // Wen and Yu hinder: a lower water fraction needs a smaller slip for the same weight.
        let wy = Drag::WenYu {
            alphac: "alpha.water".into(),
        };
        let free = drag_law_slip(&wy, d, rho_p, &water, 1.0, g);
        let hindered = drag_law_slip(&wy, d, rho_p, &water, 0.9, g);
        assert!(hindered < free, "{hindered} vs {free}");
    }
}
