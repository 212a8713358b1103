//! The locomotion task's file: velocity-command walking on an empty field, beside the shooting
//! scenarios. A locomotion file is written `Locomotion(..)` at its top level where a shooting
//! scenario is written `Scenario(..)` (RON cannot tell `task: Locomotion(..)` from an unnamed
//! struct: a named struct's name is not checked, so the kind of file is its top-level name, as
//! for curricula).
//!
//! It declares the command distribution, the observation (an ordered list of named blocks), the
//! action (joint targets about the standing pose, or residuals on the hand-written walker), the
//! reward terms as named weighted terms, the fall rule, pushes, and the training settings; see
//! `docs/guide/locomotion.md`.

use std::collections::HashSet;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::num::{Bounds, Positive, Share};
use super::scenario::{FallSpec, Limits, MassMatrix, Protocol, RobotStart, TrainingSpec};
use super::source::Source;
use crate::control::LegScales;
use crate::error::{ConfigError, ErrorKind, Problem};
use crate::partition::check_path_name;

/// A locomotion file as written (every section required but `pushes` and `training`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Locomotion", deny_unknown_fields)]
pub struct LocomotionSpec {
    /// The task's label.
    pub name: String,
    /// The robot's start pose, restored at every reset.
    pub robot: RobotStart,
    /// Episode time limit.
    pub limits: Limits,
    /// Training (its seed) or evaluation.
    pub protocol: Protocol,
    /// Physics step and solver.
    pub physics: LocomotionPhysics,
    /// The velocity commands episodes draw.
    pub commands: CommandSpec,
    /// The observation: these blocks, in order.
    pub observation: Vec<LocoObs>,
    /// How the policy's outputs become joint targets.
    pub actions: LocoActions,
    /// Weighted reward terms; each term is a rate per second of simulated time, integrated over
    /// the decision (so that weights read as in Isaac Lab's and legged_gym's velocity tasks).
    pub rewards: Vec<LocoRewardEntry>,
    /// When the robot has fallen (ends the episode).
    pub fall: FallSpec,
    /// Pushes: the base's horizontal velocity kicked at intervals; none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pushes: Option<Pushes>,
    /// Per-episode randomisation of the robot's physics (foot friction, link masses, a
    /// payload); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomisation: Option<Randomisation>,
    /// How a policy is trained on it; paper Table III when omitted.
    #[serde(default)]
    pub training: TrainingSpec,
}

/// The physics of a locomotion field (no ball in play: it is parked far away).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocomotionPhysics {
    /// Physics step, seconds.
    pub dt_s: Positive,
    /// Substeps per physics step.
    pub substeps: NonZeroUsize,
    /// Solver iterations per substep.
    pub solver_iterations: NonZeroUsize,
    /// How the multibody assembles its mass matrix (default `TreeSparse`).
    #[serde(default)]
    pub mass_matrix: MassMatrix,
}

/// The commands: each episode starts with one and draws a new one every `resample_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// Forward speed range, m/s (heading frame).
    pub vx_m_s: Bounds,
    /// Lateral speed range (to the left), m/s.
    pub vy_m_s: Bounds,
    /// Yaw rate range (counter-clockwise), rad/s.
    pub yaw_rate_rad_s: Bounds,
    /// Share of draws that are a stand (all three zero).
    pub stand_share: Share,
    /// Seconds between draws.
    pub resample_s: Positive,
}

/// One block of the observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LocoObs {
    /// The base's linear velocity in its own frame, m/s (3).
    BaseLinearVelocity,
    /// The base's angular velocity in its own frame, rad/s (3).
    BaseAngularVelocity,
    /// Gravity's direction in the base frame (3).
    ProjectedGravity,
    /// The command: vx, vy, yaw rate (3).
    Command,
    /// Joint angles minus the standing pose, radians (12).
    JointPositions,
    /// Joint velocities, rad/s (12).
    JointVelocities,
    /// The previous decision's action (as many as the action has).
    LastAction,
    /// The gait clock: sin and cos of its angle (2); the walker's own cycle with
    /// `WalkerResiduals`, else a clock of `actions.gait_period_s`.
    GaitClock,
    /// The base height above the ground, metres (1).
    BaseHeight,
}

impl LocoObs {
    /// Values of this block, for an action of `action_len` values.
    pub fn len(self, action_len: usize) -> usize {
        match self {
            LocoObs::BaseLinearVelocity
            | LocoObs::BaseAngularVelocity
            | LocoObs::ProjectedGravity
            | LocoObs::Command => 3,
            LocoObs::JointPositions | LocoObs::JointVelocities => crate::control::LEG_JOINTS,
            LocoObs::LastAction => action_len,
            LocoObs::GaitClock => 2,
            LocoObs::BaseHeight => 1,
        }
    }
}

/// The action path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocoActions {
    /// Physics steps per decision.
    pub decision_period: NonZeroUsize,
    /// Eq. 1's α: u_t = α u_{t-1} + (1 - α) a_t (0: no smoothing).
    pub smoothing_alpha: Share,
    /// One full gait cycle (both legs), seconds: the `GaitClock` observation and the
    /// `GaitContact` reward (not used by `WalkerResiduals`, which has its own clock).
    pub gait_period_s: Positive,
    /// What the 12 actions are.
    pub kind: LocoActionKind,
}

/// What the 12 actions are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LocoActionKind {
    /// Joint targets about the standing pose: q* = q_nominal + scale · u (degrees in the file).
    JointTargets {
        /// Degrees per unit of action.
        scale_deg: Positive,
    },
    /// Residuals on the hand-written walker, which walks the command itself: q* = walker(q, c)
    /// + k · u (see [`crate::walk::Walker::targets_with`]).
    WalkerResiduals {
        /// The walker's gains file, relative to this file; the command ranges must lie within
        /// its ranges.
        walker: String,
        /// Degrees per unit of action, per joint of a leg.
        residual_scale_deg: LegScales,
        /// Whether the residuals act while the walker stands (its gait stopped); with `false`
        /// the walker stands, and catches a push, on its own, and the residuals act only while
        /// it steps. Default `true`.
        #[serde(default = "yes", skip_serializing_if = "is_yes")]
        stand_residuals: bool,
    },
}

/// `true`, the default of [`LocoActionKind::WalkerResiduals`]'s `stand_residuals`.
fn yes() -> bool {
    true
}

/// Whether `b` is the default `true` (left out of what is written).
fn is_yes(b: &bool) -> bool {
    *b
}

/// A named, weighted reward term.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocoRewardEntry {
    /// Label used in logs; unique within the file.
    pub name: String,
    /// Weight (per second of simulated time).
    pub weight: super::num::Finite,
    /// What the term computes.
    pub term: LocoTerm,
}

/// The kinds of locomotion reward term: each a rate per second (see [`LocomotionSpec::rewards`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LocoTerm {
    /// exp(-|v_xy - c_xy|² / σ²), heading frame.
    LinearVelocityTracking {
        /// σ, m/s.
        sigma_m_s: Positive,
    },
    /// exp(-(ω_z - c_ω)² / σ²).
    YawRateTracking {
        /// σ, rad/s.
        sigma_rad_s: Positive,
    },
    /// v_z², (m/s)².
    VerticalSpeed,
    /// |ω_xy|² of the base frame, (rad/s)².
    RollPitchRate,
    /// |g_xy|², the squared sine of the tilt.
    Orientation,
    /// (h - target)², m².
    BaseHeight {
        /// Target base height, metres.
        target_m: Positive,
    },
    /// At each touchdown, the air time just ended minus `target_s` (seconds); zero under a stand
    /// command.
    FeetAirTime {
        /// Air time that earns nothing, seconds.
        target_s: Positive,
    },
    /// Each foot that should be on the ground by the gait clock (the first `stance_share` of its
    /// half of the cycle) and is, or should be in the air and is: 1 per foot; a stand asks for
    /// both feet down.
    GaitContact {
        /// Share of a leg's cycle spent in stance.
        stance_share: Share,
    },
    /// Σ |v_foot,xy|² over the feet on the ground, (m/s)².
    FootSlip,
    /// Σ (a_t - a_{t-1})² over the actions.
    ActionRate,
    /// Σ over the joints of how far each passes `margin_share` of its half range from the
    /// range's centre, radians.
    JointLimits {
        /// Share of the half range that is free.
        margin_share: Share,
    },
    /// Σ q̇², (rad/s)².
    JointSpeed,
    /// Σ (q - q_nominal)² under a stand command, rad².
    StandStill,
    /// 1 while up.
    Alive,
    /// 1 / decision time at the decision the robot falls (so the term sums to the weight).
    Fall,
}

/// Pushes: at every `every_s` (or at gaps drawn uniformly in `[every_s, every_max_s]`), the
/// base's horizontal velocity changes by a vector of a speed drawn uniformly from `speed_m_s` in
/// a direction drawn uniformly.
///
/// A fixed period meets a periodic gait at the same few phases of its step in every episode
/// (every episode starts from standing), so a policy learns to catch a push there only; drawn
/// gaps spread the pushes over every phase (MuJoCo Playground's and Isaac Lab's push intervals
/// are ranges for the same reason; docs/results/walking-skill.md measures the phases).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pushes {
    /// Seconds between pushes (the first at `every_s`), or the shortest gap with `every_max_s`.
    pub every_s: Positive,
    /// The longest gap between pushes, seconds (at least `every_s`): each gap, the first
    /// included, is drawn uniformly in `[every_s, every_max_s]` from the environment's stream,
    /// after the push's direction and speed (the first at the episode's first physics step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every_max_s: Option<Positive>,
    /// Speed of a push, m/s (min, max); `(x, x)` is not a range: write a small width.
    pub speed_m_s: PushSpeed,
}

/// The robot's physics drawn anew at every episode start, each from its own range (uniform),
/// from the environment's stream after the episode's command: the policy learns a gait that
/// does not rest on one friction or one mass distribution (legged_gym's and Isaac Lab's
/// friction and added-mass events). Omitted fields stay at the robot's own values.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomisation {
    /// The friction coefficient of the feet's contacts with the ground (without it, 0.9: the
    /// average of a foot's 0.8 and the ground's 1.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_friction: Option<Bounds>,
    /// A factor on each link's mass and inertia, each link drawing its own (lo > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_mass_scale: Option<Bounds>,
    /// A payload on the base at its centre of mass, kg (0 <= lo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_kg: Option<Bounds>,
}

/// A push speed range, `(lo, hi)` with 0 ≤ lo ≤ hi.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "(f64, f64)", into = "(f64, f64)")]
pub struct PushSpeed {
    /// Slowest push, m/s.
    pub lo: f64,
    /// Fastest push, m/s.
    pub hi: f64,
}

impl TryFrom<(f64, f64)> for PushSpeed {
    type Error = String;
    fn try_from((lo, hi): (f64, f64)) -> Result<Self, String> {
        if lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi {
            Ok(PushSpeed { lo, hi })
        } else {
            Err(format!(
                "expected a speed range (lo, hi) with 0 <= lo <= hi, found ({lo}, {hi})"
            ))
        }
    }
}

impl From<PushSpeed> for (f64, f64) {
    fn from(p: PushSpeed) -> (f64, f64) {
        (p.lo, p.hi)
    }
}

/// What a locomotion policy is bound to: its observation blocks and its action path, the
/// walker's gains included (a policy file is whole without the files it was trained from).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocoLayout {
    /// The observation blocks, in order.
    pub observation: Vec<LocoObs>,
    /// Physics steps per decision.
    pub decision_period: NonZeroUsize,
    /// Eq. 1's α.
    pub smoothing_alpha: Share,
    /// The gait clock's cycle, seconds.
    pub gait_period_s: Positive,
    /// The physics step the policy was trained at, seconds (a policy's decision is
    /// `decision_period` of them; 0.01 in checkpoints written before it was recorded).
    #[serde(default = "default_dt")]
    pub dt_s: Positive,
    /// What the 12 actions are.
    pub action: LayoutAction,
}

/// The physics step of layouts that did not record theirs.
fn default_dt() -> Positive {
    Positive::new(0.01).expect("positive")
}

/// The action of a [`LocoLayout`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LayoutAction {
    /// Joint targets about the standing pose.
    JointTargets {
        /// Degrees per unit of action.
        scale_deg: Positive,
    },
    /// Residuals on the hand-written walker with these gains.
    WalkerResiduals {
        /// Degrees per unit of action, per joint of a leg.
        residual_scale_deg: LegScales,
        /// The walker's gains.
        walker: Box<crate::walk::WalkGains>,
        /// Whether the residuals act while the walker stands (see
        /// [`LocoActionKind::WalkerResiduals`]).
        #[serde(default = "yes", skip_serializing_if = "is_yes")]
        stand_residuals: bool,
    },
}

impl LocoLayout {
    /// Action values (12 leg joints).
    pub fn action_len(&self) -> usize {
        crate::control::LEG_JOINTS
    }

    /// Observation values.
    pub fn observation_len(&self) -> usize {
        let a = self.action_len();
        self.observation.iter().map(|o| o.len(a)).sum()
    }

    /// Whether a policy of `self` may start a run of `other` (`init_from`): the same layout, up
    /// to whether the residuals act while the walker stands and to the walker's gains (the same
    /// networks on the same inputs, their residuals on a changed walker: fine-tuning a skill
    /// onto it; a resume asks for the very same layout).
    pub fn starts(&self, other: &LocoLayout) -> bool {
        let mut mine = self.clone();
        if let (
            LayoutAction::WalkerResiduals {
                stand_residuals,
                walker,
                ..
            },
            LayoutAction::WalkerResiduals {
                stand_residuals: theirs,
                walker: their_walker,
                ..
            },
        ) = (&mut mine.action, &other.action)
        {
            *stand_residuals = *theirs;
            walker.clone_from(their_walker);
        }
        mine == *other
    }

    /// This layout's residuals played on the walker of `gains` instead of the one it names;
    /// refused for a layout of joint targets, which no walker plays.
    pub fn set_walker(&mut self, gains: crate::walk::WalkGains) -> Result<(), String> {
        match &mut self.action {
            LayoutAction::WalkerResiduals { walker, .. } => {
                **walker = gains;
                Ok(())
            }
            LayoutAction::JointTargets { .. } => {
                Err("a skill of joint targets plays on no walker".into())
            }
        }
    }

    /// The walker's command ranges, where the actions are residuals on it.
    pub fn walker_ranges(&self) -> Option<&crate::walk::CommandRanges> {
        match &self.action {
            LayoutAction::WalkerResiduals { walker, .. } => Some(&walker.ranges),
            LayoutAction::JointTargets { .. } => None,
        }
    }
}

/// What a locomotion episode is, apart from the policy's layout: for playing a stored policy on
/// commands of one's own ([`Locomotion::from_layout`]).
#[derive(Clone, Debug)]
pub struct EpisodeSettings {
    /// The commands drawn (unless scripted).
    pub commands: CommandSpec,
    /// Pushes, if any.
    pub pushes: Option<Pushes>,
    /// The fall rule.
    pub fall: FallSpec,
    /// Episode time limit, seconds.
    pub episode_s: Positive,
    /// Seed of the protocol.
    pub seed: u64,
}

/// A checked locomotion file.
#[derive(Clone, Debug)]
pub struct Locomotion {
    spec: LocomotionSpec,
    path: PathBuf,
    walker: Option<crate::walk::WalkGains>,
}

impl Locomotion {
    /// Loads and checks `path`.
    pub fn load(path: &Path) -> Result<Locomotion, ConfigError> {
        Locomotion::from_source(&Source::read(path)?)
    }

    /// Parses and checks `source`.
    pub fn from_source(source: &Source) -> Result<Locomotion, ConfigError> {
        let spec: LocomotionSpec = source.parse()?;
        let walker = check(&spec, source)?;
        Ok(Locomotion {
            spec,
            path: source.path.clone(),
            walker,
        })
    }

    /// The resolved file.
    pub fn spec(&self) -> &LocomotionSpec {
        &self.spec
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The walker's gains, where the actions are residuals on it.
    pub fn walker(&self) -> Option<&crate::walk::WalkGains> {
        self.walker.as_ref()
    }

    /// The policy layout.
    pub fn layout(&self) -> LocoLayout {
        let a = &self.spec.actions;
        LocoLayout {
            observation: self.spec.observation.clone(),
            decision_period: a.decision_period,
            smoothing_alpha: a.smoothing_alpha,
            gait_period_s: a.gait_period_s,
            dt_s: self.spec.physics.dt_s,
            action: match &a.kind {
                LocoActionKind::JointTargets { scale_deg } => LayoutAction::JointTargets {
                    scale_deg: *scale_deg,
                },
                LocoActionKind::WalkerResiduals {
                    residual_scale_deg,
                    stand_residuals,
                    ..
                } => LayoutAction::WalkerResiduals {
                    residual_scale_deg: residual_scale_deg.clone(),
                    walker: Box::new(self.walker.clone().expect("loaded with the file")),
                    stand_residuals: *stand_residuals,
                },
            },
        }
    }

    /// A task that plays a policy of `layout` on `settings` (no reward terms: nothing is
    /// learned), on the default physics at the layout's step, from the origin facing +x.
    pub fn from_layout(name: &str, layout: &LocoLayout, settings: EpisodeSettings) -> Locomotion {
        let (kind, walker) = match &layout.action {
            LayoutAction::JointTargets { scale_deg } => (
                LocoActionKind::JointTargets {
                    scale_deg: *scale_deg,
                },
                None,
            ),
            LayoutAction::WalkerResiduals {
                residual_scale_deg,
                walker,
                stand_residuals,
            } => (
                LocoActionKind::WalkerResiduals {
                    walker: "(the policy's own)".into(),
                    residual_scale_deg: residual_scale_deg.clone(),
                    stand_residuals: *stand_residuals,
                },
                Some((**walker).clone()),
            ),
        };
        let spec = LocomotionSpec {
            name: name.to_owned(),
            robot: RobotStart {
                x_m: super::num::Finite::new(0.0).expect("finite"),
                y_m: super::num::Finite::new(0.0).expect("finite"),
                yaw_deg: super::num::Finite::new(0.0).expect("finite"),
            },
            limits: Limits {
                episode_s: settings.episode_s,
            },
            protocol: Protocol::Training {
                seed: settings.seed,
            },
            physics: LocomotionPhysics {
                dt_s: layout.dt_s,
                substeps: NonZeroUsize::MIN,
                solver_iterations: NonZeroUsize::MIN,
                mass_matrix: MassMatrix::default(),
            },
            commands: settings.commands,
            observation: layout.observation.clone(),
            actions: LocoActions {
                decision_period: layout.decision_period,
                smoothing_alpha: layout.smoothing_alpha,
                gait_period_s: layout.gait_period_s,
                kind,
            },
            rewards: Vec::new(),
            fall: settings.fall,
            pushes: settings.pushes,
            randomisation: None,
            training: TrainingSpec::default(),
        };
        Locomotion {
            spec,
            path: PathBuf::from(format!("({name})")),
            walker,
        }
    }

    /// The resolved file as RON.
    pub fn to_ron(&self) -> String {
        super::to_ron("Locomotion", &self.spec)
    }
}

/// Checks what the schema cannot, section by section (the first mistake found is reported):
/// labels, the observation's blocks, times, pushes, the training settings, the walker.
fn check(
    spec: &LocomotionSpec,
    source: &Source,
) -> Result<Option<crate::walk::WalkGains>, ConfigError> {
    check_path_name(&spec.name, "locomotion task name", &[]).map_err(|p| p.locate(source))?;
    super::scenario::checks::reward_labels(spec.rewards.iter().map(|e| e.name.as_str()))
        .map_err(|p| p.locate(source))?;
    observation(spec, source)?;
    times(spec).map_err(|p| p.locate(source))?;
    randomisation(spec).map_err(|p| p.locate(source))?;
    super::scenario::checks::training_settings(&spec.training).map_err(|p| p.locate(source))?;
    if spec.training.evaluate.is_some() {
        return Err(Problem::new(ErrorKind::Invalid(
            "training: evaluate is for shooting scenarios; a locomotion task is measured by \
             `engine bench walk --skill`"
                .into(),
        ))
        .or_near("evaluate")
        .locate(source));
    }
    walker(spec, source)
}

/// The observation: at least one block, none twice.
fn observation(spec: &LocomotionSpec, source: &Source) -> Result<(), ConfigError> {
    let mut blocks = HashSet::new();
    for o in &spec.observation {
        if !blocks.insert(*o) {
            let name = format!("{o:?}");
            return Err(source.error(
                source.locate(&name, 1),
                ErrorKind::Duplicate {
                    what: "observation block".into(),
                    name,
                },
            ));
        }
    }
    if spec.observation.is_empty() {
        return Err(Problem::new(ErrorKind::Invalid(
            "observation: expected at least one block".into(),
        ))
        .or_near("observation")
        .locate(source));
    }
    Ok(())
}

/// Times: a decision of at most 1 s, and the episode, the command period and the push period
/// each at least one decision; pushes of at most 5 m/s.
fn times(spec: &LocomotionSpec) -> Result<(), Problem> {
    let dt = spec.physics.dt_s.get();
    let decision_s = dt * spec.actions.decision_period.get() as f64;
    let invalid = |text: String, near: &str| Problem::new(ErrorKind::Invalid(text)).or_near(near);
    if dt > 0.05 {
        return Err(invalid(
            format!("physics: a step of {dt} s; expected at most 0.05 s"),
            "dt_s",
        ));
    }
    if decision_s > 1.0 {
        return Err(invalid(
            format!(
                "actions: a decision period of {} physics steps of {dt} s is {decision_s} s; \
                 expected at most 1 s per decision",
                spec.actions.decision_period.get()
            ),
            "decision_period",
        ));
    }
    let at_least_a_decision = [
        (
            "limits: an episode",
            spec.limits.episode_s.get(),
            "episode_s",
        ),
        (
            "commands: a resampling period",
            spec.commands.resample_s.get(),
            "resample_s",
        ),
    ];
    for (what, seconds, near) in at_least_a_decision.into_iter().chain(
        spec.pushes
            .as_ref()
            .map(|p| ("pushes: a period", p.every_s.get(), "every_s")),
    ) {
        if seconds < decision_s {
            return Err(invalid(
                format!("{what} of {seconds} s is shorter than one decision ({decision_s} s)"),
                near,
            ));
        }
    }
    if let Some(p) = &spec.pushes
        && let Some(max) = p.every_max_s
        && max.get() < p.every_s.get()
    {
        return Err(invalid(
            format!(
                "pushes: every_max_s of {} s is shorter than every_s ({} s); expected the \
                 longest gap at least the shortest",
                max.get(),
                p.every_s.get()
            ),
            "every_max_s",
        ));
    }
    if let Some(p) = &spec.pushes
        && p.speed_m_s.hi > 5.0
    {
        return Err(invalid(
            format!(
                "pushes: speed_m_s up to {} m/s: expected at most 5 m/s",
                p.speed_m_s.hi
            ),
            "speed_m_s",
        ));
    }
    Ok(())
}

/// The randomisation's ranges: friction and payload not negative, mass factors positive, none
/// beyond what a sane robot is (friction 5, factor 10, payload 100 kg).
fn randomisation(spec: &LocomotionSpec) -> Result<(), Problem> {
    let Some(r) = &spec.randomisation else {
        return Ok(());
    };
    let ranges = [
        ("foot_friction", r.foot_friction, false, 5.0),
        ("link_mass_scale", r.link_mass_scale, true, 10.0),
        ("payload_kg", r.payload_kg, false, 100.0),
    ];
    for (what, range, positive, most) in ranges {
        let Some(b) = range else { continue };
        let low_ok = if positive {
            b.lo() > 0.0
        } else {
            b.lo() >= 0.0
        };
        if !low_ok || b.hi() > most {
            let low = if positive { "0 < lo" } else { "0 <= lo" };
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "randomisation: {what} ({}, {}); expected {low} and hi <= {most}",
                b.lo(),
                b.hi()
            )))
            .or_near(what));
        }
    }
    Ok(())
}

/// The walker of `WalkerResiduals`: its gains file loads, and the commands lie within its ranges
/// (the walker clamps what lies outside them).
fn walker(
    spec: &LocomotionSpec,
    source: &Source,
) -> Result<Option<crate::walk::WalkGains>, ConfigError> {
    let LocoActionKind::WalkerResiduals { walker, .. } = &spec.actions.kind else {
        return Ok(None);
    };
    let path = super::relative_to(&source.path, walker);
    if !path.is_file() {
        return Err(Problem::at(
            walker,
            ErrorKind::Invalid(format!(
                "the walker's gains `{}` are not a file",
                path.display()
            )),
        )
        .locate(source));
    }
    let gains = crate::walk::WalkGains::load(&path)?;
    let c = &spec.commands;
    let r = &gains.ranges;
    for (what, want, have) in [
        ("vx_m_s", c.vx_m_s, r.vx),
        ("vy_m_s", c.vy_m_s, r.vy),
        ("yaw_rate_rad_s", c.yaw_rate_rad_s, r.yaw_rate),
    ] {
        if want.lo() < have.0 || want.hi() > have.1 {
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "commands: {what} ({}, {}) reaches outside the walker's range ({}, {}) in {}: \
                 the walker would clamp the command",
                want.lo(),
                want.hi(),
                have.0,
                have.1,
                path.display()
            )))
            .or_near(what)
            .locate(source));
        }
    }
    Ok(Some(gains))
}

impl CommandSpec {
    /// Whether (vx, vy, yaw rate) lies within the ranges (a stand always does).
    pub fn admits(&self, c: [f64; 3]) -> bool {
        let inside = |b: Bounds, v: f64| b.lo() - 1e-9 <= v && v <= b.hi() + 1e-9;
        c == [0.0; 3]
            || (inside(self.vx_m_s, c[0])
                && inside(self.vy_m_s, c[1])
                && inside(self.yaw_rate_rad_s, c[2]))
    }
}
