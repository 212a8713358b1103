//! The report of a curriculum run, rebuilt from what the stages stored and from nothing else:
//! `report.md` (tables in the form of the paper's Tables IV, V and VI, the diagnosis tables, and
//! every evaluation's per-cell rates), `report.json` (the same numbers), CSV tables under `tables/`, and
//! PNG and SVG plots under `plots/` (outcome maps, per-cell heatmaps before and after, training
//! curves). `engine report DIR` and the end of `engine run` both call [`write`]; the same stored
//! rows give byte-identical files.

mod markdown;
pub mod plot;
pub mod seeds;
pub mod tables;
pub mod text;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::config::curriculum::{ControllerSpec, CurriculumFile};
use crate::config::{Scenario, Stage};
use crate::diagnose::Diagnosis;
use crate::eval::TrialRow;
use crate::run_folder::{
    CURRICULUM, CURRICULUM_HASH, EVAL_LOG, LOG, PLOTS, REPLAYS, REPORT, REPORT_JSON, ROWS,
    RUN_RECORD, RunRecord, SCENARIO, TABLES, stage_folder, stage_result, write_atomic,
};
use tables::{CompareStats, EvalStats};

/// A training stage's log, as the report reads it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainLog {
    /// The stage.
    pub stage: String,
    /// Updates of the stage's whole budget (from its `run.json`); the log holds fewer when the
    /// stage was stopped.
    pub total_updates: u64,
    /// Environment steps at the end of each update.
    pub env_steps: Vec<u64>,
    /// Mean episode return of each update's rollout.
    pub mean_return: Vec<f64>,
    /// Share of each rollout's episodes that scored.
    pub success_rate: Vec<f64>,
    /// Mean episode length of each rollout, decisions, and its fall rate (logs written before
    /// these columns existed have none).
    pub episodes: Option<(Vec<f64>, Vec<f64>)>,
    /// The periodic deterministic evaluations (`eval_log.csv`): environment steps, success rate
    /// and fall rate of each; none when the stage had none.
    pub evaluations: Option<(Vec<u64>, Vec<f64>, Vec<f64>)>,
    /// An adaptive ball distribution's cells and the weights set after each update (the
    /// `ball_weight_<cell>` columns); none for other distributions.
    pub ball_weights: Option<(Vec<String>, Vec<Vec<f64>>)>,
}

/// A finished evaluation with what the report needs of its scenario.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// Its numbers.
    pub stats: EvalStats,
    /// Its scenario (field, goal, partitions).
    pub scenario: Scenario,
    /// Its rows.
    pub rows: Vec<TrialRow>,
    /// The replays its stage stored (none in runs made before replays were stored).
    pub replays: Vec<crate::replay::StoredReplay>,
}

/// A diagnosis and the stage that made it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DiagnosisRecord {
    /// The `Diagnose` stage.
    pub stage: String,
    /// The evaluation it diagnosed.
    pub evaluation: String,
    /// What it found and chose.
    pub diagnosis: Diagnosis,
}

/// Everything a report shows, loaded from a run folder.
#[derive(Clone, Debug)]
pub struct Report {
    /// The curriculum as the run resolved it.
    pub curriculum: CurriculumFile,
    /// Its SHA-256 (with its scenarios).
    pub hash: String,
    /// The stages not (yet) finished, with their kind.
    pub pending: Vec<(String, &'static str)>,
    /// Training logs, in stage order.
    pub training: Vec<TrainLog>,
    /// Evaluations, in stage order.
    pub evaluations: Vec<Evaluation>,
    /// Diagnoses, in stage order.
    pub diagnoses: Vec<DiagnosisRecord>,
    /// Comparisons, in stage order.
    pub comparisons: Vec<CompareStats>,
}

/// The numbers of `report.json`.
#[derive(Serialize)]
struct ReportJson<'a> {
    curriculum: &'a str,
    seed: u64,
    hash: &'a str,
    pending: Vec<&'a str>,
    training: Vec<TrainSummary<'a>>,
    evaluations: Vec<&'a EvalStats>,
    diagnoses: &'a [DiagnosisRecord],
    comparisons: &'a [CompareStats],
}

/// A training stage's first and last logged update.
#[derive(Serialize)]
struct TrainSummary<'a> {
    stage: &'a str,
    updates: usize,
    total_updates: u64,
    env_steps: u64,
    first_return: Option<f64>,
    last_return: Option<f64>,
    last_success_rate: Option<f64>,
}

impl Report {
    /// Loads what the run folder `dir` holds: its resolved curriculum and every finished stage.
    pub fn load(dir: &Path) -> Result<Report, String> {
        let path = dir.join(CURRICULUM);
        let source = crate::config::Source::read(&path).map_err(|e| e.to_string())?;
        let curriculum: CurriculumFile = source.parse().map_err(|e| e.to_string())?;
        let hash_path = dir.join(CURRICULUM_HASH);
        let hash = std::fs::read_to_string(&hash_path)
            .map_err(|e| format!("{}: {e}", hash_path.display()))?
            .trim()
            .to_owned();
        let mut report = Report {
            curriculum: curriculum.clone(),
            hash,
            pending: Vec::new(),
            training: Vec::new(),
            evaluations: Vec::new(),
            diagnoses: Vec::new(),
            comparisons: Vec::new(),
        };
        for stage in &curriculum.stages {
            let name = stage.name();
            let stage_dir = stage_folder(dir, name);
            let done = match stage {
                Stage::Train { .. } => stage_dir.join(LOG).exists(),
                _ => stage_dir.join(ROWS).exists(),
            };
            if !done {
                report.pending.push((name.to_owned(), stage.kind()));
                continue;
            }
            match stage {
                Stage::Train { .. } => report.training.push(read_log(name, &stage_dir)?),
                Stage::Evaluate {
                    controller,
                    time_limit_s,
                    ..
                } => {
                    let scenario =
                        Scenario::load(&stage_dir.join(SCENARIO)).map_err(|e| e.to_string())?;
                    let rows: Vec<TrialRow> = stage_result(dir, name)?;
                    let limit =
                        time_limit_s.map_or(scenario.spec().limits.episode_s.get(), |t| t.get());
                    let stats = tables::eval_stats(
                        name,
                        controller_text(controller),
                        &scenario,
                        limit,
                        &rows,
                    );
                    let replays_path = stage_dir.join(REPLAYS);
                    let replays = if replays_path.exists() {
                        let text = std::fs::read_to_string(&replays_path)
                            .map_err(|e| format!("{}: {e}", replays_path.display()))?;
                        serde_json::from_str(&text)
                            .map_err(|e| format!("{}: malformed: {e}", replays_path.display()))?
                    } else {
                        Vec::new()
                    };
                    report.evaluations.push(Evaluation {
                        stats,
                        scenario,
                        rows,
                        replays,
                    });
                }
                Stage::Diagnose { evaluation, .. } => report.diagnoses.push(DiagnosisRecord {
                    stage: name.to_owned(),
                    evaluation: evaluation.clone(),
                    diagnosis: stage_result(dir, name)?,
                }),
                Stage::Compare { a, b, .. } => {
                    let c = report.compare(name, a, b)?;
                    report.comparisons.push(c);
                }
            }
        }
        Ok(report)
    }

    /// The finished evaluation `name`.
    pub fn evaluation(&self, name: &str) -> Option<&Evaluation> {
        self.evaluations.iter().find(|e| e.stats.stage == name)
    }

    /// The paired comparison of the evaluations `a` and `b`, following the diagnosis made on `a`
    /// (or, for a holdout set, the diagnosis whose holdout `a` is).
    fn compare(&self, stage: &str, a: &str, b: &str) -> Result<CompareStats, String> {
        let (Some(ea), Some(eb)) = (self.evaluation(a), self.evaluation(b)) else {
            return Err(format!(
                "stage `{stage}` is done but `{a}` or `{b}` has no stored rows"
            ));
        };
        if ea.rows.len() != eb.rows.len() {
            return Err(format!("`{a}` and `{b}` have different numbers of trials"));
        }
        let partitions: Vec<(String, Vec<String>)> = ea
            .scenario
            .partitions()
            .iter()
            .map(|p| (p.name().to_owned(), p.cell_names()))
            .collect();
        let diagnosis = self
            .diagnoses
            .iter()
            .find(|d| d.evaluation == a)
            .map(|d| (d.stage.as_str(), &d.diagnosis, true))
            .or_else(|| {
                self.diagnoses
                    .iter()
                    .find(|d| {
                        d.diagnosis
                            .holdout
                            .as_ref()
                            .is_some_and(|h| h.evaluation == a)
                    })
                    .map(|d| (d.stage.as_str(), &d.diagnosis, false))
            });
        Ok(tables::compare_stats(
            (stage, a, b),
            &ea.rows,
            &eb.rows,
            &partitions,
            diagnosis,
        ))
    }

    /// `report.md`.
    pub fn markdown(&self) -> String {
        markdown::render(self)
    }

    /// `report.json`.
    pub fn json(&self) -> String {
        let training = self
            .training
            .iter()
            .map(|t| TrainSummary {
                stage: &t.stage,
                updates: t.env_steps.len(),
                total_updates: t.total_updates,
                env_steps: t.env_steps.last().copied().unwrap_or(0),
                first_return: t.mean_return.first().copied(),
                last_return: t.mean_return.last().copied(),
                last_success_rate: t.success_rate.last().copied(),
            })
            .collect();
        let json = ReportJson {
            curriculum: &self.curriculum.name,
            seed: self.curriculum.seed,
            hash: &self.hash,
            pending: self.pending.iter().map(|(n, _)| n.as_str()).collect(),
            training,
            evaluations: self.evaluations.iter().map(|e| &e.stats).collect(),
            diagnoses: &self.diagnoses,
            comparisons: &self.comparisons,
        };
        serde_json::to_string_pretty(&json).expect("serialises") + "\n"
    }
}

/// The files a report wrote, relative to the run folder.
#[derive(Clone, Debug)]
pub struct Written {
    /// Every file, in the order written.
    pub files: Vec<PathBuf>,
}

/// Builds the report of the run folder `dir` and writes it there (each file to a temporary name,
/// then renamed).
pub fn write(dir: &Path) -> Result<Written, String> {
    let report = Report::load(dir)?;
    let mut files = Vec::new();
    let mut put = |rel: PathBuf, bytes: &[u8]| -> Result<(), String> {
        let path = dir.join(&rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
        }
        write_atomic(&path, bytes)?;
        files.push(rel);
        Ok(())
    };
    for (name, text) in markdown::csv_tables(&report) {
        put(Path::new(TABLES).join(name), text.as_bytes())?;
    }
    for p in plot::plots(&report)? {
        put(
            Path::new(PLOTS).join(format!("{}.svg", p.name)),
            p.svg.as_bytes(),
        )?;
        put(Path::new(PLOTS).join(format!("{}.png", p.name)), &p.png)?;
    }
    for e in &report.evaluations {
        for r in &e.replays {
            let (gif, _) = crate::replay::render::gif(&r.trajectory)?;
            put(r.gif_path(&e.stats.stage).into(), &gif)?;
        }
    }
    put(REPORT_JSON.into(), report.json().as_bytes())?;
    put(REPORT.into(), report.markdown().as_bytes())?;
    Ok(Written { files })
}

/// The controller as the report names it.
fn controller_text(c: &ControllerSpec) -> String {
    match c {
        ControllerSpec::Policy(stage) => format!("policy of `{stage}`"),
        ControllerSpec::Checkpoint(path) => format!("checkpoint `{}`", text::markdown_cell(path)),
        ControllerSpec::Baseline => "rule-driven baseline".into(),
        ControllerSpec::GaitOnly => "gait prior only".into(),
    }
}

/// The columns the report uses from a training log, and the stage's budget from its record.
fn read_log(stage: &str, dir: &Path) -> Result<TrainLog, String> {
    let record_path = dir.join(RUN_RECORD);
    let record: RunRecord = serde_json::from_str(
        &std::fs::read_to_string(&record_path)
            .map_err(|e| format!("{}: {e}", record_path.display()))?,
    )
    .map_err(|e| format!("{}: malformed: {e}", record_path.display()))?;
    let path = dir.join(LOG);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("{}: no column `{name}`", path.display()))
    };
    let (steps, ret, success) = (col("env_steps")?, col("mean_return")?, col("success_rate")?);
    let mut log = TrainLog {
        stage: stage.to_owned(),
        total_updates: record
            .spec
            .total_updates_over(record.envs, record.ranks.unwrap_or(1)),
        env_steps: Vec::new(),
        mean_return: Vec::new(),
        success_rate: Vec::new(),
        episodes: None,
        evaluations: None,
        ball_weights: None,
    };
    let episode_cols = col("mean_length").ok().zip(col("fall_rate").ok());
    let mut episodes = (Vec::new(), Vec::new());
    let weight_cols: Vec<(usize, String)> = header
        .iter()
        .enumerate()
        .filter_map(|(k, h)| Some((k, h.strip_prefix("ball_weight_")?.to_owned())))
        .collect();
    let mut weights = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let bad = || format!("{}: line {}: malformed row", path.display(), k + 2);
        let get = |i: usize| fields.get(i).copied().ok_or_else(bad);
        log.env_steps.push(get(steps)?.parse().map_err(|_| bad())?);
        log.mean_return.push(get(ret)?.parse().map_err(|_| bad())?);
        log.success_rate
            .push(get(success)?.parse().map_err(|_| bad())?);
        if let Some((length, falls)) = episode_cols {
            episodes.0.push(get(length)?.parse().map_err(|_| bad())?);
            episodes.1.push(get(falls)?.parse().map_err(|_| bad())?);
        }
        if !weight_cols.is_empty() {
            let row: Result<Vec<f64>, String> = weight_cols
                .iter()
                .map(|(i, _)| get(*i)?.parse().map_err(|_| bad()))
                .collect();
            weights.push(row?);
        }
    }
    log.episodes = episode_cols.map(|_| episodes);
    if !weight_cols.is_empty() {
        let cells = weight_cols.into_iter().map(|(_, c)| c).collect();
        log.ball_weights = Some((cells, weights));
    }
    let eval_path = dir.join(EVAL_LOG);
    if eval_path.is_file() {
        let text = std::fs::read_to_string(&eval_path)
            .map_err(|e| format!("{}: {e}", eval_path.display()))?;
        let mut evals = (Vec::new(), Vec::new(), Vec::new());
        for (k, line) in text.lines().skip(1).enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            let bad = || format!("{}: line {}: malformed row", eval_path.display(), k + 2);
            let num = |i: usize| -> Result<f64, String> {
                f.get(i).and_then(|v| v.parse().ok()).ok_or_else(bad)
            };
            evals
                .0
                .push(f.get(1).and_then(|v| v.parse().ok()).ok_or_else(bad)?);
            evals.1.push(num(6)?);
            evals.2.push(num(7)?);
        }
        log.evaluations = Some(evals);
    }
    Ok(log)
}
