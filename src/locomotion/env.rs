//! `LocoEnv`: N locomotion environments over the physics world. Each decision applies one action
//! per environment for `decision_period` physics steps (joint targets about the standing pose,
//! or residuals on the hand-written walker walking the command), pushes the robots whose push is
//! due, draws new commands whose time has come, and returns observations, rewards and episode
//! ends; an ended episode restarts at once.
//!
//! Every draw (commands, push directions and speeds) comes from the environment's own stream, in
//! the order the episode meets them, so a run is reproducible whatever the sharding.

use bevy::math::Vec3;
use rand::RngExt;

use super::body::{Frame, SkillBody};
use super::terms::{self, TermView};
use crate::config::locomotion::{LocoLayout, LocoTerm, Locomotion, Pushes};
use crate::control::LEG_JOINTS;
use crate::rng::ChaCha8Rng;
use crate::robot::Robot;
use crate::sim::{GoalGeometry, SimParams, SimWorld};

/// A foot counts as on the ground while its link origin is less than this above where it rests
/// when the robot stands, metres.
pub const CONTACT_MARGIN_M: f32 = 0.015;

/// An environment's state at the end of its episode, before the restart (a replay's last frame).
#[derive(Clone, Debug, PartialEq)]
pub struct EndState {
    /// Base position, metres.
    pub base_pos: [f32; 3],
    /// Base orientation (x, y, z, w).
    pub base_quat: [f32; 4],
    /// Joint angles, engine order.
    pub q: Vec<f32>,
}

/// How a locomotion episode went.
#[derive(Clone, Debug, PartialEq)]
pub struct LocoEpisode {
    /// Whether it ended in a fall.
    pub fell: bool,
    /// Seconds of simulated time.
    pub time_s: f64,
    /// Decisions taken.
    pub decisions: u64,
    /// Per-term reward sums, in the file's order.
    pub term_sums: Vec<f64>,
    /// Pushes received.
    pub pushes: u32,
    /// Whether a physics blow-up cut it.
    pub physics_reset: bool,
}

struct State {
    command: [f32; 3],
    steps: u64,
    decisions: u64,
    air_s: [f32; 2],
    contact: [bool; 2],
    sums: Vec<f64>,
    pushes: u32,
    /// The physics step (of the episode) of the next push, once drawn.
    next_push: Option<u64>,
}

/// N locomotion environments.
pub struct LocoEnv {
    world: SimWorld,
    task: Locomotion,
    layout: LocoLayout,
    /// Each environment's action path and observation.
    bodies: Vec<SkillBody>,
    nominal: [f32; LEG_JOINTS],
    /// Each joint's free band: centre and half width (`JointLimits`).
    bands: [(f32, f32); LEG_JOINTS],
    envs: Vec<State>,
    obs: Vec<Vec<f32>>,
    final_obs: Vec<Vec<f32>>,
    rewards: Vec<f32>,
    ends: Vec<Option<LocoEpisode>>,
    dt: f32,
    standing_height: f32,
    /// Height of a resting foot's link origin, metres.
    foot_rest_z: f32,
    /// Commands come from [`LocoEnv::set_command`] only (no draws).
    scripted: bool,
    /// Wall-clock seconds spent inside the physics world's steps (measurement only).
    physics_wall_s: f64,
    /// The push each environment took in the last decision, if any (m/s, field frame).
    pushes: Vec<Option<[f32; 2]>>,
    /// Each environment's state at the end of its last episode, when kept.
    end_states: Option<Vec<Option<EndState>>>,
    episode_s: f64,
}

/// The goal of a locomotion field: far away, out of the robot's path.
fn far_goal() -> GoalGeometry {
    GoalGeometry {
        centre: Vec3::new(1000.0, 0.0, 0.0),
        facing_rad: std::f32::consts::PI,
        width: 2.6,
        height: 1.2,
        depth: 0.6,
    }
}

/// Where the ball waits, out of the robot's way (well inside the sane distance,
/// [`crate::sim::MAX_SANE_DISTANCE_M`]).
const PARKED_BALL: (f32, f32) = (0.0, 500.0);

/// A command drawn from `spec`: a stand with its share, else uniform in each range.
pub fn draw_command(
    spec: &crate::config::locomotion::CommandSpec,
    rng: &mut ChaCha8Rng,
) -> [f32; 3] {
    let stand = rng.random::<f64>() < spec.stand_share.get();
    let mut u = |b: crate::config::num::Bounds| rng.random_range(b.lo()..b.hi()) as f32;
    let c = [u(spec.vx_m_s), u(spec.vy_m_s), u(spec.yaw_rate_rad_s)];
    if stand { [0.0; 3] } else { c }
}

/// Draws environment `i`'s robot physics from `r` (foot friction, then each link's mass
/// factor in the model's order, then the payload; a range left out draws nothing).
fn randomise(
    world: &mut SimWorld,
    i: usize,
    r: &crate::config::locomotion::Randomisation,
    rng: &mut ChaCha8Rng,
) {
    let mut draw = |b: crate::config::num::Bounds| rng.random_range(b.lo()..b.hi()) as f32;
    if let Some(f) = r.foot_friction {
        world.set_foot_friction(i, draw(f));
    }
    if r.link_mass_scale.is_some() || r.payload_kg.is_some() {
        let bodies = world.robot().model.bodies.len();
        let scales: Vec<f32> = (0..bodies)
            .map(|_| r.link_mass_scale.map_or(1.0, &mut draw))
            .collect();
        let payload = r.payload_kg.map_or(0.0, &mut draw);
        world.set_masses(i, &scales, payload);
    }
}

impl LocoEnv {
    /// `n` environments of `task` with `robot`, each at its start (standing, no command: the
    /// first reset draws the commands).
    pub fn new(task: &Locomotion, robot: &Robot, n: usize) -> LocoEnv {
        let spec = task.spec();
        let p = &spec.physics;
        let params = SimParams {
            dt: p.dt_s.get() as f32,
            substeps: p.substeps.get(),
            solver_iterations: p.solver_iterations.get(),
            mass_matrix: p.mass_matrix,
            robot_xy: (spec.robot.x_m.get(), spec.robot.y_m.get()),
            robot_yaw_rad: spec.robot.yaw_deg.get().to_radians(),
            ..SimParams::default()
        };
        let dt = params.dt;
        let mut world = SimWorld::new(robot, far_goal(), params, n);
        for i in 0..n {
            world.reset(i, PARKED_BALL, Vec3::ZERO);
        }
        let foot_rest_z = world.states.feet_pos[0][0][2].min(world.states.feet_pos[0][1][2]);
        let layout = task.layout();
        let bodies = vec![SkillBody::new(&layout, robot, dt); n];
        let nominal: [f32; LEG_JOINTS] = std::array::from_fn(|k| robot.nominal[k] as f32);
        let margin = spec
            .rewards
            .iter()
            .find_map(|e| match e.term {
                LocoTerm::JointLimits { margin_share } => Some(margin_share.get() as f32),
                _ => None,
            })
            .unwrap_or(1.0);
        let bands = std::array::from_fn(|k| {
            let (lo, hi) = robot.model.joints[robot.model.actuated[k]].limits;
            (((lo + hi) / 2.0) as f32, ((hi - lo) / 2.0) as f32 * margin)
        });
        let obs_len = layout.observation_len();
        let mut env = LocoEnv {
            world,
            task: task.clone(),
            bodies,
            nominal,
            bands,
            envs: (0..n).map(|_| Self::fresh(spec.rewards.len())).collect(),
            obs: vec![vec![0.0; obs_len]; n],
            final_obs: vec![vec![0.0; obs_len]; n],
            rewards: vec![0.0; n],
            ends: vec![None; n],
            dt,
            standing_height: robot.standing_root_height() as f32,
            foot_rest_z,
            scripted: false,
            physics_wall_s: 0.0,
            pushes: vec![None; n],
            end_states: None,
            episode_s: spec.limits.episode_s.get(),
            layout,
        };
        for i in 0..n {
            env.write_obs(i, false);
        }
        env
    }

    fn fresh(terms: usize) -> State {
        State {
            command: [0.0; 3],
            steps: 0,
            decisions: 0,
            air_s: [0.0; 2],
            contact: [true; 2],
            sums: vec![0.0; terms],
            pushes: 0,
            next_push: None,
        }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The policy layout.
    pub fn layout(&self) -> &LocoLayout {
        &self.layout
    }

    /// From now on commands change only by [`LocoEnv::set_command`] (a scripted sequence).
    pub fn script_commands(&mut self) {
        self.scripted = true;
    }

    /// Sets environment `i`'s command (vx, vy, yaw rate) and its observation.
    pub fn set_command(&mut self, i: usize, command: [f32; 3]) {
        self.envs[i].command = command;
        self.write_obs(i, false);
    }

    /// Environment `i`'s command.
    pub fn command(&self, i: usize) -> [f32; 3] {
        self.envs[i].command
    }

    /// The push environment `i` took in the last decision, if any: the base's horizontal
    /// velocity change, m/s, field frame.
    pub fn last_push(&self, i: usize) -> Option<[f32; 2]> {
        self.pushes[i]
    }

    /// From now on an environment whose episode ends keeps its last state, taken before the
    /// restart, for [`LocoEnv::take_end_state`].
    pub fn keep_end_states(&mut self) {
        self.end_states = Some(vec![None; self.len()]);
    }

    /// Environment `i`'s state at the end of its last episode, once.
    pub fn take_end_state(&mut self, i: usize) -> Option<EndState> {
        self.end_states.as_mut().and_then(|e| e[i].take())
    }

    /// The per-term reward sums of environment `i`'s running episode, in the file's order.
    pub fn term_sums(&self, i: usize) -> &[f64] {
        &self.envs[i].sums
    }

    /// Wall-clock seconds spent in physics steps so far (measurement only).
    pub fn physics_wall_seconds(&self) -> f64 {
        self.physics_wall_s
    }

    /// Sets the episode time limit, seconds.
    pub fn set_time_limit(&mut self, seconds: f64) {
        self.episode_s = seconds;
    }

    /// The physics world (for read-back).
    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    /// Environment `i`'s observation.
    pub fn observation(&self, i: usize) -> &[f32] {
        &self.obs[i]
    }

    /// Rewards of the last decision.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    /// Environment `i`'s episode that ended in the last decision, once.
    pub fn take_episode(&mut self, i: usize) -> Option<LocoEpisode> {
        self.ends[i].take()
    }

    /// Environment `i`'s observation at the end of its last episode, before the restart.
    pub fn final_observation(&self, i: usize) -> &[f32] {
        &self.final_obs[i]
    }

    /// Starts a new episode everywhere, environment `i` drawing from `rngs[i]`.
    pub fn reset_all(&mut self, rngs: &mut [ChaCha8Rng]) {
        for i in 0..self.len() {
            self.restart(i, &mut rngs[i]);
        }
        self.ends.iter_mut().for_each(|e| *e = None);
    }

    fn restart(&mut self, i: usize, rng: &mut ChaCha8Rng) {
        self.world.reset(i, PARKED_BALL, Vec3::ZERO);
        self.bodies[i].reset();
        self.envs[i] = Self::fresh(self.task.spec().rewards.len());
        if !self.scripted {
            self.envs[i].command = draw_command(&self.task.spec().commands, rng);
        }
        if let Some(r) = &self.task.spec().randomisation {
            randomise(&mut self.world, i, r, rng);
        }
        self.write_obs(i, false);
    }

    /// One decision: `actions[i]` (12 values in the action box) for environment `i`.
    pub fn step_each(&mut self, actions: &[&[f32]], rngs: &mut [ChaCha8Rng]) {
        let mut rate = vec![0.0f32; self.len()];
        for (((env, body), a), r) in self
            .envs
            .iter_mut()
            .zip(&mut self.bodies)
            .zip(actions)
            .zip(&mut rate)
        {
            *r = body.act(a);
            env.decisions += 1;
        }
        let period = self.task.spec().actions.decision_period.get();
        let n = self.len();
        self.pushes.iter_mut().for_each(|p| *p = None);
        let mut touchdown = vec![[0.0f32; 2]; n];
        let mut slip = vec![0.0f32; n];
        for _ in 0..period {
            self.physics_step(&mut touchdown, &mut slip);
            self.events(rngs);
        }
        for i in 0..n {
            self.finish(i, touchdown[i], slip[i] / period as f32, rate[i], rngs);
        }
    }

    /// Every environment's joint targets, then one physics step; contacts and air times after.
    fn physics_step(&mut self, touchdown: &mut [[f32; 2]], slip: &mut [f32]) {
        let n = self.len();
        for i in 0..n {
            let targets = self.bodies[i].targets(&self.world.states, i, self.envs[i].command);
            self.world.set_targets(i, &targets);
        }
        let before: Vec<[[f32; 3]; 2]> = self.world.states.feet_pos.clone();
        let clock = std::time::Instant::now();
        self.world.step();
        self.physics_wall_s += clock.elapsed().as_secs_f64();
        let dt = self.dt;
        let s = &self.world.states;
        for i in 0..n {
            let env = &mut self.envs[i];
            env.steps += 1;
            for f in 0..2 {
                let p = s.feet_pos[i][f];
                let down = p[2] < self.foot_rest_z + CONTACT_MARGIN_M;
                if down && !env.contact[f] {
                    touchdown[i][f] = env.air_s[f];
                }
                if down {
                    let (dx, dy) = (p[0] - before[i][f][0], p[1] - before[i][f][1]);
                    slip[i] += (dx * dx + dy * dy) / (dt * dt);
                    env.air_s[f] = 0.0;
                } else {
                    env.air_s[f] += dt;
                }
                env.contact[f] = down;
            }
        }
    }

    /// Pushes and command draws due after the physics step just taken.
    fn events(&mut self, rngs: &mut [ChaCha8Rng]) {
        let spec = self.task.spec();
        let dt = f64::from(self.dt);
        let steps_of = |seconds: f64| (seconds / dt).round().max(1.0) as u64;
        let due = |steps: u64, every: f64| steps.is_multiple_of(steps_of(every));
        // The physics steps to the next push: the period, or a gap drawn in its range.
        let gap = |p: &Pushes, rng: &mut ChaCha8Rng| match p.every_max_s {
            Some(max) if max.get() > p.every_s.get() => {
                steps_of(rng.random_range(p.every_s.get()..max.get()))
            }
            _ => steps_of(p.every_s.get()),
        };
        for i in 0..self.len() {
            let steps = self.envs[i].steps;
            if let Some(p) = &spec.pushes {
                let rng = &mut rngs[i];
                let next = *self.envs[i].next_push.get_or_insert_with(|| gap(p, rng));
                if steps == next {
                    let angle = rng.random_range(0.0..std::f64::consts::TAU);
                    let speed = if p.speed_m_s.hi > p.speed_m_s.lo {
                        rng.random_range(p.speed_m_s.lo..p.speed_m_s.hi)
                    } else {
                        p.speed_m_s.lo
                    };
                    let dv = Vec3::new(
                        (speed * angle.cos()) as f32,
                        (speed * angle.sin()) as f32,
                        0.0,
                    );
                    self.world.push_robot(i, dv);
                    self.envs[i].pushes += 1;
                    self.envs[i].next_push = Some(next + gap(p, rng));
                    self.pushes[i] = Some([dv.x, dv.y]);
                }
            }
            if !self.scripted && due(steps, spec.commands.resample_s.get()) {
                self.envs[i].command = draw_command(&spec.commands, &mut rngs[i]);
            }
        }
    }

    /// The end of a decision in environment `i`: its fall and time limit, reward and
    /// observation; an ended episode restarts.
    fn finish(
        &mut self,
        i: usize,
        touchdown: [f32; 2],
        slip: f32,
        action_rate: f32,
        rngs: &mut [ChaCha8Rng],
    ) {
        let spec = self.task.spec();
        let t = self.envs[i].steps as f64 * f64::from(self.dt);
        let sane = self.world.states.is_sane(i, self.world.joints());
        let s = &self.world.states;
        let fall = &spec.fall;
        let fell = sane
            && (s.base_height[i] < fall.height_share.get() as f32 * self.standing_height
                || s.tilt[i] > fall.tilt_deg.get().to_radians() as f32);
        let timeout = t >= self.episode_s - 1e-9;
        let decision_s = spec.actions.decision_period.get() as f32 * self.dt;
        self.rewards[i] = 0.0;
        if sane {
            let view = self.view(i, touchdown, slip, action_rate, fell);
            let env = &mut self.envs[i];
            let mut total = 0.0f64;
            for (entry, sum) in spec.rewards.iter().zip(&mut env.sums) {
                let r =
                    f64::from(terms::value(&entry.term, &view) * decision_s) * entry.weight.get();
                *sum += r;
                total += r;
            }
            self.rewards[i] = total as f32;
        }
        if sane && !fell && !timeout {
            self.write_obs(i, false);
            return;
        }
        if sane {
            self.write_obs(i, true);
        } else {
            let (obs, fin) = (&self.obs[i], &mut self.final_obs[i]);
            fin.clone_from(obs);
        }
        if let Some(ends) = &mut self.end_states {
            let s = &self.world.states;
            let j = LEG_JOINTS;
            ends[i] = sane.then(|| EndState {
                base_pos: s.base_pos[i],
                base_quat: s.base_quat[i],
                q: s.q[i * j..(i + 1) * j].to_vec(),
            });
        }
        let env = &self.envs[i];
        self.ends[i] = Some(LocoEpisode {
            fell,
            time_s: t,
            decisions: env.decisions,
            term_sums: env.sums.clone(),
            pushes: env.pushes,
            physics_reset: !sane,
        });
        self.restart(i, &mut rngs[i]);
    }

    /// What the reward terms read of environment `i` now.
    fn view(&self, i: usize, touchdown: [f32; 2], slip: f32, rate: f32, fell: bool) -> TermView {
        let s = &self.world.states;
        let env = &self.envs[i];
        let frame = Frame::of(s, i);
        let n = LEG_JOINTS;
        let q = &s.q[i * n..(i + 1) * n];
        let qd = &s.qd[i * n..(i + 1) * n];
        let mut excess = 0.0;
        let mut pose = 0.0;
        for k in 0..n {
            let (mid, half) = self.bands[k];
            excess += ((q[k] - mid).abs() - half).max(0.0);
            pose += (q[k] - self.nominal[k]).powi(2);
        }
        let wanted = match self.task.spec().rewards.iter().find_map(|e| match e.term {
            LocoTerm::GaitContact { stance_share } => Some(stance_share.get() as f32),
            _ => None,
        }) {
            Some(share) if env.command != [0.0; 3] => {
                let [l, r] = self.bodies[i].leg_shares();
                [
                    terms::stance_wanted(l, share),
                    terms::stance_wanted(r, share),
                ]
            }
            _ => [true, true],
        };
        TermView {
            command: env.command,
            velocity: frame.heading_velocity,
            vertical_speed: s.base_linvel[i][2],
            yaw_rate: s.base_angvel[i][2],
            roll_pitch_rate: [frame.body_angvel.x, frame.body_angvel.y],
            gravity_xy: [frame.gravity.x, frame.gravity.y],
            height: s.base_height[i],
            touchdown_air_s: touchdown,
            contact: env.contact,
            stance_wanted: wanted,
            foot_slip: slip,
            action_rate: rate,
            limit_excess: excess,
            joint_speed_sq: qd.iter().map(|v| v * v).sum(),
            pose_error_sq: pose,
            fell,
        }
    }

    /// Writes environment `i`'s observation into its row of `obs` (or of `final_obs`).
    fn write_obs(&mut self, i: usize, fin: bool) {
        let rows = if fin {
            &mut self.final_obs
        } else {
            &mut self.obs
        };
        self.bodies[i].observe(&self.world.states, i, self.envs[i].command, &mut rows[i]);
    }
}
