//! The carrier's fields in a time directory: U, p, phi, the old levels and Crank-Nicolson's
//! `ddt0` fields a restart reads, the fvOptions' state and the turbulence fields.

use super::Flow;
use crate::case::TimeDir;
use crate::case::schemes::DdtScheme;
use crate::field::FvMesh;
use crate::foam::FoamResult;
use crate::foam::write::WriteOptions;
use crate::fv::ddt;

impl Flow {
    /// Writes U, p and phi into a time directory being written.
    pub fn write(
        &self,
        mesh: &FvMesh,
        td: &TimeDir,
        name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        self.u.write(mesh, &td.path(&self.u.name)?, name, opts)?;
        self.p.write(mesh, &td.path(&self.p.name)?, name, opts)?;
        self.phi
            .write(mesh, &td.path(&self.phi.name)?, name, opts)?;
        if self.schemes.ddt_u == DdtScheme::Backward {
            // The old levels, for a restart: backward uses both fields' old-old levels from the
            // first step, and v1912 writes U_0 and phi_0 from then on.
            let mut u0 = self.u_old.clone();
            u0.name = format!("{}_0", self.u.name);
            u0.write(mesh, &td.path(&u0.name)?, name, opts)?;
            let mut phi0 = self.phi_old.clone();
            phi0.name = format!("{}_0", self.phi.name);
            phi0.write(mesh, &td.path(&phi0.name)?, name, opts)?;
        }
        if let Some(cn) = &self.cn {
            // The old levels, for a restart, as v1912 writes them once a field's old-old level
            // exists: U's from the first step, phi's from the step after its first use.
            let mut u0 = self.u_old.clone();
            u0.name = format!("{}_0", self.u.name);
            u0.write(mesh, &td.path(&u0.name)?, name, opts)?;
            let phi0_from = match cn.corr_phi.start {
                ddt::Ddt0Start::Fresh(s) => s + 2,
                ddt::Ddt0Start::Restart => self.start_index + 2,
            };
            if self.time_index() >= phi0_from {
                let mut phi0 = self.phi_old.clone();
                phi0.name = format!("{}_0", self.phi.name);
                phi0.write(mesh, &td.path(&phi0.name)?, name, opts)?;
            }
            for f in [&cn.ddt0_u.field, &cn.corr_u.field] {
                f.write(mesh, &td.path(&f.name)?, name, opts)?;
            }
            let f = &cn.corr_phi.field;
            f.write(mesh, &td.path(&f.name)?, name, opts)?;
            if let Some((_, d)) = &cn.alpha {
                d.field.write(mesh, &td.path(&d.field.name)?, name, opts)?;
            }
        }
        self.options.write_state(td, name, opts)?;
        self.turbulence.write(mesh, td, name, opts)?;
        Ok(())
    }
}
