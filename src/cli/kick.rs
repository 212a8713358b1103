//! `engine bench kick`: parses the kick benchmark's flags, runs it ([`crate::bench::kick`]) and
//! prints one line per kick (with `--each`), the summary, and the rows to `--out` as CSV.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use super::num;
use super::player::Player;
use crate::bench::kick::{FALL_WINDOW_S, Kick, KickSetup, KickSummary};

/// The arguments of `engine bench kick`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct KickArgs {
    /// The scenario whose world, task and ball distribution the kicks use (either protocol).
    scenario: PathBuf,
    /// Who kicks.
    #[command(flatten)]
    player: Player,
    /// Kicks.
    #[arg(long, default_value_t = 200, value_parser = num::count::<usize>)]
    kicks: usize,
    /// Seed of the ball positions and the start errors.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Start this far behind the behind-ball point, metres (0: on it; further back the robot
    /// walks up to it first, as in an episode).
    #[arg(long, default_value_t = 0.0, value_parser = num::non_negative)]
    back: f64,
    /// Largest sideways error of the robot's start from the behind-ball point, metres.
    #[arg(long, default_value_t = 0.05, value_parser = num::non_negative)]
    lateral: f64,
    /// Largest error of the start along the line through the ball, metres.
    #[arg(long, default_value_t = 0.1, value_parser = num::non_negative)]
    along: f64,
    /// Largest heading error of the start, degrees.
    #[arg(long, default_value_t = 5.0, value_parser = num::non_negative)]
    heading: f64,
    /// Seconds a kick may take to touch the ball.
    #[arg(long, default_value_t = 10.0, value_parser = num::positive)]
    deadline: f64,
    /// Most seconds the ball is followed after the touch (at least 2): until it rests, scores,
    /// leaves the field or is touched again (a ball kicked at 2.5 m/s takes 10 s or more to
    /// rest).
    #[arg(long, default_value_t = 15.0, value_parser = num::positive)]
    follow: f64,
    /// Kicks side by side per wave, each wave in a fresh world.
    #[arg(long, default_value_t = 50, value_parser = num::count::<usize>)]
    envs: usize,
    /// Threads the waves are shared over (results do not depend on it).
    #[arg(long, default_value_t = 2, value_parser = num::count::<usize>)]
    threads: usize,
    /// Print one line per kick as well.
    #[arg(long)]
    each: bool,
    /// Write one CSV row per kick here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

/// Runs the kicks of `a` and prints their figures.
pub fn exec(a: KickArgs) -> Result<ExitCode, Failure> {
    let (scenario, robot, controller) = a.player.load_with(&a.scenario, &a.robot)?;
    let setup = KickSetup {
        kicks: a.kicks,
        seed: a.seed,
        spread: crate::task::KickStartSpread {
            back_m: a.back,
            lateral_m: a.lateral,
            along_m: a.along,
            heading_deg: a.heading,
        },
        deadline_s: a.deadline,
        follow_s: a.follow,
        envs: a.envs,
        threads: a.threads,
    };
    let starts = crate::bench::kick::draw_starts(&scenario, &setup).map_err(Failure::Usage)?;
    let start = std::time::Instant::now();
    let kicks = crate::bench::kick::kicks(&scenario, &robot, &controller, &setup, &starts)
        .map_err(Failure::Failed)?;
    let wall = start.elapsed().as_secs_f64();
    if let Some(path) = &a.out {
        crate::run_folder::write_atomic(path, csv(&kicks).as_bytes()).map_err(Failure::Failed)?;
    }
    let mut out = io::stdout().lock();
    if a.each {
        out.write_all(csv(&kicks).as_bytes())?;
    }
    let s = KickSummary::of(&kicks);
    let n = s.kicks.max(1) as f64;
    let t = s.touched.max(1) as f64;
    writeln!(
        out,
        "kicks: {} from {} m behind the behind-ball point of balls drawn from `{}` (seed {}; start \
         errors ±{} m sideways, ±{} m along, ±{}°), played by {}",
        s.kicks,
        a.back,
        scenario.spec().name,
        a.seed,
        a.lateral,
        a.along,
        a.heading,
        a.player.describe()
    )?;
    writeln!(
        out,
        "touched       {:>4} ({:.1} %), {:.2} s to the touch on average",
        s.touched,
        100.0 * s.touched as f64 / n,
        s.touch_s
    )?;
    writeln!(
        out,
        "ball speed    {:.2} m/s mean, {:.2} median (top speed within 0.5 s of the touch)",
        s.speed.0, s.speed.1
    )?;
    writeln!(
        out,
        "direction     {:.1}° mean, {:.1}° median |error| against the line to the goal centre",
        s.direction_deg.0, s.direction_deg.1
    )?;
    writeln!(
        out,
        "on target     {:>4} ({:.1} % of touches): the ball's line enters the goal mouth",
        s.on_target,
        100.0 * s.on_target as f64 / t
    )?;
    writeln!(
        out,
        "distance      {:.2} m mean, touch to last seen",
        s.distance_m
    )?;
    writeln!(
        out,
        "goals         {:>4} ({:.1} %)",
        s.goals,
        100.0 * s.goals as f64 / n
    )?;
    writeln!(
        out,
        "falls         {:>4} within {FALL_WINDOW_S} s of the touch ({:.1} % of touches), {} before a touch",
        s.falls_after,
        100.0 * s.falls_after as f64 / t,
        s.falls_before
    )?;
    writeln!(out, "wall clock    {wall:.1} s")?;
    Ok(ExitCode::SUCCESS)
}

/// The kicks as CSV, a header then one row each.
fn csv(kicks: &[Kick]) -> String {
    let opt = |v: Option<f64>, digits: usize| v.map_or(String::new(), |v| format!("{v:.digits$}"));
    let mut s = String::from(
        "index,x,y,touch_s,speed_m_s,direction_error_deg,on_target,distance_m,goal,fell_after_s,fell_before\n",
    );
    for k in kicks {
        s.push_str(&format!(
            "{},{:.6},{:.6},{},{:.3},{},{},{:.3},{},{},{}\n",
            k.index,
            k.x,
            k.y,
            opt(k.touch_s, 2),
            k.speed_m_s,
            opt(k.direction_error_deg, 2),
            k.on_target,
            k.distance_m,
            k.goal,
            opt(k.fell_after_s, 2),
            k.fell_before
        ));
    }
    s
}
