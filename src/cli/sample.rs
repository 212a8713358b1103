//! `engine sample`: draw ball positions from a scenario's distribution.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;

use super::failure::Failure;
use crate::config::Scenario;
use crate::rng;

/// The arguments of `engine sample`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Without --seed the scenario's protocol seed is used, so the points are exactly the positions an
evaluation of the scenario uses. A frozen dataset gives its points in order; --seed draws the
dataset anew from that seed.

Examples:
  engine sample scenarios/eval_200.ron --format csv
  engine sample scenarios/near_ball.ron -n 5 --seed 3 --format json")]
pub struct Args {
    /// The scenario file.
    scenario: PathBuf,
    /// Seed of the draw (default: the scenario's protocol seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Number of points (default: the evaluation's trial count, or the size of a fixed set,
    /// or 20).
    #[arg(short = 'n', long = "count")]
    count: Option<usize>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
}

/// Output format of `engine sample`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated, with a header row `x,y,<partition>...`.
    Csv,
    /// A JSON array of `{"x", "y", "cells": {partition: cell}}`.
    Json,
}

/// Draws the points, writes them to standard output and the counts per cell to standard error.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        scenario: path,
        seed,
        count,
        format,
    } = args;
    let scenario = Scenario::load(&path)?;
    let spec = scenario.spec();
    let seed = seed.unwrap_or_else(|| spec.protocol.seed());
    let mut sampler = if seed == spec.protocol.seed() {
        scenario.sampler()
    } else {
        spec.ball
            .with_frozen_seed(seed)
            .resolve(&scenario.sampling_context())
            .map_err(|p| {
                Failure::Usage(format!(
                    "{}: with --seed {seed}: {}",
                    path.display(),
                    p.kind
                ))
            })?
    };
    let n = count
        .or_else(|| scenario.evaluation_trials())
        .or_else(|| spec.ball.finite_set_len())
        .unwrap_or(20);
    let mut r = rng::stream(seed, rng::BALL_STREAM);

    // Rows are written as they are drawn, so a large `-n` needs no memory.
    let partitions = scenario.partitions();
    let mut out = io::BufWriter::new(io::stdout().lock());
    let mut counts: Vec<Vec<usize>> = partitions
        .iter()
        .map(|p| vec![0; p.cells().len()])
        .collect();
    match format {
        Format::Csv => {
            let header: Vec<&str> = ["x", "y"]
                .into_iter()
                .chain(partitions.iter().map(|p| p.name()))
                .collect();
            writeln!(out, "{}", header.join(","))?;
        }
        Format::Json => write!(out, "[")?,
    }
    for i in 0..n {
        let p = sampler
            .sample(&mut r)
            .map_err(|e| Failure::Usage(e.to_string()))?;
        let cells: Vec<&str> = partitions
            .iter()
            .zip(&mut counts)
            .map(|(part, count)| {
                let c = part.cell_of(p);
                count[c] += 1;
                part.cells()[c].name.as_str()
            })
            .collect();
        match format {
            Format::Csv => writeln!(out, "{:.6},{:.6},{}", p.x, p.y, cells.join(","))?,
            Format::Json => {
                let named: serde_json::Map<String, serde_json::Value> = partitions
                    .iter()
                    .zip(&cells)
                    .map(|(part, c)| (part.name().to_owned(), (*c).into()))
                    .collect();
                let row = serde_json::json!({ "x": p.x, "y": p.y, "cells": named });
                write!(out, "{}\n  {row}", if i == 0 { "" } else { "," })?;
            }
        }
    }
    if format == Format::Json {
        writeln!(out, "{}]", if n == 0 { "" } else { "\n" })?;
    }
    out.flush()?;

    let mut err = io::stderr().lock();
    writeln!(
        err,
        "{n} points, seed {seed}, scenario `{}`",
        scenario.name()
    )?;
    for (part, count) in partitions.iter().zip(&counts) {
        writeln!(err, "partition `{}`:", part.name())?;
        for (cell, k) in part.cells().iter().zip(count) {
            writeln!(err, "  {:<16} {k:>6}", cell.name)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
