//! Patch conditions of volume fields, with OpenFOAM's coefficient interface: a face value is
//! `valueInternalCoeffs * cell value + valueBoundaryCoeffs` and a normal gradient is
//! `gradientInternalCoeffs * cell value + gradientBoundaryCoeffs`; the implicit operators build their
//! boundary matrix coefficients from these.

use nalgebra::{Matrix3, Vector3};

use super::function1::Function1;
use super::fvmesh::FvPatch;
use super::value::FieldValue;
use crate::foam::{FoamError, FoamResult};

/// The patch condition types coarsefoam supports (OpenFOAM's type names).
pub const SUPPORTED: &[&str] = &[
    "fixedValue",
    "zeroGradient",
    "calculated",
    "noSlip",
    "slip",
    "symmetry",
    "symmetryPlane",
    "empty",
    "fixedGradient",
    "fixedFluxPressure",
    "extrapolatedCalculated",
    "cyclic",
    "inletOutlet",
    "pressureInletOutletVelocity",
    "outletInlet",
    "totalPressure",
    "uniformTotalPressure",
    "uniformFixedValue",
    "flowRateInletVelocity",
    "interstitialInletVelocity",
];

/// A patch condition type.
#[derive(Clone, Debug, PartialEq)]
pub enum Bc<T> {
    /// A given value.
    FixedValue,
    /// Zero velocity (a fixed value of zero, written without `value`).
    NoSlip,
    /// Zero normal gradient.
    ZeroGradient,
    /// A given normal gradient (units of the field per m).
    FixedGradient(Vec<T>),
    /// A normal gradient set by the pressure equation so that the flux through the patch is the
    /// one the velocity condition gives (`fixedFluxPressure`, OpenFOAM's `constrainPressure`).
    FixedFluxPressure(Vec<T>),
    /// Values set by the code that computes the field; not usable in an implicit operator.
    Calculated,
    /// Calculated, evaluated as the adjacent cell value.
    ExtrapolatedCalculated,
    /// Zero normal component, zero normal gradient of the tangential part (`slip`).
    Slip,
    /// The `symmetry` constraint.
    Symmetry,
    /// The `symmetryPlane` constraint.
    SymmetryPlane,
    /// No faces: the direction is not solved.
    Empty,
    /// Coupled to the neighbour patch of a translational cyclic pair (the coupling is the mesh
    /// patch's): the face value interpolates the cells on both sides.
    Cyclic,
    /// `inletValue` where the flux enters, zero gradient where it leaves (a mixed condition whose
    /// value fraction is 1 on inflow faces).
    InletOutlet {
        /// Value on inflow faces.
        inlet: Vec<T>,
        /// Value fraction per face (1 inflow, 0 outflow), from the last flux update.
        frac: Vec<f64>,
        /// The flux field's name (`phi` keyword).
        phi: String,
    },
    /// `outletValue` where the flux leaves, zero gradient where it enters (the mirror of
    /// inletOutlet: value fraction 1 on outflow faces).
    OutletInlet {
        /// Value on outflow faces.
        outlet: Vec<T>,
        /// Value fraction per face (1 outflow, 0 inflow), from the last flux update.
        frac: Vec<f64>,
        /// The flux field's name (`phi` keyword).
        phi: String,
    },
    /// A fixed value given as a function of time (`uniformValue`, a `Function1`), set at the start
    /// of each time step.
    UniformFixedValue(Function1<T>),
    /// Velocity of a given volumetric flow rate (m^3/s, a `Function1` of time) into the domain,
    /// uniform over the patch along the inward normal: `-n Q / sum |S_f|` (scalar time functions
    /// only; vector fields only).
    FlowRateInletVelocity(Function1<f64>),
    /// Kinematic total pressure (m^2/s^2): `p0 - 0.5 |U|^2` on inflow faces, `p0` on outflow faces,
    /// from the velocity patch values and the flux of the last update (the incompressible form;
    /// scalar fields only).
    TotalPressure {
        /// Total pressure per face.
        p0: Vec<T>,
        /// `uniformTotalPressure`: p0 as a function of time (`p0` set from it at each step).
        uniform: Option<Function1<T>>,
        /// The velocity field's name (`U` keyword).
        u: String,
        /// The flux field's name (`phi` keyword).
        phi: String,
    },
    /// Velocity through a packed or fluidised bed's inlet (MPPICFoam's Goldschmidt tutorial): the
    /// superficial `inletVelocity` divided by the carrier volume fraction on the face,
    /// `U_b = inletVelocity / alpha_b`, set when alpha changes (vector fields only).
    InterstitialInletVelocity {
        /// Superficial (volume-averaged) inlet velocity per face (m/s).
        inlet: Vec<T>,
        /// The volume-fraction field's name (`alpha` keyword).
        alpha: String,
        /// The flux field's name (`phi` keyword).
        phi: String,
    },
    /// Velocity: zero gradient on outflow; on inflow the tangential part is zero and the normal
    /// part zero-gradient (a direction-mixed condition with fraction `neg(phi) (I - n n)`).
    PressureInletOutletVelocity {
        /// Value fraction tensor per face, from the last flux update.
        frac: Vec<Matrix3<f64>>,
        /// The flux field's name.
        phi: String,
    },
}

impl<T: FieldValue> Bc<T> {
    /// OpenFOAM's type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Bc::FixedValue => "fixedValue",
            Bc::NoSlip => "noSlip",
            Bc::ZeroGradient => "zeroGradient",
            Bc::FixedGradient(_) => "fixedGradient",
            Bc::FixedFluxPressure(_) => "fixedFluxPressure",
            Bc::Calculated => "calculated",
            Bc::ExtrapolatedCalculated => "extrapolatedCalculated",
            Bc::Slip => "slip",
            Bc::Symmetry => "symmetry",
            Bc::SymmetryPlane => "symmetryPlane",
            Bc::Empty => "empty",
            Bc::Cyclic => "cyclic",
            Bc::InletOutlet { .. } => "inletOutlet",
            Bc::PressureInletOutletVelocity { .. } => "pressureInletOutletVelocity",
            Bc::OutletInlet { .. } => "outletInlet",
            Bc::UniformFixedValue(_) => "uniformFixedValue",
            Bc::FlowRateInletVelocity(_) => "flowRateInletVelocity",
            Bc::TotalPressure {
                uniform: Some(_), ..
            } => "uniformTotalPressure",
            Bc::TotalPressure { .. } => "totalPressure",
            Bc::InterstitialInletVelocity { .. } => "interstitialInletVelocity",
        }
    }

    /// True for the conditions that are fixed values with their own rule for the value
    /// (OpenFOAM's fixedValue-derived types; the coefficients are fixedValue's).
    pub fn is_fixed(&self) -> bool {
        matches!(
            self,
            Bc::FixedValue
                | Bc::NoSlip
                | Bc::UniformFixedValue(_)
                | Bc::FlowRateInletVelocity(_)
                | Bc::TotalPressure { .. }
                | Bc::InterstitialInletVelocity { .. }
        )
    }

    /// True if the condition fixes the value (OpenFOAM's `fixesValue()`; true for the mixed types
    /// too, which is what zeroes ddtCorr on them and spares p a reference level).
    pub fn fixes_value(&self) -> bool {
        self.is_fixed()
            || matches!(
                self,
                Bc::InletOutlet { .. }
                    | Bc::OutletInlet { .. }
                    | Bc::PressureInletOutletVelocity { .. }
            )
    }

    /// True if a computed field may overwrite the patch values (OpenFOAM's `assignable()`): false
    /// for fixed values and slip; true for symmetry (a transform condition), inletOutlet and
    /// pressureInletOutletVelocity (which override their mixed base); false for outletInlet
    /// (a plain mixed condition) and the fixed-value types.
    pub fn assignable(&self) -> bool {
        !(self.is_fixed() || matches!(self, Bc::Slip | Bc::OutletInlet { .. }))
    }

    fn is_transform(&self) -> bool {
        matches!(self, Bc::Slip | Bc::Symmetry | Bc::SymmetryPlane)
    }
}

/// The condition of a field on one patch, with its face values.
#[derive(Clone, Debug)]
pub struct PatchField<T> {
    /// The condition.
    pub bc: Bc<T>,
    /// Face values (one per patch face; none on `empty` patches).
    pub value: Vec<T>,
}

fn implicit_error<T: FieldValue>(bc: &Bc<T>, patch: &FvPatch) -> FoamError {
    FoamError::msg(format!(
        "patch '{}': a '{}' condition cannot be used in an implicit operator (it has no \
         coefficients); use fixedValue, zeroGradient, fixedGradient or a constraint type",
        patch.name,
        bc.type_name()
    ))
}

/// The per-direction factors `sqrt|S_ii|` of a direction-mixed fraction (OpenFOAM's
/// `snGradTransformDiag`).
fn dm_diag<T: FieldValue>(s: &Matrix3<f64>) -> T {
    T::from_diag(&Vector3::new(
        s[(0, 0)].abs().sqrt(),
        s[(1, 1)].abs().sqrt(),
        s[(2, 2)].abs().sqrt(),
    ))
}

impl<T: FieldValue> PatchField<T> {
    /// Updates flux-dependent conditions from the patch faces' flux `phi` (OpenFOAM's
    /// `updateCoeffs` of inletOutlet and pressureInletOutletVelocity; the latter also re-evaluates
    /// its values, as OpenFOAM's does).
    pub fn update_flux(&mut self, patch: &FvPatch, phi: &[f64], internal: &[T]) {
        match &mut self.bc {
            Bc::InletOutlet { frac, .. } => {
                for (f, p) in frac.iter_mut().zip(phi) {
                    *f = if *p >= 0.0 { 0.0 } else { 1.0 };
                }
            }
            Bc::OutletInlet { frac, .. } => {
                for (f, p) in frac.iter_mut().zip(phi) {
                    *f = if *p >= 0.0 { 1.0 } else { 0.0 };
                }
            }
            Bc::PressureInletOutletVelocity { frac, .. } => {
                for ((f, p), n) in frac.iter_mut().zip(phi).zip(&patch.nf) {
                    let neg = if *p < 0.0 { 1.0 } else { 0.0 };
                    *f = (Matrix3::identity() - n * n.transpose()) * neg;
                }
                self.evaluate(patch, internal);
            }
            _ => {}
        }
    }

    /// Sets the values of the time-dependent conditions for time `t` (s); `mag_sf` are the patch
    /// faces' areas (m^2). OpenFOAM does this in `updateCoeffs` when the first matrix of the field
    /// is built in a time step, before anything reads the patch values.
    pub fn update_time(&mut self, patch: &FvPatch, mag_sf: &[f64], t: f64) -> FoamResult<()> {
        match &self.bc {
            Bc::UniformFixedValue(f) => {
                let v = f.value(t).map_err(|e| {
                    FoamError::msg(format!("patch '{}', uniformValue: {e}", patch.name))
                })?;
                self.value.iter_mut().for_each(|x| *x = v);
            }
            Bc::TotalPressure {
                uniform: Some(f),
                p0,
                ..
            } => {
                let v = f
                    .value(t)
                    .map_err(|e| FoamError::msg(format!("patch '{}', p0: {e}", patch.name)))?;
                let p0 = vec![v; p0.len()];
                if let Bc::TotalPressure { p0: old, .. } = &mut self.bc {
                    *old = p0;
                }
            }
            Bc::FlowRateInletVelocity(f) => {
                let q = f.value(t).map_err(|e| {
                    FoamError::msg(format!("patch '{}', volumetricFlowRate: {e}", patch.name))
                })?;
                let area: f64 = mag_sf.iter().sum();
                let avg = -q / area;
                for (x, n) in self.value.iter_mut().zip(&patch.nf) {
                    // The normal as a field value: the condition exists for vectors only.
                    let mut v = T::zero();
                    for d in 0..T::N.min(3) {
                        v.set_cmpt(d, n[d] * avg);
                    }
                    *x = v;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Recomputes the face values from the cell values next to the patch (OpenFOAM's `evaluate`).
    pub fn evaluate(&mut self, patch: &FvPatch, internal: &[T]) {
        match &self.bc {
            // Time- and flux-dependent fixed values are set by their own updates
            // (`PatchField::update_time`, `VolField::update_total_pressure`).
            Bc::FixedValue
            | Bc::Calculated
            | Bc::Empty
            | Bc::UniformFixedValue(_)
            | Bc::FlowRateInletVelocity(_)
            | Bc::TotalPressure { .. }
            | Bc::InterstitialInletVelocity { .. } => {}
            Bc::NoSlip => self.value.iter_mut().for_each(|v| *v = T::zero()),
            Bc::ZeroGradient | Bc::ExtrapolatedCalculated => {
                for (v, &c) in self.value.iter_mut().zip(&patch.face_cells) {
                    *v = internal[c as usize];
                }
            }
            Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => {
                for (i, v) in self.value.iter_mut().enumerate() {
                    let c = internal[patch.face_cells[i] as usize];
                    *v = c + g[i] * (1.0 / patch.delta_coeffs[i]);
                }
            }
            Bc::Slip | Bc::Symmetry | Bc::SymmetryPlane => {
                for (i, v) in self.value.iter_mut().enumerate() {
                    let c = internal[patch.face_cells[i] as usize];
                    *v = (c + c.reflect(&patch.nf[i])) * 0.5;
                }
            }
            Bc::Cyclic => {
                if let Some(cp) = &patch.coupling {
                    for (i, v) in self.value.iter_mut().enumerate() {
                        *v = cp.interpolate(patch.face_cells[i], i, internal);
                    }
                }
            }
            Bc::InletOutlet { inlet: r, frac, .. }
            | Bc::OutletInlet {
                outlet: r, frac, ..
            } => {
                let inlet = r;
                for (i, v) in self.value.iter_mut().enumerate() {
                    let c = internal[patch.face_cells[i] as usize];
                    *v = inlet[i] * frac[i] + c * (1.0 - frac[i]);
                }
            }
            Bc::PressureInletOutletVelocity { frac, .. } => {
                for (i, v) in self.value.iter_mut().enumerate() {
                    let c = internal[patch.face_cells[i] as usize];
                    *v = c - c.transform(&frac[i]);
                }
            }
        }
    }

    /// The normal gradient at each face (units of the field per m).
    pub fn sn_grad(&self, patch: &FvPatch, internal: &[T], out: &mut Vec<T>) {
        out.clear();
        for i in 0..self.value.len() {
            let c = internal[patch.face_cells[i] as usize];
            let g = match &self.bc {
                Bc::ZeroGradient => T::zero(),
                Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => g[i],
                Bc::Slip | Bc::Symmetry | Bc::SymmetryPlane => {
                    (c.reflect(&patch.nf[i]) - c) * (0.5 * patch.delta_coeffs[i])
                }
                Bc::Cyclic if patch.coupled() => {
                    let n = patch.coupling.as_ref().map_or(0, |cp| cp.nbr_cells[i]);
                    (internal[n as usize] - c) * patch.delta_coeffs[i]
                }
                Bc::InletOutlet { inlet: r, frac, .. }
                | Bc::OutletInlet {
                    outlet: r, frac, ..
                } => (r[i] - c) * (frac[i] * patch.delta_coeffs[i]),
                Bc::PressureInletOutletVelocity { frac, .. } => {
                    -(c.transform(&frac[i]) * patch.delta_coeffs[i])
                }
                _ => (self.value[i] - c) * patch.delta_coeffs[i],
            };
            out.push(g);
        }
    }

    /// `valueInternalCoeffs` and `valueBoundaryCoeffs` at each face, or an error for conditions
    /// without coefficients. On a cyclic patch they are the patch weights `w` and `1 - w`, and the
    /// boundary coefficient multiplies the neighbour cell's value.
    pub fn value_coeffs(
        &self,
        patch: &FvPatch,
        internal: &[T],
        int_c: &mut Vec<T>,
        bou_c: &mut Vec<T>,
    ) -> FoamResult<()> {
        int_c.clear();
        bou_c.clear();
        for i in 0..self.value.len() {
            let (a, b) = match &self.bc {
                bc if bc.is_fixed() => (T::zero(), self.value[i]),
                Bc::ZeroGradient => (T::splat(1.0), T::zero()),
                Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => {
                    (T::splat(1.0), g[i] * (1.0 / patch.delta_coeffs[i]))
                }
                Bc::Cyclic if patch.coupled() => {
                    let w = patch.coupling.as_ref().map_or(1.0, |cp| cp.weights[i]);
                    (T::splat(w), T::splat(1.0 - w))
                }
                bc if bc.is_transform() => {
                    let c = internal[patch.face_cells[i] as usize];
                    let a = T::splat(1.0) - T::sym_diag(&patch.nf[i]);
                    (a, self.value[i] - a.cmpt_mul(c))
                }
                Bc::InletOutlet { inlet: r, frac, .. }
                | Bc::OutletInlet {
                    outlet: r, frac, ..
                } => (T::splat(1.0 - frac[i]), r[i] * frac[i]),
                Bc::PressureInletOutletVelocity { frac, .. } => {
                    let c = internal[patch.face_cells[i] as usize];
                    let a = T::splat(1.0) - dm_diag::<T>(&frac[i]);
                    (a, self.value[i] - a.cmpt_mul(c))
                }
                bc => return Err(implicit_error(bc, patch)),
            };
            int_c.push(a);
            bou_c.push(b);
        }
        Ok(())
    }

    /// `gradientInternalCoeffs` and `gradientBoundaryCoeffs` at each face; on a cyclic patch
    /// `-deltaCoeffs` and `+deltaCoeffs`, the latter multiplying the neighbour cell's value.
    pub fn gradient_coeffs(
        &self,
        patch: &FvPatch,
        internal: &[T],
        int_c: &mut Vec<T>,
        bou_c: &mut Vec<T>,
    ) -> FoamResult<()> {
        int_c.clear();
        bou_c.clear();
        for i in 0..self.value.len() {
            let dc = patch.delta_coeffs[i];
            let (a, b) = match &self.bc {
                bc if bc.is_fixed() => (T::splat(-dc), self.value[i] * dc),
                Bc::ZeroGradient => (T::zero(), T::zero()),
                Bc::FixedGradient(g) | Bc::FixedFluxPressure(g) => (T::zero(), g[i]),
                Bc::Cyclic if patch.coupled() => (T::splat(-dc), T::splat(dc)),
                bc if bc.is_transform() => {
                    let c = internal[patch.face_cells[i] as usize];
                    let n: &Vector3<f64> = &patch.nf[i];
                    let a = T::sym_diag(n) * (-dc);
                    let sn = (c.reflect(n) - c) * (0.5 * dc);
                    (a, sn - a.cmpt_mul(c))
                }
                Bc::InletOutlet { inlet: r, frac, .. }
                | Bc::OutletInlet {
                    outlet: r, frac, ..
                } => (T::splat(-frac[i] * dc), r[i] * (frac[i] * dc)),
                Bc::PressureInletOutletVelocity { frac, .. } => {
                    let c = internal[patch.face_cells[i] as usize];
                    let a = dm_diag::<T>(&frac[i]) * (-dc);
                    let sn = -(c.transform(&frac[i]) * dc);
                    (a, sn - a.cmpt_mul(c))
                }
                bc => return Err(implicit_error(bc, patch)),
            };
            int_c.push(a);
            bou_c.push(b);
        }
        Ok(())
    }
}

impl<T: FieldValue> PatchField<T> {
    /// Updates an `interstitialInletVelocity` patch from the carrier volume fraction on its faces:
    /// `inletVelocity / alpha_b`.
    pub fn update_interstitial(&mut self, alpha_b: &[f64]) {
        if let Bc::InterstitialInletVelocity { inlet, .. } = &self.bc {
            for ((v, u), a) in self.value.iter_mut().zip(inlet).zip(alpha_b) {
                // Component by component, a division as OpenFOAM's vector / scalar.
                for d in 0..T::N {
                    v.set_cmpt(d, u.cmpt(d) / a);
                }
            }
        }
    }
}

impl PatchField<f64> {
    /// Updates a `totalPressure` patch from the flux `phi` and velocity `u` on its faces:
    /// `p0 - 0.5 (1 - pos0(phi)) |U|^2` (kinematic pressure, m^2/s^2).
    pub fn update_total_pressure(&mut self, phi: &[f64], u: &[Vector3<f64>]) {
        if let Bc::TotalPressure { p0, .. } = &self.bc {
            for (i, v) in self.value.iter_mut().enumerate() {
                let inflow = if phi[i] >= 0.0 { 0.0 } else { 1.0 };
                *v = p0[i] - 0.5 * inflow * u[i].norm_squared();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn patch() -> FvPatch {
        FvPatch {
            name: "w".into(),
            kind: "wall".into(),
            groups: vec![],
            start: 0,
            size: 1,
            face_cells: vec![0],
            nf: vec![Vector3::new(0.0, 1.0, 0.0)],
            delta_coeffs: vec![4.0],
            coupling: None,
        }
    }

    #[test]
    fn coefficients_reproduce_value_and_gradient() {
        let p = patch();
        let cell = [Vector3::new(1.0, 2.0, 3.0)];
        for bc in [
            Bc::FixedValue,
            Bc::ZeroGradient,
            Bc::FixedGradient(vec![Vector3::new(0.5, 0.0, -1.0)]),
            Bc::Slip,
            Bc::SymmetryPlane,
        ] {
            let mut pf = PatchField {
                bc,
                value: vec![Vector3::new(7.0, 0.0, 1.0)],
            };
            pf.evaluate(&p, &cell);
            let (mut a, mut b) = (vec![], vec![]);
            pf.value_coeffs(&p, &cell, &mut a, &mut b).unwrap();
            let v = a[0].component_mul(&cell[0]) + b[0];
            assert!((v - pf.value[0]).norm() < 1e-14, "{:?}", pf.bc);
            pf.gradient_coeffs(&p, &cell, &mut a, &mut b).unwrap();
            let g = a[0].component_mul(&cell[0]) + b[0];
            let mut sn = vec![];
            pf.sn_grad(&p, &cell, &mut sn);
            assert!((g - sn[0]).norm() < 1e-14, "{:?}", pf.bc);
        }
        // Symmetry: normal component removed, tangential kept; snGrad = -n (n·U) dc.
        let mut pf = PatchField {
            bc: Bc::<Vector3<f64>>::Symmetry,
            value: vec![Vector3::zeros()],
        };
        pf.evaluate(&p, &cell);
        assert_eq!(pf.value[0], Vector3::new(1.0, 0.0, 3.0));
        let mut sn = vec![];
        pf.sn_grad(&p, &cell, &mut sn);
        assert_eq!(sn[0], Vector3::new(0.0, -8.0, 0.0));
    }

    #[test]
    fn calculated_has_no_coefficients() {
        let p = patch();
        let pf = PatchField {
            bc: Bc::<f64>::Calculated,
            value: vec![0.0],
        };
        let (mut a, mut b) = (vec![], vec![]);
        let e = pf.value_coeffs(&p, &[1.0], &mut a, &mut b).unwrap_err();
        assert!(e.to_string().contains("calculated"), "{e}");
    }
}
