//! The scenario language: the field, the robot's start, the ball distribution, partitions, time
//! limits, the episode protocol and the reward terms of one task setting.
//!
//! A scenario file parses into [`ScenarioFile`], whose sections are all optional so that a file
//! may name one `base` scenario and give only the sections it replaces (each given section
//! replaces the base's whole section). [`Scenario::load`] follows the `base` chain, fills the
//! sections, checks every reference and number, and builds the partitions and the ball sampler.

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::num::{Bounds, Finite, NonNegative, Positive, Share};
use super::source::Source;
use crate::error::{ConfigError, ErrorKind, Problem};
use crate::geometry::{Point, Rect};
use crate::partition::{Partition, PartitionSpec};
use crate::sampling::{BallSampler, Distribution, SamplingContext};
use crate::task::rewards::RewardEntry;

pub(super) mod checks;

/// A scenario file as written: `Scenario(name: .., base: .., field: .., ..)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename = "Scenario", deny_unknown_fields)]
pub struct ScenarioFile {
    /// The scenario's label.
    pub name: String,
    /// A scenario file (path relative to this file) whose sections this one starts from.
    #[serde(default)]
    pub base: Option<String>,
    /// The field; required without `base`.
    #[serde(default)]
    pub field: Option<FieldSpec>,
    /// The robot's start pose; required without `base`.
    #[serde(default)]
    pub robot: Option<RobotStart>,
    /// How ball positions are drawn; required without `base`.
    #[serde(default)]
    pub ball: Option<Distribution>,
    /// Named spatial partitions; default none.
    #[serde(default)]
    pub partitions: Option<Vec<PartitionSpec>>,
    /// Time limits; required without `base`.
    #[serde(default)]
    pub limits: Option<Limits>,
    /// Training or evaluation, with its seed; required without `base`.
    #[serde(default)]
    pub protocol: Option<Protocol>,
    /// Weighted reward terms (Table II); required without `base`.
    #[serde(default)]
    pub rewards: Option<Vec<RewardEntry>>,
    /// Physics step, solver and ball; required without `base`.
    #[serde(default)]
    pub physics: Option<PhysicsSpec>,
    /// The shooting task's settings; required without `base`.
    #[serde(default)]
    pub task: Option<TaskSpec>,
    /// How a policy is trained on this scenario (PPO, networks, environments); paper Table III
    /// when omitted.
    #[serde(default)]
    pub training: Option<TrainingSpec>,
}

/// How a policy is trained on a scenario. Every field may be omitted: its default is paper Table
/// III (ML-Agents' defaults where the paper is silent).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainingSpec {
    /// Environment steps (decisions of one environment) to train for (default 7.0e7, the paper's
    /// budget); `engine train --steps` and a curriculum's `Train` stage override it.
    pub steps: u64,
    /// The PPO update.
    pub ppo: crate::rl::config::PpoConfig,
    /// The policy and value networks.
    pub net: crate::rl::config::NetConfig,
    /// Environments stepped side by side (default 64).
    pub envs: usize,
    /// Threads stepping them (default 2: this machine's cores; results do not depend on it).
    pub threads: usize,
    /// Updates between checkpoints (default 10).
    pub checkpoint_every: u64,
    /// A deterministic evaluation of the policy every few updates, logged to `eval_log.csv` and
    /// plotted in reports (the rollout's own figures come from noisy actions); none by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluate: Option<TrainEvaluation>,
}

/// A training run's periodic evaluation (a scenario's `training.evaluate`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainEvaluation {
    /// Updates between evaluations (after the update whose number is a multiple of this).
    pub every_updates: std::num::NonZeroU64,
    /// The evaluation scenario (an `Evaluation` protocol), path relative to the file that
    /// gives this `training` section.
    pub scenario: String,
    /// Time limit per trial, seconds (the evaluation scenario's own when omitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<Positive>,
}

impl Default for TrainingSpec {
    fn default() -> Self {
        TrainingSpec {
            steps: 70_000_000,
            ppo: Default::default(),
            net: Default::default(),
            envs: 64,
            threads: 2,
            checkpoint_every: 10,
            evaluate: None,
        }
    }
}

/// A scenario with every section filled in, as `engine validate --resolved` prints it (it parses
/// back as a scenario file).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename = "Scenario")]
pub struct ScenarioSpec {
    /// The scenario's label.
    pub name: String,
    /// The field.
    pub field: FieldSpec,
    /// The robot's start pose.
    pub robot: RobotStart,
    /// How ball positions are drawn.
    pub ball: Distribution,
    /// Named spatial partitions.
    pub partitions: Vec<PartitionSpec>,
    /// Time limits.
    pub limits: Limits,
    /// Training or evaluation.
    pub protocol: Protocol,
    /// Weighted reward terms.
    pub rewards: Vec<RewardEntry>,
    /// Physics step, solver and ball.
    pub physics: PhysicsSpec,
    /// The shooting task's settings.
    pub task: TaskSpec,
    /// How a policy is trained on it.
    pub training: TrainingSpec,
}

/// The shooting task's settings (paper section III).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The action path: smoothing, residual scales, gait prior.
    pub actions: crate::control::ActionSpec,
    /// Behind-ball distance d of Eq. (3), metres (paper: 0.65).
    pub behind_ball_m: Positive,
    /// The phase switching thresholds and the steering command (section III-E).
    pub phases: crate::task::phases::PhaseSpec,
    /// When the robot has fallen (ends the episode).
    pub fall: FallSpec,
    /// A protocol failure when the ball leaves this rectangle (x, y in metres), ending the
    /// episode; default none: the ball may roll anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_out_of: Option<PlayArea>,
    /// Beyond the paper: the fall rule of training episodes (an evaluation always uses `fall`),
    /// e.g. a 35° tilt, so that training does not spend the last third of a falling episode in
    /// an unrecoverable fall. `fall` by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training_fall: Option<FallSpec>,
    /// Beyond the paper: training draws a ball again (at most 1000 times) while its behind-ball
    /// point p_k lies closer than this to the robot's start, metres (a start inside the
    /// MoveToKickPoint radius begins in FaceGoal, with the gait off). None by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training_min_kick_point_m: Option<Positive>,
    /// Beyond the paper: a kick drill, to train a kick of its own (a walk prior's `kick`). Every
    /// episode whose ball is drawn (training's, not an evaluation trial's) starts the robot near
    /// the ball's behind-ball point p_k within this spread, facing the goal, as `engine bench
    /// kick` does; and every episode ends with its first attempt (a miss is a failure), so that
    /// all of it is one kick and what follows it. None by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kick_drill: Option<crate::task::KickStartSpread>,
    /// A kick drill's episode runs on this long into its second attempt before it ends, seconds
    /// (with an `approach` policy playing it, a fall it causes is then the kick's); it ends as
    /// the second attempt begins by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kick_drill_hold_s: Option<Positive>,
    /// Values appended after the paper's 59 observation values, in order (default none: the
    /// paper's observation).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub observation_extras: Vec<crate::control::ObsExtra>,
}

impl TaskSpec {
    /// What a policy trained on this task is bound to: its observation and action layout.
    pub fn policy_layout(&self) -> crate::task::layout::PolicyLayout {
        crate::task::layout::PolicyLayout {
            actions: self.actions.clone(),
            observation_extras: self.observation_extras.clone(),
        }
    }
}

/// A rectangle of the field, metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlayArea {
    /// Extent on x.
    pub x_m: Bounds,
    /// Extent on y.
    pub y_m: Bounds,
}

/// When the robot counts as fallen (DESIGN.md: base below 55 % of its standing height, or tilt
/// above 60°).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FallSpec {
    /// Fallen below this share of the standing base height.
    pub height_share: Share,
    /// Fallen above this tilt, degrees.
    pub tilt_deg: Positive,
}

/// The physics of the field: time step, solver and the ball.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// Physics step, seconds (paper: 0.01).
    pub dt_s: Positive,
    /// Substeps per physics step.
    pub substeps: NonZeroUsize,
    /// Solver iterations per substep (1 measured fastest and stable; see docs/guide/robot-and-physics.md).
    pub solver_iterations: NonZeroUsize,
    /// How the robot's multibody assembles and factorises its mass matrix; default
    /// `TreeSparse`. Always written in the resolved scenario, so that its hash (and so a resume)
    /// tells runs made under the two assemblies apart.
    #[serde(default)]
    pub mass_matrix: MassMatrix,
    /// The ball.
    pub ball: BallSpec,
}

/// How the robot's multibody assembles and factorises its joint-space mass matrix each physics
/// step (the patched rapier in `vendor/rapier3d`, see `vendor/README.md`). Both give the same
/// dynamics up to rounding, but a trajectory is chaotic: the same policy plays a trial
/// differently under each, so results are comparable only under one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MassMatrix {
    /// Rapier's own: one dense product per link over all 18 degrees of freedom, then dense LU
    /// factorisations. The reference the tree-sparse assembly is tested against, and the
    /// dynamics of every result the engine shipped before the tree-sparse one became the default.
    Dense,
    /// Each link's products on the degrees of freedom it depends on, and a factorisation along
    /// the kinematic tree without fill-in: about 1.5× fewer instructions per physics step. The
    /// default: every shipped result is measured with it.
    #[default]
    TreeSparse,
}

/// The ball's physical properties.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallSpec {
    /// Radius, metres.
    pub radius_m: Positive,
    /// Mass, kg.
    pub mass_kg: Positive,
    /// Friction coefficient.
    pub friction: NonNegative,
    /// Restitution coefficient, in [0, 1].
    pub restitution: Share,
    /// Linear damping, 1/s: a ball rolling at v m/s stops after roughly v / damping metres.
    pub linear_damping_per_s: NonNegative,
    /// Angular damping, 1/s.
    pub angular_damping_per_s: NonNegative,
}

/// The field: where balls may be placed, and the goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    /// Ball-sampling bounds on x, metres (paper: (-5.5, 5.5)).
    pub ball_x_m: Bounds,
    /// Ball-sampling bounds on y, metres (paper: (-4.0, 4.0)).
    pub ball_y_m: Bounds,
    /// The goal.
    pub goal: GoalSpec,
    /// Boards around the field that the ball bounces off; default none (DESIGN.md: no walls
    /// unless a scenario adds them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<Walls>,
}

/// Boards standing on the edges of a rectangle: the ball and the robot stay inside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    /// Inner faces on x, metres.
    pub x_m: Bounds,
    /// Inner faces on y, metres.
    pub y_m: Bounds,
    /// Height of the boards, metres.
    pub height_m: Positive,
    /// Restitution of the boards.
    pub restitution: Share,
}

/// The goal: its centre on the goal line and its mouth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// Centre of the goal line, x, metres.
    pub x_m: Finite,
    /// Centre of the goal line, y, metres.
    pub y_m: Finite,
    /// Direction the mouth opens to (into the field), degrees from +x; 180 for a goal at +x.
    pub facing_deg: Finite,
    /// Width between the posts, metres.
    pub mouth_width_m: Positive,
    /// Height under the crossbar, metres.
    pub mouth_height_m: Positive,
    /// Depth of the net behind the line, metres.
    pub depth_m: Positive,
}

impl GoalSpec {
    /// The goal mouth on the ground.
    pub fn mouth(&self) -> crate::geometry::Mouth {
        let facing = self.facing_deg.get().to_radians();
        crate::geometry::Mouth {
            centre: crate::geometry::Point::new(self.x_m.get(), self.y_m.get()),
            along: crate::geometry::Point::new(-facing.sin(), facing.cos()),
            half_width: self.mouth_width_m.get() / 2.0,
        }
    }
}

/// The robot's start pose, restored at every reset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotStart {
    /// Base position, x, metres.
    pub x_m: Finite,
    /// Base position, y, metres.
    pub y_m: Finite,
    /// Heading, degrees counter-clockwise from +x.
    pub yaw_deg: Finite,
}

/// Time limits of an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Episode time limit, seconds of simulated time (paper: 30 s spatial trials).
    pub episode_s: Positive,
}

/// Whether the scenario trains or evaluates, and its seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Protocol {
    /// Training episodes, drawing ball positions from the seed's streams.
    Training {
        /// Seed of every random stream of the run.
        seed: u64,
    },
    /// A fixed number of evaluation trials.
    Evaluation {
        /// Seed of every random stream of the evaluation.
        seed: u64,
        /// How many trials.
        trials: Trials,
        /// Small seeded offsets of every trial's start (none by default). The physics is
        /// deterministic, so without them the rounds of `Rounds(r)` repeat one trial r times.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        perturb: Option<Perturbation>,
    },
}

/// Each evaluation trial's start offsets, drawn uniformly per trial from the protocol seed's
/// `start_perturbation` stream, the same for every controller: the robot's start moves by up to
/// `robot_xy_m` along x and along y and turns by up to `robot_yaw_deg`, the ball by up to
/// `ball_xy_m` along x and y.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Largest shift of the robot's start along each axis, metres (at most 0.5).
    pub robot_xy_m: NonNegative,
    /// Largest turn of the robot's start, degrees (at most 30).
    pub robot_yaw_deg: NonNegative,
    /// Largest shift of the ball along each axis, metres (at most 0.5).
    pub ball_xy_m: NonNegative,
}

/// One trial's start offsets.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StartOffsets {
    /// The ball's shift (x, y), metres.
    pub ball: Point,
    /// The robot's move.
    pub robot: RobotOffset,
}

/// A move of the robot's start on the ground: a shift and a turn about the vertical through the
/// base (an evaluation trial's perturbed start).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotOffset {
    /// Shift along x, metres.
    pub dx: f64,
    /// Shift along y, metres.
    pub dy: f64,
    /// Turn, radians (counter-clockwise).
    pub yaw: f64,
}

impl RobotOffset {
    /// No move.
    pub const ZERO: RobotOffset = RobotOffset {
        dx: 0.0,
        dy: 0.0,
        yaw: 0.0,
    };
}

/// The number of evaluation trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Trials {
    /// This many trials.
    Count(NonZeroUsize),
    /// Every position of a finite ordered set (`Points` in order, or `Frozen`) this many times,
    /// round after round (the paper's P1..P8 × 5).
    Rounds(NonZeroUsize),
}

impl Protocol {
    /// The protocol's seed.
    pub fn seed(&self) -> u64 {
        match self {
            Protocol::Training { seed } | Protocol::Evaluation { seed, .. } => *seed,
        }
    }
}

/// Most trials one evaluation may run.
pub const MAX_TRIALS: usize = 1_000_000;

/// A loaded, checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    spec: ScenarioSpec,
    partitions: Vec<Arc<Partition>>,
    sampler: BallSampler,
    files: Vec<PathBuf>,
    /// The file of the chain that gave the `training` section (paths in it are relative to it).
    training_file: PathBuf,
    /// The baseline the walking prior's agents play (its rules, and the learned skill they walk
    /// on), resolved from the task section's `prior: Walk(..)`; the shipped one otherwise.
    walk_prior: Option<Arc<WalkPriorFiles>>,
}

/// What a task section's `prior: Walk(..)` names, read: the skill's file and the rules, the
/// paths as read from the working directory.
#[derive(Clone, Debug, Default)]
pub struct WalkPriorFiles {
    /// The learned skill's file (checked to be a locomotion policy).
    pub skill: Option<PathBuf>,
    /// The rules read.
    pub rules: Option<crate::config::rules::Rules>,
    /// The rules' file.
    pub rules_path: Option<PathBuf>,
    /// The kick policy's file (checked to be a checkpoint or policy file; its layout is checked
    /// against the scenario's where the environments are built).
    pub kick: Option<PathBuf>,
    /// The approach policy's file (checked as `kick`).
    pub approach: Option<PathBuf>,
}

/// Which file of the `base` chain each section came from.
struct Origins<'a> {
    sources: &'a [Source],
    field: usize,
    training: usize,
    ball: usize,
    partitions: usize,
    protocol: usize,
    rewards: usize,
    limits: usize,
    task: usize,
}

impl Scenario {
    /// Loads the scenario file `path`, following its `base` chain.
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        let mut chain: Vec<PathBuf> = Vec::new();
        Self::load_chain(path, &mut chain).map_err(|mut e| {
            // A mistake in a base file names the files that led to it, nearest first.
            if let Some(k) = chain.iter().position(|p| *p == e.path) {
                for referrer in chain[..k].iter().rev() {
                    e = e.reached_from("base of", referrer);
                }
            }
            e
        })
    }

    /// Reads `path` and its `base` chain, each file's path pushed on `chain` as it is read.
    fn load_chain(path: &Path, chain: &mut Vec<PathBuf>) -> Result<Scenario, ConfigError> {
        let mut sources = Vec::new();
        let mut files: Vec<ScenarioFile> = Vec::new();
        let mut seen: Vec<PathBuf> = Vec::new();
        let mut next = Some(path.to_owned());
        while let Some(p) = next.take() {
            let canonical = std::fs::canonicalize(&p).unwrap_or_else(|_| p.clone());
            if seen.contains(&canonical) {
                let mut chain: Vec<String> = sources
                    .iter()
                    .map(|s: &Source| s.path.display().to_string())
                    .collect();
                chain.push(p.display().to_string());
                let last = sources.last().expect("a loop needs a file before it");
                let base = files
                    .last()
                    .and_then(|f| f.base.clone())
                    .unwrap_or_default();
                return Err(Problem::at(&base, ErrorKind::BaseCycle(chain)).locate(last));
            }
            chain.push(p.clone());
            let source = match Source::read(&p) {
                Ok(s) => s,
                Err(e) => match sources.last() {
                    // A missing base: report it where the `base` is written.
                    Some(child) => {
                        let base = files
                            .last()
                            .and_then(|f| f.base.clone())
                            .unwrap_or_default();
                        let ErrorKind::Io(why) = e.kind else {
                            return Err(e);
                        };
                        return Err(Problem::at(
                            &base,
                            ErrorKind::Invalid(format!(
                                "cannot read base scenario `{}`: {why}",
                                p.display()
                            )),
                        )
                        .locate(child));
                    }
                    None => return Err(e),
                },
            };
            check_kind(&source, "Scenario")?;
            let file: ScenarioFile = source.parse()?;
            if let Some(base) = &file.base {
                next = Some(super::relative_to(&p, base));
            }
            seen.push(canonical);
            sources.push(source);
            files.push(file);
        }
        Self::resolve(&sources, files)
    }

    fn resolve(sources: &[Source], files: Vec<ScenarioFile>) -> Result<Scenario, ConfigError> {
        let top = &sources[0];
        // For each section, the nearest file in the chain that gives it.
        let find = |get: &dyn Fn(&ScenarioFile) -> bool,
                    field: &str,
                    default: bool|
         -> Result<Option<usize>, ConfigError> {
            match files.iter().position(get) {
                Some(i) => Ok(Some(i)),
                None if default => Ok(None),
                None => Err(top.error(
                    top.locate("Scenario", 0),
                    ErrorKind::Missing(field.to_owned()),
                )),
            }
        };
        let o_field = find(&|f| f.field.is_some(), "field", false)?.unwrap_or(0);
        let o_robot = find(&|f| f.robot.is_some(), "robot", false)?.unwrap_or(0);
        let o_ball = find(&|f| f.ball.is_some(), "ball", false)?.unwrap_or(0);
        let o_partitions = find(&|f| f.partitions.is_some(), "partitions", true)?;
        let o_limits = find(&|f| f.limits.is_some(), "limits", false)?.unwrap_or(0);
        let o_protocol = find(&|f| f.protocol.is_some(), "protocol", false)?.unwrap_or(0);
        let o_rewards = find(&|f| f.rewards.is_some(), "rewards", false)?.unwrap_or(0);
        let o_physics = find(&|f| f.physics.is_some(), "physics", false)?.unwrap_or(0);
        let o_task = find(&|f| f.task.is_some(), "task", false)?.unwrap_or(0);
        let o_training = find(&|f| f.training.is_some(), "training", true)?;
        let origins = Origins {
            sources,
            field: o_field,
            training: o_training.unwrap_or(0),
            ball: o_ball,
            partitions: o_partitions.unwrap_or(0),
            protocol: o_protocol,
            rewards: o_rewards,
            limits: o_limits,
            task: o_task,
        };
        let take = |i: usize| &files[i];
        let spec = ScenarioSpec {
            name: files[0].name.clone(),
            field: take(o_field).field.clone().expect("found above"),
            robot: take(o_robot).robot.clone().expect("found above"),
            ball: take(o_ball).ball.clone().expect("found above"),
            partitions: o_partitions
                .map(|i| take(i).partitions.clone().expect("found above"))
                .unwrap_or_default(),
            limits: take(o_limits).limits.clone().expect("found above"),
            protocol: take(o_protocol).protocol.clone().expect("found above"),
            rewards: take(o_rewards).rewards.clone().expect("found above"),
            physics: take(o_physics).physics.clone().expect("found above"),
            task: take(o_task).task.clone().expect("found above"),
            training: o_training
                .map(|i| take(i).training.clone().expect("found above"))
                .unwrap_or_default(),
        };
        Self::check(
            spec,
            &origins,
            sources.iter().map(|s| s.path.clone()).collect(),
        )
    }

    /// The scenario with every section filled in.
    pub fn spec(&self) -> &ScenarioSpec {
        &self.spec
    }

    /// The periodic evaluation of `training.evaluate`: its scenario, loaded (it must be an
    /// evaluation scenario), the updates between evaluations and the time limit; `None` without
    /// one.
    pub fn training_evaluation(&self) -> Option<Result<(Scenario, u64, Option<f64>), ConfigError>> {
        let e = self.spec.training.evaluate.as_ref()?;
        Some((|| {
            let file = super::relative_to(&self.training_file, &e.scenario);
            let scenario = Scenario::load(&file)
                .map_err(|e| e.reached_from("training.evaluate of", &self.training_file))?;
            if scenario.evaluation_trials().is_none() {
                return Err(ConfigError {
                    path: self.training_file.clone(),
                    position: None,
                    kind: ErrorKind::Invalid(format!(
                        "training.evaluate needs an evaluation scenario, and `{}` trains",
                        file.display()
                    )),
                    via: Vec::new(),
                });
            }
            Ok((
                scenario,
                e.every_updates.get(),
                e.time_limit_s.map(|t| t.get()),
            ))
        })())
    }

    /// The scenario's label.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The files read, the scenario's own first, then its `base` chain.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// The same scenario with its ball distribution replaced by `ball` (resolved against this
    /// scenario's field and partitions).
    pub fn with_ball(&self, ball: Distribution) -> Result<Scenario, String> {
        let sampler = ball
            .resolve(&self.sampling_context())
            .map_err(|p| p.kind.to_string())?;
        let mut spec = self.spec.clone();
        spec.ball = ball;
        Ok(Scenario {
            spec,
            partitions: self.partitions.clone(),
            sampler,
            files: self.files.clone(),
            training_file: self.training_file.clone(),
            walk_prior: self.walk_prior.clone(),
        })
    }

    /// The same scenario played with a policy's layout: its action path and observation extras
    /// replace this scenario's (an evaluation plays a stored policy the way it was trained);
    /// `Err` when the layout's walking skill or rules file cannot be read.
    pub fn with_policy_layout(
        &self,
        layout: &crate::task::layout::PolicyLayout,
    ) -> Result<Scenario, String> {
        let mut s = self.clone();
        s.spec.task.actions = layout.actions.clone();
        s.spec.task.observation_extras = layout.observation_extras.clone();
        s.walk_prior = checks::walk_prior_as_written(&layout.actions.prior)?;
        Ok(s)
    }

    /// The same scenario with the policy of `kick` (a checkpoint or policy file, as read from
    /// the working directory) playing its kick: the walk prior's `kick`, pinned by the file's
    /// SHA-256. `Err` for a scenario without a walk prior, an unreadable file, or a policy of
    /// another layout.
    pub fn with_kick(&self, kick: &std::path::Path) -> Result<Scenario, String> {
        let mut s = self.clone();
        let crate::control::Prior::Walk(w) = &mut s.spec.task.actions.prior else {
            return Err(format!(
                "{}: the scenario plays the gait prior; a kick plays through a walk prior",
                self.spec.name
            ));
        };
        w.kick = Some(kick.display().to_string());
        w.kick_sha256 = Some(crate::config::sha256_file_hex(kick)?);
        let mut files = self.walk_prior.as_deref().cloned().unwrap_or_default();
        files.kick = Some(kick.to_owned());
        s.walk_prior = Some(Arc::new(files));
        let stored = crate::rl::checkpoint::read(kick)?;
        crate::task::kick::check_layout(kick, stored.header.layout.as_ref(), &s.policy_layout())?;
        Ok(s)
    }

    /// The files the task section's `prior: Walk(..)` names (none for the shipped baseline).
    pub fn walk_prior_files(&self) -> Option<&WalkPriorFiles> {
        self.walk_prior.as_deref()
    }

    /// What a policy trained on this scenario is bound to: the task's layout, with the walking
    /// prior's files named as read from the working directory (so that the policy finds them
    /// wherever it is evaluated from there).
    pub fn policy_layout(&self) -> crate::task::layout::PolicyLayout {
        let mut layout = self.spec.task.policy_layout();
        if let (Some(f), crate::control::Prior::Walk(w)) =
            (&self.walk_prior, &mut layout.actions.prior)
        {
            let shown = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
            w.skill = shown(&f.skill).or(w.skill.take());
            w.rules = shown(&f.rules_path).or(w.rules.take());
            w.kick = shown(&f.kick).or(w.kick.take());
            w.approach = shown(&f.approach).or(w.approach.take());
        }
        layout
    }

    /// The resolved partitions, in the order written.
    pub fn partitions(&self) -> &[Arc<Partition>] {
        &self.partitions
    }

    /// The partition named `name`.
    pub fn partition(&self, name: &str) -> Option<&Arc<Partition>> {
        self.partitions.iter().find(|p| p.name() == name)
    }

    /// A fresh sampler of the scenario's ball distribution (ordered sets start at their first
    /// point).
    pub fn sampler(&self) -> BallSampler {
        self.sampler.clone()
    }

    /// The field's ball-sampling bounds.
    pub fn field_bounds(&self) -> Rect {
        Rect::new(
            self.spec.field.ball_x_m.interval(),
            self.spec.field.ball_y_m.interval(),
        )
    }

    /// The sampling context of this scenario (to resolve another distribution against it).
    pub fn sampling_context(&self) -> SamplingContext<'_> {
        sampling_context(&self.spec, self.field_bounds(), &self.partitions)
    }

    /// The number of evaluation trials, or `None` for a training scenario.
    pub fn evaluation_trials(&self) -> Option<usize> {
        Self::trials(&self.spec)
    }

    fn trials(spec: &ScenarioSpec) -> Option<usize> {
        match &spec.protocol {
            Protocol::Training { .. } => None,
            Protocol::Evaluation {
                trials: Trials::Count(n),
                ..
            } => Some(n.get()),
            Protocol::Evaluation {
                trials: Trials::Rounds(r),
                ..
            } => Some(
                r.get()
                    .saturating_mul(spec.ball.finite_set_len().unwrap_or(0)),
            ),
        }
    }

    /// The start offsets of `n` evaluation trials, in order (zeros without `perturb`).
    pub fn start_offsets(&self, n: usize) -> Vec<StartOffsets> {
        use rand::RngExt;
        let Protocol::Evaluation {
            seed,
            perturb: Some(p),
            ..
        } = &self.spec.protocol
        else {
            return vec![StartOffsets::default(); n];
        };
        let mut rng = crate::rng::stream(*seed, crate::rng::PERTURB_STREAM);
        let (r, a, b) = (
            p.robot_xy_m.get(),
            p.robot_yaw_deg.get().to_radians(),
            p.ball_xy_m.get(),
        );
        let mut u = |half: f64| half * (2.0 * rng.random::<f64>() - 1.0);
        (0..n)
            .map(|_| {
                let robot = RobotOffset {
                    dx: u(r),
                    dy: u(r),
                    yaw: u(a),
                };
                let ball = Point::new(u(b), u(b));
                StartOffsets { ball, robot }
            })
            .collect()
    }

    /// The ball positions of an evaluation scenario's trials, in order, drawn from the protocol
    /// seed's ball stream (so the same scenario always gives the same positions).
    pub fn evaluation_positions(&self) -> Option<Result<Vec<Point>, crate::sampling::SampleError>> {
        let n = self.evaluation_trials()?;
        let mut rng = crate::rng::stream(self.spec.protocol.seed(), crate::rng::BALL_STREAM);
        Some(self.sampler().draw(n, &mut rng))
    }

    /// The resolved scenario as RON.
    pub fn to_ron(&self) -> String {
        super::to_ron("Scenario", &self.spec)
    }

    /// [`Scenario::to_ron`] with the walk prior's skill and rules files named by absolute
    /// paths, so that the text loads from any folder (a run folder's stored `scenario.ron`,
    /// which the report reads again).
    pub fn to_ron_anywhere(&self) -> String {
        let mut spec = self.spec.clone();
        if let (Some(f), crate::control::Prior::Walk(w)) =
            (&self.walk_prior, &mut spec.task.actions.prior)
        {
            let absolute = |p: &Option<PathBuf>| {
                p.as_ref()
                    .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.clone()))
                    .map(|p| p.display().to_string())
            };
            if f.skill.is_some() {
                w.skill = absolute(&f.skill);
            }
            if f.rules_path.is_some() {
                w.rules = absolute(&f.rules_path);
            }
            if f.kick.is_some() {
                w.kick = absolute(&f.kick);
            }
            if f.approach.is_some() {
                w.approach = absolute(&f.approach);
            }
        }
        super::to_ron("Scenario", &spec)
    }

    /// SHA-256 of the resolved scenario's RON, in hex: changes whenever anything that affects a
    /// run changes.
    pub fn hash(&self) -> String {
        super::sha256_hex(&self.to_ron())
    }
}

/// What a distribution of `spec` is resolved against: `field`, the robot's start, the goal and
/// `partitions`.
fn sampling_context<'a>(
    spec: &ScenarioSpec,
    field: Rect,
    partitions: &'a [Arc<Partition>],
) -> SamplingContext<'a> {
    SamplingContext {
        field,
        robot: Point::new(spec.robot.x_m.get(), spec.robot.y_m.get()),
        robot_yaw_rad: spec.robot.yaw_deg.get().to_radians(),
        goal: Point::new(spec.field.goal.x_m.get(), spec.field.goal.y_m.get()),
        goal_facing_rad: spec.field.goal.facing_deg.get().to_radians(),
        partitions,
    }
}

/// Refuses a file whose top-level value is not `expected` (e.g. a curriculum given as a scenario).
pub(super) fn check_kind(source: &Source, expected: &str) -> Result<(), ConfigError> {
    match source.top_level_name() {
        Some(name) if name == expected => Ok(()),
        found => Err(source.error(
            found
                .as_deref()
                .and_then(|n| source.locate(n, 0))
                .or(Some(crate::error::Position { line: 1, col: 1 })),
            ErrorKind::Invalid(format!(
                "expected a `{expected}(..)` file, found {}",
                found.map_or_else(
                    || "no named top-level value".to_owned(),
                    |n| format!("`{n}(..)`")
                )
            )),
        )),
    }
}
