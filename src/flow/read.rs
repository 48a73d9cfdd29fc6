//! `Flow::read`: the carrier's fields and settings at the start of a run, each part by a function
//! of its own: fvSolution with GAMG's face weights, the form, the schemes of each form, alpha_c's
//! start value, the pressure reference, the old levels of a restart and Crank-Nicolson's state.

use std::path::Path;

use super::time_levels::three_level;
use super::{
    Algorithm, CnState, Controls, CouplingCarry, Ddt0, Flow, Form, Schemes, V3, turbulence,
};
use crate::case::Case;
use crate::case::schemes::{DdtScheme, FvSchemes, GradScheme, LaplacianScheme, SnGrad};
use crate::case::solution::FvSolution;
use crate::case::transport::Carrier;
use crate::field::{Bc, FieldValue, FvMesh, SurfaceField, VolField};
use crate::foam::{Dims, FoamError, FoamResult};
use crate::fv::{ddt, fvc};

impl Flow {
    /// Reads the carrier fields of time directory `start_dir`; the settings (transport, gravity,
    /// fvSchemes, fvSolution, fvOptions, turbulence) are the case's.
    pub fn read(case: &Case, start_dir: &Path, mesh: &FvMesh) -> FoamResult<Flow> {
        let carrier = &case.transport;
        let solution = solution_with_face_weights(case.solution()?, mesh);
        let controls = Controls::read(&solution)?;
        let form = match (controls.algorithm, &carrier.phase) {
            (Algorithm::Piso, _) => Form::Ico,
            (Algorithm::Pimple, None) => Form::Pimple,
            (Algorithm::Pimple, Some(_)) => Form::Dpm,
        };
        let u_name = carrier.field("U");
        let phi_name = carrier.field("phi");
        let u = VolField::<V3>::read(&start_dir.join(&u_name), mesh)?;
        let p = VolField::<f64>::read(&start_dir.join("p"), mesh)?;
        // Laminar (Stokes), a RAS or an LES model (turbulence::read refuses what is not solved).
        let turbulence = turbulence::read(
            case,
            start_dir,
            mesh,
            carrier.phase.as_deref(),
            carrier.nu,
            &u,
        )?;
        let phi_path = start_dir.join(&phi_name);
        let phi = if exists(&phi_path) {
            SurfaceField::read(&phi_path, mesh)?
        } else {
            fvc::flux(mesh, &u, &phi_name)
        };
        let fs = case.schemes()?;
        let schemes = match form {
            Form::Ico | Form::Pimple => {
                // pisoFoam (PISO with a turbulence model) takes divDevReff as pimpleFoam does.
                let dev_reff = form == Form::Pimple || turbulence.is_modelled();
                single_phase_schemes(fs, carrier, dev_reff)?
            }
            Form::Dpm => dpm_schemes(fs, carrier)?,
        };
        let alpha = start_alpha(mesh, &carrier.field("alpha"));
        let g = if form == Form::Dpm {
            case.g
        } else {
            V3::zeros()
        };
        let p_ref = pressure_reference(&p, &controls, mesh)?;
        let (start_index, _) = read_time_index(start_dir)?;
        let restart_old = if three_level(schemes.ddt_u) {
            read_old_level(start_dir, mesh, &u_name, &phi_name)?
        } else {
            None
        };
        let cn = match schemes.ddt_u {
            DdtScheme::CrankNicolson(psi) => Some(crank_nicolson_state(
                psi,
                ddt::Ddt0Start::Fresh(start_index + 1),
                (form, &schemes, carrier),
                (start_dir, mesh),
                (&u, &phi),
            )?),
            _ => None,
        };
        check_alpha_crank_nicolson(form, &schemes, fs, carrier)?;
        let mut options = crate::fv::options::FvOptions::read(case)?;
        options.read_state(start_dir)?;
        Ok(Flow {
            form,
            u_old: u.clone(),
            phi_old: phi.clone(),
            u_old_old: u.clone(),
            phi_old_old: phi.clone(),
            step_index: 0,
            dt_prev: None,
            u,
            p,
            phi,
            nu: carrier.nu,
            alpha_old: alpha.internal.clone(),
            alpha_old_old: alpha.internal.clone(),
            alpha_old_restored: false,
            alpha,
            g,
            solution,
            controls,
            schemes,
            p_ref,
            cumulative_cont_err: 0.0,
            div_buf: Vec::new(),
            solver_cache: Vec::new(),
            source_buf: Vec::new(),
            options,
            momentum_source: None,
            time: 0.0,
            cloud_source: None,
            alpha_set: false,
            alpha_started: false,
            first_ddt_alpha_zero: false,
            restart_state: true,
            carry: CouplingCarry::new(),
            cn,
            start_index,
            restart_old,
            turbulence,
        })
    }
}

/// Whether a field file is there (plain or gzipped).
fn exists(path: &Path) -> bool {
    path.exists() || path.with_extension("gz").exists()
}

/// The case's fvSolution with faceAreaPair weights for GAMG, computed once per mesh as OpenFOAM
/// does; the shared weights also let the agglomeration be cached between solves.
fn solution_with_face_weights(solution: &FvSolution, mesh: &FvMesh) -> FvSolution {
    let mut solution = solution.clone();
    let areas: Vec<[f64; 3]> = mesh.sf[..mesh.n_internal]
        .iter()
        .map(|s| [s.x, s.y, s.z])
        .collect();
    solution.set_face_weights(std::sync::Arc::from(crate::linalg::face_area_pair_weights(
        &areas,
    )));
    solution
}

/// icoFoam's, pisoFoam's and pimpleFoam's schemes (`dev_reff`: the stress term is divDevReff,
/// not icoFoam's laplacian(nu, U)).
fn single_phase_schemes(fs: &FvSchemes, carrier: &Carrier, dev_reff: bool) -> FoamResult<Schemes> {
    let u_name = carrier.field("U");
    let phi_name = carrier.field("phi");
    let ddt_u = fs.ddt(&format!("ddt({u_name})"))?;
    let grad_p = fs.grad("grad(p)")?;
    let mut lap_u = if !dev_reff {
        fs.laplacian(&format!("laplacian(nu,{u_name})"))?
    } else {
        fs.div(&format!("div((nuEff*dev2(T(grad({u_name})))))"))?;
        fs.laplacian(&format!("laplacian(nuEff,{u_name})"))?
    };
    // icoFoam asks for grad(U) only for a corrected laplacian's correction.
    let grad_u = if dev_reff || corrected(lap_u) {
        fs.grad(&format!("grad({u_name})"))?
    } else {
        GradScheme::GaussLinear
    };
    lap_u.grad = grad_u;
    let mut lap_p = fs.laplacian(&format!("laplacian((1|A({u_name})),p)"))?;
    lap_p.grad = grad_p;
    fs.interpolation(&format!("interpolate((1|A({u_name})))"))?;
    fs.interpolation("flux(HbyA)")?;
    let div_key = format!("div({phi_name},{u_name})");
    let div_u = fs.div(&div_key)?;
    Ok(Schemes {
        ddt_u,
        ddt_alpha: DdtScheme::Euler,
        div_u,
        lap_u,
        lap_p,
        sn_grad_p: SnGrad::Corrected,
        grad_p,
        grad_u,
        div_grad: fs.div_grad(&div_key, &u_name)?,
    })
}

/// DPMFoam's continuous-phase schemes (alpha_c inside the time derivative, the stress and the
/// pressure equation).
fn dpm_schemes(fs: &FvSchemes, carrier: &Carrier) -> FoamResult<Schemes> {
    let u_name = carrier.field("U");
    let alpha_name = carrier.field("alpha");
    let nu_eff = carrier.field("nuEff");
    let ddt_u = fs.ddt(&format!("ddt({alpha_name},{u_name})"))?;
    let ddt_alpha = fs.ddt(&format!("ddt({alpha_name})"))?;
    let grad_u = fs.grad(&format!("grad({u_name})"))?;
    fs.div(&format!(
        "div((({alpha_name}*{nu_eff})*dev2(T(grad({u_name})))))"
    ))?;
    fs.interpolation(&format!("interpolate({alpha_name})"))?;
    let mut lap_u = fs.laplacian(&format!("laplacian(({alpha_name}*{nu_eff}),{u_name})"))?;
    lap_u.grad = grad_u;
    let mut lap_p = fs.laplacian("laplacian((alphacf*Dp),p)")?;
    let sn_grad_p = fs.sn_grad("snGrad(p)")?;
    let uses_grad_p =
        corrected(lap_p) || matches!(sn_grad_p, SnGrad::Corrected | SnGrad::Limited(_));
    let grad_p = if uses_grad_p {
        fs.grad("grad(p)")?
    } else {
        GradScheme::GaussLinear
    };
    lap_p.grad = grad_p;
    let div_key = format!("div({},{u_name})", carrier.field("alphaPhi"));
    Ok(Schemes {
        ddt_u,
        ddt_alpha,
        div_u: fs.div(&div_key)?,
        lap_u,
        lap_p,
        sn_grad_p,
        grad_p,
        grad_u,
        div_grad: fs.div_grad(&div_key, &u_name)?,
    })
}

/// alpha_c at the start: 1 until a cloud displaces the fluid (DPMFoam: max(1 - theta, alphacMin)).
fn start_alpha(mesh: &FvMesh, name: &str) -> VolField<f64> {
    VolField::uniform(
        mesh,
        name,
        Dims::Numeric(vec![0.0; 7]),
        1.0,
        mesh.patches
            .iter()
            .map(|p| {
                if p.is_empty_patch() {
                    Bc::Empty
                } else {
                    Bc::Calculated
                }
            })
            .collect(),
    )
}

/// The pressure reference (cell, value) when no patch fixes p: fvSolution's pRefCell and
/// pRefValue, which must be there and name a cell.
fn pressure_reference(
    p: &VolField<f64>,
    c: &Controls,
    mesh: &FvMesh,
) -> FoamResult<Option<(usize, f64)>> {
    if !p.needs_reference() {
        return Ok(None);
    }
    let (Some(cell), Some(value)) = (c.p_ref_cell, c.p_ref_value) else {
        return Err(FoamError::at(
            &c.dict.pos,
            "p has no fixed-value patch, so it needs a reference: give pRefCell and \
             pRefValue in the PISO/PIMPLE dictionary of fvSolution",
        ));
    };
    if cell >= mesh.n_cells {
        return Err(FoamError::at(
            &c.dict.pos,
            format!(
                "pRefCell {cell} is not a cell (the mesh has {})",
                mesh.n_cells
            ),
        ));
    }
    Ok(Some((cell, value)))
}

/// The old level written beside the start fields (`U_0`, `phi_0`) for a three-level scheme, if
/// both are there.
fn read_old_level(
    start_dir: &Path,
    mesh: &FvMesh,
    u_name: &str,
    phi_name: &str,
) -> FoamResult<Option<(VolField<V3>, SurfaceField)>> {
    let up = start_dir.join(format!("{u_name}_0"));
    let pp = start_dir.join(format!("{phi_name}_0"));
    if !(exists(&up) && exists(&pp)) {
        return Ok(None);
    }
    let mut u0 = VolField::<V3>::read(&up, mesh)?;
    u0.name = u_name.to_string();
    let mut p0 = SurfaceField::read(&pp, mesh)?;
    p0.name = phi_name.to_string();
    Ok(Some((u0, p0)))
}

/// Crank-Nicolson's `ddt0` fields (read at a restart, else zero and counting from `fresh`).
fn crank_nicolson_state(
    psi: f64,
    fresh: ddt::Ddt0Start,
    (form, schemes, carrier): (Form, &Schemes, &Carrier),
    (start_dir, mesh): (&Path, &FvMesh),
    (u, phi): (&VolField<V3>, &SurfaceField),
) -> FoamResult<CnState> {
    let u_name = carrier.field("U");
    let alpha_name = carrier.field("alpha");
    let phi_name = carrier.field("phi");
    let ddt0_name = if form == Form::Dpm {
        format!("ddt0({alpha_name},{u_name})")
    } else {
        format!("ddt0({u_name})")
    };
    let alpha_cn = match schemes.ddt_alpha {
        DdtScheme::CrankNicolson(pa) if form == Form::Dpm => Some((
            pa,
            Ddt0::at_start(
                fresh,
                ddt0_vol::<f64>(
                    mesh,
                    start_dir,
                    &format!("ddt0({alpha_name})"),
                    &Dims::Numeric(vec![0.0; 7]),
                )?,
            ),
        )),
        _ => None,
    };
    let corr_phi_name = format!("ddtCorrDdt0({phi_name})");
    let cp = start_dir.join(&corr_phi_name);
    let corr_phi = if exists(&cp) {
        Ddt0 {
            field: SurfaceField::read(&cp, mesh)?,
            start: ddt::Ddt0Start::Restart,
            k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, ddt::Ddt0Start::Restart),
        }
    } else {
        let mut dims = phi.dims.clone();
        per_second(&mut dims);
        Ddt0 {
            field: SurfaceField::zeros(mesh, &corr_phi_name, dims, true),
            start: fresh,
            k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, fresh),
        }
    };
    Ok(CnState {
        psi,
        ddt0_u: Ddt0::at_start(fresh, ddt0_vol(mesh, start_dir, &ddt0_name, &u.dims)?),
        corr_u: Ddt0::at_start(
            fresh,
            ddt0_vol(mesh, start_dir, &format!("ddtCorrDdt0({u_name})"), &u.dims)?,
        ),
        corr_phi,
        alpha: alpha_cn,
    })
}

/// Refuses Crank-Nicolson on `ddt(alpha)` without it on `ddt(alpha,U)` (DPMFoam form).
fn check_alpha_crank_nicolson(
    form: Form,
    schemes: &Schemes,
    fs: &FvSchemes,
    carrier: &Carrier,
) -> FoamResult<()> {
    if form != Form::Dpm
        || !matches!(schemes.ddt_alpha, DdtScheme::CrankNicolson(_))
        || matches!(schemes.ddt_u, DdtScheme::CrankNicolson(_))
    {
        return Ok(());
    }
    let (alpha_name, u_name) = (carrier.field("alpha"), carrier.field("U"));
    let key = format!("ddt({alpha_name})");
    let (_, pos) = fs.lookup("ddtSchemes", &key)?;
    Err(FoamError::at(
        &pos,
        format!(
            "'{key}': CrankNicolson is supported only with ddt({alpha_name},{u_name}) \
             CrankNicolson too (accepted for '{key}' here: Euler, backward)"
        ),
    ))
}

/// `calculated` on every patch but the constraint ones (empty, cyclic, symmetry), which keep their
/// type: what OpenFOAM gives a field made from a value (the `ddt0` fields).
fn calculated_bcs<T: FieldValue>(mesh: &FvMesh) -> Vec<Bc<T>> {
    mesh.patches
        .iter()
        .map(|p| match p.kind.as_str() {
            _ if p.is_empty_patch() => Bc::Empty,
            _ if p.coupled() => Bc::Cyclic,
            "symmetry" => Bc::Symmetry,
            "symmetryPlane" => Bc::SymmetryPlane,
            _ => Bc::Calculated,
        })
        .collect()
}

/// A `ddt0` vol field named `name`: read from `start_dir` if there (a restart), else zero.
fn ddt0_vol<T: FieldValue>(
    mesh: &FvMesh,
    start_dir: &Path,
    name: &str,
    dims: &Dims,
) -> FoamResult<Ddt0<VolField<T>>> {
    let path = start_dir.join(name);
    let (field, start) = if exists(&path) {
        (VolField::read(&path, mesh)?, ddt::Ddt0Start::Restart)
    } else {
        let mut dims = dims.clone();
        per_second(&mut dims);
        let f = VolField::uniform(mesh, name, dims, T::zero(), calculated_bcs(mesh));
        (f, ddt::Ddt0Start::Fresh(0))
    };
    Ok(Ddt0 {
        field,
        start,
        k: ddt::CnCoeffs::new(0.0, 1.0, 1.0, 0, start),
    })
}

/// Divides a dimension set by time (the dimensions of a time derivative).
fn per_second(dims: &mut Dims) {
    if let Dims::Numeric(v) = dims
        && v.len() > 2
    {
        v[2] -= 1.0;
    }
}

/// `index` and `deltaT` (s) of a start directory's uniform/time; `(0, None)` without one.
fn read_time_index(start_dir: &Path) -> FoamResult<(i64, Option<f64>)> {
    let path = start_dir.join("uniform/time");
    if !path.exists() {
        return Ok((0, None));
    }
    let f = crate::foam::read_file(&path)?;
    let index = f.body.label_or("index", 0)?.max(0);
    let dt = match f.body.get("deltaT") {
        Some(_) => Some(f.body.scalar("deltaT")?),
        None => None,
    };
    Ok((index, dt))
}

/// True if the laplacian scheme has an explicit non-orthogonal correction (which takes the
/// field's gradient scheme).
fn corrected(s: LaplacianScheme) -> bool {
    matches!(s.sn_grad, SnGrad::Corrected | SnGrad::Limited(_))
}
