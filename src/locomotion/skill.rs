//! A walking skill to play: the hand-written walker alone, or a learned locomotion policy, on
//! commands of one's own (`engine walk --skill`, `engine bench walk --skill`).

use crate::config::locomotion::{
    CommandSpec, EpisodeSettings, LayoutAction, LocoLayout, LocoObs, Pushes,
};
use crate::config::num::{Positive, Share};
use crate::config::scenario::FallSpec;
use crate::control::{LEG_JOINTS, LegScales};
use crate::rl::policy::Policy;
use crate::walk::{Sample, WalkGains};

/// What walks: the hand-written walker alone, or a learned policy of a locomotion layout.
#[derive(Clone, Debug)]
pub enum Skill {
    /// The hand-written walker with these gains.
    Walker(WalkGains),
    /// A learned locomotion policy.
    Learned(Box<Policy>, Box<LocoLayout>),
}

impl Skill {
    /// The layout the environments are built with (for the walker: zero residuals on it, seeing
    /// the command only).
    pub fn layout(&self) -> LocoLayout {
        match self {
            Skill::Learned(_, l) => (**l).clone(),
            Skill::Walker(g) => {
                let zero = crate::config::num::NonNegative::new(0.0).expect("zero");
                LocoLayout {
                    observation: vec![LocoObs::Command],
                    decision_period: std::num::NonZeroUsize::new(2).expect("2"),
                    smoothing_alpha: Share::new(0.0).expect("share"),
                    gait_period_s: Positive::new(0.8).expect("positive"),
                    dt_s: Positive::new(0.01).expect("positive"),
                    action: LayoutAction::WalkerResiduals {
                        residual_scale_deg: LegScales {
                            hip_pitch: zero,
                            hip_roll: zero,
                            hip_yaw: zero,
                            knee: zero,
                            ankle_pitch: zero,
                            ankle_roll: zero,
                        },
                        walker: Box::new(g.clone()),
                        stand_residuals: true,
                    },
                }
            }
        }
    }

    /// Reads a learned skill from a checkpoint or policy file: its policy, its layout and the
    /// commands it was trained on.
    pub fn load(path: &std::path::Path) -> Result<(Skill, Option<CommandSpec>), String> {
        let stored = crate::rl::checkpoint::read(path)?;
        let layout = stored.header.locomotion_layout.clone().ok_or_else(|| {
            format!(
                "{}: not a locomotion policy (its checkpoint has no locomotion layout)",
                path.display()
            )
        })?;
        let policy = stored.policy(&burn::tensor::Device::flex())?;
        let commands = stored.header.locomotion_commands.clone();
        Ok((Skill::Learned(Box::new(policy), Box::new(layout)), commands))
    }

    /// This learned skill with its residuals played on the walker of `gains` instead of the one
    /// it was trained on; refused for the walker alone or a skill of joint targets.
    pub fn on_walker(self, gains: WalkGains) -> Result<Skill, String> {
        let Skill::Learned(policy, mut layout) = self else {
            return Err("--walker: the walker alone has no residuals to carry over".into());
        };
        layout
            .set_walker(gains)
            .map_err(|why| format!("--walker: {why}"))?;
        Ok(Skill::Learned(policy, layout))
    }

    /// The actions for `n` observation rows of this skill's layout (zero residuals for the
    /// walker alone).
    pub fn act(&self, obs: &[f32], n: usize) -> Vec<f32> {
        match self {
            Skill::Walker(_) => vec![0.0; n * LEG_JOINTS],
            Skill::Learned(policy, _) => policy.act(obs, n),
        }
    }
}

/// The episode settings a skill is played with: `commands` (scripted, usually), `pushes`, the
/// shooting task's fall rule (base below 55 % of its standing height, or tilt above 60°), and
/// `episode_s`.
pub fn settings(
    commands: CommandSpec,
    pushes: Option<Pushes>,
    episode_s: f64,
    seed: u64,
) -> EpisodeSettings {
    EpisodeSettings {
        commands,
        pushes,
        fall: FallSpec {
            height_share: Share::new(0.55).expect("share"),
            tilt_deg: Positive::new(60.0).expect("positive"),
        },
        episode_s: Positive::new(episode_s).expect("a positive time"),
        seed,
    }
}

/// Walks `skill` alone through `segments` from standing at the origin, on the default physics,
/// sampling the pose at every decision; stops at a fall (the shooting task's rule).
pub fn walk(
    skill: &Skill,
    robot: &crate::robot::Robot,
    segments: &[crate::walk::Segment],
) -> crate::walk::Walk {
    use crate::config::num::Bounds;
    let layout = skill.layout();
    let total: f64 = segments.iter().map(|s| s.seconds).sum();
    let any = Bounds::new(-10.0, 10.0).expect("a range");
    let commands = CommandSpec {
        vx_m_s: any,
        vy_m_s: any,
        yaw_rate_rad_s: any,
        stand_share: Share::new(0.0).expect("share"),
        resample_s: Positive::new(1e6).expect("positive"),
    };
    let task = crate::config::locomotion::Locomotion::from_layout(
        "walk",
        &layout,
        settings(commands, None, total + 1.0, 0),
    );
    let mut env = super::LocoEnv::new(&task, robot, 1);
    env.script_commands();
    let mut rngs = vec![crate::rng::stream(0, "walk_pushes")];
    env.reset_all(&mut rngs);
    let decision_s = task.spec().physics.dt_s.get() * layout.decision_period.get() as f64;
    let mut path = vec![Sample::of(&env.world().states, 0, 0.0, 0.0)];
    let mut fell_at = None;
    let mut k = 0u64;
    'segments: for seg in segments {
        let c = seg.command;
        env.set_command(0, [c.vx as f32, c.vy as f32, c.yaw_rate as f32]);
        for _ in 0..(seg.seconds / decision_s).round() as u64 {
            let actions = skill.act(env.observation(0), 1);
            env.step_each(&[&actions], &mut rngs);
            k += 1;
            if let Some(e) = env.take_episode(0) {
                fell_at = Some(e.time_s);
                break 'segments;
            }
            let prev = path.last().map_or(0.0, |s: &Sample| s.yaw);
            path.push(Sample::of(
                &env.world().states,
                0,
                k as f64 * decision_s,
                prev,
            ));
        }
    }
    crate::walk::Walk { path, fell_at }
}
