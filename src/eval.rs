//! Evaluating a controller over an evaluation scenario's trials: every trial is one episode from
//! its ball position with the protocol's time limit, and gives one row (index, position, cell in
//! every partition, outcome, time, attempts, touches). Trials run side by side in waves of `envs`
//! environments, each wave in a freshly built world: a reset slot keeps traces of its previous
//! episode (rapier's contact warm-start), a fresh one does not, and the physics of a slot does
//! not depend on the others; the policy runs in fixed, padded batches. So each trial depends only
//! on its position and the controller, and the rows do not depend on the number of slots.

use serde::{Deserialize, Serialize};

use crate::config::Scenario;
use crate::config::scenario::StartOffsets;
use crate::geometry::Point;
use crate::rl::policy::Policy;
use crate::robot::Robot;
use crate::task::env::VecEnv;
use crate::task::layout::PolicyLayout;
use crate::task::rewards::End;

/// Rows of inference per batch: the policy always sees batches of this size (padded), so a row's
/// actions do not depend on how many trials run at once.
const BATCH: usize = 64;

/// Who plays the trials.
#[derive(Clone)]
pub enum Controller {
    /// A learned policy (its deterministic mean actions), played with the layout it was trained
    /// with where its checkpoint records one.
    Policy(Box<Policy>, Option<Box<PolicyLayout>>),
    /// The periodic gait prior alone (zero residuals).
    GaitOnly,
    /// The rule-driven baseline: walking skill plus chasing and contact rules.
    Baseline(Box<crate::baseline::Baseline>),
}

impl Controller {
    /// The policy stored in the checkpoint at `path`, on the CPU backend.
    pub fn from_checkpoint(path: &std::path::Path) -> Result<Controller, String> {
        let stored = crate::rl::checkpoint::read(path)?;
        let policy = stored.policy(&burn::tensor::Device::flex())?;
        let layout = stored.header.layout.clone().map(Box::new);
        Ok(Controller::Policy(Box::new(policy), layout))
    }
}

/// One trial's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index, from 0.
    pub index: usize,
    /// The trial's position, x (m): the ball starts there, or within the protocol's
    /// `perturb.ball_xy_m` of it.
    pub x: f64,
    /// The trial's position, y (m).
    pub y: f64,
    /// The position's cell in each partition, in the scenario's order.
    pub cells: Vec<String>,
    /// How the episode ended.
    pub outcome: End,
    /// Episode time, seconds.
    pub time_s: f64,
    /// Attempts started.
    pub attempts: u32,
    /// First effective touches.
    pub touches: u32,
}

impl TrialRow {
    /// Whether the trial scored.
    pub fn scored(&self) -> bool {
        self.outcome == End::Goal
    }
}

/// Runs every trial of `scenario` (an evaluation scenario) with `controller`, at most `envs` at a
/// time in each wave, equal waves shared out over `threads` worker threads, each trial with `time_limit_s`
/// (the scenario's limit when `None`). Stops with an error before the next wave once `stop` is
/// set.
pub fn evaluate(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    time_limit_s: Option<f64>,
    sizes: (usize, usize),
    stop: &crate::interrupt::Stop,
) -> Result<Vec<TrialRow>, String> {
    evaluate_trials(scenario, robot, controller, time_limit_s, sizes, stop, None)
}

/// As [`evaluate`], for the trials `trials` alone (all when `None`): their rows are the rows
/// [`evaluate`] gives for them, byte for byte (an evaluation shard, [`crate::shard`]).
pub fn evaluate_trials(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    time_limit_s: Option<f64>,
    (envs, threads): (usize, usize),
    stop: &crate::interrupt::Stop,
    trials: Option<std::ops::Range<usize>>,
) -> Result<Vec<TrialRow>, String> {
    let all = trial_starts(scenario)?;
    let trials = trials.unwrap_or(0..all.len());
    let first = trials.start;
    let starts = all.get(trials.clone()).ok_or_else(|| {
        format!(
            "trials {}..{} do not exist: scenario `{}` has {}",
            trials.start,
            trials.end,
            scenario.spec().name,
            all.len()
        )
    })?;
    let n = starts.len().max(1);
    let threads = threads.clamp(1, n);
    // As many waves as `envs` allows, rounded up to a multiple of the threads, then equal waves:
    // the threads get equal work (the rows do not depend on the wave size).
    let wave_count = n.div_ceil(envs.clamp(1, n)).div_ceil(threads) * threads;
    let envs = n.div_ceil(wave_count.min(n));
    let limit = time_limit_s.unwrap_or(scenario.spec().limits.episode_s.get());
    let waves: Vec<&[(Point, StartOffsets)]> = starts.chunks(envs).collect();
    let wave = |controller: &Controller, k: usize| {
        if stop.requested() {
            return Err("interrupted".to_owned());
        }
        run_wave(
            scenario,
            robot,
            controller,
            limit,
            (first + k * envs, waves[k]),
            None,
        )
    };
    over_threads(waves.len(), threads, controller, wave)
}

/// Runs waves `0..waves` of `wave`, wave k on thread k mod `threads` with a copy of
/// `controller` each, and joins their items in wave order (the first error, in wave order,
/// wins).
pub(crate) fn over_threads<T: Send>(
    waves: usize,
    threads: usize,
    controller: &Controller,
    wave: impl Fn(&Controller, usize) -> Result<Vec<T>, String> + Sync,
) -> Result<Vec<T>, String> {
    let threads = threads.clamp(1, waves.max(1));
    let mut done: Vec<(usize, Result<Vec<T>, String>)> = if threads == 1 {
        (0..waves).map(|k| (k, wave(controller, k))).collect()
    } else {
        std::thread::scope(|s| {
            let workers: Vec<_> = (0..threads)
                .map(|t| {
                    let mine = controller.clone();
                    let wave = &wave;
                    s.spawn(move || {
                        (t..waves)
                            .step_by(threads)
                            .map(|k| (k, wave(&mine, k)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().expect("an evaluation worker panicked"))
                .collect()
        })
    };
    done.sort_by_key(|(k, _)| *k);
    let mut out = Vec::new();
    for (_, items) in done {
        out.extend(items?);
    }
    Ok(out)
}

/// Every trial's ball position and start offsets, in trial order.
fn trial_starts(scenario: &Scenario) -> Result<Vec<(Point, StartOffsets)>, String> {
    let positions = scenario
        .evaluation_positions()
        .ok_or_else(|| {
            format!(
                "scenario `{}` is not an evaluation scenario",
                scenario.spec().name
            )
        })?
        .map_err(|e| e.to_string())?;
    let offsets = scenario.start_offsets(positions.len());
    Ok(positions.into_iter().zip(offsets).collect())
}

/// One decision of a recorded trial: the state after it and the action that led to it (zeros
/// for the first state and where the baseline or the gait alone plays).
#[derive(Clone, Debug, PartialEq)]
pub struct Recorded {
    /// The state.
    pub state: crate::task::env::Snapshot,
    /// The controller's action, clipped to [-1, 1].
    pub action: Vec<f32>,
}

/// Plays trial `trial` of `scenario` alone, recording its state at the start and after every
/// decision up to its end: the row equals the one [`evaluate`] gives for that trial (each trial
/// depends only on its start and the controller).
pub fn replay_trial(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    time_limit_s: Option<f64>,
    trial: usize,
) -> Result<(TrialRow, Vec<Recorded>), String> {
    let starts = trial_starts(scenario)?;
    if trial >= starts.len() {
        return Err(format!(
            "trial {trial} does not exist: scenario `{}` has {} trials (0 to {})",
            scenario.spec().name,
            starts.len(),
            starts.len().saturating_sub(1)
        ));
    }
    let limit = time_limit_s.unwrap_or(scenario.spec().limits.episode_s.get());
    let mut frames = Vec::new();
    let chunk = &starts[trial..=trial];
    let row = run_wave(
        scenario,
        robot,
        controller,
        limit,
        (trial, chunk),
        Some(&mut frames),
    )?
    .pop()
    .expect("one trial");
    Ok((row, frames))
}

/// One wave: the trials at `chunk` (numbered from `first`), side by side in a fresh world; with
/// `record`, the first trial's states and actions (see [`replay_trial`]).
fn run_wave(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    limit: f64,
    (first, chunk): (usize, &[(Point, StartOffsets)]),
    mut record: Option<&mut Vec<Recorded>>,
) -> Result<Vec<TrialRow>, String> {
    // Balls drawn at resets are replaced by the trials' positions at once.
    let mut scratch = crate::rng::stream(0, "unused");
    let n = chunk.len();
    let (mut env, scenario) = controller_env(scenario, robot, controller, n, limit)?;
    let scenario = &scenario;
    let a_len = env.act_len();
    for (i, &(p, o)) in chunk.iter().enumerate() {
        env.reset_moved(i, Point::new(p.x + o.ball.x, p.y + o.ball.y), o.robot);
    }
    let mut ended: Vec<Option<TrialRow>> = vec![None; n];
    let mut actor = Actor::new(&env);
    if let Some(frames) = record.as_deref_mut() {
        env.keep_end_snapshots();
        frames.push(Recorded {
            state: env.snapshot(0),
            action: vec![0.0; a_len],
        });
    }
    while ended.iter().any(Option::is_none) {
        let actions = actor.act(controller, &env);
        env.step(actions, &mut scratch).map_err(|e| e.to_string())?;
        if let Some(frames) = record.as_deref_mut()
            && ended[0].is_none()
        {
            let state = match env.take_end_snapshot(0) {
                Some(last) => last,
                None => env.snapshot(0),
            };
            let action = match controller {
                Controller::Policy(..) => actions[0].clone(),
                _ => vec![0.0; a_len],
            };
            frames.push(Recorded { state, action });
        }
        for (i, slot) in ended.iter_mut().enumerate() {
            let Some(info) = env.infos[i].take() else {
                continue;
            };
            if slot.is_some() {
                continue; // a finished trial's slot plays on until the wave ends
            }
            let (p, _) = chunk[i];
            *slot = Some(TrialRow {
                index: first + i,
                x: p.x,
                y: p.y,
                cells: cells_of(scenario, p),
                outcome: info.outcome,
                time_s: info.time_s,
                attempts: info.attempts,
                touches: info.touches,
            });
        }
    }
    Ok(ended
        .into_iter()
        .map(|r| r.expect("every trial of the wave ended"))
        .collect())
}

/// A world of `n` environments of `scenario` for `controller`: the scenario with the policy's
/// own layout where its checkpoint records one (returned beside the world), the baseline playing
/// where it plays, each episode limited to `limit` seconds; a policy whose sizes do not fit the
/// task is refused.
pub(crate) fn controller_env(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    n: usize,
    limit: f64,
) -> Result<(VecEnv, Scenario), String> {
    let scenario = match controller {
        Controller::Policy(_, Some(layout)) => scenario.with_policy_layout(layout)?,
        _ => scenario.clone(),
    };
    let mut scratch = crate::rng::stream(0, "unused");
    let mut env = VecEnv::new(&scenario, robot, n, &mut scratch).map_err(|e| e.to_string())?;
    env.set_time_limit(limit);
    if let Controller::Baseline(b) = controller {
        env.use_baseline(b, robot);
    }
    let (d, a_len) = (env.obs_len(), env.act_len());
    if let Controller::Policy(policy, _) = controller
        && (policy.obs_dim() != d || policy.act_dim() != a_len)
    {
        return Err(format!(
            "the policy maps {} observations to {} actions, but this scenario's task has {d} \
             observations and {a_len} actions",
            policy.obs_dim(),
            policy.act_dim()
        ));
    }
    Ok((env, scenario))
}

/// The controller's actions for every environment of a world: a policy's deterministic mean
/// actions, in padded batches of [`BATCH`] rows (so a row's actions do not depend on how many
/// environments there are); zeros where the baseline or the gait alone plays.
pub(crate) struct Actor {
    flat: Vec<f32>,
    actions: Vec<Vec<f32>>,
}

impl Actor {
    /// An actor for the environments of `env`.
    pub(crate) fn new(env: &VecEnv) -> Actor {
        Actor {
            flat: vec![0.0; BATCH * env.obs_len()],
            actions: vec![vec![0.0; env.act_len()]; env.len()],
        }
    }

    /// The actions for `env`'s observations now.
    pub(crate) fn act(&mut self, controller: &Controller, env: &VecEnv) -> &[Vec<f32>] {
        let (d, a_len) = (env.obs_len(), env.act_len());
        if let Controller::Policy(policy, _) = controller {
            for (obs, acts) in env.obs.chunks(BATCH).zip(self.actions.chunks_mut(BATCH)) {
                self.flat.iter_mut().for_each(|v| *v = 0.0);
                for (k, o) in obs.iter().enumerate() {
                    self.flat[k * d..(k + 1) * d].copy_from_slice(o);
                }
                let a = policy.act(&self.flat, BATCH);
                for (k, act) in acts.iter_mut().enumerate() {
                    act.copy_from_slice(&a[k * a_len..(k + 1) * a_len]);
                }
            }
        }
        &self.actions
    }
}

/// The cell of `p` in every partition of `scenario`.
pub fn cells_of(scenario: &Scenario, p: Point) -> Vec<String> {
    scenario
        .partitions()
        .iter()
        .map(|part| part.cells()[part.cell_of(p)].name.clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interrupt::Stop;
    use crate::report::text::{rows_csv, summary};
    use crate::train::{Overrides, Silent, Start};

    fn fixture(path: &str) -> Scenario {
        Scenario::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn rows_do_not_depend_on_how_many_trials_run_at_once() {
        let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).unwrap();
        let eval = fixture("tests/fixtures/eval/three_points.ron");
        // A (barely) trained policy from the tiny training fixture.
        let dir = std::env::temp_dir().join(format!("soccer_eval_{}", std::process::id()));
        let train = fixture("tests/fixtures/train/tiny.ron");
        crate::train::run(
            &train,
            &robot,
            &Overrides::default(),
            &Start::Fresh,
            &dir,
            &mut Silent,
        )
        .unwrap();
        let policy = Controller::from_checkpoint(&dir.join(crate::run_folder::CHECKPOINT)).unwrap();
        for controller in [&policy, &Controller::GaitOnly] {
            let one = evaluate(&eval, &robot, controller, Some(3.0), (1, 1), &Stop::new()).unwrap();
            let three =
                evaluate(&eval, &robot, controller, Some(3.0), (3, 1), &Stop::new()).unwrap();
            let two = evaluate(&eval, &robot, controller, Some(3.0), (2, 1), &Stop::new()).unwrap();
            let two_threads =
                evaluate(&eval, &robot, controller, Some(3.0), (2, 2), &Stop::new()).unwrap();
            let again =
                evaluate(&eval, &robot, controller, Some(3.0), (1, 2), &Stop::new()).unwrap();
            assert_eq!(one, two_threads, "waves over two threads");
            assert_eq!(one, again, "one trial per wave, two threads");
            assert_eq!(one.len(), 6, "3 points x 2 rounds");
            assert_eq!(one, three);
            assert_eq!(one, two);
            assert!(one.iter().all(|r| r.time_s <= 3.0 + 1e-9));
            assert_eq!(one[0].x, one[3].x, "rounds repeat the positions");
        }
        let rows = evaluate(
            &eval,
            &robot,
            &Controller::GaitOnly,
            Some(3.0),
            (2, 2),
            &Stop::new(),
        )
        .unwrap();
        assert!(
            rows.iter().all(|r| r.outcome == End::Fall),
            "the gait alone falls: {rows:?}"
        );
        let csv = rows_csv(&eval, &rows);
        assert!(
            csv.starts_with("index,x,y,quadrants,outcome,time_s,attempts,touches\n0,"),
            "{csv}"
        );
        let text = summary(&eval, &rows);
        assert!(
            text.starts_with("goals 0/6 (0.0 %, 95 % Wilson 0.0-39.0 %), falls 6"),
            "{text}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
