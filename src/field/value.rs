//! The value types a field can hold (scalar, vector, symmTensor) and their conversion to and from
//! the OpenFOAM file language.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use nalgebra::Matrix3;

use nalgebra::Vector3;

use crate::foam::{Item, List};

/// A field value: a fixed number of f64 components with the arithmetic the operators need.
pub trait FieldValue:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Send
    + Sync
    + 'static
{
    /// Number of components.
    const N: usize;
    /// OpenFOAM's type word (`scalar`, `vector`).
    const TYPE: &'static str;
    /// Component suffixes used in solver log lines (`Ux`, `Uy`, `Uz`); empty for scalars.
    const CMPT_NAMES: &'static [&'static str];
    /// Zero.
    fn zero() -> Self;
    /// Every component equal to `v` (OpenFOAM's `pTraits<T>::one * v`).
    fn splat(v: f64) -> Self;
    /// Component `d`.
    fn cmpt(&self, d: usize) -> f64;
    /// Sets component `d`.
    fn set_cmpt(&mut self, d: usize, v: f64);
    /// Component-wise product.
    fn cmpt_mul(self, o: Self) -> Self;
    /// Mean of the components (OpenFOAM's `cmptAv`).
    fn cmpt_av(&self) -> f64 {
        (0..Self::N).map(|d| self.cmpt(d)).sum::<f64>() / Self::N as f64
    }
    /// Magnitude.
    fn mag(&self) -> f64;
    /// The mirror image in a plane of unit normal `n` (`(I - 2nn)·v`); scalars are unchanged.
    fn reflect(self, n: &Vector3<f64>) -> Self;
    /// The diagonal of the symmetry transform's normal-gradient part: `|n_i|` per component for a
    /// vector, zero for a scalar (a scalar's normal gradient on a symmetry plane is zero).
    fn sym_diag(n: &Vector3<f64>) -> Self;
    /// Dot product with a vector, as a vector for scalars (`s * v`)... used only for vectors:
    /// `v · s`. For scalars there is no such product; returns 0.
    fn dot(&self, s: &Vector3<f64>) -> f64;
    /// The symmetric-tensor transform `S · v` for a vector; a scalar is unchanged.
    fn transform(self, s: &nalgebra::Matrix3<f64>) -> Self;
    /// A vector of per-direction factors as a value (`v` for a vector, 1 for a scalar), as OpenFOAM's
    /// `transformFieldMask` applies them.
    fn from_diag(v: &Vector3<f64>) -> Self;
    /// Reads one value from an item (`0.5`, `(1 0 0)`).
    fn from_item(it: &Item) -> Option<Self>;
    /// Reads a list of values.
    fn from_list(l: &List) -> Option<Vec<Self>>;
    /// One value as an item.
    fn to_item(&self) -> Item;
    /// Values as a list.
    fn to_list(v: &[Self]) -> List;
}

impl FieldValue for f64 {
    const N: usize = 1;
    const TYPE: &'static str = "scalar";
    const CMPT_NAMES: &'static [&'static str] = &[""];
    fn zero() -> Self {
        0.0
    }
    fn splat(v: f64) -> Self {
        v
    }
    fn cmpt(&self, _d: usize) -> f64 {
        *self
    }
    fn set_cmpt(&mut self, _d: usize, v: f64) {
        *self = v;
    }
    fn cmpt_mul(self, o: Self) -> Self {
        self * o
    }
    fn mag(&self) -> f64 {
        self.abs()
    }
    fn reflect(self, _n: &Vector3<f64>) -> Self {
        self
    }
    fn sym_diag(_n: &Vector3<f64>) -> Self {
        0.0
    }
    fn dot(&self, _s: &Vector3<f64>) -> f64 {
        0.0
    }
    fn transform(self, _s: &nalgebra::Matrix3<f64>) -> Self {
        self
    }
    fn from_diag(_v: &Vector3<f64>) -> Self {
        1.0
    }
    fn from_item(it: &Item) -> Option<Self> {
        it.as_f64()
    }
    fn from_list(l: &List) -> Option<Vec<Self>> {
        l.to_scalars()
    }
    fn to_item(&self) -> Item {
        Item::Scalar(*self)
    }
    fn to_list(v: &[Self]) -> List {
        List::Scalars(v.to_vec())
    }
}

impl FieldValue for Vector3<f64> {
    const N: usize = 3;
    const TYPE: &'static str = "vector";
    const CMPT_NAMES: &'static [&'static str] = &["x", "y", "z"];
    fn zero() -> Self {
        Vector3::zeros()
    }
    fn splat(v: f64) -> Self {
        Vector3::new(v, v, v)
    }
    fn cmpt(&self, d: usize) -> f64 {
        self[d]
    }
    fn set_cmpt(&mut self, d: usize, v: f64) {
        self[d] = v;
    }
    fn cmpt_mul(self, o: Self) -> Self {
        self.component_mul(&o)
    }
    fn mag(&self) -> f64 {
        self.norm()
    }
    fn reflect(self, n: &Vector3<f64>) -> Self {
        self - n * (2.0 * n.dot(&self))
    }
    fn sym_diag(n: &Vector3<f64>) -> Self {
        n.abs()
    }
    fn dot(&self, s: &Vector3<f64>) -> f64 {
        Vector3::dot(self, s)
    }
    fn transform(self, s: &nalgebra::Matrix3<f64>) -> Self {
        s * self
    }
    fn from_diag(v: &Vector3<f64>) -> Self {
        *v
    }
    fn from_item(it: &Item) -> Option<Self> {
        crate::foam::value::item_vector(it).map(|v| Vector3::new(v[0], v[1], v[2]))
    }
    fn from_list(l: &List) -> Option<Vec<Self>> {
        let flat = l.to_tuples(3)?;
        Some(
            flat.chunks_exact(3)
                .map(|c| Vector3::new(c[0], c[1], c[2]))
                .collect(),
        )
    }
    fn to_item(&self) -> Item {
        Item::List(List::Scalars(vec![self.x, self.y, self.z]))
    }
    fn to_list(v: &[Self]) -> List {
        List::Tuples {
            width: 3,
            data: v.iter().flat_map(|x| [x.x, x.y, x.z]).collect(),
        }
    }
}

/// A symmetric tensor, OpenFOAM's `symmTensor`: components `(xx xy xz yy yz zz)` in that order.
/// Held by derived fields only (fieldAverage's `UPrime2Mean`); no equation is solved for one.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SymmTensor(pub [f64; 6]);

impl SymmTensor {
    /// `v v` (OpenFOAM's `sqr` of a vector).
    pub fn sqr(v: &Vector3<f64>) -> SymmTensor {
        SymmTensor([
            v.x * v.x,
            v.x * v.y,
            v.x * v.z,
            v.y * v.y,
            v.y * v.z,
            v.z * v.z,
        ])
    }

    /// As a full 3x3 matrix.
    pub fn to_matrix(self) -> Matrix3<f64> {
        let [xx, xy, xz, yy, yz, zz] = self.0;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    /// The symmetric part of a 3x3 matrix.
    pub fn from_matrix(m: &Matrix3<f64>) -> SymmTensor {
        let s = |i: usize, j: usize| 0.5 * (m[(i, j)] + m[(j, i)]);
        SymmTensor([s(0, 0), s(0, 1), s(0, 2), s(1, 1), s(1, 2), s(2, 2)])
    }

    fn map2(self, o: SymmTensor, f: impl Fn(f64, f64) -> f64) -> SymmTensor {
        let mut r = [0.0; 6];
        for (i, x) in r.iter_mut().enumerate() {
            *x = f(self.0[i], o.0[i]);
        }
        SymmTensor(r)
    }
}

impl Add for SymmTensor {
    type Output = SymmTensor;
    fn add(self, o: SymmTensor) -> SymmTensor {
        self.map2(o, |a, b| a + b)
    }
}

impl Sub for SymmTensor {
    type Output = SymmTensor;
    fn sub(self, o: SymmTensor) -> SymmTensor {
        self.map2(o, |a, b| a - b)
    }
}

impl Mul<f64> for SymmTensor {
    type Output = SymmTensor;
    fn mul(self, s: f64) -> SymmTensor {
        SymmTensor(self.0.map(|a| a * s))
    }
}

impl Neg for SymmTensor {
    type Output = SymmTensor;
    fn neg(self) -> SymmTensor {
        SymmTensor(self.0.map(|a| -a))
    }
}

impl AddAssign for SymmTensor {
    fn add_assign(&mut self, o: SymmTensor) {
        *self = *self + o;
    }
}

impl SubAssign for SymmTensor {
    fn sub_assign(&mut self, o: SymmTensor) {
        *self = *self - o;
    }
}

impl FieldValue for SymmTensor {
    const N: usize = 6;
    const TYPE: &'static str = "symmTensor";
    const CMPT_NAMES: &'static [&'static str] = &["xx", "xy", "xz", "yy", "yz", "zz"];
    fn zero() -> Self {
        SymmTensor([0.0; 6])
    }
    fn splat(v: f64) -> Self {
        SymmTensor([v; 6])
    }
    fn cmpt(&self, d: usize) -> f64 {
        self.0[d]
    }
    fn set_cmpt(&mut self, d: usize, v: f64) {
        self.0[d] = v;
    }
    fn cmpt_mul(self, o: Self) -> Self {
        self.map2(o, |a, b| a * b)
    }
    /// The Frobenius norm of the full tensor (OpenFOAM's `mag`).
    fn mag(&self) -> f64 {
        let [xx, xy, xz, yy, yz, zz] = self.0;
        (xx * xx + yy * yy + zz * zz + 2.0 * (xy * xy + xz * xz + yz * yz)).sqrt()
    }
    /// `R S R` with the reflection `R = I - 2nn`.
    fn reflect(self, n: &Vector3<f64>) -> Self {
        let r = Matrix3::identity() - 2.0 * n * n.transpose();
        SymmTensor::from_matrix(&(r * self.to_matrix() * r))
    }
    /// The components' normal-gradient factors of a symmetry plane (OpenFOAM's
    /// `transformFieldMask` of `sqr(n)`'s magnitudes).
    fn sym_diag(n: &Vector3<f64>) -> Self {
        SymmTensor::sqr(&n.abs())
    }
    fn dot(&self, _s: &Vector3<f64>) -> f64 {
        0.0
    }
    /// `S T S` for the symmetric transform `S`.
    fn transform(self, s: &Matrix3<f64>) -> Self {
        SymmTensor::from_matrix(&(s * self.to_matrix() * s.transpose()))
    }
    fn from_diag(v: &Vector3<f64>) -> Self {
        SymmTensor::sqr(v)
    }
    fn from_item(it: &Item) -> Option<Self> {
        let Item::List(l) = it else { return None };
        let s = l.to_scalars()?;
        let a: [f64; 6] = s.try_into().ok()?;
        Some(SymmTensor(a))
    }
    fn from_list(l: &List) -> Option<Vec<Self>> {
        let flat = l.to_tuples(6)?;
        Some(
            flat.chunks_exact(6)
                .map(|c| SymmTensor([c[0], c[1], c[2], c[3], c[4], c[5]]))
                .collect(),
        )
    }
    fn to_item(&self) -> Item {
        Item::List(List::Scalars(self.0.to_vec()))
    }
    fn to_list(v: &[Self]) -> List {
        List::Tuples {
            width: 6,
            data: v.iter().flat_map(|x| x.0).collect(),
        }
    }
}

/// OpenFOAM's `sqr` from a field value type to the type of its square: a scalar's square, a
/// vector's outer product with itself (the `Prime2Mean` fields' types).
pub trait Square: FieldValue {
    /// The type of `sqr(x)`.
    type Sq: FieldValue;
    /// `sqr(x)`.
    fn sqr(&self) -> Self::Sq;
}

impl Square for f64 {
    type Sq = f64;
    fn sqr(&self) -> f64 {
        self * self
    }
}

impl Square for Vector3<f64> {
    type Sq = SymmTensor;
    fn sqr(&self) -> SymmTensor {
        SymmTensor::sqr(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_and_sym_diag() {
        let n = Vector3::new(0.0, 1.0, 0.0);
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(v.reflect(&n), Vector3::new(1.0, -2.0, 3.0));
        assert_eq!(<Vector3<f64>>::sym_diag(&n), Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(2.5f64.reflect(&n), 2.5);
        assert_eq!(Vector3::new(1.0, 2.0, 6.0).cmpt_av(), 3.0);
    }

    #[test]
    fn symm_tensor_square_mag_and_reflect() {
        let v = Vector3::new(1.0, 2.0, 3.0);
        let s = SymmTensor::sqr(&v);
        assert_eq!(s.0, [1.0, 2.0, 3.0, 4.0, 6.0, 9.0]);
        // |v v| = |v|^2.
        assert!((s.mag() - 14.0).abs() < 1e-12);
        // Reflecting v v in the y plane is (Rv)(Rv).
        let n = Vector3::new(0.0, 1.0, 0.0);
        assert_eq!(s.reflect(&n), SymmTensor::sqr(&v.reflect(&n)));
        let it = s.to_item();
        assert_eq!(SymmTensor::from_item(&it), Some(s));
    }
}
