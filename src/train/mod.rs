//! A training run on a scenario, as `engine train` and a curriculum's `Train` stage run it: the
//! run folder, checkpoints, the training log and progress.
//!
//! The run folder ([`crate::run_folder`] names its files) holds:
//! - `scenario.ron`: the resolved scenario;
//! - `run.json`: the training settings, the environment count and the configuration hash;
//! - `checkpoint.bin`: the latest checkpoint (every `checkpoint_every` updates and at the end);
//! - `log.csv`: one row per update.
//!
//! One process at a time trains into a folder: a second one is refused ([`TrainError::Folder`]).
//!
//! A resumed run truncates the log to the checkpoint's updates and continues both, so a stopped
//! and resumed run leaves the same files (but for the wall-clock column) as an uninterrupted one.

use std::io::Write;
use std::path::{Path, PathBuf};

use burn::tensor::Device;

mod ranks;

pub use ranks::Ranks;

use crate::config::locomotion::Locomotion;
use crate::config::{Scenario, sha256_hex};
use crate::rl::checkpoint;
use crate::rl::collective::{Collective, Solo};
use crate::rl::ppo::{EpisodeMeans, TrainSpec, Trainer, UpdateRow};
use crate::rl::vec_task::VecTask;
use crate::rl::workers::ShootingTask;
use crate::robot::Robot;
use crate::run_folder::{
    CHECKPOINT, EVAL_LOG, LOG, RUN_RECORD, RunRecord, SCENARIO, check_writable, write_atomic,
};

/// What a run may override of its scenario's `training` section.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Environment steps.
    pub steps: Option<u64>,
    /// Environments.
    pub envs: Option<usize>,
    /// Threads (does not change results).
    pub threads: Option<usize>,
    /// Seed (default: the scenario's protocol seed).
    pub seed: Option<u64>,
}

/// How a run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// From freshly drawn networks.
    Fresh,
    /// From the policy (networks and normaliser) of a checkpoint file.
    InitFrom(PathBuf),
    /// Continuing the run in the output folder from its checkpoint.
    Resume,
}

/// Why a training run failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// Occurs when another process is writing the run folder (the command exits with status 2,
    /// as for a curriculum run's `RunError::Folder`).
    #[error("{0}")]
    Folder(String),
    /// Occurs when anything else fails.
    #[error("{0}")]
    Failed(String),
}

impl From<String> for TrainError {
    fn from(message: String) -> TrainError {
        TrainError::Failed(message)
    }
}

impl From<crate::run_folder::HoldError> for TrainError {
    fn from(e: crate::run_folder::HoldError) -> TrainError {
        match e {
            crate::run_folder::HoldError::InUse { .. } => TrainError::Folder(e.to_string()),
            crate::run_folder::HoldError::Io { .. } => TrainError::Failed(e.to_string()),
        }
    }
}

/// What a finished run leaves.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final checkpoint.
    pub checkpoint: PathBuf,
    /// The training log.
    pub log: PathBuf,
    /// The rows of this invocation's updates.
    pub rows: Vec<UpdateRow>,
    /// Updates in all.
    pub updates: u64,
}

/// What a run trains on: a shooting scenario or a locomotion task.
#[derive(Clone, Copy, Debug)]
pub enum Target<'a> {
    /// A shooting scenario.
    Shooting(&'a Scenario),
    /// A locomotion task.
    Locomotion(&'a Locomotion),
}

impl Target<'_> {
    /// The training settings.
    pub fn training(&self) -> &crate::config::scenario::TrainingSpec {
        match self {
            Target::Shooting(s) => &s.spec().training,
            Target::Locomotion(l) => &l.spec().training,
        }
    }

    /// The protocol's seed.
    fn seed(&self) -> u64 {
        match self {
            Target::Shooting(s) => s.spec().protocol.seed(),
            Target::Locomotion(l) => l.spec().protocol.seed(),
        }
    }

    /// The label.
    pub fn name(&self) -> &str {
        match self {
            Target::Shooting(s) => &s.spec().name,
            Target::Locomotion(l) => &l.spec().name,
        }
    }

    /// The resolved file as RON (the run folder's `scenario.ron`).
    pub fn to_ron(&self) -> String {
        match self {
            Target::Shooting(s) => s.to_ron(),
            Target::Locomotion(l) => l.to_ron(),
        }
    }
}

/// The settings of a run of `scenario` with `o`, and the number of environments and threads.
pub fn settings(scenario: &Scenario, o: &Overrides) -> (TrainSpec, usize, usize) {
    target_settings(Target::Shooting(scenario), o)
}

/// As [`settings`], for any target.
pub fn target_settings(target: Target<'_>, o: &Overrides) -> (TrainSpec, usize, usize) {
    let t = target.training();
    let seed = o.seed.unwrap_or_else(|| target.seed());
    let spec = TrainSpec {
        ppo: t.ppo.clone(),
        net: t.net.clone(),
        seed,
        total_steps: o.steps.unwrap_or(t.steps),
        checkpoint_every: t.checkpoint_every,
    };
    (
        spec,
        o.envs.unwrap_or(t.envs),
        o.threads.unwrap_or(t.threads),
    )
}

/// The hash of what decides a run's results: the resolved scenario (threads aside), the training
/// settings and the number of environments, all but the step budget: a run resumes to a larger
/// budget (`--resume DIR --steps N`), any other change is refused.
pub fn config_hash(scenario: &Scenario, spec: &TrainSpec, envs: usize) -> String {
    target_hash(Target::Shooting(scenario), spec, envs)
}

/// As [`config_hash`], for any target.
pub fn target_hash(target: Target<'_>, spec: &TrainSpec, envs: usize) -> String {
    let neutral = |t: &mut crate::config::scenario::TrainingSpec| {
        t.threads = 0;
        t.envs = envs;
        t.steps = 0;
    };
    let resolved = match target {
        Target::Shooting(s) => {
            let mut r = s.spec().clone();
            neutral(&mut r.training);
            crate::config::to_ron("", &r)
        }
        Target::Locomotion(l) => {
            let mut r = l.spec().clone();
            neutral(&mut r.training);
            crate::config::to_ron("", &r)
        }
    };
    let spec = TrainSpec {
        total_steps: 0,
        ..spec.clone()
    };
    let text = format!(
        "{}\n{}",
        resolved,
        serde_json::to_string(&spec).expect("serialises")
    );
    sha256_hex(&text)
}

/// The log's wall-clock columns: the only values that differ between identical runs.
pub const WALL_CLOCK_COLUMNS: [&str; 6] = [
    "steps_per_second",
    "env_s",
    "inference_s",
    "learn_s",
    "total_s",
    "exchange_s",
];

/// The log's column names for a task with these reward terms and adaptive ball cells.
fn header(terms: &[String], cells: &[String]) -> String {
    let mut cols: Vec<String> = [
        "update",
        "env_steps",
        "episodes",
        "rollout_episodes",
        "mean_return",
        "success_rate",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    cols.extend(EpisodeMeans::COLUMNS.iter().map(|s| (*s).to_owned()));
    cols.extend(terms.iter().map(|t| format!("term_{t}")));
    cols.extend(
        [
            "policy_loss",
            "value_loss",
            "entropy",
            "approx_kl",
            "clip_fraction",
            "explained_variance",
            "learning_rate",
        ]
        .iter()
        .chain(&WALL_CLOCK_COLUMNS[..5])
        .chain(&["physics_resets", "exchange_s"])
        .map(|s| (*s).to_owned()),
    );
    cols.extend(cells.iter().map(|c| format!("ball_weight_{c}")));
    cols.join(",")
}

/// One CSV line of `row`.
pub fn csv_row(row: &UpdateRow) -> String {
    let mut out = format!(
        "{},{},{},{},{},{}",
        row.update,
        row.env_steps,
        row.episodes,
        row.rollout_episodes,
        row.mean_return,
        row.success_rate
    );
    for v in row.episode.values() {
        out.push_str(&format!(",{v}"));
    }
    for t in &row.mean_terms {
        out.push_str(&format!(",{t}"));
    }
    let t = &row.timing;
    out.push_str(&format!(
        ",{},{},{},{},{},{},{},{:.1},{:.3},{:.3},{:.3},{:.3},{},{:.4}",
        row.policy_loss,
        row.value_loss,
        row.entropy,
        row.approx_kl,
        row.clip_fraction,
        row.explained_variance,
        row.learning_rate,
        row.steps_per_second,
        t.env_s,
        t.inference_s,
        t.learn_s,
        t.total_s,
        row.physics_resets,
        t.exchange_s
    ));
    for w in &row.ball_weights {
        out.push_str(&format!(",{w}"));
    }
    out
}

/// Runs (or resumes) training of `scenario` into `out`, holding the folder for the whole run
/// ([`crate::run_folder::hold`]).
pub fn run(
    scenario: &Scenario,
    robot: &Robot,
    o: &Overrides,
    start: &Start,
    out: &Path,
    progress: &mut dyn Progress,
) -> Result<Outcome, TrainError> {
    run_target(Target::Shooting(scenario), robot, o, start, out, progress)
}

/// As [`run`], for any target.
pub fn run_target(
    target: Target<'_>,
    robot: &Robot,
    o: &Overrides,
    start: &Start,
    out: &Path,
    progress: &mut dyn Progress,
) -> Result<Outcome, TrainError> {
    run_ranked(target, robot, o, start, out, progress, Ranks::One)
}

/// As [`run_target`], over `ranks` (a data-parallel run: [`ranks`]). Rank 0 holds the folder
/// and writes every file; the other ranks read it when resuming.
pub fn run_ranked(
    target: Target<'_>,
    robot: &Robot,
    o: &Overrides,
    start: &Start,
    out: &Path,
    progress: &mut dyn Progress,
    ranks: Ranks,
) -> Result<Outcome, TrainError> {
    let lead = ranks.rank() == 0;
    let _held = match lead {
        true => {
            check_writable(out)?;
            Some(crate::run_folder::hold(out)?)
        }
        false => None,
    };
    let record_path = out.join(RUN_RECORD);
    // A resume takes the stored run's settings unless told otherwise.
    let mut o = o.clone();
    if let Start::Resume = start {
        let text = std::fs::read_to_string(&record_path)
            .map_err(|e| format!("{}: cannot resume: {e}", record_path.display()))?;
        let stored: RunRecord = serde_json::from_str(&text)
            .map_err(|e| format!("{}: malformed: {e}", record_path.display()))?;
        o.steps = o.steps.or(Some(stored.spec.total_steps));
        o.seed = o.seed.or(Some(stored.spec.seed));
        o.envs = o.envs.or(Some(stored.envs));
    }
    let (spec, envs, threads) = target_settings(target, &o);
    spec.ppo.check(envs)?;
    let hash = target_hash(target, &spec, envs);
    // The locomotion task has no periodic evaluation (its files refuse `training.evaluate`); in
    // a data-parallel run rank 0 plays it.
    let periodic = match target {
        Target::Shooting(scenario) if lead => match scenario.training_evaluation() {
            Some(loaded) => {
                let (eval, every, limit) = loaded.map_err(|e| e.to_string())?;
                Some(Periodic {
                    every,
                    scenario: eval,
                    robot: robot.clone(),
                    limit,
                })
            }
            None => None,
        },
        _ => None,
    };
    let task = || match target {
        Target::Shooting(scenario) => ShootingTask::new(scenario, robot, envs, threads),
        Target::Locomotion(l) => ShootingTask::locomotion(l, robot, envs, threads),
    };
    let run = RunParts {
        threads,
        hash: &hash,
        start,
        out,
        periodic: periodic.as_ref(),
    };
    Ok(match ranks {
        Ranks::One => train_task(target, spec, task()?, &run, progress)?,
        Ranks::Process(comm) => train_rank(target, spec, task()?, comm, &run, progress)?,
        Ranks::Virtual(k, timeout) => {
            ranks::virtual_run(k, timeout, target, spec, &task, &run, progress)?
        }
    })
}

/// A training run's periodic deterministic evaluation (`training.evaluate`).
pub struct Periodic {
    /// Updates between evaluations.
    pub every: u64,
    /// The evaluation scenario.
    pub scenario: Scenario,
    /// The robot.
    pub robot: Robot,
    /// Time limit per trial, seconds (the scenario's own when `None`).
    pub limit: Option<f64>,
}

/// The periodic evaluation log's columns.
pub const EVAL_LOG_HEADER: &str =
    "update,env_steps,trials,goals,falls,timeouts,success_rate,fall_rate,mean_goal_time_s";

/// How a run is set up, beside its settings and task.
#[derive(Clone, Copy)]
pub struct RunParts<'a> {
    /// Threads (does not change results).
    pub threads: usize,
    /// The configuration hash.
    pub hash: &'a str,
    /// How it starts.
    pub start: &'a Start,
    /// The run folder.
    pub out: &'a Path,
    /// The periodic evaluation, if any.
    pub periodic: Option<&'a Periodic>,
}

/// Plays `periodic`'s trials with the trainer's current policy (mean actions); one log line.
fn periodic_row<T: VecTask>(
    trainer: &Trainer<T>,
    periodic: &Periodic,
    threads: usize,
) -> Result<String, String> {
    let layout = trainer.task.layout().map(Box::new);
    let controller = crate::eval::Controller::Policy(Box::new(trainer.policy()), layout);
    let rows = crate::eval::evaluate(
        &periodic.scenario,
        &periodic.robot,
        &controller,
        periodic.limit,
        (64, threads),
        &crate::interrupt::Stop::new(),
    )?;
    let limit = periodic
        .limit
        .unwrap_or(periodic.scenario.spec().limits.episode_s.get());
    let s = crate::report::tables::eval_stats("", String::new(), &periodic.scenario, limit, &rows);
    let o = &s.overall;
    Ok(format!(
        "{},{},{},{},{},{},{},{},{}",
        trainer.updates,
        trainer.steps,
        o.trials,
        o.goals,
        s.falls,
        s.timeouts,
        o.rate,
        s.falls as f64 / o.trials.max(1) as f64,
        s.success_time_s.map_or(f64::NAN, |t| t.mean)
    ))
}

/// As [`run`], over any task (the built-in one in tests).
pub fn train_task<T: VecTask>(
    target: Target<'_>,
    spec: TrainSpec,
    task: T,
    parts: &RunParts<'_>,
    progress: &mut dyn Progress,
) -> Result<Outcome, String> {
    train_rank(target, spec, task, Box::new(Solo), parts, progress)
}

/// As [`train_task`], as rank `comm.rank()` of a data-parallel run: rank 0 writes the folder's
/// files and reports progress; every rank stops at the same checkpoint when any is asked to.
pub fn train_rank<T: VecTask>(
    target: Target<'_>,
    spec: TrainSpec,
    task: T,
    comm: Box<dyn Collective>,
    parts: &RunParts<'_>,
    progress: &mut dyn Progress,
) -> Result<Outcome, String> {
    let RunParts {
        threads,
        hash,
        start,
        out,
        periodic,
    } = *parts;
    let device = Device::flex();
    let ckpt = out.join(CHECKPOINT);
    let log = out.join(LOG);
    let envs = task.envs();
    let terms = task.term_names();
    let (lead, ranks) = (comm.rank() == 0, comm.size());
    let mut comm = comm;
    if ranks > 1 {
        ranks::injected_stall(comm.rank());
    }
    same_run(&mut *comm, hash, &spec, start)?;
    let mut trainer = start_trainer(start, spec, task, (&ckpt, out), &device, hash, comm)?;
    if !lead {
        // Rank r > 0: the same updates and exchanges as rank 0, writing nothing.
        let rows = train_loop(&mut trainer, None, progress)?;
        return Ok(Outcome {
            checkpoint: PathBuf::new(),
            log: PathBuf::new(),
            rows,
            updates: trainer.updates,
        });
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let record = RunRecord {
        config_hash: hash.to_owned(),
        scenario: target.name().to_owned(),
        spec: trainer.spec.clone(),
        envs,
        threads,
        ranks: (ranks > 1).then_some(ranks),
        init_from: match start {
            Start::InitFrom(p) => Some(p.clone()),
            _ => None,
        },
    };
    if !matches!(start, Start::Resume) {
        write_atomic(&out.join(SCENARIO), target.to_ron().as_bytes())?;
        let json = serde_json::to_string_pretty(&record).expect("serialises");
        write_atomic(&out.join(RUN_RECORD), json.as_bytes())?;
    }
    // The log holds exactly the checkpoint's updates before this invocation appends.
    let cells = trainer.task.ball_cells();
    let file = open_log(&log, (&terms, &cells), start, trainer.updates)?;
    // The periodic evaluation's log, likewise truncated to the checkpoint's updates.
    let eval_log = out.join(EVAL_LOG);
    let mut eval_file = match periodic {
        Some(_) => Some(open_eval_log(&eval_log, start, trainer.updates)?),
        None => None,
    };

    let mut lead = Lead {
        file,
        log: &log,
        ckpt: &ckpt,
        hash,
        eval: periodic
            .zip(eval_file.as_mut())
            .map(|(p, f)| (p, f, eval_log.as_path())),
        threads,
    };
    let rows = train_loop(&mut trainer, Some(&mut lead), progress)?;
    Ok(Outcome {
        checkpoint: ckpt,
        log,
        rows,
        updates: trainer.updates,
    })
}

/// What rank 0 writes while it trains: the log, the checkpoints, the periodic evaluation.
struct Lead<'a> {
    file: std::fs::File,
    log: &'a Path,
    ckpt: &'a Path,
    hash: &'a str,
    eval: Option<(&'a Periodic, &'a mut std::fs::File, &'a Path)>,
    threads: usize,
}

/// Updates until the run is done or a stop reaches a checkpoint, every rank alike; `lead` (rank
/// 0's) writes the files and reports progress. Returns the rows of these updates.
fn train_loop<T: VecTask>(
    trainer: &mut Trainer<T>,
    mut lead: Option<&mut Lead<'_>>,
    progress: &mut dyn Progress,
) -> Result<Vec<UpdateRow>, String> {
    let total = trainer.total_updates();
    if lead.is_some() {
        progress.start(trainer.updates, total, trainer.steps);
    }
    let mut rows = Vec::new();
    let mut stopping = false;
    while !trainer.finished() {
        let row = trainer.update()?;
        let boundary = trainer
            .updates
            .is_multiple_of(trainer.spec.checkpoint_every);
        if let Some(l) = lead.as_deref_mut() {
            writeln!(l.file, "{}", csv_row(&row))
                .map_err(|e| format!("{}: {e}", l.log.display()))?;
        }
        if boundary || trainer.finished() {
            let streams = trainer.all_streams()?;
            if let Some(l) = lead.as_deref_mut() {
                l.file
                    .flush()
                    .map_err(|e| format!("{}: {e}", l.log.display()))?;
                checkpoint::save_streams(trainer, &streams, l.ckpt, l.hash)?;
            }
        }
        if let Some(l) = lead.as_deref_mut() {
            progress.update(&row, total);
            if let Some((p, f, path)) = l.eval.as_mut()
                && trainer.updates.is_multiple_of(p.every)
            {
                let line = periodic_row(trainer, p, l.threads)?;
                writeln!(f, "{line}").map_err(|e| format!("{}: {e}", path.display()))?;
                f.flush().map_err(|e| format!("{}: {e}", path.display()))?;
                progress.note(&format!(
                    "evaluation after update {}: {line}",
                    trainer.updates
                ));
            }
        }
        rows.push(row);
        // A stop waits for the next checkpoint: environments restart at checkpoints, so a
        // resume from one continues exactly as the uninterrupted run would.
        stopping |= progress.should_stop();
        if boundary && trainer.any_rank(stopping)? {
            break;
        }
    }
    if lead.is_some() {
        progress.finish();
    }
    Ok(rows)
}

/// Refuses ranks that were given different runs (configurations, budgets or starts), naming
/// the first that differs from rank 0.
fn same_run(
    comm: &mut dyn Collective,
    hash: &str,
    spec: &TrainSpec,
    start: &Start,
) -> Result<(), String> {
    if comm.size() == 1 {
        return Ok(());
    }
    let mine = format!(
        "configuration {hash}, {} steps, start {start:?}",
        spec.total_steps
    );
    let all = comm.all_gather(mine.as_bytes())?;
    match all.iter().position(|p| p != &all[0]) {
        None => Ok(()),
        Some(r) => Err(format!(
            "rank {r} was given another run than rank 0 ({} against {}): every rank must run \
             the same command",
            String::from_utf8_lossy(&all[r]),
            String::from_utf8_lossy(&all[0])
        )),
    }
}

/// The trainer a run starts with: resumed from the run folder's checkpoint `ckpt` (to the budget
/// of `spec`), or new (fresh, or from the policy of a checkpoint file) where no run is there yet.
fn start_trainer<T: VecTask>(
    start: &Start,
    spec: TrainSpec,
    task: T,
    (ckpt, out): (&Path, &Path),
    device: &Device,
    hash: &str,
    comm: Box<dyn Collective>,
) -> Result<Trainer<T>, String> {
    Ok(match start {
        Start::Resume => {
            let mut t = checkpoint::resume_ranked(ckpt, task, device, hash, comm)?;
            // The budget may have grown (the hash leaves it out): the run goes on to the new
            // one, with a linearly decaying learning rate now decaying over the new budget.
            t.spec.total_steps = spec.total_steps;
            t
        }
        Start::Fresh | Start::InitFrom(_) => {
            if ckpt.exists() {
                return Err(format!(
                    "{}: a run is already there; resume it with --resume, or choose another \
                     --out",
                    out.display()
                ));
            }
            match start {
                Start::InitFrom(p) => {
                    checkpoint::init_from_ranked(p, spec.clone(), task, device, comm)?
                }
                _ => Trainer::new_ranked(spec.clone(), task, device, comm)?,
            }
        }
    })
}

/// Writes the training log `log` afresh, holding exactly the checkpoint's `updates` rows when
/// resuming, and opens it for appending.
fn open_log(
    log: &Path,
    (terms, cells): (&[String], &[String]),
    start: &Start,
    updates: u64,
) -> Result<std::fs::File, String> {
    let mut lines = vec![header(terms, cells)];
    if let Start::Resume = start {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        // A log written before a column was added gets empty (unknown) trailing fields.
        let columns = lines[0].split(',').count();
        lines.extend(text.lines().skip(1).take(updates as usize).map(|l| {
            let missing = columns.saturating_sub(l.split(',').count());
            format!("{l}{}", ",".repeat(missing))
        }));
    }
    write_atomic(log, (lines.join("\n") + "\n").as_bytes())?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(log)
        .map_err(|e| format!("{}: {e}", log.display()))
}

/// Writes the periodic evaluation's log `eval_log` afresh, holding the rows of the checkpoint's
/// `updates` when resuming, and opens it for appending.
fn open_eval_log(eval_log: &Path, start: &Start, updates: u64) -> Result<std::fs::File, String> {
    let mut lines = vec![EVAL_LOG_HEADER.to_owned()];
    if let Start::Resume = start {
        let text = std::fs::read_to_string(eval_log).unwrap_or_default();
        lines.extend(
            text.lines()
                .skip(1)
                .filter(|l| {
                    l.split(',')
                        .next()
                        .and_then(|u| u.parse::<u64>().ok())
                        .is_some_and(|u| u <= updates)
                })
                .map(str::to_owned),
        );
    }
    write_atomic(eval_log, (lines.join("\n") + "\n").as_bytes())?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(eval_log)
        .map_err(|e| format!("{}: {e}", eval_log.display()))
}

/// Where a run reports its progress.
pub trait Progress {
    /// Before the first update of this invocation.
    fn start(&mut self, done: u64, total: u64, steps: u64);
    /// After each update.
    fn update(&mut self, row: &UpdateRow, total: u64);
    /// At the end.
    fn finish(&mut self);
    /// A line to show between updates (a periodic evaluation's result).
    fn note(&mut self, _text: &str) {}
    /// Whether to stop: asked after each update; training then goes on to the next checkpoint
    /// and stops there, so that the run resumes exactly.
    fn should_stop(&self) -> bool {
        false
    }
}

/// No progress output.
pub struct Silent;

impl Progress for Silent {
    fn start(&mut self, _: u64, _: u64, _: u64) {}
    fn update(&mut self, _: &UpdateRow, _: u64) {}
    fn finish(&mut self) {}
}

/// A progress bar with ETA on a terminal, one plain line per update otherwise (standard error).
pub struct Console {
    bar: Option<indicatif::ProgressBar>,
    started: std::time::Instant,
    first: u64,
}

impl Console {
    /// Chooses the bar or plain lines by whether standard error is a terminal.
    pub fn new() -> Console {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(0);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} updates · {elapsed_precise} · ETA {eta} · {msg}",
                )
                .expect("valid template"),
            );
            bar
        });
        Console {
            bar,
            started: std::time::Instant::now(),
            first: 0,
        }
    }
}

impl Default for Console {
    fn default() -> Self {
        Console::new()
    }
}

fn summary(row: &UpdateRow) -> String {
    let e = &row.episode;
    let resets = match row.physics_resets {
        0 => String::new(),
        n => format!("physics resets {n} · "),
    };
    let tail = format!(
        "{resets}EV {:.2} · {:.0} steps/s",
        row.explained_variance, row.steps_per_second
    );
    if row.rollout_episodes == 0 {
        // Means over no episode are not numbers: say so instead of printing NaN.
        return format!(
            "{} steps · no episode ended in this rollout · {tail}",
            row.env_steps
        );
    }
    format!(
        "{} steps · return {:.3} · success {:.1}% · length {:.0} · falls {:.0}% · touches {:.2} \
         · {tail}",
        row.env_steps,
        row.mean_return,
        100.0 * row.success_rate,
        e.length,
        100.0 * e.fall_rate,
        e.touches,
    )
}

impl Progress for Console {
    fn start(&mut self, done: u64, total: u64, steps: u64) {
        self.started = std::time::Instant::now();
        self.first = done;
        match &self.bar {
            Some(bar) => {
                bar.set_length(total);
                bar.set_position(done);
            }
            None => eprintln!("training: update {done} of {total} done, {steps} steps"),
        }
    }

    fn update(&mut self, row: &UpdateRow, total: u64) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(row.update);
                bar.set_message(summary(row));
            }
            None => {
                let done = (row.update - self.first) as f64;
                let left = total.saturating_sub(row.update) as f64;
                let eta = self.started.elapsed().as_secs_f64() / done.max(1.0) * left;
                eprintln!(
                    "update {}/{total} · {} · ETA {}",
                    row.update,
                    summary(row),
                    hms(eta)
                );
            }
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }

    fn note(&mut self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    /// Ctrl-C (see [`crate::interrupt`]).
    fn should_stop(&self) -> bool {
        crate::interrupt::ctrl_c_requested()
    }
}

/// Seconds as `1h02m03s`.
pub fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}h{:02}m{:02}s", s / 3600, s / 60 % 60, s % 60)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::config::{Activation, NetConfig, PpoConfig};
    use crate::rl::toy::PointReach;

    fn spec(total_steps: u64) -> TrainSpec {
        TrainSpec {
            ppo: PpoConfig {
                buffer_size: 512,
                batch_size: 128,
                ..PpoConfig::default()
            },
            net: NetConfig {
                hidden: vec![32],
                activation: Activation::Tanh,
                ..NetConfig::default()
            },
            seed: 5,
            total_steps,
            checkpoint_every: 2,
        }
    }

    fn toy() -> PointReach {
        PointReach::new(8, &mut crate::rl::ppo::env_rngs(0, 8))
    }

    /// Stops after `after` updates of this invocation.
    struct StopAfter(u64, u64);

    impl Progress for StopAfter {
        fn start(&mut self, _: u64, _: u64, _: u64) {}
        fn update(&mut self, _: &UpdateRow, _: u64) {
            self.1 += 1;
        }
        fn finish(&mut self) {}
        fn should_stop(&self) -> bool {
            self.1 >= self.0
        }
    }

    /// The log without its wall-clock columns.
    fn log_without_timing(dir: &Path) -> Vec<String> {
        let text = std::fs::read_to_string(dir.join(LOG)).unwrap();
        let timing = WALL_CLOCK_COLUMNS;
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        text.lines()
            .map(|l| {
                l.split(',')
                    .zip(&header)
                    .filter(|(_, h)| !timing.contains(h))
                    .map(|(v, _)| v)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    }

    #[test]
    fn a_stopped_run_resumes_to_the_same_log_and_policy() {
        let scenario = Scenario::load("scenarios/near_ball.ron".as_ref()).unwrap();
        let root = std::env::temp_dir().join(format!("soccer_train_{}", std::process::id()));
        let (whole, parts) = (root.join("whole"), root.join("parts"));
        let s = spec(7 * 512);
        let run = |dir: &Path, start: &Start, p: &mut dyn Progress| {
            let parts = RunParts {
                threads: 1,
                hash: "h",
                start,
                out: dir,
                periodic: None,
            };
            train_task(Target::Shooting(&scenario), s.clone(), toy(), &parts, p)
        };
        let done = run(&whole, &Start::Fresh, &mut Silent).unwrap();
        assert_eq!(done.updates, 7);
        // Asked to stop after 3 updates: it goes on to the checkpoint at 4.
        run(&parts, &Start::Fresh, &mut StopAfter(3, 0)).unwrap();
        assert_eq!(log_without_timing(&parts).len(), 1 + 4);
        let again = run(&parts, &Start::Fresh, &mut Silent);
        assert!(again.unwrap_err().contains("already there"));
        let rest = run(&parts, &Start::Resume, &mut Silent).unwrap();
        assert_eq!(rest.rows.first().map(|r| r.update), Some(5));
        assert_eq!(log_without_timing(&parts), log_without_timing(&whole));
        let policy = |dir: &Path| {
            let stored = checkpoint::read(&dir.join(CHECKPOINT)).unwrap();
            stored.policy(&Device::flex()).unwrap()
        };
        let obs: Vec<f32> = (0..12).map(|k| (k as f32).sin()).collect();
        assert_eq!(policy(&whole).act(&obs, 4), policy(&parts).act(&obs, 4));
        std::fs::remove_dir_all(&root).ok();
    }
}
