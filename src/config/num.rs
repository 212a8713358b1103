//! Numbers checked while parsing: ron attaches the line and column to a value that fails its
//! check, so `inf`, `NaN`, a negative time limit or an empty range is reported where it is written.

use serde::{Deserialize, Serialize};

macro_rules! checked_f64 {
    ($(#[$doc:meta])* $name:ident, $expect:literal, |$v:ident| $ok:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
        #[serde(try_from = "f64", into = "f64")]
        pub struct $name(f64);

        impl $name {
            /// The number.
            pub fn get(self) -> f64 {
                self.0
            }

            /// Checks `v`; `Err` says what was expected.
            pub fn new($v: f64) -> Result<Self, String> {
                if $ok {
                    Ok(Self($v))
                } else {
                    Err(format!(concat!("expected ", $expect, ", found {}"), $v))
                }
            }
        }

        impl TryFrom<f64> for $name {
            type Error = String;
            fn try_from(v: f64) -> Result<Self, String> {
                Self::new(v)
            }
        }

        impl From<$name> for f64 {
            fn from(v: $name) -> f64 {
                v.0
            }
        }
    };
}

checked_f64!(
    /// A finite number (not `inf`, not `NaN`).
    Finite, "a finite number", |v| v.is_finite()
);
checked_f64!(
    /// A finite number greater than zero (sizes, standard deviations, time limits).
    Positive, "a finite number greater than 0", |v| v.is_finite() && v > 0.0
);
checked_f64!(
    /// A finite number that is zero or more (radii that may start at the centre).
    NonNegative, "a finite number of 0 or more", |v| v.is_finite() && v >= 0.0
);
checked_f64!(
    /// A share in `[0, 1]`.
    Share, "a number in [0, 1]", |v| (0.0..=1.0).contains(&v)
);

/// A finite range `(lo, hi)` with `lo < hi`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "(f64, f64)", into = "(f64, f64)")]
pub struct Bounds {
    lo: f64,
    hi: f64,
}

impl Bounds {
    /// Checks `(lo, hi)`; `Err` says what was expected.
    pub fn new(lo: f64, hi: f64) -> Result<Self, String> {
        if !(lo.is_finite() && hi.is_finite()) {
            Err(format!(
                "expected a range of finite numbers, found ({lo}, {hi})"
            ))
        } else if lo >= hi {
            Err(format!(
                "expected a non-empty range (lo, hi) with lo < hi, found ({lo}, {hi})"
            ))
        } else {
            Ok(Self { lo, hi })
        }
    }

    /// Lower end.
    pub fn lo(self) -> f64 {
        self.lo
    }

    /// Upper end.
    pub fn hi(self) -> f64 {
        self.hi
    }

    /// The range as a closed interval.
    pub fn interval(self) -> crate::geometry::Interval {
        crate::geometry::Interval::new(self.lo, self.hi)
    }
}

impl TryFrom<(f64, f64)> for Bounds {
    type Error = String;
    fn try_from((lo, hi): (f64, f64)) -> Result<Self, String> {
        Self::new(lo, hi)
    }
}

impl From<Bounds> for (f64, f64) {
    fn from(b: Bounds) -> (f64, f64) {
        (b.lo, b.hi)
    }
}

/// A finite planar point `(x, y)` in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "(f64, f64)", into = "(f64, f64)")]
pub struct XY(crate::geometry::Point);

impl XY {
    /// The point.
    pub fn point(self) -> crate::geometry::Point {
        self.0
    }
}

impl TryFrom<(f64, f64)> for XY {
    type Error = String;
    fn try_from((x, y): (f64, f64)) -> Result<Self, String> {
        if x.is_finite() && y.is_finite() {
            Ok(Self(crate::geometry::Point::new(x, y)))
        } else {
            Err(format!(
                "expected a point of finite coordinates, found ({x}, {y})"
            ))
        }
    }
}

impl From<XY> for (f64, f64) {
    fn from(p: XY) -> (f64, f64) {
        (p.0.x, p.0.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_reject_what_they_name() {
        assert!(Finite::new(f64::NAN).is_err());
        assert!(Finite::new(f64::INFINITY).is_err());
        assert!(Positive::new(0.0).is_err());
        assert!(Positive::new(-1.0).is_err());
        assert!(NonNegative::new(0.0).is_ok());
        assert!(Share::new(1.01).is_err());
        assert!(Bounds::new(1.0, 1.0).is_err());
        assert!(Bounds::new(2.0, 1.0).is_err());
        assert!(Bounds::new(-1.0, f64::INFINITY).is_err());
        assert_eq!(
            Bounds::new(-5.5, 5.5).map(|b| b.interval().width()),
            Ok(11.0)
        );
    }

    #[test]
    fn ron_reports_a_failed_check_with_its_position() {
        let err = crate::config::source::Source::from_text("n.ron", "(\n 1.0,\n -1.0)")
            .parse::<(Finite, Positive)>()
            .unwrap_err();
        assert_eq!(err.position.map(|p| p.line), Some(3));
        assert!(
            err.to_string()
                .contains("expected a finite number greater than 0, found -1"),
            "{err}"
        );
    }
}
