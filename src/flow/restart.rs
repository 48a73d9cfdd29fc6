//! What the carrier carries between steps beyond the fields v1912 writes (U, p, phi and the old
//! levels `U_0`, `phi_0`, `ddt0(...)`): the continuous-phase fraction's old level, which `backward`
//! and Crank-Nicolson read through `alpha_old_old` at the step after a restart, and the coupling
//! carry's impulse ([`super::coupling`]). Written by the default mode into
//! `uniform/coarsefoamCarrierState` (MPPICFoam does not read it; v1912 starts that level from the
//! start value again and has no carry) so that a restart continues the run exactly.

use std::path::Path;

use super::time_levels::three_level;
use super::{Flow, V3};
use crate::case::TimeDir;
use crate::foam::write::{Format, WriteOptions, fmt_scalar, write_file};
use crate::foam::{self, FoamError, FoamFile, FoamResult, Item};

/// The file's name under `<time>/uniform/`.
pub const STATE_FILE: &str = "coarsefoamCarrierState";

/// The coupling carry's keyword in [`STATE_FILE`].
const IMPULSE_KEY: &str = "couplingImpulse";

impl Flow {
    /// Whether the carrier's old alpha_c level is state of its own to write (a three-level ddt
    /// scheme, in the default mode).
    fn has_alpha_state(&self) -> bool {
        self.restart_state
            && (three_level(self.schemes.ddt_alpha) || three_level(self.schemes.ddt_u))
    }

    /// Writes [`STATE_FILE`] into `td` (nothing with two-level ddt schemes and no coupling carry).
    pub fn write_restart_state(&self, td: &TimeDir, time_name: &str) -> FoamResult<()> {
        let impulse = match self.restart_state && self.carry.enabled {
            true => self.coupling_impulse(),
            false => None,
        };
        if !self.has_alpha_state() && impulse.is_none() {
            return Ok(());
        }
        let mut text = String::new();
        if self.has_alpha_state() {
            text.push_str(&format!("alphaOld {}(", self.alpha_old.len()));
            for (i, &x) in self.alpha_old.iter().enumerate() {
                if i > 0 {
                    text.push(' ');
                }
                fmt_scalar(x, 0, &mut text);
            }
            text.push_str(");\n");
        }
        if let Some(imp) = impulse {
            text.push_str(&format!("{IMPULSE_KEY} {}(", imp.len()));
            for v in &imp {
                text.push('(');
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        text.push(' ');
                    }
                    fmt_scalar(*x, 0, &mut text);
                }
                text.push(')');
            }
            text.push_str(");\n");
        }
        let mut f = FoamFile::new(
            "dictionary",
            STATE_FILE,
            Some(&format!("{time_name}/uniform")),
        );
        f.body = foam::parse_str(&text, None)?.body;
        let opts = WriteOptions {
            format: Format::Ascii,
            precision: 0,
            compress: false,
        };
        write_file(&td.path(&format!("uniform/{STATE_FILE}"))?, &f, &opts)?;
        Ok(())
    }

    /// Reads [`STATE_FILE`] from a start directory, if there, after the start-up `set_alpha_c`:
    /// alpha_c's old level becomes the written one, and the first step's rotation keeps it as the
    /// old-old level (instead of the start value); the coupling carry's impulse goes to the first
    /// source after the restart.
    pub fn read_restart_state(&mut self, start_dir: &Path) -> FoamResult<()> {
        let path = start_dir.join(format!("uniform/{STATE_FILE}"));
        if !self.restart_state || !path.is_file() {
            return Ok(());
        }
        let f = foam::read_file(&path)?;
        let n = self.alpha_old.len();
        if self.has_alpha_state() {
            let e = f
                .body
                .get("alphaOld")
                .ok_or_else(|| FoamError::file(&path, "keyword 'alphaOld' is missing"))?;
            let values = e
                .stream()?
                .iter()
                .find_map(Item::as_list)
                .and_then(|l| l.to_scalars())
                .filter(|v| v.len() == n)
                .ok_or_else(|| {
                    FoamError::at(
                        &e.pos,
                        format!("'alphaOld': expected a list of {n} scalars (one per cell)"),
                    )
                })?;
            self.alpha_old = values;
            self.alpha_old_restored = true;
        }
        if let (Some(e), true) = (f.body.get(IMPULSE_KEY), self.carry.allowed) {
            let values = e
                .stream()?
                .iter()
                .find_map(Item::as_list)
                .and_then(|l| l.to_tuples(3))
                .filter(|v| v.len() == 3 * self.u.internal.len())
                .ok_or_else(|| {
                    FoamError::at(
                        &e.pos,
                        format!(
                            "'{IMPULSE_KEY}': expected a list of {} vectors (one per cell)",
                            self.u.internal.len()
                        ),
                    )
                })?;
            let impulse = values
                .chunks_exact(3)
                .map(|c| V3::new(c[0], c[1], c[2]))
                .collect();
            self.restore_coupling_impulse(impulse);
        }
        Ok(())
    }
}
