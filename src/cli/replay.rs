//! `engine replay`: play one trial of an evaluation scenario again and draw it.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;

use super::failure::Failure;
use super::num;
use super::player::Player;

/// The arguments of `engine replay`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The trial is played exactly as `engine eval` plays it (same start, same controller, same time
limit), so its row, printed to standard output in the form of `engine eval --out`, equals the
eval row of that trial. The format is the extension of --out (.gif, .svg, .png or .json, in
any case); another extension, or one --format contradicts, is refused (exit status 2). An --out
without an extension takes --format, or gif.

Examples:
  engine replay scenarios/eval_200.ron --policy policies/walk_prior.bin --trial 3 --out trial3.gif
  engine replay scenarios/fixed_positions.ron --baseline --trial 0 --out p1.svg
  engine replay scenarios/eval_200.ron --policy policies/walk_prior.bin --trial 3 --out t3.json")]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The evaluation scenario.
    scenario: PathBuf,
    /// Who plays.
    #[command(flatten)]
    player: Player,
    /// The trial (its index in `engine eval`'s rows, from 0).
    #[arg(long)]
    trial: usize,
    /// Seconds for the trial (default: the scenario's limit; 80 s for the baseline).
    #[arg(long, value_parser = num::positive)]
    time_limit: Option<f64>,
    /// The file to write.
    #[arg(long)]
    out: PathBuf,
    /// What to write (default: from the extension of --out; gif without one).
    #[arg(long, value_enum)]
    format: Option<ReplayFormat>,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// What `engine replay` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReplayFormat {
    /// An animated GIF, in real time.
    Gif,
    /// A filmstrip of key frames as SVG.
    Svg,
    /// A filmstrip of key frames as PNG.
    Png,
    /// The per-step trajectory.
    Json,
}

/// Plays the trial of `args`, writes it to `--out` and prints its eval row.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        scenario,
        player,
        trial,
        time_limit,
        out,
        format,
        robot,
    } = args;
    let format = format_of(&out, format)?;
    if let crate::config::ConfigFile::Locomotion(task) = crate::config::ConfigFile::load(&scenario)?
    {
        return locomotion(&task, &player, (trial, time_limit), &out, format, &robot);
    }
    let (scenario, robot, controller, time_limit) =
        player.load_evaluation(&scenario, &robot, time_limit)?;
    let clock = std::time::Instant::now();
    let t = crate::replay::record(&scenario, &robot, &controller, time_limit, trial)
        .map_err(Failure::Usage)?;
    let played_s = clock.elapsed().as_secs_f64();
    let (bytes, what) = draw(&t, format)?;
    crate::run_folder::write_atomic(&out, &bytes).map_err(Failure::Failed)?;
    let row = crate::report::text::rows_csv(&scenario, std::slice::from_ref(&t.row));
    let printed = io::stdout().lock().write_all(row.as_bytes());
    report_written(&t, &out, (bytes.len(), &what), (played_s, clock));
    printed?;
    Ok(ExitCode::SUCCESS)
}

/// Plays episode `trial` of the locomotion task `task` with the policy of `player`, writes it to
/// `out` and prints how it ended.
fn locomotion(
    task: &crate::config::locomotion::Locomotion,
    player: &Player,
    (trial, time_limit): (usize, Option<f64>),
    out: &Path,
    format: ReplayFormat,
    robot: &Path,
) -> Result<ExitCode, Failure> {
    let Some(policy) = player.policy() else {
        return Err(Failure::Usage(
            "a locomotion episode is played by a policy: give --policy".into(),
        ));
    };
    let robot = crate::robot::Robot::load(robot)?;
    let (skill, _) = crate::locomotion::Skill::load(policy).map_err(Failure::Usage)?;
    let clock = std::time::Instant::now();
    let t = crate::locomotion::replay::record(task, &skill, &robot, trial, time_limit)
        .map_err(Failure::Usage)?;
    let played_s = clock.elapsed().as_secs_f64();
    let (bytes, what) = draw(&t, format)?;
    crate::run_folder::write_atomic(out, &bytes).map_err(Failure::Failed)?;
    let pushes = t.steps.iter().filter(|s| s.push.is_some()).count();
    let printed = writeln!(
        io::stdout().lock(),
        "episode {trial}: {} at {:.2} s, {pushes} pushes",
        t.row.outcome.name(),
        t.row.time_s
    );
    report_written(&t, out, (bytes.len(), &what), (played_s, clock));
    printed?;
    Ok(ExitCode::SUCCESS)
}

/// Says on standard error what was written and how long it took.
fn report_written(
    t: &crate::replay::Trajectory,
    out: &Path,
    (size, what): (usize, &str),
    (played_s, clock): (f64, std::time::Instant),
) {
    eprintln!(
        "trial {}: {} at {:.2} s; wrote {} ({what}, {:.1} KB): played in {played_s:.1} s, \
         {:.1} s in all",
        t.row.index,
        t.row.outcome.name(),
        t.row.time_s,
        out.display(),
        size as f64 / 1024.0,
        clock.elapsed().as_secs_f64()
    );
}

/// `t` in `format`, and what that holds (steps or frames).
fn draw(t: &crate::replay::Trajectory, format: ReplayFormat) -> Result<(Vec<u8>, String), Failure> {
    Ok(match format {
        ReplayFormat::Json => (t.to_json().into_bytes(), format!("{} steps", t.steps.len())),
        ReplayFormat::Gif => {
            let (bytes, frames) = crate::replay::render::gif(t).map_err(Failure::Failed)?;
            (bytes, format!("{frames} frames"))
        }
        ReplayFormat::Svg | ReplayFormat::Png => {
            let strip = crate::replay::render::filmstrip(t).map_err(Failure::Failed)?;
            let frames = t.key_times(crate::replay::render::STRIP_FRAMES).len();
            if format == ReplayFormat::Svg {
                (strip.svg.into_bytes(), format!("{frames} key frames"))
            } else {
                (strip.png, format!("{frames} key frames"))
            }
        }
    })
}

/// The format the extension of `out` names (any case), which `--format`, if given, must agree
/// with; without an extension, `--format` or a GIF.
fn format_of(out: &Path, format: Option<ReplayFormat>) -> Result<ReplayFormat, Failure> {
    let name = |f: ReplayFormat| f.to_possible_value().map(|v| v.get_name().to_owned());
    let Some(ext) = out.extension() else {
        return Ok(format.unwrap_or(ReplayFormat::Gif));
    };
    let ext = ext.to_string_lossy();
    let named = ReplayFormat::from_str(&ext, true).map_err(|_| {
        Failure::Usage(format!(
            "--out {}: `.{ext}` is not a format a replay writes (.gif, .svg, .png or .json)",
            out.display()
        ))
    })?;
    match format {
        Some(f) if f != named => Err(Failure::Usage(format!(
            "--out {}: its extension says {}, --format says {}",
            out.display(),
            name(named).unwrap_or_default(),
            name(f).unwrap_or_default()
        ))),
        _ => Ok(named),
    }
}
