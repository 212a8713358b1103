//! The report of a curriculum run for several seeds, pooled from the seeds' run folders
//! (`seed_<S>` under the parent, [`crate::pipeline::seeds`]) and from nothing else:
//! `report.md` and `report.json` in the parent, and `tables/per_seed.csv`.
//!
//! Each seed's success rate on an evaluation is one run's score on that evaluation's task; the
//! figures are rliable's ([`crate::stats::pooled`]): the interquartile mean over seeds with its
//! 95 % stratified-bootstrap interval, and for each `Compare` stage the probability that a
//! seed's first evaluation scores above a seed's second, with its interval, beside the
//! per-seed paired counts and exact McNemar tests. The bootstrap draws from streams named after
//! the stage, so the same folders always give the same bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::Report;
use super::text::{csv_field, markdown_cell};
use crate::pipeline::seeds::SEED_FOLDER_PREFIX;
use crate::run_folder::{CURRICULUM, REPORT, REPORT_JSON, TABLES, write_atomic};
use crate::stats::pooled::{
    BOOTSTRAP_REPS, bootstrap_interval, improvement_interval, iqm, probability_of_improvement,
};

/// One seed's run.
struct SeedRun {
    seed: u64,
    report: Report,
}

/// One evaluation pooled over the seeds that finished it.
#[derive(Serialize)]
struct PooledEvaluation {
    stage: String,
    controller: String,
    scenario: String,
    /// `(seed, goals, trials)` of each seed that finished it.
    per_seed: Vec<(u64, u64, u64)>,
    mean: f64,
    iqm: f64,
    iqm_ci95: (f64, f64),
}

/// One comparison pooled over the seeds that finished it.
#[derive(Serialize)]
struct PooledComparison {
    stage: String,
    a: String,
    b: String,
    /// P(a seed's `a` scores above a seed's `b`), ties a half.
    probability_a_over_b: f64,
    ci95: (f64, f64),
    /// `(seed, both, only a, only b, neither, McNemar p)` of each seed.
    per_seed: Vec<(u64, u64, u64, u64, u64, f64)>,
}

/// What `report.json` holds.
#[derive(Serialize)]
struct PooledJson<'a> {
    curriculum: &'a str,
    seeds: Vec<u64>,
    bootstrap_resamples: usize,
    evaluations: &'a [PooledEvaluation],
    comparisons: &'a [PooledComparison],
}

/// What [`write`] wrote.
#[derive(Clone, Debug)]
pub struct PooledWritten {
    /// The seeds pooled.
    pub seeds: usize,
    /// Every file, relative to the parent, in the order written.
    pub files: Vec<PathBuf>,
}

/// Whether `dir` is the parent of seeds' run folders (and not itself a run folder).
pub fn is_parent(dir: &Path) -> bool {
    !dir.join(CURRICULUM).exists() && !seed_dirs(dir).is_empty()
}

/// The seeds' run folders under `parent`, by seed.
pub(crate) fn seed_dirs(parent: &Path) -> Vec<(u64, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Vec::new();
    };
    let mut dirs: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| {
            let path = e.ok()?.path();
            let name = path.file_name()?.to_str()?;
            let seed = name.strip_prefix(SEED_FOLDER_PREFIX)?.parse().ok()?;
            path.join(CURRICULUM).exists().then_some((seed, path))
        })
        .collect();
    dirs.sort();
    dirs
}

/// Loads every seed's run under `parent`, refusing runs of different curricula (the seed
/// aside).
fn load(parent: &Path) -> Result<Vec<SeedRun>, String> {
    let dirs = seed_dirs(parent);
    if dirs.is_empty() {
        return Err(format!(
            "{}: no run folders {SEED_FOLDER_PREFIX}<S> with a {CURRICULUM} in it",
            parent.display()
        ));
    }
    let mut runs = Vec::with_capacity(dirs.len());
    for (seed, dir) in &dirs {
        let report = Report::load(dir)?;
        runs.push(SeedRun {
            seed: *seed,
            report,
        });
    }
    let unseeded = |r: &SeedRun| {
        let mut c = r.report.curriculum.clone();
        c.seed = 0;
        c
    };
    let first = unseeded(&runs[0]);
    for r in &runs {
        if r.report.curriculum.seed != r.seed {
            return Err(format!(
                "{}: the run in {SEED_FOLDER_PREFIX}{} has seed {}",
                parent.display(),
                r.seed,
                r.report.curriculum.seed
            ));
        }
        if unseeded(r) != first {
            return Err(format!(
                "{}: {SEED_FOLDER_PREFIX}{} and {SEED_FOLDER_PREFIX}{} are runs of different \
                 curricula (not only their seeds differ)",
                parent.display(),
                runs[0].seed,
                r.seed
            ));
        }
    }
    Ok(runs)
}

/// A bootstrap stream for the figure of `stage`.
fn stream(stage: &str) -> crate::rng::ChaCha8Rng {
    crate::rng::stream(0, &format!("pooled_seeds/{stage}"))
}

/// The pooled evaluations of `runs`, in stage order.
fn evaluations(runs: &[SeedRun]) -> Vec<PooledEvaluation> {
    let mut out = Vec::new();
    for stage in &runs[0].report.curriculum.stages {
        let name = stage.name();
        let finished: Vec<(u64, &super::tables::EvalStats)> = runs
            .iter()
            .filter_map(|r| r.report.evaluation(name).map(|e| (r.seed, &e.stats)))
            .collect();
        let Some((_, first)) = finished.first() else {
            continue;
        };
        let scores = vec![
            finished
                .iter()
                .map(|(_, s)| s.overall.rate)
                .collect::<Vec<_>>(),
        ];
        out.push(PooledEvaluation {
            stage: name.to_owned(),
            controller: first.controller.clone(),
            scenario: first.scenario.clone(),
            per_seed: finished
                .iter()
                .map(|(seed, s)| (*seed, s.overall.goals, s.overall.trials))
                .collect(),
            mean: scores[0].iter().sum::<f64>() / scores[0].len() as f64,
            iqm: iqm(&scores),
            iqm_ci95: bootstrap_interval(&scores, iqm, BOOTSTRAP_REPS, &mut stream(name)),
        });
    }
    out
}

/// The pooled comparisons of `runs`, in stage order.
fn comparisons(runs: &[SeedRun]) -> Vec<PooledComparison> {
    let mut out = Vec::new();
    for stage in &runs[0].report.curriculum.stages {
        let name = stage.name();
        let finished: Vec<(u64, &super::tables::CompareStats, f64, f64)> = runs
            .iter()
            .filter_map(|r| {
                let c = r.report.comparisons.iter().find(|c| c.stage == name)?;
                let rate = |e: &str| r.report.evaluation(e).map(|e| e.stats.overall.rate);
                Some((r.seed, c, rate(&c.a)?, rate(&c.b)?))
            })
            .collect();
        let Some((_, first, ..)) = finished.first() else {
            continue;
        };
        let a = vec![finished.iter().map(|f| f.2).collect::<Vec<_>>()];
        let b = vec![finished.iter().map(|f| f.3).collect::<Vec<_>>()];
        out.push(PooledComparison {
            stage: name.to_owned(),
            a: first.a.clone(),
            b: first.b.clone(),
            probability_a_over_b: probability_of_improvement(&a, &b),
            ci95: improvement_interval(&a, &b, BOOTSTRAP_REPS, &mut stream(name)),
            per_seed: finished
                .iter()
                .map(|(seed, c, ..)| {
                    let p = &c.pairs;
                    (*seed, p.both, p.only_a, p.only_b, p.neither, c.p)
                })
                .collect(),
        });
    }
    out
}

/// `x` as a percentage with one decimal.
fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// `report.md`.
fn markdown(
    name: &str,
    seeds: &[u64],
    evals: &[PooledEvaluation],
    comps: &[PooledComparison],
) -> String {
    let mut md = String::new();
    let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let _ = writeln!(
        md,
        "# `{}` over {} seeds\n",
        markdown_cell(name),
        seeds.len()
    );
    let _ = writeln!(
        md,
        "Seeds {} (run folders `{SEED_FOLDER_PREFIX}<S>`, each with its own report). Each \
         seed's success rate on an evaluation is one run's score; the interquartile mean (IQM) \
         over the seeds and its 95 % interval come from the stratified bootstrap ({} resamples, \
         seeded), by rliable's method (Agarwal et al., NeurIPS 2021).\n",
        list.join(", "),
        BOOTSTRAP_REPS
    );
    let _ = writeln!(md, "## Evaluations\n");
    let _ = writeln!(
        md,
        "| evaluation | controller | scenario | {} | seeds | mean | IQM | 95 % interval |",
        seeds
            .iter()
            .map(|s| format!("seed {s}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(md, "|{}", " --- |".repeat(7 + seeds.len()));
    for e in evals {
        let cells: Vec<String> = seeds
            .iter()
            .map(|s| match e.per_seed.iter().find(|(seed, ..)| seed == s) {
                Some((_, g, t)) => format!("{g}/{t}"),
                None => "not run".to_owned(),
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} to {} |",
            markdown_cell(&e.stage),
            markdown_cell(&e.controller),
            markdown_cell(&e.scenario),
            cells.join(" | "),
            e.per_seed.len(),
            pct(e.mean),
            pct(e.iqm),
            pct(e.iqm_ci95.0),
            pct(e.iqm_ci95.1)
        );
    }
    if !comps.is_empty() {
        let _ = writeln!(md, "\n## Comparisons\n");
        let _ = writeln!(
            md,
            "P(a > b): the probability that a seed's first evaluation scores above a seed's \
             second (ties a half), with its 95 % interval (each side's seeds resampled \
             independently). Beside it, each seed's paired counts over the trials and its \
             two-sided exact McNemar p.\n"
        );
        let _ = writeln!(
            md,
            "| comparison | a | b | P(a > b) | 95 % interval | seed | both | only a | only b | neither | McNemar p |"
        );
        let _ = writeln!(md, "|{}", " --- |".repeat(11));
        for c in comps {
            for (k, (seed, both, a, b, neither, p)) in c.per_seed.iter().enumerate() {
                let head = if k == 0 {
                    format!(
                        "{} | {} | {} | {:.3} | {:.3} to {:.3}",
                        markdown_cell(&c.stage),
                        markdown_cell(&c.a),
                        markdown_cell(&c.b),
                        c.probability_a_over_b,
                        c.ci95.0,
                        c.ci95.1
                    )
                } else {
                    " |  |  |  | ".to_owned()
                };
                let p = super::tables::p_text(*p);
                let _ = writeln!(
                    md,
                    "| {head} | {seed} | {both} | {a} | {b} | {neither} | {p} |"
                );
            }
        }
    }
    md
}

/// `tables/per_seed.csv`: one row per evaluation and seed.
fn per_seed_csv(evals: &[PooledEvaluation]) -> String {
    let mut csv = String::from("evaluation,seed,goals,trials,rate\n");
    for e in evals {
        for (seed, g, t) in &e.per_seed {
            let rate = if *t == 0 { 0.0 } else { *g as f64 / *t as f64 };
            let _ = writeln!(csv, "{},{seed},{g},{t},{rate:.6}", csv_field(&e.stage));
        }
    }
    csv
}

/// Builds the pooled report of the seeds' runs under `parent` and writes it there (each file to
/// a temporary name, then renamed).
pub fn write(parent: &Path) -> Result<PooledWritten, String> {
    let runs = load(parent)?;
    let seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    let (evals, comps) = (evaluations(&runs), comparisons(&runs));
    let name = runs[0].report.curriculum.name.clone();
    let json = serde_json::to_string_pretty(&PooledJson {
        curriculum: &name,
        seeds: seeds.clone(),
        bootstrap_resamples: BOOTSTRAP_REPS,
        evaluations: &evals,
        comparisons: &comps,
    })
    .expect("serialises");
    let files = [
        (Path::new(TABLES).join("per_seed.csv"), per_seed_csv(&evals)),
        (PathBuf::from(REPORT_JSON), json + "\n"),
        (
            PathBuf::from(REPORT),
            markdown(&name, &seeds, &evals, &comps),
        ),
    ];
    let mut written = Vec::new();
    for (rel, text) in files {
        let path = parent.join(&rel);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        write_atomic(&path, text.as_bytes())?;
        written.push(rel);
    }
    Ok(PooledWritten {
        seeds: seeds.len(),
        files: written,
    })
}
