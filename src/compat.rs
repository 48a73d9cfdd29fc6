//! `--compat v1912`: the one place where the run mode turns into the behaviours it implies.
//!
//! The default mode keeps the physics; `--compat v1912` reproduces Debian's OpenFOAM v1912
//! MPPICFoam bit for bit, including what parity runs showed to be accidents of its implementation
//! (DESIGN.md, "v1912 as measured"). [`Mode::quirks`] turns the mode into [`Quirks`] once; the
//! models read the named quirk they need and never the mode. Depends on nothing of ours.

/// How a run integrates the parcels and which of v1912's accidents it reproduces
/// (`--compat v1912` selects [`Mode::V1912`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// The default: exact for constant acceleration, each parcel moved once per step, and none of
    /// v1912's accidents.
    #[default]
    Accurate,
    /// MPPICFoam v1912's integration and accidents, for regression against it.
    V1912,
}

/// The behaviours a [`Mode`] implies. Each field is one v1912 behaviour, `true` in `--compat
/// v1912` only; each is read in exactly one place (named in its doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Quirks {
    /// Parcels move with the velocity at the start of a sub-step, then update it
    /// (`KinematicParcel::move`), instead of along the exact constant-acceleration trajectory
    /// (`cloud::motion::Motion::move_*`).
    pub explicit_sub_steps: bool,
    /// A parcel injected in a step gets a full injection move, then the step's whole move; the
    /// default moves it for the part of the step after its injection only
    /// (`cloud::motion::Motion`).
    pub injection_double_move: bool,
    /// Sums over parcels (theta, the log's totals, the isotropy model's draws) run in v1912's list
    /// order (origId order in a serial run) instead of storage order (`cloud::Cloud`,
    /// `cloud::mppic::packing`).
    pub orig_id_order: bool,
    /// `DUcDt` (pressureGradient, virtualMass) has a zero `ddt(Uc)` part: v1912 evaluates it after
    /// the time increment has moved Uc's old value up to the current one (`run::fill_carrier`).
    pub du_dt_without_ddt: bool,
    /// A one-way (`coupled false`) MPPIC cloud loses its coupled forces (drag) after the first
    /// step (`run`).
    pub one_way_mppic_loses_drag: bool,
    /// Step 1's `fvc::ddt(alphac)` is zero: v1912 stores the old value lazily, on first use, so it
    /// equals the current one in the first step of a run (`flow::Flow::set_alpha_c`). The default
    /// takes the start cloud's alpha_c as the old value, with the parcels of a manual injection at
    /// the start time counted in it where they are injected (`run`): the first step's
    /// `ddt(alphac)` then comes from the parcels' motion, not from a start bed appearing.
    pub first_ddt_alpha_zero: bool,
    /// Stochastic isotropy's three Gaussian draws fill z, then y, then x (GCC evaluates the vector
    /// constructor's arguments right to left); the default fills x, y, z
    /// (`cloud::mppic::models::stochastic_isotropy`).
    pub isotropy_draws_zyx: bool,
    /// A restart starts the cloud's random stream at its seed again and ignores coarsefoam's own
    /// state file; the default continues the stream, so that a run of 2T equals T plus a restart
    /// for T (`run`).
    pub restart_reseeds: bool,
    /// Time directories hold only their rounded (`writePrecision`) files and a restart reads them;
    /// the default also writes a round-trip copy and restarts from it (`case::exact`, `run`).
    pub restart_from_rounded: bool,
    /// No coarse graining: MPPICFoam clips alpha_c at 1 - alphaMax instead (`run`).
    pub no_coarse_graining: bool,
    /// On cyclic pairs, two of v1912's `updateAverages` sums are off at the coupled points of a
    /// `dual` average: the Sauter radius, a copy of the (already summed) volume fraction, is summed
    /// over the pairs again by its `average(weight)`, and the collision frequency is divided by a
    /// weight that was never summed. The default sums each deposit once
    /// (`cloud::mppic::models::Averages::update_with`, told through `AveragingMesh::set_quirks`).
    pub coupled_average_resync: bool,
    /// v1912 has only its own momentum coupling, which does not give the carrier what the parcels
    /// lose; the default runs the conserving one where the case asks for it
    /// (`sourceTerms.conservative true`, `flow::coupling`), v1912 ignores the keyword.
    pub semi_implicit_drag_unbalanced: bool,
}

impl Mode {
    /// The behaviours this mode implies.
    pub fn quirks(self) -> Quirks {
        let v = self == Mode::V1912;
        Quirks {
            explicit_sub_steps: v,
            injection_double_move: v,
            orig_id_order: v,
            du_dt_without_ddt: v,
            one_way_mppic_loses_drag: v,
            first_ddt_alpha_zero: v,
            isotropy_draws_zyx: v,
            restart_reseeds: v,
            restart_from_rounded: v,
            no_coarse_graining: v,
            coupled_average_resync: v,
            semi_implicit_drag_unbalanced: v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_mode_has_no_quirk_and_v1912_all() {
        assert_eq!(Mode::Accurate.quirks(), Quirks::default());
        let q = Mode::V1912.quirks();
        let all = [
            q.explicit_sub_steps,
            q.injection_double_move,
            q.orig_id_order,
            q.du_dt_without_ddt,
            q.one_way_mppic_loses_drag,
            q.first_ddt_alpha_zero,
            q.isotropy_draws_zyx,
            q.restart_reseeds,
            q.restart_from_rounded,
            q.no_coarse_graining,
            q.coupled_average_resync,
            q.semi_implicit_drag_unbalanced,
        ];
        assert!(all.iter().all(|&b| b), "{q:?}");
    }
}
