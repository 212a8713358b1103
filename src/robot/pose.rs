//! Rigid transforms in f64.

use std::ops::Mul;

use bevy::math::{DQuat, DVec3};

/// A rigid transform: rotate, then translate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iso {
    /// Rotation.
    pub rot: DQuat,
    /// Translation.
    pub pos: DVec3,
}

impl Iso {
    /// The identity.
    pub const IDENTITY: Iso = Iso {
        rot: DQuat::IDENTITY,
        pos: DVec3::ZERO,
    };

    /// Builds a transform.
    pub fn new(rot: DQuat, pos: DVec3) -> Iso {
        Iso { rot, pos }
    }

    /// A pure rotation.
    pub fn rotation(rot: DQuat) -> Iso {
        Iso {
            rot,
            pos: DVec3::ZERO,
        }
    }

    /// Applies the transform to a point.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rot * p + self.pos
    }
}

impl Mul for Iso {
    type Output = Iso;
    fn mul(self, rhs: Iso) -> Iso {
        Iso {
            rot: (self.rot * rhs.rot).normalize(),
            pos: self.rot * rhs.pos + self.pos,
        }
    }
}
