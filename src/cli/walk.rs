//! `engine walk`: walk the robot alone on command with the baseline's walking skill, or with a
//! learned one (`--skill`).

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;
use super::num;
use crate::config::Scenario;

/// The arguments of `engine walk`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The robot starts standing at the scenario's start pose (with --skill: at the origin facing +x),
holds the command for --seconds, then stands for --stand seconds. The hand-written walker clamps
the command to the ranges of its gains file; a command outside them (or outside the range a
--skill was trained on) is reported on standard error. Exit status 1 if the robot fell.

Examples:
  engine walk --vx 0.3 --yaw-rate 0.2 --seconds 10
  engine walk --vy -0.2 --seconds 5 --every 0.5
  engine walk --skill policies/walk_skill.bin --vx 1.0 --seconds 8")]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Forward speed, m/s.
    #[arg(long, default_value_t = 0.0, value_parser = num::finite)]
    vx: f64,
    /// Lateral speed (to the left), m/s.
    #[arg(long, default_value_t = 0.0, value_parser = num::finite)]
    vy: f64,
    /// Yaw rate (counter-clockwise), rad/s.
    #[arg(long, default_value_t = 0.0, value_parser = num::finite)]
    yaw_rate: f64,
    /// Seconds the command is held.
    #[arg(long, default_value_t = 10.0, value_parser = num::non_negative)]
    seconds: f64,
    /// Seconds of standing after the command.
    #[arg(long, default_value_t = 0.0, value_parser = num::non_negative)]
    stand: f64,
    /// Seconds between printed samples of the path.
    #[arg(long, default_value_t = 1.0, value_parser = num::positive)]
    every: f64,
    /// A learned walking skill (a checkpoint or policy file of a locomotion task) instead of
    /// the hand-written walker.
    #[arg(long)]
    skill: Option<PathBuf>,
    /// The walking skill and where it walks.
    #[command(flatten)]
    world: WalkWorld,
}

/// The walking skill and the world it walks in (`engine walk`, `engine bench walk`).
#[derive(Debug, clap::Args)]
pub struct WalkWorld {
    /// The walking skill's gains.
    #[arg(long, default_value = "assets/walking/r1_walk.ron")]
    gains: PathBuf,
    /// The scenario giving the field, the physics and the robot's start.
    #[arg(long, default_value = "scenarios/fixed_positions.ron")]
    scenario: PathBuf,
    /// The robot's drive file.
    #[arg(long, default_value = "assets/robots/r1/r1.ron")]
    robot: PathBuf,
}

impl WalkWorld {
    /// Loads the scenario, the robot and the walking skill's gains.
    pub fn load(&self) -> Result<(Scenario, crate::robot::Robot, crate::walk::WalkGains), Failure> {
        Ok((
            Scenario::load(&self.scenario)?,
            crate::robot::Robot::load(&self.robot)?,
            crate::walk::WalkGains::load(&self.gains)?,
        ))
    }
}

/// Walks the command of `args`, then stands; prints the path and whether the robot stayed up
/// (exit status 1 if it fell).
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        vx,
        vy,
        yaw_rate,
        seconds,
        stand,
        every,
        skill,
        world,
    } = args;
    use crate::walk::{Segment, WalkCommand};
    let command = WalkCommand { vx, vy, yaw_rate };
    let segments = [
        Segment { command, seconds },
        Segment {
            command: WalkCommand::STAND,
            seconds: stand,
        },
    ];
    let w = match skill {
        Some(p) => {
            let robot = crate::robot::Robot::load(&world.robot)?;
            let (skill, trained) = crate::locomotion::Skill::load(&p).map_err(Failure::Usage)?;
            if let Some(c) = trained {
                let r = |b: crate::config::num::Bounds| (b.lo(), b.hi());
                let ranges = [r(c.vx_m_s), r(c.vy_m_s), r(c.yaw_rate_rad_s)];
                report_outside(command, ranges, "the range the skill was trained on");
            }
            crate::locomotion::skill::walk(&skill, &robot, &segments)
        }
        None => {
            let (scenario, robot, gains) = world.load()?;
            let r = &gains.ranges;
            report_outside(
                command,
                [r.vx, r.vy, r.yaw_rate],
                "the walker's range, where it clamps",
            );
            crate::walk::walk(&scenario, &robot, &gains, &segments)
        }
    };
    print_walk(&w, seconds, stand, every)
}

/// Says on standard error which parts of `command` lie outside `ranges` ((vx, vy, yaw rate)
/// bounds), and where: `what`.
fn report_outside(command: crate::walk::WalkCommand, ranges: [(f64, f64); 3], what: &str) {
    let parts = [
        ("--vx", command.vx),
        ("--vy", command.vy),
        ("--yaw-rate", command.yaw_rate),
    ];
    for ((flag, v), (lo, hi)) in parts.into_iter().zip(ranges) {
        if v < lo - 1e-9 || v > hi + 1e-9 {
            eprintln!("note: {flag} {v} lies outside {what} ({lo}, {hi})");
        }
    }
}

/// Prints the path of `w` every `every` seconds, what it walked, and whether it stayed up.
fn print_walk(
    w: &crate::walk::Walk,
    seconds: f64,
    stand: f64,
    every: f64,
) -> Result<ExitCode, Failure> {
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{:>6} {:>8} {:>8} {:>9} {:>8} {:>8}",
        "t (s)", "x (m)", "y (m)", "yaw (°)", "height", "tilt (°)"
    )?;
    let total = seconds + stand;
    let end = w.end();
    // Sample times k·every up to the end (the physics step is an f32, so allow its rounding).
    for t in (0..)
        .map(|k| f64::from(k) * every)
        .take_while(|t| *t <= end.t + 1e-6)
    {
        let s = w.at(t);
        writeln!(
            out,
            "{:>6.2} {:>8.3} {:>8.3} {:>9.1} {:>8.3} {:>8.1}",
            s.t,
            s.x,
            s.y,
            s.yaw.to_degrees(),
            s.height,
            s.tilt.to_degrees()
        )?;
    }
    let start = w.path[0];
    let (dx, dy) = (end.x - start.x, end.y - start.y);
    let held = w.at(seconds);
    let (hx, hy) = (held.x - start.x, held.y - start.y);
    let c = start.yaw.cos();
    let s = start.yaw.sin();
    writeln!(
        out,
        "walked {:.2} m ({:+.2} m ahead, {:+.2} m left), turned {:+.1}°; mean over the command: {:+.2} m/s ahead, {:+.2} m/s left, {:+.2} rad/s",
        dx.hypot(dy),
        c * dx + s * dy,
        -s * dx + c * dy,
        (end.yaw - start.yaw).to_degrees(),
        (c * hx + s * hy) / held.t.max(1e-9),
        (-s * hx + c * hy) / held.t.max(1e-9),
        (held.yaw - start.yaw) / held.t.max(1e-9),
    )?;
    Ok(match w.fell_at {
        Some(t) => {
            writeln!(out, "fell after {t:.2} s of {total:.2} s")?;
            ExitCode::from(1)
        }
        None => {
            writeln!(out, "stayed up for {total:.2} s")?;
            ExitCode::SUCCESS
        }
    })
}
