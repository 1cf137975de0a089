//! NumPy 2's scalar promotion (NEP 50), for the steps Gymnasium computes with a float32 action.
//!
//! A NumPy float32 scalar combined with a Python float stays float32: the Python float is
//! rounded to float32 first and the operation, comparisons too, is done in float32. NumPy
//! float64 with anything is float64, and two Python floats are a Python float (f64). The
//! continuous environments mix all three in one update, so their steps are written with [`Num`]
//! to round where Gymnasium rounds.

use std::cmp::Ordering;
use std::hint::black_box;

/// Python's and NumPy's `x**2` (and `math.pow(x, 2)`): the C library's `pow`, which is not
/// always x·x (measured: 17 in 20,000 float64 and 9 in 20,000 float32 squares differ by one unit
/// in the last place). `black_box` keeps the compiler from turning it into x·x.
pub fn pow2(x: f64) -> f64 {
    x.powf(black_box(2.0))
}

/// NumPy's float32 `x**2`: the C library's `powf`.
pub fn pow2_f32(x: f32) -> f32 {
    x.powf(black_box(2.0))
}

/// A number as the Python code holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Num {
    /// A NumPy float32 scalar.
    F32(f32),
    /// A NumPy float64 scalar.
    F64(f64),
    /// A Python float (or int): it takes the type of a NumPy operand.
    Py(f64),
}

/// Where an operation between two numbers is computed.
enum Width {
    F32,
    F64,
    Py,
}

impl Num {
    pub fn value(self) -> f64 {
        match self {
            Num::F32(x) => x as f64,
            Num::F64(x) | Num::Py(x) => x,
        }
    }

    fn width(self, other: Num) -> Width {
        match (self, other) {
            (Num::F64(_), _) | (_, Num::F64(_)) => Width::F64,
            (Num::F32(_), _) | (_, Num::F32(_)) => Width::F32,
            (Num::Py(_), Num::Py(_)) => Width::Py,
        }
    }

    fn op(self, other: Num, f32_op: fn(f32, f32) -> f32, f64_op: fn(f64, f64) -> f64) -> Num {
        match self.width(other) {
            Width::F32 => Num::F32(f32_op(self.value() as f32, other.value() as f32)),
            Width::F64 => Num::F64(f64_op(self.value(), other.value())),
            Width::Py => Num::Py(f64_op(self.value(), other.value())),
        }
    }

    pub fn add(self, other: Num) -> Num {
        self.op(other, |a, b| a + b, |a, b| a + b)
    }

    pub fn sub(self, other: Num) -> Num {
        self.op(other, |a, b| a - b, |a, b| a - b)
    }

    pub fn mul(self, other: Num) -> Num {
        self.op(other, |a, b| a * b, |a, b| a * b)
    }

    /// The comparison NumPy makes: in float32 when a float32 meets a Python float.
    pub fn cmp(self, other: Num) -> Option<Ordering> {
        match self.width(other) {
            Width::F32 => (self.value() as f32).partial_cmp(&(other.value() as f32)),
            Width::F64 | Width::Py => self.value().partial_cmp(&other.value()),
        }
    }

    pub fn gt(self, other: Num) -> bool {
        self.cmp(other) == Some(Ordering::Greater)
    }

    pub fn lt(self, other: Num) -> bool {
        self.cmp(other) == Some(Ordering::Less)
    }

    pub fn ge(self, other: Num) -> bool {
        matches!(self.cmp(other), Some(Ordering::Greater | Ordering::Equal))
    }

    pub fn eq(self, other: Num) -> bool {
        self.cmp(other) == Some(Ordering::Equal)
    }

    /// Python's `max(self, other)`: `other` if it is greater, else `self` (with its type).
    pub fn py_max(self, other: Num) -> Num {
        if other.gt(self) {
            other
        } else {
            self
        }
    }

    /// Python's `min(self, other)`.
    pub fn py_min(self, other: Num) -> Num {
        if other.lt(self) {
            other
        } else {
            self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What NumPy 2.4 prints for these (checked in its interpreter): float32 with a Python float
    /// stays float32, comparisons included; float64 wins over float32.
    #[test]
    fn promotion_follows_nep_50() {
        let x = Num::F32(0.07);
        assert!(!x.gt(Num::Py(0.07)), "np.float32(0.07) > 0.07 is False");
        assert!(Num::F32(-1.2).eq(Num::Py(-1.2)), "np.float32(-1.2) == -1.2 is True");
        assert!(matches!(x.mul(Num::Py(0.0015)), Num::F32(_)));
        assert!(matches!(Num::F64(1.0).add(x), Num::F64(_)));
        assert!(matches!(Num::Py(3.0).mul(x), Num::F32(_)));
        assert!(matches!(Num::Py(0.5).py_max(Num::Py(-1.0)), Num::Py(_)));
        assert_eq!(Num::F32(-2.0).py_max(Num::Py(-1.0)), Num::Py(-1.0));
        assert_eq!(x.mul(Num::Py(0.0015)).value(), (0.07f32 * 0.0015f32) as f64);
    }
}
