//! A robot's drive file (RON): which URDF, and per actuated joint its nominal standing angle and
//! PD gains. `assets/robots/r1/r1.ron` holds the R1's figures (r1.md: HOME pose, Kp 100 / Kd 2
//! hip and knee, 40 / 2 ankle).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::RobotModel;
use crate::config::num::{Finite, NonNegative};
use crate::config::source::Source;
use crate::error::{ConfigError, ErrorKind, Problem};

/// A drive file as written: `Robot(urdf: .., joints: [..])`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Robot", deny_unknown_fields)]
pub struct RobotFile {
    /// The URDF, path relative to this file.
    pub urdf: String,
    /// One entry per actuated joint of the URDF, any order.
    pub joints: Vec<JointDrive>,
}

/// The nominal angle and PD gains of one actuated joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointDrive {
    /// Joint name, as in the URDF.
    pub name: String,
    /// Nominal standing angle, radians (within the joint's limits).
    pub nominal_rad: Finite,
    /// Position gain, N·m/rad.
    pub kp: NonNegative,
    /// Velocity gain, N·m·s/rad.
    pub kd: NonNegative,
    /// Rotor inertia added to the joint, kg·m² (r1.md: 0.01).
    pub armature: NonNegative,
}

/// A robot with its drives, in the engine's joint order.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The kinematic and inertial model.
    pub model: RobotModel,
    /// The URDF path.
    pub urdf: PathBuf,
    /// Nominal angles, engine order.
    pub nominal: Vec<f64>,
    /// Position gains, engine order.
    pub kp: Vec<f64>,
    /// Velocity gains, engine order.
    pub kd: Vec<f64>,
    /// Armatures, engine order.
    pub armature: Vec<f64>,
}

impl Robot {
    /// Loads a drive file and its URDF.
    pub fn load(path: &Path) -> Result<Robot, ConfigError> {
        let source = Source::read(path)?;
        let file: RobotFile = source.parse()?;
        let urdf = crate::config::relative_to(path, &file.urdf);
        let model = RobotModel::load(&urdf).map_err(|e| {
            Problem::at(
                &file.urdf,
                ErrorKind::Invalid(format!("cannot load the URDF: {e}")),
            )
            .locate(&source)
        })?;
        let names = model.actuated_names();
        let n = names.len();
        let (mut nominal, mut kp, mut kd, mut armature) =
            (vec![f64::NAN; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for d in &file.joints {
            let Some(k) = names.iter().position(|&j| j == d.name) else {
                return Err(Problem::at(
                    &d.name,
                    ErrorKind::UnknownName {
                        what: format!("actuated joint of `{}`", urdf.display()),
                        found: d.name.clone(),
                        known: names.iter().map(|s| s.to_string()).collect(),
                    },
                )
                .locate(&source));
            };
            if !nominal[k].is_nan() {
                return Err(Problem::at_nth(
                    &d.name,
                    1,
                    ErrorKind::Duplicate {
                        what: "joint".into(),
                        name: d.name.clone(),
                    },
                )
                .locate(&source));
            }
            let (lo, hi) = model.joints[model.actuated[k]].limits;
            let q = d.nominal_rad.get();
            if !(lo..=hi).contains(&q) {
                return Err(Problem::invalid(
                    &d.name,
                    format!(
                        "nominal angle {q} rad of `{}` is outside its limits [{lo}, {hi}]",
                        d.name
                    ),
                )
                .locate(&source));
            }
            nominal[k] = q;
            kp[k] = d.kp.get();
            kd[k] = d.kd.get();
            armature[k] = d.armature.get();
        }
        if let Some(k) = nominal.iter().position(|q| q.is_nan()) {
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "joint `{}` has no drive: every actuated joint of the URDF needs an entry",
                names[k]
            )))
            .or_near("joints:")
            .locate(&source));
        }
        Ok(Robot {
            model,
            urdf,
            nominal,
            kp,
            kd,
            armature,
        })
    }

    /// This robot with the position gain of every ankle joint (name containing "ankle") set to
    /// `kp`: the R1 stands on its PD drives with ankle Kp 300 but not with r1.md's 40
    /// (docs/guide/robot-and-physics.md, "Standing on the r1 gains").
    pub fn with_ankle_kp(&self, kp: f64) -> Robot {
        let mut r = self.clone();
        for (k, &j) in self.model.actuated.iter().enumerate() {
            if self.model.joints[j].name.contains("ankle") {
                r.kp[k] = kp;
            }
        }
        r
    }

    /// Height of the root frame above the lowest collision point at the nominal pose: where the
    /// root goes when the robot stands on flat ground.
    pub fn standing_root_height(&self) -> f64 {
        -self.model.z_extent(&self.nominal).0
    }
}
