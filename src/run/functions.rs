//! The carrier's fields as the function objects see them ([`crate::functions::FieldSource`]):
//! cell fields and the face flux.

use nalgebra::Vector3;

use crate::field::{SurfaceField, VolField};
use crate::flow::Flow;
use crate::functions::FieldSource;

/// The solved carrier's cell fields by object name: velocity, pressure, the continuous phase's
/// volume fraction (DPMFoam/MPPICFoam form), the face flux and the turbulence model's fields; none
/// for a frozen carrier.
pub(super) struct CarrierFields<'a>(pub Option<&'a Flow>);

impl FieldSource for CarrierFields<'_> {
    fn scalar(&self, name: &str) -> Option<&VolField<f64>> {
        let f = self.0?;
        if f.p.name == name {
            return Some(&f.p);
        }
        if f.alpha.name == name && f.form == crate::flow::Form::Dpm {
            return Some(&f.alpha);
        }
        f.turbulence.fields().into_iter().find(|v| v.name == name)
    }

    fn vector(&self, name: &str) -> Option<&VolField<Vector3<f64>>> {
        let f = self.0?;
        (f.u.name == name).then_some(&f.u)
    }

    fn surface(&self, name: &str) -> Option<&SurfaceField> {
        let f = self.0?;
        (f.phi.name == name).then_some(&f.phi)
    }

    fn names(&self) -> Vec<String> {
        let Some(f) = self.0 else {
            return Vec::new();
        };
        let mut v = vec![f.u.name.clone(), f.p.name.clone(), f.phi.name.clone()];
        if f.form == crate::flow::Form::Dpm {
            v.push(f.alpha.name.clone());
        }
        v.extend(f.turbulence.fields().into_iter().map(|x| x.name.clone()));
        v
    }
}
