//! The action path: how one policy output becomes the joint drives' targets (paper section
//! III-C). Each step is written once:
//!
//! 1. **The policy edge** ([`crate::rl::policy::policy_edge`]): the Gaussian's sample (training) or its
//!    mean (evaluation) is clipped to the action box [-1, 1]. This is the only clip; the ONNX
//!    export writes the same bound into its graph.
//! 2. **Eq. 1**, once per decision ([`crate::control::smooth_actions`]): u_t = α u_{t-1} +
//!    (1 - α) a_t.
//! 3. **The prior**, at every physics step ([`Drive`]): the cosine gait of Eq. 2 under the
//!    residuals ([`CosineGait`]), or the walking skill with the residuals added inside it and the
//!    rules' command scaled by the last three outputs ([`WalkSkill`]), or the rules alone.
//! 4. **The physics** ([`crate::sim::SimWorld::set_targets`]) clamps each target to its joint's
//!    limits (the only clamp) and its PD drive limits the torque at the effort limit.

use crate::baseline::Agent;
use crate::control::{
    self, ActionSpec, GaitRad, LEG_JOINTS, gait_offsets, ramp_gait_scale, residual_targets,
};
use crate::robot::Robot;
use crate::task::phases::Phase;

/// How the residual targets become joint targets, in the words of the export's contract.
pub const TARGET_RULE: &str = "q_target = nominal + prior + scale_rad * c_t * u (c_t: the \
                               phase's approach_scale or kick_scale), clamped to the joint \
                               limits; under the Walk prior the residual is added inside the \
                               walking skill";

/// The residual scale c_t and the gait scale c_g in `phase` (paper section III-C): c_t is the
/// approach scale except while kicking; c_g is the gait's approach scale while walking to p_k,
/// its align scale while turning to the goal and after the kick.
pub fn phase_scales(a: &ActionSpec, phase: Phase) -> (f64, f64) {
    match phase {
        Phase::MoveToKickPoint => (a.approach_scale.get(), a.gait.approach_scale.get()),
        Phase::FaceGoal => (a.approach_scale.get(), a.gait.align_scale.get()),
        Phase::KickTrain => (a.kick_scale.get(), a.gait.kick_scale.get()),
        Phase::PostKick => (a.approach_scale.get(), a.gait.align_scale.get()),
    }
}

/// [`phase_scales`] of every phase, by [`Phase::index`].
fn scale_table(a: &ActionSpec) -> [(f64, f64); 4] {
    Phase::ALL.map(|p| phase_scales(a, p))
}

/// The paper's prior: the open-loop cosine gait of Eq. 2 with the policy's residuals added,
/// q = q_nominal + g(c_g) + k c_t u.
#[derive(Clone, Debug)]
pub struct CosineGait {
    gait: GaitRad,
    k_rad: [f32; 6],
    nominal: [f32; LEG_JOINTS],
    /// The gait scale's ramp, seconds per unit (none: c_g jumps at a phase change).
    ramp_s: Option<f32>,
    scales: [(f64, f64); 4],
}

impl CosineGait {
    /// The prior of the action path `a` on `robot`.
    pub fn new(a: &ActionSpec, robot: &Robot) -> CosineGait {
        CosineGait {
            gait: GaitRad::from(&a.gait),
            k_rad: a.residual_scale_deg.radians(),
            nominal: std::array::from_fn(|k| robot.nominal[k] as f32),
            ramp_s: a.gait.ramp_s.map(|r| r.get() as f32),
            scales: scale_table(a),
        }
    }

    /// The gait itself, in radians.
    pub fn gait(&self) -> &GaitRad {
        &self.gait
    }

    /// The joint targets of one physics step of `dt` seconds, from the smoothed action `u` in
    /// `phase` at gait step `gait_t`; `c_g` (the gait scale now) moves towards the phase's value
    /// first. The physics clamps them to the joint limits.
    pub fn targets(
        &self,
        u: &[f32],
        phase: Phase,
        gait_t: u64,
        c_g: &mut f32,
        dt: f32,
    ) -> [f32; LEG_JOINTS] {
        let (c_t, target) = self.scales[phase.index()];
        *c_g = ramp_gait_scale(*c_g, target as f32, dt, self.ramp_s);
        let residual = residual_targets(u, &self.k_rad, c_t as f32);
        let gait = gait_offsets(gait_t, &self.gait, *c_g);
        control::joint_targets(&self.nominal, &gait, &residual)
    }
}

/// Beyond the paper: the policy on the walking skill. The 12 residuals are added inside the
/// walker, and each of the last three outputs u scales one component of the rules' command
/// (forward, lateral, yaw rate) by 1 + gain · u ([`crate::control::WalkPrior`]).
#[derive(Clone, Debug)]
pub struct WalkSkill {
    gains: [f64; 3],
    k_rad: [f32; 6],
    scales: [(f64, f64); 4],
}

impl WalkSkill {
    /// The prior of the action path `a` with the command gains `gains`.
    pub fn new(a: &ActionSpec, gains: &control::WalkPrior) -> WalkSkill {
        WalkSkill {
            gains: [
                gains.vx_gain.get(),
                gains.vy_gain.get(),
                gains.yaw_rate_gain.get(),
            ],
            k_rad: a.residual_scale_deg.radians(),
            scales: scale_table(a),
        }
    }

    /// The command scale and the residual targets (radians) the walking skill takes, from the
    /// smoothed action `u` in `phase`.
    pub fn inputs(&self, u: &[f32], phase: Phase) -> ([f64; 3], [f32; LEG_JOINTS]) {
        let (c_t, _) = self.scales[phase.index()];
        let scale = std::array::from_fn(|k| 1.0 + self.gains[k] * f64::from(u[LEG_JOINTS + k]));
        let residual = residual_targets(&u[..LEG_JOINTS], &self.k_rad, c_t as f32);
        (scale, residual)
    }
}

/// What turns each environment's smoothed actions into joint targets.
#[derive(Clone, Debug)]
pub enum Drive {
    /// The cosine gait of Eq. 2 (the scenario's prior `Gait`).
    CosineGait(CosineGait),
    /// The walking skill and chase rules, one agent per environment: under the policy (the
    /// scenario's prior `Walk(..)`), or, with no policy, the rule-driven baseline playing alone
    /// (the actions are ignored).
    Walking {
        /// One agent per environment.
        agents: Vec<Agent>,
        /// The policy's part, when a policy plays.
        policy: Option<WalkSkill>,
    },
}

impl Drive {
    /// The drive of the action path `a` on `robot` for `n` environments stepping every `dt`
    /// seconds; under the walking prior its agents play `baseline` (rules, and a learned skill
    /// where there is one).
    pub fn new(
        a: &ActionSpec,
        robot: &Robot,
        (n, dt): (usize, f64),
        baseline: &crate::baseline::Baseline,
    ) -> Drive {
        match &a.prior {
            control::Prior::Gait => Drive::CosineGait(CosineGait::new(a, robot)),
            control::Prior::Walk(w) => Drive::Walking {
                agents: vec![Agent::new(baseline, robot, dt); n],
                policy: Some(WalkSkill::new(a, w)),
            },
        }
    }

    /// The rule-driven baseline alone.
    pub fn rules(baseline: &crate::baseline::Baseline, robot: &Robot, n: usize, dt: f64) -> Drive {
        Drive::Walking {
            agents: vec![Agent::new(baseline, robot, dt); n],
            policy: None,
        }
    }

    /// The walking skill's agents, where the walking skill plays.
    pub fn agents(&self) -> Option<&[Agent]> {
        match self {
            Drive::CosineGait(_) => None,
            Drive::Walking { agents, .. } => Some(agents),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;

    fn near_ball() -> Scenario {
        Scenario::load("scenarios/near_ball.ron".as_ref()).expect("the shipped scenario loads")
    }

    #[test]
    fn the_phase_table_follows_section_iii_c() {
        let s = near_ball();
        let a = &s.spec().task.actions;
        let (c_t, c_g) = phase_scales(a, Phase::KickTrain);
        assert_eq!((c_t, c_g), (a.kick_scale.get(), a.gait.kick_scale.get()));
        let (c_t, c_g) = phase_scales(a, Phase::FaceGoal);
        assert_eq!(c_t, a.approach_scale.get());
        assert_eq!(c_g, a.gait.align_scale.get());
        assert_eq!(
            scale_table(a)[Phase::PostKick.index()],
            phase_scales(a, Phase::PostKick)
        );
    }

    #[test]
    fn zero_residuals_on_the_cosine_gait_give_nominal_plus_gait() {
        let s = near_ball();
        let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("the shipped robot");
        let a = &s.spec().task.actions;
        let prior = CosineGait::new(a, &robot);
        let mut c_g = phase_scales(a, Phase::MoveToKickPoint).1 as f32;
        let t = prior.targets(
            &[0.0; LEG_JOINTS],
            Phase::MoveToKickPoint,
            17,
            &mut c_g,
            0.01,
        );
        let gait = gait_offsets(17, prior.gait(), c_g);
        for k in 0..LEG_JOINTS {
            assert_eq!(t[k], robot.nominal[k] as f32 + gait[k] + 0.0, "joint {k}");
        }
        // A full residual on the left knee moves it by k_knee · c_t.
        let mut u = [0.0; LEG_JOINTS];
        u[3] = 1.0;
        let moved = prior.targets(&u, Phase::MoveToKickPoint, 17, &mut c_g, 0.01);
        let k_knee = a.residual_scale_deg.knee.get().to_radians() as f32;
        let c_t = a.approach_scale.get() as f32;
        assert!((moved[3] - t[3] - k_knee * c_t).abs() < 1e-6);
    }
}
