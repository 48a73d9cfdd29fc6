//! The carrier as the parcels see it during one cloud step: the carrier fields at the parcels (fed
//! as plain cell and point values; the cloud never sees the flow), what the forces need besides
//! the parcels, and one sub-step's momentum exchange with a cell.

pub mod coupling;
pub mod fill;
pub mod interpolation;

use nalgebra::Vector3;

use crate::foam::FoamResult;

use crate::cloud::forces::ForceModel;
use crate::cloud::settings::{Integration, Interpolation};
use interpolation::{TetTris, VolPointInterpolation};

type V3 = Vector3<f64>;

/// A carrier field as the parcels see it: its interpolation scheme, cell values and (for
/// `cellPoint`) point values.
#[derive(Clone, Debug, Default)]
pub struct CarrierField<T> {
    /// `cell` or `cellPoint`.
    pub scheme: Option<Interpolation>,
    /// One value per cell.
    pub cells: Vec<T>,
    /// One value per mesh point (empty unless the scheme is `cellPoint`).
    pub points: Vec<T>,
}

impl<T: interpolation::FieldValue> CarrierField<T> {
    /// Sets the cell values and, for `cellPoint`, the point values from the cells and the boundary
    /// face values `patches` (one slice per patch; see [`VolPointInterpolation::interpolate`]).
    pub fn set(
        &mut self,
        scheme: Interpolation,
        vpi: &VolPointInterpolation,
        cells: &[T],
        patches: &[&[T]],
    ) -> FoamResult<()> {
        self.scheme = Some(scheme);
        self.cells.clear();
        self.cells.extend_from_slice(cells);
        if scheme == Interpolation::CellPoint {
            self.points.resize(vpi.n_points(), T::zero());
            vpi.interpolate(cells, patches, &mut self.points)?;
        } else {
            self.points.clear();
        }
        Ok(())
    }

    /// A uniform field read by `cell` interpolation (a frozen carrier).
    pub fn uniform(value: T, n_cells: usize) -> CarrierField<T> {
        CarrierField {
            scheme: Some(Interpolation::Cell),
            cells: vec![value; n_cells],
            points: Vec::new(),
        }
    }

    /// [`CarrierField::at`] with the parcel's tet triangle `tri` (`TetTris::tri_of`) looked up
    /// by the caller, once for several fields.
    #[inline]
    pub fn at_tri(&self, b: &crate::cloud::motion::track::Bary, tri: &[usize; 3]) -> T {
        match self.scheme {
            Some(Interpolation::CellPoint) => {
                let y = &b.coords;
                let pts = &self.points;
                self.cells[b.cell] * y[0]
                    + pts[tri[0]] * y[1]
                    + pts[tri[1]] * y[2]
                    + pts[tri[2]] * y[3]
            }
            _ => self.cells[b.cell],
        }
    }

    /// True if reading this field needs the parcel's tet triangle (`cellPoint`).
    #[inline]
    pub fn needs_tri(&self) -> bool {
        self.scheme == Some(Interpolation::CellPoint)
    }

    /// The value at a parcel in tet `b`.
    #[inline]
    pub fn at(&self, tris: &TetTris, b: &crate::cloud::motion::track::Bary) -> T {
        match self.scheme {
            Some(Interpolation::CellPoint) => {
                interpolation::cell_point(tris, &self.cells, &self.points, b)
            }
            _ => self.cells[b.cell],
        }
    }
}

/// The carrier as the forces read it during one cloud step: the previous step's fields (v1912
/// builds its interpolators when the step's tracking data is made, before the carrier solve).
#[derive(Clone, Debug, Default)]
pub struct CarrierState {
    /// Density (kg/m^3).
    pub rho: CarrierField<f64>,
    /// Velocity (m/s).
    pub u: CarrierField<V3>,
    /// Dynamic viscosity (Pa s).
    pub mu: CarrierField<f64>,
    /// Carrier volume fraction per cell, read by the dense-phase drag models (cell values, as
    /// v1912's drag models read `alphac[cell]`).
    pub alpha_c: Vec<f64>,
    /// DUc/Dt = ddt(Uc) + Uc & grad(Uc) (m/s^2), when a pressureGradient or virtualMass force needs
    /// it (v1912's `DUcDt`, interpolated with the scheme given for `DUcDt`).
    pub du_dt: Option<CarrierField<V3>>,
}

/// What the forces need besides the parcels: the force list and how velocities are integrated,
/// the carrier values, and whether the exchange is accumulated.
pub struct ParcelForces<'a> {
    /// The forces, in `particleForces` order.
    pub forces: &'a [ForceModel],
    /// `integrationSchemes.U`.
    pub integration: Integration,
    /// Gravity (m/s^2), for the gravity force.
    pub g: V3,
    /// The carrier values.
    pub carrier: &'a CarrierState,
    /// `solution.coupled`: exchange momentum with the carrier.
    pub coupled: bool,
    /// The coupled forces (drag, pressure gradient, virtual mass) act. v1912's MPPIC cloud switches
    /// them to `solution.coupled` after its first step's motion, so a one-way MPPIC cloud has no
    /// drag from its second step on; `--compat v1912` reproduces that (`Cloud::evolve` clears
    /// this then).
    pub coupled_forces: bool,
    /// `solution.cellValueSourceCorrection`.
    pub cell_value_source_correction: bool,
    /// `constantProperties.rhoMin` (kg/m^3): the interpolated carrier density is clipped to it.
    pub rho_min: f64,
    /// The tet triangles, for cellPoint interpolation.
    pub tris: &'a TetTris<'a>,
    /// Cell volumes (m^3).
    pub cell_volumes: &'a [f64],
}

/// One sub-step's momentum exchange of one parcel with its cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// The parcel (storage index during the move).
    pub parcel: u32,
    /// 0 for the injection move of a parcel injected in this step (v1912), 1 for the step's move.
    pub pass: u8,
    /// The cell (the parcel's cell after the sub-step's track, as v1912).
    pub cell: u32,
    /// nParticle times the particle's dUTrans (kg m/s).
    pub u_trans: V3,
    /// nParticle times the particle's Spu (kg).
    pub u_coeff: f64,
}
