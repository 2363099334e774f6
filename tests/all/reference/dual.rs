//! Forward-mode automatic differentiation with dual numbers.
//!
//! A [`Dual<S>`] is `v + d*eps` with `eps^2 = 0`, generic over its scalar `S`, so
//! duals nest: `Dual<Dual<f64>>` carries two independent infinitesimals `eps1`
//! (inner) and `eps2` (outer) and its `.d.d` part is an exact mixed second
//! derivative. Everything is exact to rounding: no finite differences anywhere.
//!
//! Kinematics are written once, generic over [`Scalar`], and evaluated with `f64`
//! (values), `Dual<f64>` (first derivatives) or nested duals (second derivatives).

use std::ops::{Add, Mul, Neg, Sub};

/// The arithmetic the reference kinematics need: a commutative ring with constants,
/// `sin` and `cos`. Implemented for `f64` and for `Dual<S>` with `S: Scalar`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
pub trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// The constant `x` (all derivative parts zero).
    fn cst(x: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// The innermost real value (all infinitesimal parts dropped).
    fn re(self) -> f64;
}

impl Scalar for f64 {
    fn cst(x: f64) -> Self {
        x
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn re(self) -> f64 {
        self
    }
}

/// Dual number `v + d*eps`, `eps^2 = 0`.
#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<S> {
    /// Value part.
    pub v: S,
    /// Derivative (infinitesimal) part.
    pub d: S,
}

#[allow(
    dead_code,
    reason = "reference oracle: not every helper is used by every test"
)]
impl<S: Scalar> Dual<S> {
    /// `v + d*eps`.
    pub fn new(v: S, d: S) -> Self {
        Dual { v, d }
    }
    /// `v + 0*eps` (a constant with respect to this dual's infinitesimal).
    pub fn constant(v: S) -> Self {
        Dual { v, d: S::cst(0.0) }
    }
}

impl<S: Scalar> Add for Dual<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual {
            v: self.v + o.v,
            d: self.d + o.d,
        }
    }
}

impl<S: Scalar> Sub for Dual<S> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual {
            v: self.v - o.v,
            d: self.d - o.d,
        }
    }
}

impl<S: Scalar> Mul for Dual<S> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            d: self.v * o.d + self.d * o.v,
        }
    }
}

impl<S: Scalar> Neg for Dual<S> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: -self.d,
        }
    }
}

impl<S: Scalar> Scalar for Dual<S> {
    fn cst(x: f64) -> Self {
        Dual {
            v: S::cst(x),
            d: S::cst(0.0),
        }
    }
    fn sin(self) -> Self {
        Dual {
            v: self.v.sin(),
            d: self.v.cos() * self.d,
        }
    }
    fn cos(self) -> Self {
        Dual {
            v: self.v.cos(),
            d: -(self.v.sin() * self.d),
        }
    }
    fn re(self) -> f64 {
        self.v.re()
    }
}
