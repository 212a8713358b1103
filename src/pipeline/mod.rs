//! Running a curriculum stage by stage into a run folder.
//!
//! The whole curriculum (every stage, every scenario, every reference) is checked first; then the
//! stages run in order. The run folder holds `curriculum.ron` (resolved) and `curriculum.sha256`,
//! and one folder per stage. `Train` stages run the same code as `engine train` (their folder is
//! a training run folder); a later `Train` stage's `init_from` starts from the earlier stage's
//! final checkpoint. Resuming a run skips finished `Train` stages and continues an unfinished one
//! from its last checkpoint; a changed curriculum is refused.
//!
//! `Evaluate` stages write `rows.csv` (one row per trial), `summary.txt` and `rows.json`;
//! `Compare` stages the four pair counts and the exact McNemar p-value; `Diagnose` stages the
//! per-cell table and the chosen cell, which a later `Train` stage's `Chosen(..)` ball trains on.
//! `Evaluate(controller: Baseline)` stages play the rule-driven baseline ([`crate::baseline`]),
//! 80 s per trial unless the stage sets its limit.

pub mod seeds;
mod shards;

use std::path::{Path, PathBuf};

use crate::config::{Curriculum, Stage};
use crate::error::ConfigError;
use crate::run_folder::{
    CHECKPOINT, CURRICULUM, CURRICULUM_HASH, REPLAYS, REPORT, ROWS, ROWS_CSV, SCENARIO, SUMMARY,
    SUPERSEDED, check_writable, hold, stage_folder, stage_result, write_atomic,
};
use crate::train::{self, Overrides, Progress, Start};

/// Why a curriculum run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Occurs when the curriculum or a scenario it names is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Occurs when a stop was asked for (Ctrl-C): the run resumes with `--resume`.
    #[error("interrupted in stage `{stage}`; the run resumes with --resume")]
    Interrupted {
        /// The stage that was running or next.
        stage: String,
    },
    /// Occurs when a stage fails while running.
    #[error("stage `{stage}`: {message}")]
    Stage {
        /// The stage's label.
        stage: String,
        /// What went wrong.
        message: String,
    },
    /// Occurs when the run folder cannot be used: a run is already there (without `--resume`),
    /// the run there was started from another curriculum, another process is writing it, or it
    /// cannot be created.
    #[error("{0}")]
    Folder(String),
}

/// How to run a curriculum.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The run folder (default `runs/<curriculum name>`).
    pub out: Option<PathBuf>,
    /// Continue the run already in the folder.
    pub resume: bool,
    /// The robot's drive file.
    pub robot: PathBuf,
    /// Looked at between stages and evaluation waves; training stops through its progress
    /// reporter. A stopped run resumes.
    pub stop: crate::interrupt::Stop,
    /// Stop before the stage of this name (it and the stages after it are left to a resume).
    pub until: Option<String>,
}

/// The stages a run finished.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// The run folder.
    pub dir: PathBuf,
    /// Labels of the stages done (run now or before a resume).
    pub done: Vec<String>,
    /// The report written at the end.
    pub report: PathBuf,
}

/// Loads and checks the curriculum at `path`, then runs its stages in order until one cannot
/// run. `progress` makes the progress reporter of each training stage.
pub fn run(
    path: &Path,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
) -> Result<RunSummary, RunError> {
    run_curriculum(&Curriculum::load(path)?, opts, progress)
}

/// As [`run`], for a loaded curriculum (one seed of a curriculum of seeds:
/// [`Curriculum::with_seed`]).
pub fn run_curriculum(
    curriculum: &Curriculum,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
) -> Result<RunSummary, RunError> {
    let path = curriculum.path();
    if let Some(until) = &opts.until
        && !curriculum.stages().iter().any(|s| s.name() == until)
    {
        return Err(RunError::Stage {
            stage: until.clone(),
            message: format!("--until: {} has no stage of that name", path.display()),
        });
    }
    let dir = run_dir(curriculum, opts);
    let folder = RunError::Folder;
    let hash_file = dir.join(CURRICULUM_HASH);
    let hash = curriculum.hash();
    // Held until the run returns: one process writes the folder at a time.
    let _held;
    if opts.resume {
        let stored = std::fs::read_to_string(&hash_file)
            .map_err(|e| folder(format!("{}: cannot resume: {e}", hash_file.display())))?;
        _held = hold(&dir).map_err(|e| folder(e.to_string()))?;
        if stored.trim() == curriculum.hash_with_budgets() {
            // Started before budgets could grow: the same curriculum, stored the old way.
            write_atomic(&hash_file, format!("{hash}\n").as_bytes()).map_err(folder)?;
        } else if stored.trim() != hash {
            return Err(folder(format!(
                "{}: the run was started from a curriculum (or scenarios) hashing to {}, but \
                 this one hashes to {hash}: refusing to resume a changed curriculum",
                dir.display(),
                stored.trim()
            )));
        }
        // The same curriculum up to its budgets: the folder keeps the one it now runs.
        write_atomic(&dir.join(CURRICULUM), curriculum.to_ron().as_bytes()).map_err(folder)?;
    } else if hash_file.exists() {
        return Err(folder(format!(
            "{}: a run is already there; resume it with --resume, or choose another --out",
            dir.display()
        )));
    } else {
        check_writable(&dir).map_err(folder)?;
        _held = hold(&dir).map_err(|e| folder(e.to_string()))?;
        write_atomic(&dir.join(CURRICULUM), curriculum.to_ron().as_bytes()).map_err(folder)?;
        write_atomic(&hash_file, format!("{hash}\n").as_bytes()).map_err(folder)?;
    }
    let robot = crate::robot::Robot::load(&opts.robot).map_err(|e| folder(e.to_string()))?;
    let mut done = Vec::new();
    let result = run_stages(curriculum, &dir, opts, &robot, progress, &mut done);
    // The report covers whatever is done, also when a stage stopped the run.
    match (result, crate::report::write(&dir)) {
        (Ok(()), Ok(_)) => Ok(RunSummary {
            report: dir.join(REPORT),
            dir,
            done,
        }),
        (Ok(()), Err(message)) => Err(RunError::Stage {
            stage: "report".into(),
            message,
        }),
        (Err(e), Ok(_)) => Err(e),
        (Err(e), Err(message)) => {
            eprintln!("warning: no report: {message}");
            Err(e)
        }
    }
}

/// The run folder of `opts` for `curriculum`.
fn run_dir(curriculum: &Curriculum, opts: &RunOptions) -> PathBuf {
    opts.out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&curriculum.file().name))
}

/// Plays shard `shard` of the next `Evaluate` stage of the run of the curriculum at `path` in
/// `opts.out` (see [`shards`]): every stage before it must be done. Shards of one run play side
/// by side (each holds the folder shared, so no process writes the rest of it meanwhile).
/// Returns the shard's file.
pub fn run_shard(
    curriculum: &Curriculum,
    opts: &RunOptions,
    shard: crate::shard::Shard,
) -> Result<PathBuf, RunError> {
    let path = curriculum.path();
    let dir = run_dir(curriculum, opts);
    let folder = RunError::Folder;
    let hash_file = dir.join(CURRICULUM_HASH);
    let stored = std::fs::read_to_string(&hash_file).map_err(|e| {
        folder(format!(
            "{}: cannot play a shard of the run: {e}",
            hash_file.display()
        ))
    })?;
    if stored.trim() != curriculum.hash() {
        return Err(folder(format!(
            "{}: the run was started from another curriculum (or scenarios) than {}",
            dir.display(),
            path.display()
        )));
    }
    let _held = crate::run_folder::hold_shared(&dir).map_err(|e| folder(e.to_string()))?;
    let robot = crate::robot::Robot::load(&opts.robot).map_err(|e| folder(e.to_string()))?;
    shards::play(curriculum, &dir, opts, &robot, shard)
}

/// Runs the stages of `curriculum` in order into `dir`, pushing the label of each one done.
fn run_stages(
    curriculum: &Curriculum,
    dir: &Path,
    opts: &RunOptions,
    robot: &crate::robot::Robot,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
    done: &mut Vec<String>,
) -> Result<(), RunError> {
    for (index, stage) in curriculum.stages().iter().enumerate() {
        if opts.until.as_deref() == Some(stage.name()) {
            eprintln!("stopping before stage `{}` (--until)", stage.name());
            break;
        }
        if opts.stop.requested() {
            return Err(RunError::Interrupted {
                stage: stage.name().to_owned(),
            });
        }
        match stage {
            Stage::Train { .. } => train_stage(curriculum, index, dir, opts, robot, progress)?,
            Stage::Evaluate { name, .. }
            | Stage::Compare { name, .. }
            | Stage::Diagnose { name, .. } => {
                judging_stage(curriculum, stage, name, dir, opts, robot)?
            }
        }
        done.push(stage.name().to_owned());
    }
    Ok(())
}

/// Runs the `Evaluate`, `Compare` or `Diagnose` stage `stage` called `name`, unless its result
/// is already in `dir`.
fn judging_stage(
    curriculum: &Curriculum,
    stage: &Stage,
    name: &str,
    dir: &Path,
    opts: &RunOptions,
    robot: &crate::robot::Robot,
) -> Result<(), RunError> {
    let stage_dir = stage_folder(dir, name);
    if !stage_dir.join(ROWS).exists() {
        eprintln!("stage `{name}` ({})", stage.kind());
        run_other(curriculum, stage, dir, robot, &opts.stop).map_err(|message| {
            if opts.stop.requested() {
                RunError::Interrupted {
                    stage: name.to_owned(),
                }
            } else {
                RunError::Stage {
                    stage: name.to_owned(),
                    message,
                }
            }
        })?;
    }
    Ok(())
}

/// Runs the `Train` stage at `index` into its folder under `dir`: fresh, from another stage's
/// or a file's policy, or resumed; a stage whose budget grew trains on and supersedes the later
/// stages' results.
fn train_stage(
    curriculum: &Curriculum,
    index: usize,
    dir: &Path,
    opts: &RunOptions,
    robot: &crate::robot::Robot,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
) -> Result<(), RunError> {
    with_target(curriculum, index, dir, |target, overrides| {
        train_target(
            curriculum, index, dir, opts, robot, progress, target, overrides,
        )
    })?
}

/// Calls `f` with what the `Train` stage at `index` trains (its scenario, with the ball of its
/// diagnosis where it names one) and its step budget and seed.
fn with_target<R>(
    curriculum: &Curriculum,
    index: usize,
    dir: &Path,
    f: impl FnOnce(train::Target<'_>, &Overrides) -> R,
) -> Result<R, RunError> {
    let Stage::Train {
        name,
        scenario,
        env_steps,
        ball,
        kick,
        ..
    } = &curriculum.stages()[index]
    else {
        unreachable!("a Train stage")
    };
    let failed = |message: String| RunError::Stage {
        stage: name.clone(),
        message,
    };
    let shooting;
    let target = match curriculum.locomotion(scenario) {
        Some(task) => train::Target::Locomotion(task),
        None => {
            let loaded = curriculum
                .scenario(scenario)
                .expect("the checker loaded every scenario");
            let balled = match ball {
                Some(d) => loaded
                    .with_ball(with_chosen(d, dir).map_err(failed)?)
                    .map_err(|e| failed(format!("its ball distribution: {e}")))?,
                None => loaded.clone(),
            };
            shooting = match kick {
                Some(k) => balled
                    .with_kick(&stage_folder(dir, k).join(CHECKPOINT))
                    .map_err(|e| failed(format!("its kick (stage `{k}`): {e}")))?,
                None => balled,
            };
            train::Target::Shooting(&shooting)
        }
    };
    let overrides = Overrides {
        steps: Some(env_steps.get()),
        seed: Some(curriculum.file().seed),
        ..Overrides::default()
    };
    Ok(f(target, &overrides))
}

/// Whether the `Train` stage at `index` has trained its whole budget in `dir`.
fn train_done(curriculum: &Curriculum, index: usize, dir: &Path) -> Result<bool, RunError> {
    let ckpt = stage_folder(dir, curriculum.stages()[index].name()).join(CHECKPOINT);
    if !ckpt.exists() {
        return Ok(false);
    }
    let stored = crate::rl::checkpoint::read(&ckpt).map_err(|message| RunError::Stage {
        stage: curriculum.stages()[index].name().to_owned(),
        message,
    })?;
    with_target(curriculum, index, dir, |target, overrides| {
        let (spec, envs, _) = train::target_settings(target, overrides);
        stored.header.counters.updates >= spec.total_updates(envs)
    })
}

/// [`train_stage`] once its target is known.
#[expect(clippy::too_many_arguments, reason = "the stage's whole context")]
fn train_target(
    curriculum: &Curriculum,
    index: usize,
    dir: &Path,
    opts: &RunOptions,
    robot: &crate::robot::Robot,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
    target: train::Target<'_>,
    overrides: &Overrides,
) -> Result<(), RunError> {
    let Stage::Train {
        name,
        init_from,
        init_checkpoint,
        ..
    } = &curriculum.stages()[index]
    else {
        unreachable!("a Train stage")
    };
    let failed = |message: String| RunError::Stage {
        stage: name.clone(),
        message,
    };
    let stage_dir = stage_folder(dir, name);
    let ckpt = stage_dir.join(CHECKPOINT);
    let start = if ckpt.exists() {
        let stored = crate::rl::checkpoint::read(&ckpt).map_err(failed)?;
        let h = &stored.header;
        let (spec, envs, _) = train::target_settings(target, overrides);
        if h.counters.updates >= spec.total_updates(envs) {
            return Ok(()); // finished before the resume
        }
        if h.counters.updates >= h.spec.total_updates(envs) {
            eprintln!(
                "stage `{name}`: its budget grew from {} to {} steps; it trains on, and the \
                 stages after it run again",
                h.spec.total_steps, spec.total_steps
            );
            // Every later result came from the old policy: moved aside before training on,
            // so that a stop during the extension leaves no stale result behind.
            for later in &curriculum.stages()[index + 1..] {
                supersede(dir, later.name(), name).map_err(|message| RunError::Stage {
                    stage: later.name().to_owned(),
                    message,
                })?;
            }
        }
        Start::Resume
    } else {
        match (init_from, init_checkpoint) {
            (Some(from), _) => Start::InitFrom(stage_folder(dir, from).join(CHECKPOINT)),
            (None, Some(file)) => {
                Start::InitFrom(crate::config::relative_to(curriculum.path(), file))
            }
            (None, None) => Start::Fresh,
        }
    };
    if matches!(start, Start::Resume) && !opts.resume {
        return Err(failed(format!(
            "{}: a run is already there; resume it with --resume",
            stage_dir.display()
        )));
    }
    let mut reporter = progress(name);
    let trained = train::run_target(
        target,
        robot,
        overrides,
        &start,
        &stage_dir,
        reporter.as_mut(),
    )
    .map_err(|e| match e {
        train::TrainError::Folder(message) => RunError::Folder(message),
        train::TrainError::Failed(message) => failed(message),
    })?;
    let (spec, envs, _) = train::target_settings(target, overrides);
    if trained.updates < spec.total_updates(envs) {
        return Err(RunError::Interrupted {
            stage: name.clone(),
        });
    }
    Ok(())
}

/// Moves stage `name`'s folder, if any, to `superseded/<name>` (`.1`, `.2`, ... when taken),
/// because stage `grown` before it trained on: nothing written is lost, and the stage runs again.
fn supersede(dir: &Path, name: &str, grown: &str) -> Result<(), String> {
    let from = stage_folder(dir, name);
    if !from.exists() {
        return Ok(());
    }
    let aside = dir.join(SUPERSEDED);
    std::fs::create_dir_all(&aside).map_err(|e| format!("{}: {e}", aside.display()))?;
    let mut to = aside.join(name);
    let mut k = 0;
    while to.exists() {
        k += 1;
        to = aside.join(format!("{name}.{k}"));
    }
    std::fs::rename(&from, &to).map_err(|e| format!("{}: {e}", from.display()))?;
    eprintln!(
        "stage `{name}`: its result came before `{grown}` trained on; moved to {} and run again",
        to.display()
    );
    Ok(())
}

/// Runs an `Evaluate` stage (rows, CSV, summary, replays), a `Compare` stage (paired counts,
/// McNemar) or a `Diagnose` stage (per-cell results, the chosen cell) into its folder.
fn run_other(
    curriculum: &Curriculum,
    stage: &Stage,
    dir: &Path,
    robot: &crate::robot::Robot,
    stop: &crate::interrupt::Stop,
) -> Result<(), String> {
    let stage_dir = stage_folder(dir, stage.name());
    std::fs::create_dir_all(&stage_dir).map_err(|e| format!("{}: {e}", stage_dir.display()))?;
    match stage {
        Stage::Evaluate {
            scenario,
            controller,
            time_limit_s,
            ..
        } => {
            let scenario = curriculum
                .scenario(scenario)
                .expect("the checker loaded every scenario");
            let limit = time_limit_s.map(|t| t.get());
            run_evaluate(
                curriculum,
                (scenario, controller, limit),
                dir,
                &stage_dir,
                robot,
                stop,
            )
        }
        Stage::Compare { a, b, .. } => run_compare(a, b, dir, &stage_dir),
        Stage::Diagnose {
            evaluation,
            partition,
            rule,
            ..
        } => run_diagnose(curriculum, (evaluation, partition, rule), dir, &stage_dir),
        Stage::Train { .. } => unreachable!("Train stages run in `run`"),
    }
}

/// An `Evaluate` stage: `scenario` played by `controller` with its time limit, or the rows of
/// its shards where they were played apart ([`shards`]).
fn run_evaluate(
    curriculum: &Curriculum,
    (scenario, controller, time_limit_s): (
        &crate::config::Scenario,
        &crate::config::curriculum::ControllerSpec,
        Option<f64>,
    ),
    dir: &Path,
    stage_dir: &Path,
    robot: &crate::robot::Robot,
    stop: &crate::interrupt::Stop,
) -> Result<(), String> {
    use crate::report::text::{rows_csv, summary};
    let played = StagePlayer::new(curriculum, dir, (scenario, controller), time_limit_s)?;
    let rows = match shards::merged(stage_dir, &played.shard_of(scenario, 0, 1)?)? {
        Some(rows) => rows,
        None => {
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            crate::eval::evaluate(
                scenario,
                robot,
                &played.controller,
                played.limit,
                (64, threads),
                stop,
            )?
        }
    };
    let text = summary(scenario, &rows);
    write_atomic(
        &stage_dir.join(SCENARIO),
        scenario.to_ron_anywhere().as_bytes(),
    )?;
    eprint!("{text}");
    write_atomic(
        &stage_dir.join(ROWS_CSV),
        rows_csv(scenario, &rows).as_bytes(),
    )?;
    write_atomic(&stage_dir.join(SUMMARY), text.as_bytes())?;
    let replays =
        crate::replay::record_picks(scenario, robot, &played.controller, played.limit, &rows)?;
    let json = serde_json::to_string(&replays).expect("serialises");
    write_atomic(&stage_dir.join(REPLAYS), json.as_bytes())?;
    let json = serde_json::to_string(&rows).expect("serialises");
    write_atomic(&stage_dir.join(ROWS), json.as_bytes())
}

/// Who plays an `Evaluate` stage, with its time limit and its identity as a shard records it.
struct StagePlayer {
    controller: crate::eval::Controller,
    limit: Option<f64>,
    identity: String,
}

impl StagePlayer {
    /// The controller of an `Evaluate` stage of `curriculum` run in `dir`. The baseline walks
    /// with the stage scenario's walking skill and rules where its walk prior names them
    /// (`scenarios/skill_prior/`), else with the shipped walker and rules.
    fn new(
        curriculum: &Curriculum,
        dir: &Path,
        (scenario, controller): (
            &crate::config::Scenario,
            &crate::config::curriculum::ControllerSpec,
        ),
        time_limit_s: Option<f64>,
    ) -> Result<StagePlayer, String> {
        use crate::config::curriculum::ControllerSpec as C;
        use crate::eval::Controller;
        let file_identity = |path: &Path| -> Result<String, String> {
            Ok(format!("policy:{}", crate::config::sha256_file_hex(path)?))
        };
        let (controller, identity) = match controller {
            C::Policy(train) => {
                let path = stage_folder(dir, train).join(CHECKPOINT);
                (Controller::from_checkpoint(&path)?, file_identity(&path)?)
            }
            C::Checkpoint(path) => {
                let path = crate::config::relative_to(curriculum.path(), path);
                (Controller::from_checkpoint(&path)?, file_identity(&path)?)
            }
            C::GaitOnly => (Controller::GaitOnly, "gait-only".to_owned()),
            C::Baseline => {
                let files = scenario.walk_prior_files();
                let own = files.filter(|f| f.skill.is_some() || f.rules.is_some());
                let identity = match own {
                    None => "baseline:shipped".to_owned(),
                    Some(f) => {
                        let digest = |p: &Option<std::path::PathBuf>, none: &str| match p {
                            Some(p) => crate::config::sha256_file_hex(p),
                            None => Ok(none.to_owned()),
                        };
                        let skill = digest(&f.skill, "walker")?;
                        let rules = digest(&f.rules_path, "shipped")?;
                        format!("baseline:skill:{skill}:rules:{rules}")
                    }
                };
                let baseline = crate::baseline::Baseline::of_scenario(scenario)?;
                (Controller::Baseline(Box::new(baseline)), identity)
            }
        };
        let limit = time_limit_s.or(match controller {
            Controller::Baseline(_) => Some(crate::baseline::TIME_LIMIT_S),
            _ => None,
        });
        Ok(StagePlayer {
            controller,
            limit,
            identity,
        })
    }

    /// The header of shard `index` of `count` of this stage's evaluation of `scenario`.
    fn shard_of(
        &self,
        scenario: &crate::config::Scenario,
        index: usize,
        count: usize,
    ) -> Result<crate::shard::ShardHeader, String> {
        Ok(crate::shard::ShardHeader::of(
            crate::shard::Shard::new(index, count)?,
            scenario,
            self.identity.clone(),
            self.limit,
        ))
    }
}

/// A `Compare` stage: the paired outcomes of the evaluations `a` and `b` and the exact McNemar
/// test.
fn run_compare(a: &str, b: &str, dir: &Path, stage_dir: &Path) -> Result<(), String> {
    use crate::eval::TrialRow;
    let (ra, rb): (Vec<TrialRow>, Vec<TrialRow>) = (stage_result(dir, a)?, stage_result(dir, b)?);
    let pairs = crate::stats::Pairs::of(
        ra.iter().map(TrialRow::scored),
        rb.iter().map(TrialRow::scored),
    )
    .ok_or_else(|| format!("`{a}` and `{b}` have different numbers of trials"))?;
    let text = format!(
        "{a} vs {b}: both scored {}, only {a} {}, only {b} {}, neither {}; \
         two-sided exact McNemar p = {}\n",
        pairs.both,
        pairs.only_a,
        pairs.only_b,
        pairs.neither,
        crate::report::tables::p_text(crate::stats::mcnemar_exact(pairs.only_a, pairs.only_b))
    );
    eprint!("{text}");
    write_atomic(&stage_dir.join(SUMMARY), text.as_bytes())?;
    let json = serde_json::to_string(&pairs).expect("serialises");
    write_atomic(&stage_dir.join(ROWS), json.as_bytes())
}

/// A `Diagnose` stage: the per-cell results of `evaluation` on `partition` and the cell `rule`
/// chooses.
fn run_diagnose(
    curriculum: &Curriculum,
    (evaluation, partition, rule): (&str, &String, &crate::config::curriculum::SelectionRule),
    dir: &Path,
    stage_dir: &Path,
) -> Result<(), String> {
    use crate::eval::TrialRow;
    // The per-cell results of an earlier evaluation on the diagnosed partition.
    let cells_of = |evaluation: &str| {
        let Some(Stage::Evaluate { scenario, .. }) =
            curriculum.stages().iter().find(|s| s.name() == evaluation)
        else {
            unreachable!("the checker resolved the evaluation")
        };
        let scenario = curriculum
            .scenario(scenario)
            .expect("the checker loaded every scenario");
        let rows: Vec<TrialRow> = stage_result(dir, evaluation)?;
        crate::diagnose::cell_results(scenario, &rows, partition)
    };
    let cells = cells_of(evaluation)?;
    let held = match rule {
        crate::config::curriculum::SelectionRule::ConfirmedOnHoldout { holdout, .. } => {
            Some((holdout.as_str(), cells_of(holdout)?))
        }
        _ => None,
    };
    let (chosen, holdout) =
        crate::diagnose::choose(&cells, rule, held.as_ref().map(|(n, c)| (*n, c.as_slice())))?;
    let d = crate::diagnose::Diagnosis {
        partition: partition.clone(),
        rule: rule.clone(),
        chosen,
        cells,
        holdout,
    };
    let text = crate::diagnose::table(&d);
    eprint!("{text}");
    write_atomic(&stage_dir.join(SUMMARY), text.as_bytes())?;
    let json = serde_json::to_string_pretty(&d).expect("serialises");
    write_atomic(&stage_dir.join(ROWS), json.as_bytes())
}

/// `d` with every `Chosen(diagnosis, share)` replaced by the cells that diagnosis chose (read from
/// its stage folder).
fn with_chosen(
    d: &crate::sampling::Distribution,
    dir: &Path,
) -> Result<crate::sampling::Distribution, String> {
    use crate::sampling::{Component, Distribution};
    Ok(match d {
        Distribution::Chosen {
            diagnosis,
            other_cells_share,
        } => {
            let found: crate::diagnose::Diagnosis = stage_result(dir, diagnosis)?;
            crate::diagnose::chosen_distribution(&found, other_cells_share.get())
        }
        Distribution::Mixture(parts) => Distribution::Mixture(
            parts
                .iter()
                .map(|c| {
                    Ok(Component {
                        weight: c.weight,
                        of: with_chosen(&c.of, dir)?,
                    })
                })
                .collect::<Result<_, String>>()?,
        ),
        Distribution::Difference { from, minus } => Distribution::Difference {
            from: Box::new(with_chosen(from, dir)?),
            minus: minus.clone(),
        },
        Distribution::Frozen { n, seed, from } => Distribution::Frozen {
            n: *n,
            seed: *seed,
            from: Box::new(with_chosen(from, dir)?),
        },
        other => other.clone(),
    })
}
