//! `VecEnv`: N shooting environments over the physics world. Each `step` takes one action per
//! environment, runs the action path for `decision_period` physics steps, advances the phase
//! machines, and returns observations, rewards, done flags and, for finished episodes, their
//! outcome; finished environments are reset at once with a new ball position.

use bevy::math::{Quat, Vec3};
use rand::Rng;

use super::action::{Drive, phase_scales};
use super::episode::{EndRules, episode_end};
use super::layout::{OBSERVATION_LEN, PolicyLayout};
use super::observe::{ObsInput, observe};
use super::phases::{Aim, Phase, PhaseChange, PhaseInput, PhaseMachine};
use super::rewards::{End, Launch, StepView, reward};
use crate::config::Scenario;
use crate::config::scenario::RobotOffset;
use crate::config::scenario::ScenarioSpec;
use crate::control::{self, LEG_JOINTS, ObsExtra};
use crate::geometry::{Point, heading};
use crate::robot::Robot;
use crate::sampling::{BallSampler, SampleError};
use crate::sim::{GoalGeometry, SimParams, SimWorld, States};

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
    /// Where the ball started (what an adaptive ball distribution learns from; not in rows).
    #[serde(skip)]
    pub ball_start: Point,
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
    /// The ball's start.
    ball_start: Point,
    /// Whether the controllers play this episode in the mirror image (a walk prior's
    /// `mirror_left` and a ball that starts left of the goal's axis, or `mirror_right` and one
    /// right of it; [`super::mirror`]).
    mirrored: bool,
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
    /// What turns the smoothed actions into joint targets: the scenario's prior, or the rules.
    drive: Drive,
    nominal: [f32; LEG_JOINTS],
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
    before: Vec<Distances>,
    /// Wall-clock seconds spent inside the physics world's steps (for `engine bench env`).
    physics_wall_s: f64,
    /// Called around every physics step, when set.
    probe: Option<PhysicsProbe>,
    /// Episode time limit, seconds (the scenario's unless set).
    episode_s: f64,
    /// When set, each environment's state at the end of its episode, taken before the reset
    /// (see [`VecEnv::keep_end_snapshots`]).
    end_snapshots: Option<Vec<Option<Snapshot>>>,
    /// Episodes cut by a physics blow-up so far.
    physics_resets: u64,
    /// The policies playing some phases in place of the actions given: the walk prior's kick
    /// (the kick phases) and approach (the others), where it names them.
    players: Vec<super::kick::KickPlayer>,
    /// The side of the goal's axis whose episodes are played in the mirror image (the walk
    /// prior's `mirror_left` or `mirror_right`).
    mirror: Option<super::mirror::Side>,
    /// The reflected world of the mirrored environment being read, one environment's buffers
    /// allocated once ([`super::mirror::states_into`]).
    reflected: States,
}

/// The planar position of environment `i`'s foot nearer to `ball` (the left one on a tie).
fn nearer_foot(s: &States, i: usize, ball: Point) -> Point {
    let [a, b] = s.feet_pos[i].map(|p| Point::new(f64::from(p[0]), f64::from(p[1])));
    if a.distance(ball) <= b.distance(ball) {
        a
    } else {
        b
    }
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
        let layout = scenario.policy_layout();
        let mirror = match &layout.actions.prior {
            control::Prior::Walk(w) => super::mirror::Side::of(w)
                .map_err(|why| SampleError(format!("{}: {why}", spec.name)))?,
            _ => None,
        };
        if mirror.is_some() && aim.into_goal.y.abs() > 1e-9 {
            return Err(SampleError(format!(
                "{}: the walk prior's mirror image reflects the world in the goal's axis, which \
                 must lie along the field's x axis (goal facing_deg 0 or 180, found {})",
                spec.name,
                spec.field.goal.facing_deg.get()
            )));
        }
        let files = scenario.walk_prior_files();
        let players = [
            (files.and_then(|f| f.kick.as_ref()), true),
            (files.and_then(|f| f.approach.as_ref()), false),
        ]
        .into_iter()
        .filter_map(|(path, kicks)| path.map(|p| (p, kicks)))
        .map(|(p, kicks)| super::kick::KickPlayer::load(p, &layout, kicks).map_err(SampleError))
        .collect::<Result<Vec<_>, _>>()?;
        let mut env = VecEnv {
            world: SimWorld::new(robot, goal, params, n),
            scenario: std::sync::Arc::new(scenario.clone()),
            sampler: scenario.sampler(),
            aim,
            drive: Drive::new(
                &spec.task.actions,
                robot,
                (n, f64::from(params.dt)),
                &crate::baseline::Baseline::of_scenario(scenario).map_err(SampleError)?,
            ),
            nominal,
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
            end_snapshots: None,
            physics_resets: 0,
            layout,
            players,
            mirror,
            reflected: States::zeroed(1, LEG_JOINTS),
        };
        for i in 0..n {
            let (ball, robot) = env.drawn_start(rng)?;
            env.envs.push(env.fresh_state(ball));
            env.place(i, ball, robot);
        }
        Ok(env)
    }

    /// A drawn episode's start: a ball ([`VecEnv::draw`]) and, in a kick drill, the robot near
    /// its behind-ball point ([`crate::task::kick_start`], from the same stream), else at the
    /// scenario's start.
    fn drawn_start<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
    ) -> Result<(Point, RobotOffset), SampleError> {
        let ball = self.draw(rng)?;
        let Some(spread) = self.scenario.spec().task.kick_drill else {
            return Ok((ball, RobotOffset::ZERO));
        };
        let (at, yaw) = super::kick_start(ball, &self.aim, &spread, rng);
        let r = &self.scenario.spec().robot;
        let moved = RobotOffset {
            dx: at.x - r.x_m.get(),
            dy: at.y - r.y_m.get(),
            yaw: crate::geometry::wrap_angle(yaw - r.yaw_deg.get().to_radians()),
        };
        Ok((ball, moved))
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
            ball_start: ball,
            mirrored: self
                .mirror
                .is_some_and(|side| side.holds(ball.y, self.aim.goal.y)),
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
        self.drive = Drive::rules(baseline, robot, self.envs.len(), self.dt);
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
        self.drive.agents().map(|a| &a[i])
    }

    /// Every environment's joint targets for this physics step, from its smoothed action through
    /// the prior ([`Drive`]); the walking skill reads what each environment's phase machine and
    /// body show now.
    fn prior_targets(&mut self) {
        let dt = self.dt as f32;
        match &mut self.drive {
            Drive::CosineGait(prior) => {
                for (env, t) in self.envs.iter_mut().zip(&mut self.targets) {
                    *t = prior.targets(&env.u, env.machine.phase, env.gait_t, &mut env.c_g, dt);
                }
            }
            Drive::Walking { agents, policy } => {
                let plane = self.aim.goal.y;
                for (i, (env, agent)) in self.envs.iter().zip(agents.iter_mut()).enumerate() {
                    // A mirrored episode's controllers read the reflected world.
                    let at = if env.mirrored {
                        let r = &mut self.reflected;
                        super::mirror::states_into(&self.world.states, i, plane as f32, r);
                        (&*r, 0)
                    } else {
                        (&self.world.states, i)
                    };
                    let input = phase_input(at.0, at.1);
                    let machine = &env.machine;
                    let view = crate::baseline::View {
                        phase: machine.phase,
                        kick_point: match env.mirrored {
                            true => super::mirror::point(machine.kick_point, plane),
                            false => machine.kick_point,
                        },
                        base: input.base,
                        yaw: input.yaw,
                        ball: input.ball,
                    };
                    let (scale, residual) = match policy {
                        Some(p) => p.inputs(&env.u, machine.phase),
                        None => ([1.0; 3], [0.0; LEG_JOINTS]),
                    };
                    let t = agent.targets_with(at, &view, &self.aim, scale, &residual);
                    self.targets[i] = match env.mirrored {
                        true => super::mirror::legs(&t),
                        false => t,
                    };
                }
            }
        }
    }

    fn place(&mut self, i: usize, ball: Point, robot: RobotOffset) {
        if let Drive::Walking { agents, .. } = &mut self.drive {
            agents[i].reset();
        }
        self.world
            .reset_moved(i, (ball.x as f32, ball.y as f32), Vec3::ZERO, robot);
        self.envs[i] = self.fresh_state(ball);
        let input = phase_input(&self.world.states, i);
        self.observe_row(i, &input, false);
    }

    /// Writes environment `i`'s observation, from the world it reads as `input`, into its row of
    /// `obs` (or of `final_obs`).
    fn observe_row(&mut self, i: usize, input: &PhaseInput, fin: bool) {
        let rows = if fin {
            &mut self.final_obs
        } else {
            &mut self.obs
        };
        let mut row = std::mem::take(&mut rows[i]);
        let mut reflected = std::mem::take(&mut self.reflected);
        self.observation(i, input, &mut row, &mut reflected);
        self.reflected = reflected;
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

    /// The joint targets environment `i`'s prior gave for the last physics step (the legs, in
    /// the engine's joint order).
    pub fn joint_targets(&self, i: usize) -> [f32; LEG_JOINTS] {
        self.targets[i]
    }

    /// Whether environment `i`'s episode is played in the mirror image (a walk prior's
    /// `mirror_left` or `mirror_right`, and its ball started on that side of the goal's axis).
    pub fn mirrored(&self, i: usize) -> bool {
        self.envs[i].mirrored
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

    /// Writes environment `i`'s observation into `out`; a mirrored environment's reflected
    /// world goes through `reflected` (one environment's buffers).
    fn observation(&self, i: usize, input: &PhaseInput, out: &mut [f32], reflected: &mut States) {
        let machine = &self.envs[i].machine;
        let spec = &self.scenario.spec().task.phases;
        let mut yaw_rate_command = machine.steering(input, &self.aim, spec) as f32;
        let mut kick_point = machine.kick_point;
        // A mirrored episode's policies read the reflected world (the task is symmetric about
        // the goal's axis: the steering command reflects to its negative).
        let (s, i_env, i) = if self.envs[i].mirrored {
            let plane = self.aim.goal.y;
            yaw_rate_command = -yaw_rate_command;
            kick_point = super::mirror::point(kick_point, plane);
            super::mirror::states_into(&self.world.states, i, plane as f32, reflected);
            (&*reflected, i, 0)
        } else {
            (&self.world.states, i, i)
        };
        let n = LEG_JOINTS;
        let q = s.base_quat[i];
        let obs_in = ObsInput {
            base_pos: Vec3::from_array(s.base_pos[i]),
            base_rot: Quat::from_xyzw(q[0], q[1], q[2], q[3]),
            base_linvel: Vec3::from_array(s.base_linvel[i]),
            base_angvel: Vec3::from_array(s.base_angvel[i]),
            q: &s.q[i * n..(i + 1) * n],
            nominal: &self.nominal,
            qd: &s.qd[i * n..(i + 1) * n],
            yaw_rate_command,
            ball: Vec3::from_array(s.ball_pos[i]),
            ball_vel: Vec3::from_array(s.ball_vel[i]),
            goal: self.aim.goal,
            kick_point,
            phase: machine.phase,
            feet: [
                Vec3::from_array(s.feet_pos[i][0]),
                Vec3::from_array(s.feet_pos[i][1]),
            ],
        };
        let (paper, mut extras) = out.split_at_mut(OBSERVATION_LEN);
        observe(&obs_in, paper.try_into().expect("59 values"));
        // The extras are the controllers' own (the clock, the smoothed action, the command),
        // already in the frame they play in.
        let i = i_env;
        let env = &self.envs[i];
        let agent = self.baseline_agent(i);
        for extra in &self.layout.observation_extras {
            let values: &mut [f32];
            (values, extras) = std::mem::take(&mut extras).split_at_mut(extra.len(env.u.len()));
            match extra {
                ObsExtra::GaitClock => {
                    let angle = match &self.drive {
                        Drive::Walking { agents, .. } => agents[i].cycle_angle(),
                        Drive::CosineGait(prior) => Some(
                            std::f32::consts::PI * (env.gait_t as f32 / prior.gait().period_steps),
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

    /// Distances the progress terms compare before and after a step, of environment `i` whose
    /// world reads as `input`.
    fn distances(&self, i: usize, input: &PhaseInput) -> Distances {
        let s = &self.world.states;
        let machine = &self.envs[i].machine;
        let shoot = (self.aim.goal.y - input.ball.y).atan2(self.aim.goal.x - input.ball.x);
        (
            input.base.distance(machine.kick_point),
            nearer_foot(s, i, input.ball).distance(input.ball),
            input.ball.distance(self.aim.goal),
            crate::geometry::wrap_angle(shoot - input.yaw).abs(),
        )
    }

    /// Sets the cell weights of an adaptive ball distribution (see
    /// [`crate::sampling::adaptive`]) for the balls drawn from now on.
    pub fn set_ball_weights(&mut self, weights: &[f64]) -> Result<(), SampleError> {
        self.sampler.set_cell_weights(weights)
    }

    /// Starts a new episode in every environment, environment `i` drawing its ball from
    /// `rngs[i % rngs.len()]`.
    pub fn reset_all<R: Rng>(&mut self, rngs: &mut [R]) -> Result<(), SampleError> {
        for i in 0..self.len() {
            let k = i % rngs.len();
            let (ball, robot) = self.drawn_start(&mut rngs[k])?;
            self.place(i, ball, robot);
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
    /// [`VecEnv::act_len`] values, in the action box (the policy edge, [`crate::rl::policy::policy_edge`]).
    pub fn step_each<A: AsRef<[f32]>, R: Rng>(
        &mut self,
        actions: &[A],
        rngs: &mut [R],
    ) -> Result<(), SampleError> {
        let mut before = std::mem::take(&mut self.before);
        for (i, b) in before.iter_mut().enumerate() {
            let input = phase_input(&self.world.states, i);
            *b = self.distances(i, &input);
        }
        self.smooth(actions);
        let period = self.scenario.spec().task.actions.decision_period.get();
        for _ in 0..period {
            self.physics_step();
        }
        let scenario = std::sync::Arc::clone(&self.scenario);
        let spec = scenario.spec();
        let rules = self.end_rules(spec);
        for (i, &b) in before.iter().enumerate() {
            if let Err(e) = self.finish(i, b, (spec, &rules), rngs) {
                // Only this error path allocates: the buffer is rebuilt.
                self.before = vec![(0.0, 0.0, 0.0, 0.0); self.envs.len()];
                return Err(e);
            }
        }
        self.before = before;
        Ok(())
    }

    /// Eq. 1 for every environment, once per decision; an environment in a phase that a kick
    /// or approach policy plays takes that policy's action in place of the one given.
    fn smooth<A: AsRef<[f32]>>(&mut self, actions: &[A]) {
        let alpha = self.scenario.spec().task.actions.smoothing_alpha.get() as f32;
        // Nothing is allocated here without players (the step allocates nothing).
        let mut played: Vec<Option<Vec<f32>>> = Vec::new();
        if !self.players.is_empty() {
            played = vec![None; self.envs.len()];
            let phases: Vec<Phase> = self.envs.iter().map(|e| e.machine.phase).collect();
            for p in &self.players {
                for (slot, a) in played.iter_mut().zip(p.actions(&phases, &self.obs)) {
                    *slot = slot.take().or(a);
                }
            }
        }
        for (i, (env, action)) in self.envs.iter_mut().zip(actions).enumerate() {
            let action = match played.get(i) {
                Some(Some(a)) => a.as_slice(),
                _ => action.as_ref(),
            };
            assert_eq!(action.len(), env.u.len(), "one value per action");
            control::smooth_actions(&mut env.u, action, alpha);
            env.decisions += 1;
            env.phase_decisions[env.machine.phase.index()] += 1;
        }
    }

    /// One physics step of every environment: the prior's targets, then the world steps.
    fn physics_step(&mut self) {
        self.prior_targets();
        for env in &mut self.envs {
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

    /// The end of a decision in environment `i`, whose distances before it were `before`: the
    /// phase machine, the episode's end, the reward and the next observation, read from one
    /// [`PhaseInput`]; an episode that ended starts afresh.
    fn finish<R: Rng>(
        &mut self,
        i: usize,
        before: Distances,
        (spec, rules): (&ScenarioSpec, &EndRules<'_>),
        rngs: &mut [R],
    ) -> Result<(), SampleError> {
        let dt = self.dt;
        let period = spec.task.actions.decision_period.get();
        let t = self.envs[i].steps as f64 * dt;
        if !self.world.states.is_sane(i, self.world.joints()) {
            return self.blow_up(i, t, rngs);
        }
        let input = phase_input(&self.world.states, i);
        let phase = self.envs[i].machine.phase;
        let touched_before = self.envs[i].machine.touches;
        if let Some(change) =
            self.envs[i]
                .machine
                .update(&input, &self.aim, &spec.task.phases, t, dt * period as f64)
        {
            self.envs[i].phases.push(change);
        }
        let first_touch = self.envs[i].machine.touches > touched_before;
        // A kick drill's episode is its first attempt, and the hold into the next one.
        let drill_over = spec.task.kick_drill.is_some()
            && self.envs[i].machine.attempts > 1
            && spec.task.kick_drill_hold_s.is_none_or(|hold| {
                let mut changes = self.envs[i].phases.iter().rev();
                let second = changes.find(|c| c.to == Phase::MoveToKickPoint);
                t - second.map_or(t, |c| c.t) >= hold.get()
            });
        let end = episode_end(&self.world.states, i, rules, t)
            .or_else(|| drill_over.then_some(End::Failure));
        let after = self.distances(i, &input);
        let s = &self.world.states;
        let v = s.ball_vel[i];
        let (gx, gy) = (
            self.aim.goal.x - input.ball.x,
            self.aim.goal.y - input.ball.y,
        );
        let glen = gx.hypot(gy).max(1e-9);
        let machine = &self.envs[i].machine;
        let launch =
            (phase == Phase::KickTrain && machine.phase != Phase::KickTrain && machine.touched)
                .then(|| {
                    let velocity = Point::new(f64::from(v[0]), f64::from(v[1]));
                    let ahead = Point::new(input.ball.x + velocity.x, input.ball.y + velocity.y);
                    Launch {
                        on_target: spec.field.goal.mouth().entered_by(input.ball, ahead),
                        speed: velocity.x.hypot(velocity.y),
                    }
                });
        let strike_offset_m = first_touch.then(|| {
            let foot = nearer_foot(s, i, input.ball);
            let (ux, uy) = (gx / glen, gy / glen);
            ux * (input.ball.y - foot.y) - uy * (input.ball.x - foot.x)
        });
        let view = StepView {
            phase,
            kick_point_distance: (before.0, after.0),
            foot_ball_distance: (before.1, after.1),
            ball_goal_distance: (before.2, after.2),
            heading_error: (before.3, after.3),
            ball_velocity: Point::new(f64::from(v[0]), f64::from(v[1])),
            ball_to_goal: Point::new(gx / glen, gy / glen),
            tilt: f64::from(s.tilt[i]),
            first_touch,
            touched: self.envs[i].machine.touched || first_touch,
            launch,
            strike_offset_m,
            end,
        };
        self.rewards[i] = reward(&spec.rewards, &view, &mut self.envs[i].sums) as f32;
        self.dones[i] = end.is_some();
        self.infos[i] = end.map(|outcome| self.episode_info(i, outcome, t, false));
        if end.is_none() {
            self.observe_row(i, &input, false);
            return Ok(());
        }
        self.observe_row(i, &input, true);
        if self.end_snapshots.is_some() {
            let last = self.snapshot(i);
            if let Some(ends) = &mut self.end_snapshots {
                ends[i] = Some(last);
            }
        }
        self.restart(i, rngs)
    }

    /// The rules an episode ends by: training's own fall rule where a training scenario sets one.
    fn end_rules<'a>(&self, spec: &'a ScenarioSpec) -> EndRules<'a> {
        let training = matches!(
            spec.protocol,
            crate::config::scenario::Protocol::Training { .. }
        );
        let fall = match &spec.task.training_fall {
            Some(f) if training => f,
            _ => &spec.task.fall,
        };
        EndRules {
            fall,
            standing_height: self.standing_height,
            ball_out_of: spec.task.ball_out_of.as_ref(),
            episode_s: self.episode_s,
        }
    }

    /// A blow-up in environment `i` at `t` seconds: nothing of this step is trusted. The episode
    /// ends with no reward for the step, its final observation the last sane one, and the
    /// environment starts afresh.
    fn blow_up<R: Rng>(&mut self, i: usize, t: f64, rngs: &mut [R]) -> Result<(), SampleError> {
        self.physics_resets += 1;
        self.rewards[i] = 0.0;
        self.dones[i] = true;
        let (obs, fin) = (&self.obs[i], &mut self.final_obs[i]);
        fin.clone_from(obs);
        self.infos[i] = Some(self.episode_info(i, End::Failure, t, true));
        if let Some(ends) = &mut self.end_snapshots {
            ends[i] = None; // no picture of a state that is not one
        }
        self.restart(i, rngs)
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
            ball_start: env.ball_start,
        }
    }

    /// Starts environment `i`'s next episode with a ball drawn from `rngs[i % rngs.len()]`.
    fn restart<R: Rng>(&mut self, i: usize, rngs: &mut [R]) -> Result<(), SampleError> {
        let k = i % rngs.len();
        let (ball, robot) = self.drawn_start(&mut rngs[k])?;
        self.place(i, ball, robot);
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

/// The distances the progress terms compare (to p_k, foot to ball, ball to goal, heading error).
type Distances = (f64, f64, f64, f64);

/// What the phase machine, the observation and the rewards read of environment `i`'s world.
fn phase_input(s: &States, i: usize) -> PhaseInput {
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
