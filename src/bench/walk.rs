//! `engine bench walk`: the baseline's walking skill on random commands (uniform over the gains'
//! ranges, seeded), each held from standing: the speed-tracking error after the first seconds,
//! and the falls.

use rand::RngExt;

use crate::config::Scenario;
use crate::rng;
use crate::robot::Robot;
use crate::walk::{Segment, Tracking, WalkCommand, WalkGains};

/// How `engine bench walk` walks.
#[derive(Clone, Copy, Debug)]
pub struct WalkSetup {
    /// Commands.
    pub commands: usize,
    /// Seconds each command is held.
    pub seconds: f64,
    /// Seconds at the start left out of the tracking error.
    pub settle: f64,
    /// Seed of the command draws.
    pub seed: u64,
}

/// What the walks gave, over all commands.
#[derive(Clone, Copy, Debug, Default)]
pub struct WalkFigure {
    /// Walks that fell.
    pub falls: usize,
    /// Walks that stayed up.
    pub up: usize,
    /// Mean speed error |v - v_cmd| over the walks that stayed up, m/s (0 when none did).
    pub speed_error: f64,
    /// Mean yaw-rate error over the walks that stayed up, rad/s (0 when none did).
    pub yaw_rate_error: f64,
}

/// Walks `setup.commands` random commands, one after the other, each from standing; `each` sees
/// every command with its number and tracking as soon as it is walked (an error from it stops the
/// bench).
pub fn walk<E>(
    scenario: &Scenario,
    robot: &Robot,
    gains: &WalkGains,
    setup: WalkSetup,
    mut each: impl FnMut(usize, WalkCommand, &Tracking) -> Result<(), E>,
) -> Result<WalkFigure, E> {
    let WalkSetup {
        commands,
        seconds,
        settle,
        seed,
    } = setup;
    let mut rng = rng::stream(seed, "walk_commands");
    let r = &gains.ranges;
    let mut draw = |(lo, hi): (f64, f64)| {
        if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        }
    };
    let (mut falls, mut ev, mut ew, mut n_up) = (0, 0.0, 0.0, 0);
    for k in 0..commands {
        let command = WalkCommand {
            vx: draw(r.vx),
            vy: draw(r.vy),
            yaw_rate: draw(r.yaw_rate),
        };
        let w = crate::walk::walk(scenario, robot, gains, &[Segment { command, seconds }]);
        let t = Tracking::of(&w, command, settle);
        each(k, command, &t)?;
        if t.fell {
            falls += 1;
        } else {
            n_up += 1;
            ev += (t.speed.0 - command.vx).hypot(t.speed.1 - command.vy);
            ew += (t.yaw_rate - command.yaw_rate).abs();
        }
    }
    let mean = |sum: f64| if n_up > 0 { sum / n_up as f64 } else { 0.0 };
    Ok(WalkFigure {
        falls,
        up: n_up,
        speed_error: mean(ev),
        yaw_rate_error: mean(ew),
    })
}
