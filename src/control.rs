//! The action path of paper section III-C: exponential smoothing of the policy's actions (Eq. 1),
//! residual joint targets, and the periodic gait prior (Eq. 2), combined into the 12 leg joint
//! targets. Every scale comes from the scenario's `task` section; angles are degrees there and
//! radians here.
//!
//! Joint order (the engine's, r1.md): left then right leg, each hip pitch, hip roll, hip yaw,
//! knee, ankle pitch, ankle roll.

use serde::{Deserialize, Serialize};

use crate::config::num::{Finite, NonNegative, Positive, Share};

/// Number of actuated leg joints.
pub const LEG_JOINTS: usize = 12;

/// Index of each joint within one leg.
pub mod leg {
    /// Hip pitch.
    pub const HIP_PITCH: usize = 0;
    /// Hip roll.
    pub const HIP_ROLL: usize = 1;
    /// Hip yaw.
    pub const HIP_YAW: usize = 2;
    /// Knee.
    pub const KNEE: usize = 3;
    /// Ankle pitch.
    pub const ANKLE_PITCH: usize = 4;
    /// Ankle roll.
    pub const ANKLE_ROLL: usize = 5;
}

/// The action path's settings (a scenario's `task.actions`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSpec {
    /// Physics steps per policy decision (DESIGN.md: 2, i.e. 50 Hz).
    pub decision_period: std::num::NonZeroUsize,
    /// Smoothing factor α of Eq. 1, in [0, 1] (paper: 0.8).
    pub smoothing_alpha: Share,
    /// Residual scale k_i per leg joint, degrees (paper: 10, 20, 30, 30, 30, 10), used for both
    /// legs.
    pub residual_scale_deg: LegScales,
    /// Phase scale c_t while approaching (paper: 1).
    pub approach_scale: NonNegative,
    /// Phase scale c_t while kicking (paper: 1.2).
    pub kick_scale: NonNegative,
    /// The gait prior.
    pub gait: GaitSpec,
    /// What the residuals are added to: the paper's open-loop gait (`Gait`, the default) or the
    /// closed-loop walking skill driven by the chase rules (`Walk(..)`).
    #[serde(default, skip_serializing_if = "Prior::is_gait")]
    pub prior: Prior,
}

impl ActionSpec {
    /// Values the policy outputs per decision: the 12 residuals, then the prior's command
    /// outputs (none for the gait prior).
    pub fn action_len(&self) -> usize {
        LEG_JOINTS + self.prior.command_len()
    }
}

/// The motion the policy's residuals correct (a scenario's `task.actions.prior`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Prior {
    /// The paper's periodic cosine gait (Eq. 2, `gait` above): open loop, the policy must learn
    /// balance itself.
    #[default]
    Gait,
    /// A closed-loop prior (beyond the paper): the rule-driven baseline's walking skill
    /// (`src/walk/`), commanded by its chase rules (`src/baseline.rs`) on the task's phase machine,
    /// runs at every physics step. The 12 residuals are added inside the walker (to the desired
    /// angle of a joint it holds by its own PD, to the drive target of the others), and three more
    /// outputs scale the rules' walking command. With zero outputs it plays exactly the baseline.
    Walk(WalkPrior),
}

impl Prior {
    /// Whether this is the paper's gait prior.
    pub fn is_gait(&self) -> bool {
        *self == Prior::Gait
    }

    /// The command outputs this prior adds after the 12 residuals.
    pub fn command_len(&self) -> usize {
        match self {
            Prior::Gait => 0,
            Prior::Walk(_) => 3,
        }
    }
}

/// The walking-skill prior's settings: how far the policy's three command outputs scale the
/// rules' command. Each component of the command is multiplied by 1 + gain · u (u the smoothed
/// output in [-1, 1]), so the policy can hurry or slow each motion the rules ask for, but never
/// add one they do not ask for: a stand stays a stand and a turn in place stays one (the walking
/// skill turns and walks together badly, and exploration noise added to the command would make it
/// do both all the time).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkPrior {
    /// Gain on the forward speed.
    pub vx_gain: NonNegative,
    /// Gain on the lateral speed.
    pub vy_gain: NonNegative,
    /// Gain on the yaw rate.
    pub yaw_rate_gain: NonNegative,
    /// A learned walking skill (a locomotion policy file, relative to the scenario file that
    /// gives this task section) that walks the rules' commands in place of the hand-written
    /// walker; the residuals are added to its joint targets. None by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skill: Option<String>,
    /// The chase rules' file (relative as `skill`); the shipped `baseline_rules.ron` by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rules: Option<String>,
    /// SHA-256 of the skill's file: filled in when the scenario is read (a value written must
    /// match the file), so that the resolved scenario, its hash and a policy's layout name the
    /// very skill, not only its path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skill_sha256: Option<String>,
    /// Clamp the scaled command to the ranges the learned skill was trained on (its
    /// checkpoint's command distribution), so that the gains cannot ask it for a speed or turn
    /// it never learned; false by default (the policies trained before keep their layout). A
    /// scenario that sets it names a `skill`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub clamp_command: bool,
    /// A kick of its own (beyond the paper): a shooting policy file (relative as `skill`) of
    /// this very layout, trained on kicks (a scenario's `task.kick_drill`), that plays the
    /// KickTrain and PostKick phases in place of the policy trained here; its actions go through
    /// the same smoothing (Eq. 1) and walk prior. None by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kick: Option<String>,
    /// SHA-256 of the kick policy's file, filled in when the scenario is read, as `skill_sha256`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kick_sha256: Option<String>,
    /// The other way round, for a kick drill: a shooting policy file (relative as `skill`) of
    /// this very layout that plays every phase but KickTrain and PostKick (the approach and the
    /// line-up) in place of the policy trained here, so that a kick is trained from where that
    /// shooter brings the robot. None by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<String>,
    /// SHA-256 of the approach policy's file, filled in when the scenario is read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach_sha256: Option<String>,
    /// Play the episodes whose ball starts left of the goal's axis (y above the goal centre's)
    /// in the mirror image (beyond the paper; `src/task/mirror.rs`): every controller of this
    /// prior (the policy, its kick and approach players, the chase rules, the walking skill)
    /// reads the world reflected in the vertical plane through the goal's axis, and its joint
    /// targets are reflected back, so a shooter that plays one side of the goal better plays
    /// both as that one. The goal must face along the field's x axis. False by default.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror_left: bool,
    /// The same for the episodes whose ball starts right of the goal's axis (y below the goal
    /// centre's), for a shooter that plays the left side better; not with `mirror_left`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirror_right: bool,
}

/// A value appended after the paper's 59 observation values (a scenario's
/// `task.observation_extras`, in the order listed). The paper's observation is not Markov: the
/// prior's clock and the smoothed action drive the joints but are not observed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObsExtra {
    /// sin and cos of the prior's gait cycle (a full left-right cycle is 2π; both 0 while the
    /// walking skill stands): 2 values.
    GaitClock,
    /// The smoothed action u of Eq. 1 after the last decision: one value per action.
    SmoothedAction,
    /// The walking prior's command after the policy's scaling (forward and lateral speed m/s,
    /// yaw rate rad/s; zeros for the gait prior): 3 values.
    PriorCommand,
}

impl ObsExtra {
    /// Number of values, for an action path of `action_len` values.
    pub fn len(self, action_len: usize) -> usize {
        match self {
            ObsExtra::GaitClock => 2,
            ObsExtra::SmoothedAction => action_len,
            ObsExtra::PriorCommand => 3,
        }
    }
}

/// One value per joint of a leg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegScales {
    /// Hip pitch.
    pub hip_pitch: NonNegative,
    /// Hip roll.
    pub hip_roll: NonNegative,
    /// Hip yaw.
    pub hip_yaw: NonNegative,
    /// Knee.
    pub knee: NonNegative,
    /// Ankle pitch.
    pub ankle_pitch: NonNegative,
    /// Ankle roll.
    pub ankle_roll: NonNegative,
}

impl LegScales {
    /// The six values in joint order, converted from degrees to radians.
    pub fn radians(&self) -> [f32; 6] {
        [
            self.hip_pitch,
            self.hip_roll,
            self.hip_yaw,
            self.knee,
            self.ankle_pitch,
            self.ankle_roll,
        ]
        .map(|v| v.get().to_radians() as f32)
    }
}

/// The periodic gait prior of Eq. 2 (a scenario's `task.actions.gait`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// Unilateral period T1, physics steps (paper: 35).
    pub period_steps: Positive,
    /// Amplitude d_h, degrees (paper: 25).
    pub amplitude_deg: Finite,
    /// Offset d_0, degrees (paper: 5).
    pub offset_deg: Finite,
    /// Gait scale c_g while approaching the behind-ball point (paper: 1).
    pub approach_scale: NonNegative,
    /// Gait scale c_g in heading alignment (paper: 0: no stepping, no overshoot).
    pub align_scale: NonNegative,
    /// Gait scale c_g while kicking (paper: 1).
    pub kick_scale: NonNegative,
    /// Beyond the paper: c_g moves to each phase's value at most 1 per this many seconds,
    /// rather than jumping (entering FaceGoal mid-swing would otherwise move the targets by up
    /// to 30° / 60° / 30° in one step). None by default: the paper's switch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<Positive>,
}

/// Exponential smoothing of the actions, paper Eq. (1): u_t = α u_{t-1} + (1 - α) a_t. The
/// actions come from the policy edge ([`crate::rl::policy::policy_edge`]), already in [-1, 1].
pub fn smooth_actions(u: &mut [f32], a: &[f32], alpha: f32) {
    debug_assert_eq!(u.len(), a.len());
    for (u, a) in u.iter_mut().zip(a) {
        *u = alpha * *u + (1.0 - alpha) * a;
    }
}

/// Residual joint targets, paper section III-C: q_i^RL = k_i c_t u_{t,i} (radians), with the six
/// per-leg scales `k_rad` used for both legs.
pub fn residual_targets(u: &[f32], k_rad: &[f32; 6], c_t: f32) -> [f32; LEG_JOINTS] {
    std::array::from_fn(|i| k_rad[i % 6] * c_t * u[i])
}

/// The phase function of paper Eq. (2): φ(t) = (1 - cos(2πt / T1)) / 2, with t in physics steps.
pub fn gait_phase(t: f32, period_steps: f32) -> f32 {
    (1.0 - (std::f32::consts::TAU * t / period_steps).cos()) / 2.0
}

/// The single-leg gait amplitude g = (d_h φ + d_0) c_g (paper section III-C), radians.
pub fn gait_amplitude(phi: f32, d_h: f32, d_0: f32, c_g: f32) -> f32 {
    (d_h * phi + d_0) * c_g
}

/// The gait prior's offsets of all 12 joints at physics step `t` (paper section III-C).
///
/// The legs take turns: the left leg is active in even half-cycles `[2m T1, (2m+1) T1)`, the right
/// leg in odd ones. The active leg's phase follows Eq. (2) over its half-cycle; the resting leg's
/// phase is 0, so it keeps the offset d_0 c_g and the targets are continuous at every switch. A
/// leg's amplitude g goes to hip pitch -g, knee +2g, ankle pitch -g (a lift that keeps the foot
/// parallel to the hip).
pub fn gait_offsets(t: u64, gait: &GaitRad, c_g: f32) -> [f32; LEG_JOINTS] {
    let period = gait.period_steps;
    let half_cycles = (t as f64 / f64::from(period)).floor() as u64;
    let within = (t as f64 - half_cycles as f64 * f64::from(period)) as f32;
    let active_left = half_cycles.is_multiple_of(2);
    let mut out = [0.0; LEG_JOINTS];
    for (side, active) in [(0, active_left), (6, !active_left)] {
        let phi = if active {
            gait_phase(within, period)
        } else {
            0.0
        };
        let g = gait_amplitude(phi, gait.amplitude, gait.offset, c_g);
        out[side + leg::HIP_PITCH] = -g;
        out[side + leg::KNEE] = 2.0 * g;
        out[side + leg::ANKLE_PITCH] = -g;
    }
    out
}

/// The gait scale c_g after one physics step of `dt` seconds from `current` towards `target`:
/// at once without a ramp, else by at most dt / ramp_s.
pub fn ramp_gait_scale(current: f32, target: f32, dt: f32, ramp_s: Option<f32>) -> f32 {
    match ramp_s {
        None => target,
        Some(r) => current + (target - current).clamp(-dt / r, dt / r),
    }
}

/// The gait prior in radians, from its spec.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitRad {
    /// T1, physics steps.
    pub period_steps: f32,
    /// d_h, radians.
    pub amplitude: f32,
    /// d_0, radians.
    pub offset: f32,
}

impl From<&GaitSpec> for GaitRad {
    fn from(g: &GaitSpec) -> Self {
        GaitRad {
            period_steps: g.period_steps.get() as f32,
            amplitude: g.amplitude_deg.get().to_radians() as f32,
            offset: g.offset_deg.get().to_radians() as f32,
        }
    }
}

/// Joint targets: nominal pose + gait offsets + residuals (paper section III-C). The physics
/// clamps each to its joint's limits ([`crate::sim::SimWorld::set_targets`]).
pub fn joint_targets(
    nominal: &[f32; LEG_JOINTS],
    gait: &[f32; LEG_JOINTS],
    residual: &[f32; LEG_JOINTS],
) -> [f32; LEG_JOINTS] {
    std::array::from_fn(|i| nominal[i] + gait[i] + residual[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_GAIT: GaitRad = GaitRad {
        period_steps: 35.0,
        amplitude: 25.0 * std::f32::consts::PI / 180.0,
        offset: 5.0 * std::f32::consts::PI / 180.0,
    };

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn eq1_smoothing_moves_a_fifth_of_the_way_with_alpha_0_8() {
        let mut u = [0.0; 12];
        let mut a = [0.0; 12];
        a[0] = 1.0;
        a[1] = -1.0;
        smooth_actions(&mut u, &a, 0.8);
        assert!(close(u[0], 0.2) && close(u[1], -0.2) && u[2] == 0.0);
        smooth_actions(&mut u, &a, 0.8);
        assert!(
            close(u[0], 0.36),
            "0.8 · 0.2 + 0.2 · 1 = 0.36, got {}",
            u[0]
        );
    }

    #[test]
    fn residuals_scale_by_joint_and_phase() {
        let k: [f32; 6] = [10.0f32, 20.0, 30.0, 30.0, 30.0, 10.0].map(f32::to_radians);
        let u = [1.0; 12];
        let r = residual_targets(&u, &k, 1.2);
        assert!(close(r[1], 24f32.to_radians()), "hip roll: 20° · 1.2");
        assert!(close(r[9], 36f32.to_radians()), "right knee: 30° · 1.2");
        assert!(
            close(r[11], 12f32.to_radians()),
            "right ankle roll: 10° · 1.2"
        );
    }

    #[test]
    fn eq2_phase_is_zero_at_the_ends_and_one_in_the_middle() {
        assert!(close(gait_phase(0.0, 35.0), 0.0));
        assert!(close(gait_phase(17.5, 35.0), 1.0));
        assert!(close(gait_phase(35.0, 35.0), 0.0));
        assert!(close(gait_phase(8.75, 35.0), 0.5));
    }

    #[test]
    fn legs_alternate_in_adjacent_half_cycles() {
        let deg = |v: f32| v.to_degrees();
        // Left leg mid-swing at t = 17.5 (rounded to 17 and 18 on the step grid): right leg rests.
        let g = gait_offsets(17, &PAPER_GAIT, 1.0);
        let phi = gait_phase(17.0, 35.0);
        assert!(
            close(deg(g[leg::KNEE]), 2.0 * (25.0 * phi + 5.0)),
            "left knee +2g"
        );
        assert!(
            close(deg(g[leg::HIP_PITCH]), -(25.0 * phi + 5.0)),
            "left hip pitch -g"
        );
        assert!(
            close(deg(g[leg::ANKLE_PITCH]), -(25.0 * phi + 5.0)),
            "left ankle pitch -g"
        );
        assert!(
            close(deg(g[6 + leg::KNEE]), 10.0),
            "resting right knee keeps 2 d_0"
        );
        // Next half-cycle: the right leg swings.
        let g = gait_offsets(35 + 17, &PAPER_GAIT, 1.0);
        assert!(close(deg(g[6 + leg::KNEE]), 2.0 * (25.0 * phi + 5.0)));
        assert!(close(deg(g[leg::KNEE]), 10.0));
        // Rolls and yaws are never touched; c_g = 0 switches the gait off.
        assert!(
            g.iter()
                .enumerate()
                .all(|(i, v)| [0, 3, 4].contains(&(i % 6)) || *v == 0.0)
        );
        assert!(gait_offsets(10, &PAPER_GAIT, 0.0).iter().all(|v| *v == 0.0));
        // Continuous at the switch: both knees at 2 d_0 just before and at the switch.
        let before = gait_offsets(34, &PAPER_GAIT, 1.0);
        let at = gait_offsets(35, &PAPER_GAIT, 1.0);
        assert!((deg(before[leg::KNEE]) - deg(at[leg::KNEE])).abs() < 1.0);
    }

    #[test]
    fn a_gait_ramp_moves_c_g_at_its_rate_and_no_ramp_jumps() {
        assert_eq!(ramp_gait_scale(1.0, 0.0, 0.01, None), 0.0);
        assert!(close(ramp_gait_scale(1.0, 0.0, 0.01, Some(0.2)), 0.95));
        assert!(close(ramp_gait_scale(0.98, 1.0, 0.01, Some(0.2)), 1.0));
        let mut c = 0.0;
        for _ in 0..20 {
            c = ramp_gait_scale(c, 1.0, 0.01, Some(0.2));
        }
        assert!(close(c, 1.0), "0.2 s from 0 to 1: {c}");
    }

    #[test]
    fn targets_add_nominal_gait_and_residual() {
        let nominal = [0.3; 12];
        let gait = [0.2; 12];
        let mut residual = [0.1; 12];
        residual[3] = 0.4;
        let t = joint_targets(&nominal, &gait, &residual);
        assert!(close(t[0], 0.6));
        assert!(close(t[3], 0.9), "no clamp here: the physics clamps");
    }
}
