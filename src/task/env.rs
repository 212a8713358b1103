//! `VecEnv`: N shooting environments over the physics world. Each `step` takes one action per
//! environment, runs the action path for `decision_period` physics steps, advances the phase
//! machines, and returns observations, rewards, done flags and, for finished episodes, their
//! outcome; finished environments are reset at once with a new ball position.

use bevy::math::{Quat, Vec3};
use rand::Rng;

use super::layout::{OBSERVATION_LEN, PolicyLayout};
use super::observe::{ObsInput, heading, observe};
use super::phases::{Aim, Phase, PhaseChange, PhaseInput, PhaseMachine};
use super::rewards::{End, StepView, reward};
use crate::config::Scenario;
use crate::control::{self, GaitRad, LEG_JOINTS, ObsExtra};
use crate::geometry::Point;
use crate::robot::Robot;
use crate::sampling::{BallSampler, SampleError};
use crate::sim::{GoalGeometry, RobotOffset, SimParams, SimWorld};

/// How an episode went.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeInfo {
    /// How it ended.
    pub outcome: End,
    /// Seconds of simulated time.
    pub time_s: f64,
    /// Attempts started.
    pub attempts: u32,
    /// First effective touches.
    pub touches: u32,
    /// Per-term reward sums, in the scenario's order.
    pub term_sums: Vec<f64>,
    /// Phase changes, in order.
    pub phases: Vec<PhaseChange>,
    /// Decisions taken.
    pub decisions: u64,
    /// Decisions taken in each phase, by [`Phase::index`].
    pub phase_decisions: [u64; 4],
    /// Whether the episode was cut by a physics blow-up (a read-back that is not a sane state,
    /// [`crate::sim::States::is_sane`]): its outcome is `Failure`, its last step earned nothing,
    /// and its final observation is the last sane one.
    pub physics_reset: bool,
}

impl EpisodeInfo {
    /// Times KickTrain was entered.
    pub fn kick_entries(&self) -> usize {
        self.phases
            .iter()
            .filter(|c| c.to == Phase::KickTrain)
            .count()
    }
}

/// One environment's state after a decision, as a replay records it: the base pose, the joint
/// angles, the ball, the phase machine and the reward so far.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Episode time, seconds.
    pub t: f64,
    /// Base position, field frame, metres.
    pub base_pos: [f32; 3],
    /// Base orientation `(x, y, z, w)`.
    pub base_quat: [f32; 4],
    /// Actuated joint angles, engine order, radians.
    pub q: Vec<f32>,
    /// Ball position, metres.
    pub ball: [f32; 3],
    /// Ball velocity, m/s.
    pub ball_vel: [f32; 3],
    /// The phase.
    pub phase: Phase,
    /// The behind-ball point p_k.
    pub kick_point: Point,
    /// The smoothed action u (Eq. 1).
    pub smoothed: Vec<f32>,
    /// The reward of the last decision.
    pub reward: f32,
    /// Per-term reward sums so far, in the scenario's order.
    pub term_sums: Vec<f64>,
    /// Attempts started so far.
    pub attempts: u32,
    /// First effective touches so far.
    pub touches: u32,
    /// The baseline's walk command (vx, vy, yaw rate), where the walking skill plays.
    pub command: Option<[f32; 3]>,
}

/// A controller: observations in, 12 actions in [-1, 1] out, per environment.
pub trait Controller {
    /// Fills `actions[i]` for every environment `i` from `obs[i]`.
    fn act(&mut self, obs: &[Vec<f32>], actions: &mut [[f32; LEG_JOINTS]]);
}

/// The gait prior alone: zero residuals.
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitOnly;

impl Controller for GaitOnly {
    fn act(&mut self, _: &[Vec<f32>], actions: &mut [[f32; LEG_JOINTS]]) {
        actions.iter_mut().for_each(|a| *a = [0.0; LEG_JOINTS]);
    }
}

/// A fixed action sequence, the same for every environment: the `k`-th call applies
/// `sequence[k % len]` (an empty sequence applies zeros). For scripted tests and examples.
#[derive(Clone, Debug, Default)]
pub struct FixedSequence {
    /// The actions, one per decision step.
    pub sequence: Vec<[f32; LEG_JOINTS]>,
    step: usize,
}

impl FixedSequence {
    /// A controller that plays `sequence` in a loop.
    pub fn new(sequence: Vec<[f32; LEG_JOINTS]>) -> FixedSequence {
        FixedSequence { sequence, step: 0 }
    }
}

impl Controller for FixedSequence {
    fn act(&mut self, _: &[Vec<f32>], actions: &mut [[f32; LEG_JOINTS]]) {
        let a = if self.sequence.is_empty() {
            [0.0; LEG_JOINTS]
        } else {
            self.sequence[self.step % self.sequence.len()]
        };
        actions.iter_mut().for_each(|x| *x = a);
        self.step += 1;
    }
}

/// The residual scale c_t and the gait scale c_g in `phase` (paper section III-C).
fn phase_scales(a: &control::ActionSpec, phase: Phase) -> (f64, f64) {
    match phase {
        Phase::MoveToKickPoint => (a.approach_scale.get(), a.gait.approach_scale.get()),
        Phase::FaceGoal => (a.approach_scale.get(), a.gait.align_scale.get()),
        Phase::KickTrain => (a.kick_scale.get(), a.gait.kick_scale.get()),
        Phase::PostKick => (a.approach_scale.get(), a.gait.align_scale.get()),
    }
}

/// Where a physics step begins or ends, for [`VecEnv::set_physics_probe`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhysicsEdge {
    /// Just before the physics world steps.
    Enter,
    /// Just after it stepped.
    Leave,
}

/// A callback run around every physics step (measurement only).
pub type PhysicsProbe = Box<dyn FnMut(PhysicsEdge) + Send>;

struct EnvState {
    machine: PhaseMachine,
    /// The smoothed action u of Eq. 1 (the 12 residuals, then the prior's command outputs).
    u: Vec<f32>,
    gait_t: u64,
    /// The gait scale c_g now (ramped towards the phase's value when the gait asks for it).
    c_g: f32,
    steps: u64,
    decisions: u64,
    phase_decisions: [u64; 4],
    sums: Vec<f64>,
    phases: Vec<PhaseChange>,
}

/// N shooting environments.
pub struct VecEnv {
    world: SimWorld,
    scenario: std::sync::Arc<Scenario>,
    sampler: BallSampler,
    aim: Aim,
    gait: GaitRad,
    k_rad: [f32; 6],
    nominal: [f32; LEG_JOINTS],
    limits: [(f32, f32); LEG_JOINTS],
    envs: Vec<EnvState>,
    /// The observation and action layout.
    layout: PolicyLayout,
    /// Observations after the last step or reset: the paper's 59 values, then the extras.
    pub obs: Vec<Vec<f32>>,
    /// Rewards of the last step.
    pub rewards: Vec<f32>,
    /// Whether each environment's episode ended in the last step (it has been reset since).
    pub dones: Vec<bool>,
    /// The finished episodes' outcomes of the last step.
    pub infos: Vec<Option<EpisodeInfo>>,
    /// For an environment whose episode ended in the last step: its observation at the end, before
    /// the reset (a learner bootstraps a timeout's value from it).
    pub final_obs: Vec<Vec<f32>>,
    targets: Vec<[f32; LEG_JOINTS]>,
    /// Physics step, seconds.
    dt: f64,
    /// The base height of the robot standing at the nominal pose (for the fall rule), metres.
    standing_height: f32,
    /// Distances before the current step (kept to avoid allocating per step).
    before: Vec<(f64, f64, f64, f64)>,
    /// Wall-clock seconds spent inside the physics world's steps (for `engine bench env`).
    physics_wall_s: f64,
    /// Called around every physics step, when set.
    probe: Option<PhysicsProbe>,
    /// Episode time limit, seconds (the scenario's unless set).
    episode_s: f64,
    /// The walking skill and chase rules, one agent per environment: the closed-loop prior
    /// (`Prior::Walk`), or the rule-driven baseline playing alone.
    baseline: Option<Vec<crate::baseline::Agent>>,
    /// The closed-loop prior's command gains (vx, vy, yaw rate), when the policy drives the
    /// walking skill; `None` while the baseline plays alone (the actions are ignored).
    walk_prior: Option<[f64; 3]>,
    /// When set, each environment's state at the end of its episode, taken before the reset
    /// (see [`VecEnv::keep_end_snapshots`]).
    end_snapshots: Option<Vec<Option<Snapshot>>>,
    /// Episodes cut by a physics blow-up so far.
    physics_resets: u64,
}

impl VecEnv {
    /// Builds `n` environments of `scenario` with `robot`; ball positions come from the
    /// scenario's distribution through `rng`.
    pub fn new<R: Rng + ?Sized>(
        scenario: &Scenario,
        robot: &Robot,
        n: usize,
        rng: &mut R,
    ) -> Result<VecEnv, SampleError> {
        let spec = scenario.spec();
        let goal = GoalGeometry::from_scenario(spec);
        let params = SimParams::from_scenario(spec);
        let facing = spec.field.goal.facing_deg.get().to_radians();
        let aim = Aim {
            goal: Point::new(spec.field.goal.x_m.get(), spec.field.goal.y_m.get()),
            into_goal: Point::new(-facing.cos(), -facing.sin()),
            behind_ball_m: spec.task.behind_ball_m.get(),
        };
        let nominal: [f32; LEG_JOINTS] = std::array::from_fn(|k| robot.nominal[k] as f32);
        let limits = std::array::from_fn(|k| {
            let (lo, hi) = robot.model.joints[robot.model.actuated[k]].limits;
            (lo as f32, hi as f32)
        });
        let layout = spec.task.policy_layout();
        let mut env = VecEnv {
            world: SimWorld::new(robot, goal, params, n),
            scenario: std::sync::Arc::new(scenario.clone()),
            sampler: scenario.sampler(),
            aim,
            gait: GaitRad::from(&spec.task.actions.gait),
            k_rad: spec.task.actions.residual_scale_deg.radians(),
            nominal,
            limits,
            envs: Vec::with_capacity(n),
            obs: vec![vec![0.0; layout.observation_len()]; n],
            rewards: vec![0.0; n],
            dones: vec![false; n],
            infos: vec![None; n],
            final_obs: vec![vec![0.0; layout.observation_len()]; n],
            targets: vec![nominal; n],
            before: vec![(0.0, 0.0, 0.0, 0.0); n],
            dt: f64::from(params.dt),
            standing_height: robot.standing_root_height() as f32,
            physics_wall_s: 0.0,
            probe: None,
            episode_s: spec.limits.episode_s.get(),
            baseline: None,
            walk_prior: None,
            end_snapshots: None,
            physics_resets: 0,
            layout,
        };
        if let crate::control::Prior::Walk(w) = &spec.task.actions.prior {
            let agent =
                crate::baseline::Agent::new(&crate::baseline::Baseline::shipped(), robot, env.dt);
            env.baseline = Some(vec![agent; n]);
            env.walk_prior = Some([w.vx_gain.get(), w.vy_gain.get(), w.yaw_rate_gain.get()]);
        }
        for i in 0..n {
            let ball = env.draw(rng)?;
            env.envs.push(env.fresh_state(ball));
            env.place(i, ball, RobotOffset::ZERO);
        }
        Ok(env)
    }

    /// A ball from the scenario's distribution; with a training protocol and
    /// `training_min_kick_point_m`, drawn again while its p_k lies that close to the robot's start.
    fn draw<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Point, SampleError> {
        let spec = self.scenario.spec();
        let min = match (&spec.protocol, spec.task.training_min_kick_point_m) {
            (crate::config::scenario::Protocol::Training { .. }, Some(m)) => m.get(),
            _ => return self.sampler.sample(rng),
        };
        let start = Point::new(spec.robot.x_m.get(), spec.robot.y_m.get());
        let a = self.aim;
        for _ in 0..1000 {
            let ball = self.sampler.sample(rng)?;
            let p_k = super::behind_ball_target(ball, a.goal, a.behind_ball_m, a.into_goal);
            if p_k.distance(start) >= min {
                return Ok(ball);
            }
        }
        Err(SampleError(format!(
            "1000 draws in a row put the behind-ball point within \
             training_min_kick_point_m = {min} m of the robot's start"
        )))
    }

    fn fresh_state(&self, ball: Point) -> EnvState {
        EnvState {
            machine: PhaseMachine::new(ball, &self.aim),
            u: vec![0.0; self.layout.action_len()],
            gait_t: 0,
            c_g: phase_scales(&self.scenario.spec().task.actions, Phase::MoveToKickPoint).1 as f32,
            steps: 0,
            decisions: 0,
            phase_decisions: [0; 4],
            sums: vec![0.0; self.scenario.spec().rewards.len()],
            phases: Vec::new(),
        }
    }

    /// From now on the rule-driven baseline plays every environment: the actions given to
    /// [`VecEnv::step`] are ignored, and the joint targets come from the baseline's walking skill
    /// and rules at every physics step.
    pub fn use_baseline(&mut self, baseline: &crate::baseline::Baseline, robot: &Robot) {
        let agent = crate::baseline::Agent::new(baseline, robot, self.dt);
        self.baseline = Some(vec![agent; self.envs.len()]);
        self.walk_prior = None;
    }

    /// Observation values per environment.
    pub fn obs_len(&self) -> usize {
        self.layout.observation_len()
    }

    /// Action values per environment.
    pub fn act_len(&self) -> usize {
        self.layout.action_len()
    }

    /// The observation and action layout.
    pub fn layout(&self) -> &PolicyLayout {
        &self.layout
    }

    /// The baseline's agent in environment `i`, when the baseline plays.
    pub fn baseline_agent(&self, i: usize) -> Option<&crate::baseline::Agent> {
        self.baseline.as_ref().map(|a| &a[i])
    }

    /// The walking skill's joint targets for this physics step, from what each environment's
    /// phase machine and body show now, with the policy's residuals and command outputs unless
    /// the baseline plays alone.
    fn baseline_targets(&mut self) {
        let a = &self.scenario.spec().task.actions;
        for i in 0..self.envs.len() {
            let input = self.phase_input(i);
            let env = &self.envs[i];
            let machine = &env.machine;
            let view = crate::baseline::View {
                phase: machine.phase,
                kick_point: machine.kick_point,
                base: input.base,
                yaw: input.yaw,
                ball: input.ball,
            };
            let (scale, residual) = match self.walk_prior {
                Some(gains) => {
                    let (c_t, _) = phase_scales(a, machine.phase);
                    let u = &env.u;
                    let scale =
                        std::array::from_fn(|k| 1.0 + gains[k] * f64::from(u[LEG_JOINTS + k]));
                    let r = control::residual_targets(&u[..LEG_JOINTS], &self.k_rad, c_t as f32);
                    (scale, r)
                }
                _ => ([1.0; 3], [0.0; LEG_JOINTS]),
            };
            let agents = self.baseline.as_mut().expect("the walking skill plays");
            let body = crate::walk::Body::of(&self.world.states, i);
            self.targets[i] = agents[i].targets_with(&body, &view, &self.aim, scale, &residual);
        }
    }

    fn place(&mut self, i: usize, ball: Point, robot: RobotOffset) {
        if let Some(agents) = &mut self.baseline {
            agents[i].reset();
        }
        self.world
            .reset_moved(i, (ball.x as f32, ball.y as f32), Vec3::ZERO, robot);
        self.envs[i] = self.fresh_state(ball);
        self.observe_row(i, false);
    }

    /// Writes environment `i`'s observation into its row of `obs` (or of `final_obs`).
    fn observe_row(&mut self, i: usize, fin: bool) {
        let rows = if fin {
            &mut self.final_obs
        } else {
            &mut self.obs
        };
        let mut row = std::mem::take(&mut rows[i]);
        self.observation(i, &mut row);
        let rows = if fin {
            &mut self.final_obs
        } else {
            &mut self.obs
        };
        rows[i] = row;
    }

    /// Starts a new episode in environment `i` with the ball at `ball`.
    pub fn reset_with(&mut self, i: usize, ball: Point) {
        self.place(i, ball, RobotOffset::ZERO);
    }

    /// As [`VecEnv::reset_with`], with the robot's start moved by `robot`.
    pub fn reset_moved(&mut self, i: usize, ball: Point, robot: RobotOffset) {
        self.place(i, ball, robot);
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Sets the episode time limit (an evaluation protocol's own limit), seconds.
    pub fn set_time_limit(&mut self, seconds: f64) {
        self.episode_s = seconds;
    }

    /// The current phase of environment `i`.
    pub fn phase(&self, i: usize) -> Phase {
        self.envs[i].machine.phase
    }

    /// The behind-ball point environment `i` is walking to.
    pub fn kick_point(&self, i: usize) -> Point {
        self.envs[i].machine.kick_point
    }

    /// The per-term reward sums of environment `i`'s running episode, in the scenario's order.
    pub fn term_sums(&self, i: usize) -> &[f64] {
        &self.envs[i].sums
    }

    /// Environment `i`'s state now (after the last decision, or after its reset where its
    /// episode ended: see [`VecEnv::keep_end_snapshots`]).
    pub fn snapshot(&self, i: usize) -> Snapshot {
        let s = &self.world.states;
        let j = self.world.joints();
        let env = &self.envs[i];
        Snapshot {
            t: env.steps as f64 * self.dt,
            base_pos: s.base_pos[i],
            base_quat: s.base_quat[i],
            q: s.q[i * j..(i + 1) * j].to_vec(),
            ball: s.ball_pos[i],
            ball_vel: s.ball_vel[i],
            phase: env.machine.phase,
            kick_point: env.machine.kick_point,
            smoothed: env.u.clone(),
            reward: self.rewards[i],
            term_sums: env.sums.clone(),
            attempts: env.machine.attempts,
            touches: env.machine.touches,
            command: self.baseline_agent(i).map(|a| {
                let c = a.command;
                [c.vx as f32, c.vy as f32, c.yaw_rate as f32]
            }),
        }
    }

    /// From now on, an environment whose episode ends keeps its last state, taken before the
    /// reset, for [`VecEnv::take_end_snapshot`] (a replay's last frame).
    pub fn keep_end_snapshots(&mut self) {
        self.end_snapshots = Some(vec![None; self.envs.len()]);
    }

    /// Environment `i`'s state at the end of its last finished episode, once.
    pub fn take_end_snapshot(&mut self, i: usize) -> Option<Snapshot> {
        self.end_snapshots.as_mut().and_then(|e| e[i].take())
    }

    /// The physics world (for read-back).
    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    fn phase_input(&self, i: usize) -> PhaseInput {
        let s = &self.world.states;
        let p = s.base_pos[i];
        let q = s.base_quat[i];
        let b = s.ball_pos[i];
        let v = s.ball_vel[i];
        PhaseInput {
            base: Point::new(f64::from(p[0]), f64::from(p[1])),
            yaw: f64::from(heading(Quat::from_xyzw(q[0], q[1], q[2], q[3]))),
            tilt: f64::from(s.tilt[i]),
            ball: Point::new(f64::from(b[0]), f64::from(b[1])),
            ball_speed: f64::from(v[0].hypot(v[1])),
            touching: s.foot_contact[i][0] || s.foot_contact[i][1],
        }
    }

    fn observation(&self, i: usize, out: &mut [f32]) {
        let s = &self.world.states;
        let n = LEG_JOINTS;
        let q = s.base_quat[i];
        let input = self.phase_input(i);
        let machine = &self.envs[i].machine;
        let spec = &self.scenario.spec().task.phases;
        let obs_in = ObsInput {
            base_pos: Vec3::from_array(s.base_pos[i]),
            base_rot: Quat::from_xyzw(q[0], q[1], q[2], q[3]),
            base_linvel: Vec3::from_array(s.base_linvel[i]),
            base_angvel: Vec3::from_array(s.base_angvel[i]),
            q: &s.q[i * n..(i + 1) * n],
            nominal: &self.nominal,
            qd: &s.qd[i * n..(i + 1) * n],
            yaw_rate_command: machine.steering(&input, &self.aim, spec) as f32,
            ball: Vec3::from_array(s.ball_pos[i]),
            ball_vel: Vec3::from_array(s.ball_vel[i]),
            goal: self.aim.goal,
            kick_point: machine.kick_point,
            phase: machine.phase,
            feet: [
                Vec3::from_array(s.feet_pos[i][0]),
                Vec3::from_array(s.feet_pos[i][1]),
            ],
        };
        let (paper, mut extras) = out.split_at_mut(OBSERVATION_LEN);
        observe(&obs_in, paper.try_into().expect("59 values"));
        let env = &self.envs[i];
        let agent = self.baseline.as_ref().map(|a| &a[i]);
        for extra in &self.layout.observation_extras {
            let values: &mut [f32];
            (values, extras) = std::mem::take(&mut extras).split_at_mut(extra.len(env.u.len()));
            match extra {
                ObsExtra::GaitClock => {
                    let angle = match agent {
                        Some(a) => a.walker().cycle_angle(),
                        None => Some(
                            std::f32::consts::PI * (env.gait_t as f32 / self.gait.period_steps),
                        ),
                    };
                    let (s, c) = angle.map_or((0.0, 0.0), f32::sin_cos);
                    values.copy_from_slice(&[s, c]);
                }
                ObsExtra::SmoothedAction => values.copy_from_slice(&env.u),
                ObsExtra::PriorCommand => {
                    let c = agent.map_or(crate::walk::WalkCommand::STAND, |a| a.command);
                    values.copy_from_slice(&[c.vx as f32, c.vy as f32, c.yaw_rate as f32]);
                }
            }
        }
    }

    /// Distances the progress terms compare before and after a step.
    fn distances(&self, i: usize) -> (f64, f64, f64, f64) {
        let s = &self.world.states;
        let input = self.phase_input(i);
        let machine = &self.envs[i].machine;
        let foot = |f: usize| {
            let p = s.feet_pos[i][f];
            Point::new(f64::from(p[0]), f64::from(p[1])).distance(input.ball)
        };
        let shoot = (self.aim.goal.y - input.ball.y).atan2(self.aim.goal.x - input.ball.x);
        (
            input.base.distance(machine.kick_point),
            foot(0).min(foot(1)),
            input.ball.distance(self.aim.goal),
            crate::geometry::wrap_angle(shoot - input.yaw).abs(),
        )
    }

    /// Starts a new episode in every environment, environment `i` drawing its ball from
    /// `rngs[i % rngs.len()]`.
    pub fn reset_all<R: Rng>(&mut self, rngs: &mut [R]) -> Result<(), SampleError> {
        for i in 0..self.len() {
            let k = i % rngs.len();
            let ball = self.draw(&mut rngs[k])?;
            self.place(i, ball, RobotOffset::ZERO);
        }
        Ok(())
    }

    /// Applies one action per environment for one decision (`decision_period` physics steps);
    /// environments whose episode ends draw their next ball from `rng`.
    pub fn step<A: AsRef<[f32]>, R: Rng>(
        &mut self,
        actions: &[A],
        rng: &mut R,
    ) -> Result<(), SampleError> {
        self.step_each(actions, std::slice::from_mut(rng))
    }

    /// As [`VecEnv::step`], environment `i` drawing from `rngs[i % rngs.len()]`: with one stream
    /// per environment the draws do not depend on which environments end first. Each action has
    /// [`VecEnv::act_len`] values.
    pub fn step_each<A: AsRef<[f32]>, R: Rng>(
        &mut self,
        actions: &[A],
        rngs: &mut [R],
    ) -> Result<(), SampleError> {
        let scenario = std::sync::Arc::clone(&self.scenario);
        let spec = scenario.spec();
        let a = &spec.task.actions;
        let alpha = a.smoothing_alpha.get() as f32;
        let dt = self.dt;
        let period = a.decision_period.get();
        let ramp_s = a.gait.ramp_s.map(|r| r.get() as f32);
        let training = matches!(
            spec.protocol,
            crate::config::scenario::Protocol::Training { .. }
        );
        let fall = match &spec.task.training_fall {
            Some(f) if training => f,
            _ => &spec.task.fall,
        };
        let mut before = std::mem::take(&mut self.before);
        for (i, b) in before.iter_mut().enumerate() {
            *b = self.distances(i);
        }
        for (env, action) in self.envs.iter_mut().zip(actions) {
            let action = action.as_ref();
            assert_eq!(action.len(), env.u.len(), "one value per action");
            control::smooth_actions(&mut env.u, action, alpha);
            env.decisions += 1;
            env.phase_decisions[env.machine.phase.index()] += 1;
        }
        for _ in 0..period {
            if self.baseline.is_some() {
                self.baseline_targets();
            }
            for (i, env) in self.envs.iter_mut().enumerate() {
                if self.baseline.is_none() {
                    let (c_t, c_g) = phase_scales(a, env.machine.phase);
                    env.c_g = control::ramp_gait_scale(env.c_g, c_g as f32, dt as f32, ramp_s);
                    let residual = control::residual_targets(&env.u, &self.k_rad, c_t as f32);
                    let gait = control::gait_offsets(env.gait_t, &self.gait, env.c_g);
                    self.targets[i] =
                        control::joint_targets(&self.nominal, &gait, &residual, &self.limits);
                }
                env.gait_t += 1;
                env.steps += 1;
            }
            for (i, t) in self.targets.iter().enumerate() {
                self.world.set_targets(i, t);
            }
            if let Some(probe) = &mut self.probe {
                probe(PhysicsEdge::Enter);
            }
            let start = std::time::Instant::now();
            self.world.step();
            self.physics_wall_s += start.elapsed().as_secs_f64();
            if let Some(probe) = &mut self.probe {
                probe(PhysicsEdge::Leave);
            }
        }
        let phases = &spec.task.phases;
        let episode_s = self.episode_s;
        let joints = self.world.joints();
        for (i, &b) in before.iter().enumerate() {
            let t = self.envs[i].steps as f64 * dt;
            if !self.world.states.is_sane(i, joints) {
                // A blow-up: nothing of this step is trusted. The episode ends with no reward for
                // the step, its final observation the last sane one, and the environment starts
                // afresh.
                self.physics_resets += 1;
                self.rewards[i] = 0.0;
                self.dones[i] = true;
                let (obs, fin) = (&self.obs[i], &mut self.final_obs[i]);
                fin.clone_from(obs);
                self.infos[i] = Some(self.episode_info(i, End::Failure, t, true));
                if let Some(ends) = &mut self.end_snapshots {
                    ends[i] = None; // no picture of a state that is not one
                }
                if let Err(e) = self.restart(i, rngs) {
                    self.before = vec![(0.0, 0.0, 0.0, 0.0); self.envs.len()];
                    return Err(e);
                }
                continue;
            }
            let input = self.phase_input(i);
            let phase = self.envs[i].machine.phase;
            let touched_before = self.envs[i].machine.touches;
            if let Some(change) =
                self.envs[i]
                    .machine
                    .update(&input, &self.aim, phases, t, dt * period as f64)
            {
                self.envs[i].phases.push(change);
            }
            let first_touch = self.envs[i].machine.touches > touched_before;
            let s = &self.world.states;
            let standing = self.standing_height;
            let fell = s.base_height[i] < fall.height_share.get() as f32 * standing
                || s.tilt[i] > fall.tilt_deg.get().to_radians() as f32;
            let out = spec.task.ball_out_of.as_ref().is_some_and(|a| {
                let b = s.ball_pos[i];
                !(a.x_m.interval().contains_closed(f64::from(b[0]))
                    && a.y_m.interval().contains_closed(f64::from(b[1])))
            });
            let end = if s.goal[i] {
                Some(End::Goal)
            } else if out {
                Some(End::Failure)
            } else if fell {
                Some(End::Fall)
            } else if t >= episode_s {
                Some(End::Timeout)
            } else {
                None
            };
            let after = self.distances(i);
            let v = s.ball_vel[i];
            let (gx, gy) = (
                self.aim.goal.x - input.ball.x,
                self.aim.goal.y - input.ball.y,
            );
            let glen = gx.hypot(gy).max(1e-9);
            let view = StepView {
                phase,
                kick_point_distance: (b.0, after.0),
                foot_ball_distance: (b.1, after.1),
                ball_goal_distance: (b.2, after.2),
                heading_error: (b.3, after.3),
                ball_velocity: Point::new(f64::from(v[0]), f64::from(v[1])),
                ball_to_goal: Point::new(gx / glen, gy / glen),
                tilt: f64::from(s.tilt[i]),
                first_touch,
                touched: self.envs[i].machine.touched || first_touch,
                end,
            };
            self.rewards[i] = reward(&spec.rewards, &view, &mut self.envs[i].sums) as f32;
            self.dones[i] = end.is_some();
            self.infos[i] = end.map(|outcome| self.episode_info(i, outcome, t, false));
            if end.is_some() {
                self.observe_row(i, true);
                if self.end_snapshots.is_some() {
                    let last = self.snapshot(i);
                    if let Some(ends) = &mut self.end_snapshots {
                        ends[i] = Some(last);
                    }
                }
                if let Err(e) = self.restart(i, rngs) {
                    // Only this error path allocates: the buffer is rebuilt.
                    self.before = vec![(0.0, 0.0, 0.0, 0.0); self.envs.len()];
                    return Err(e);
                }
            } else {
                self.observe_row(i, false);
            }
        }
        self.before = before;
        Ok(())
    }

    /// The outcome of environment `i`'s episode, ending now at `t` seconds.
    fn episode_info(&self, i: usize, outcome: End, t: f64, physics_reset: bool) -> EpisodeInfo {
        let env = &self.envs[i];
        EpisodeInfo {
            outcome,
            time_s: t,
            attempts: env.machine.attempts,
            touches: env.machine.touches,
            term_sums: env.sums.clone(),
            phases: env.phases.clone(),
            decisions: env.decisions,
            phase_decisions: env.phase_decisions,
            physics_reset,
        }
    }

    /// Starts environment `i`'s next episode with a ball drawn from `rngs[i % rngs.len()]`.
    fn restart<R: Rng>(&mut self, i: usize, rngs: &mut [R]) -> Result<(), SampleError> {
        let k = i % rngs.len();
        let ball = self.draw(&mut rngs[k])?;
        self.place(i, ball, RobotOffset::ZERO);
        Ok(())
    }

    /// Episodes cut by a physics blow-up since the environments were built.
    pub fn physics_resets(&self) -> u64 {
        self.physics_resets
    }

    /// Sets the ball's velocity in environment `i` (a disturbance; a test gives an absurd one to
    /// force a blow-up).
    pub fn set_ball_velocity(&mut self, i: usize, velocity: Vec3) {
        self.world.set_ball_velocity(i, velocity);
    }

    /// Runs `probe` just before and just after every physics step from now on, so that a
    /// measurement can tell the physics world's share of a step from the task code's.
    pub fn set_physics_probe(&mut self, probe: PhysicsProbe) {
        self.probe = Some(probe);
    }

    /// Wall-clock seconds spent in physics steps so far (measurement only).
    pub fn physics_wall_seconds(&self) -> f64 {
        self.physics_wall_s
    }
}
