//! Numbers as the turbulence models write them: in the log at OpenFOAM's log precision, in field
//! files at the write precision.

use crate::foam::write::fmt_scalar;

/// A number for the log, at OpenFOAM's log precision.
pub(super) fn g6(x: f64) -> String {
    num(x, crate::linalg::log_precision())
}

/// A number at `precision` significant digits, as OpenFOAM writes it.
pub(super) fn num(x: f64, precision: usize) -> String {
    let mut s = String::new();
    fmt_scalar(x, precision, &mut s);
    s
}
