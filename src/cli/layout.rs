//! `engine layout`: print the observation and action layout a policy is bound to.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use crate::config::Scenario;

/// The arguments of `engine layout`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Without a scenario, the paper's layout (59 observations, 12 residuals on the gait prior); with
one, that scenario's: its `task.observation_extras` after the 59 values, and its prior's command
outputs after the 12 residuals.

Examples:
  engine layout
  engine layout scenarios/walk_prior/full_region.ron")]
pub struct Args {
    /// A scenario whose layout to print.
    scenario: Option<PathBuf>,
}

/// Prints the layout of the scenario of `args`, or the paper's.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let layout = match args.scenario {
        Some(path) => Some(Scenario::load(&path)?.policy_layout()),
        None => None,
    };
    table(layout.as_ref())
}

/// Prints `layout` (the paper's when `None`) as a table of indices, names, units and frames.
fn table(layout: Option<&crate::task::layout::PolicyLayout>) -> Result<ExitCode, Failure> {
    use crate::task::layout::{ACTIONS, OBSERVATION_LEN, observation_ranges};
    let mut out = io::stdout().lock();
    match layout {
        Some(l) => writeln!(
            out,
            "observation: {} values (paper Table I, then {} extra)",
            l.observation_len(),
            l.observation_len() - OBSERVATION_LEN
        )?,
        None => writeln!(out, "observation: {OBSERVATION_LEN} values (paper Table I)")?,
    }
    writeln!(
        out,
        "  {:<8} {:<33} {:<20} {:<24} group",
        "index", "name", "units", "frame"
    )?;
    for (p, r) in observation_ranges() {
        let idx = if r.len() == 1 {
            format!("{}", r.start)
        } else {
            format!("{}..{}", r.start, r.end)
        };
        writeln!(
            out,
            "  {idx:<8} {:<33} {:<20} {:<24} {}",
            p.name, p.units, p.frame, p.group
        )?;
    }
    let Some(l) = layout else {
        writeln!(
            out,
            "\nactions: {} values in [-1, 1], residuals of the leg joint targets",
            ACTIONS.len()
        )?;
        for (i, a) in ACTIONS.iter().enumerate() {
            writeln!(out, "  {i:<8} {a}")?;
        }
        return Ok(ExitCode::SUCCESS);
    };
    for (name, r, units) in l.extra_ranges() {
        let idx = format!("{}..{}", r.start, r.end);
        writeln!(out, "  {idx:<8} {name:<33} {units:<20} {:<24} extra", "-")?;
    }
    let prior = match &l.actions.prior {
        crate::control::Prior::Gait => "on the gait prior (Eq. 2)",
        crate::control::Prior::Walk(_) => {
            "on the walking-skill prior; the last 3 scale the chase rules' walking command"
        }
    };
    writeln!(
        out,
        "\nactions: {} values in [-1, 1], residuals of the leg joint targets {prior}",
        l.action_len()
    )?;
    for (i, a) in l.action_names().iter().enumerate() {
        writeln!(out, "  {i:<8} {a}")?;
    }
    Ok(ExitCode::SUCCESS)
}
