//! `engine bench walk`: a walking skill (the hand-written walker, or a learned locomotion policy)
//! on random commands, each held from standing (or, with a lead-in, from walking another random
//! command) for some seconds, 64 at a time: per command the speed and yaw rate reached after the
//! first seconds, the distance covered and whether it fell; per command family the mean errors
//! and the falls. Pushes, when asked for, kick the base's horizontal velocity at fixed intervals
//! in seeded random directions.

use rand::RngExt;

use crate::config::locomotion::{CommandSpec, Pushes};
use crate::config::num::{Bounds, Positive, Share};
use crate::locomotion::{LocoEnv, Skill};
use crate::rng;
use crate::robot::Robot;

/// How `engine bench walk` walks.
#[derive(Clone, Debug)]
pub struct WalkSetup {
    /// Commands.
    pub commands: usize,
    /// Seconds each command is held.
    pub seconds: f64,
    /// Seconds at the start left out of the tracking figures.
    pub settle: f64,
    /// Seed of the command draws and the pushes.
    pub seed: u64,
    /// The ranges (vx, vy, yaw rate) commands are drawn from, uniformly.
    pub ranges: [Bounds; 3],
    /// Share of commands that are a stand.
    pub stand_share: f64,
    /// Pushes (one speed: `speed_m_s.lo`).
    pub pushes: Option<Pushes>,
    /// A lead-in before each command: seconds of another random command (no stands), drawn
    /// uniformly from these ranges, so that the command starts from walking, as a shooter's
    /// commands do.
    pub lead_in: Option<(f64, [Bounds; 3])>,
}

/// A command's kind, by its largest component relative to a walking skill's usual reach
/// (0.5 m/s, 0.5 m/s, 1 rad/s): forward, backward, side, turn in place when the others are
/// under a fifth of it; a stand when all are zero; mixed otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub enum Family {
    /// vx > 0 dominates.
    Forward,
    /// vx < 0 dominates.
    Backward,
    /// vy dominates.
    Side,
    /// The yaw rate dominates.
    Turn,
    /// No motion.
    Stand,
    /// Two or more components.
    Mixed,
}

impl Family {
    /// The family of `c` (vx, vy, yaw rate).
    pub fn of(c: [f32; 3]) -> Family {
        let n = [c[0].abs() / 0.5, c[1].abs() / 0.5, c[2].abs()];
        let big = n.iter().copied().fold(0.0, f32::max);
        if big == 0.0 {
            return Family::Stand;
        }
        let k = n.iter().position(|&v| v == big).expect("a largest");
        if n.iter().enumerate().any(|(j, &v)| j != k && v > big / 5.0) {
            return Family::Mixed;
        }
        match k {
            0 if c[0] > 0.0 => Family::Forward,
            0 => Family::Backward,
            1 => Family::Side,
            _ => Family::Turn,
        }
    }

    /// Every family, in printing order.
    pub const ALL: [Family; 6] = [
        Family::Forward,
        Family::Backward,
        Family::Side,
        Family::Turn,
        Family::Stand,
        Family::Mixed,
    ];
}

/// What one command's walk gave.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Trial {
    /// The command (vx, vy, yaw rate).
    pub command: [f32; 3],
    /// Its family.
    pub family: Family,
    /// When it fell, seconds after the command began (negative: during the lead-in); `None` if
    /// it stayed up.
    pub fell_at: Option<f64>,
    /// Mean forward and leftward speed after the settling time (heading frame), m/s.
    pub speed: (f64, f64),
    /// Mean yaw rate after the settling time, rad/s.
    pub yaw_rate: f64,
    /// Straight-line distance from the start to where it ended, metres.
    pub distance: f64,
    /// How far it went along its start heading, metres.
    pub ahead: f64,
    /// How far it turned, radians (unwrapped).
    pub turned: f64,
}

impl Trial {
    /// |v - v_cmd| over (vx, vy), m/s.
    pub fn speed_error(&self) -> f64 {
        (self.speed.0 - f64::from(self.command[0])).hypot(self.speed.1 - f64::from(self.command[1]))
    }

    /// |ω - ω_cmd|, rad/s.
    pub fn yaw_rate_error(&self) -> f64 {
        (self.yaw_rate - f64::from(self.command[2])).abs()
    }
}

/// The commands of `setup`, drawn from the seed's `walk_commands` stream.
pub fn draw_commands(setup: &WalkSetup) -> Vec<[f32; 3]> {
    let mut rng = rng::stream(setup.seed, "walk_commands");
    (0..setup.commands)
        .map(|_| {
            let stand = rng.random::<f64>() < setup.stand_share;
            let c = draw_in(&mut rng, &setup.ranges);
            if stand { [0.0; 3] } else { c }
        })
        .collect()
}

/// The lead-in commands of `setup` (none without a lead-in), one per command, drawn from the
/// seed's `walk_lead_in` stream.
pub fn draw_lead_ins(setup: &WalkSetup) -> Vec<[f32; 3]> {
    let Some((_, ranges)) = setup.lead_in else {
        return Vec::new();
    };
    let mut rng = rng::stream(setup.seed, "walk_lead_in");
    (0..setup.commands)
        .map(|_| draw_in(&mut rng, &ranges))
        .collect()
}

/// A command (vx, vy, yaw rate) uniform in `ranges`.
fn draw_in(rng: &mut impl rand::Rng, ranges: &[Bounds; 3]) -> [f32; 3] {
    ranges.map(|b| rng.random_range(b.lo()..=b.hi()) as f32)
}

/// Walks `commands` with `skill`, each from standing for `setup.seconds` (after its lead-in,
/// `lead_ins[k]` held for the lead-in's seconds, where there is one), in waves of 64 on
/// `threads` threads; the trials come back in command order whatever the threads.
pub fn walk(
    skill: &Skill,
    robot: &Robot,
    setup: &WalkSetup,
    commands: &[[f32; 3]],
    lead_ins: &[[f32; 3]],
    threads: usize,
) -> Vec<Trial> {
    const WAVE: usize = 64;
    let waves: Vec<(usize, &[[f32; 3]], &[[f32; 3]])> = commands
        .chunks(WAVE)
        .enumerate()
        .map(|(w, c)| {
            let lead = lead_ins.get(w * WAVE..(w * WAVE + c.len())).unwrap_or(&[]);
            (w * WAVE, c, lead)
        })
        .collect();
    let threads = threads.clamp(1, waves.len().max(1));
    let mut out: Vec<Option<Trial>> = vec![None; commands.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let mine: Vec<(usize, &[[f32; 3]], &[[f32; 3]])> =
                    waves.iter().copied().skip(t).step_by(threads).collect();
                scope.spawn(move || {
                    mine.into_iter()
                        .map(|(first, c, lead)| (first, wave(skill, robot, setup, first, c, lead)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (first, trials) in h.join().expect("a walking thread") {
                for (k, t) in trials.into_iter().enumerate() {
                    out[first + k] = Some(t);
                }
            }
        }
    });
    out.into_iter()
        .map(|t| t.expect("every command walked"))
        .collect()
}

/// One wave: `commands` side by side (each after its lead-in, if any), trial `first + k` pushed
/// from its own stream.
fn wave(
    skill: &Skill,
    robot: &Robot,
    setup: &WalkSetup,
    first: usize,
    commands: &[[f32; 3]],
    lead_ins: &[[f32; 3]],
) -> Vec<Trial> {
    let n = commands.len();
    let layout = skill.layout();
    let lead_s = setup.lead_in.map_or(0.0, |l| l.0);
    let settings = crate::locomotion::skill::settings(
        CommandSpec {
            vx_m_s: setup.ranges[0],
            vy_m_s: setup.ranges[1],
            yaw_rate_rad_s: setup.ranges[2],
            stand_share: Share::new(setup.stand_share).expect("a share"),
            resample_s: Positive::new(1e6).expect("positive"),
        },
        setup.pushes.clone(),
        lead_s + setup.seconds + 1.0,
        setup.seed,
    );
    let task = crate::config::locomotion::Locomotion::from_layout("bench_walk", &layout, settings);
    let mut env = LocoEnv::new(&task, robot, n);
    env.script_commands();
    let mut rngs: Vec<_> = (0..n)
        .map(|k| rng::env_stream(setup.seed, "walk_pushes", first + k))
        .collect();
    env.reset_all(&mut rngs);
    let decision_s = task.spec().physics.dt_s.get() * layout.decision_period.get() as f64;
    let lead = if lead_ins.is_empty() {
        0
    } else {
        (lead_s / decision_s).round() as usize
    };
    let decisions = (setup.seconds / decision_s).round() as usize;
    let settle = (setup.settle / decision_s).round() as usize;
    let mut paths = vec![Vec::with_capacity(decisions + 1); n];
    let mut fell_at: Vec<Option<f64>> = vec![None; n];
    let obs_len = layout.observation_len();
    let mut obs = vec![0.0f32; n * obs_len];
    for d in 0..lead + decisions {
        if d == lead {
            for (i, p) in paths.iter_mut().enumerate() {
                p.push(pose(&env, i, 0.0));
            }
        }
        let held = |i: usize| if d < lead { lead_ins[i] } else { commands[i] };
        for i in 0..n {
            env.set_command(i, held(i));
        }
        for i in 0..n {
            obs[i * obs_len..(i + 1) * obs_len].copy_from_slice(env.observation(i));
        }
        let actions = skill.act(&obs, n);
        let rows: Vec<&[f32]> = actions.chunks_exact(12).collect();
        env.step_each(&rows, &mut rngs);
        for i in 0..n {
            if let Some(e) = env.take_episode(i)
                && fell_at[i].is_none()
            {
                fell_at[i] = Some(e.time_s - lead as f64 * decision_s);
            }
            // After a fall the environment restarted: its commands go on, unused.
            if d >= lead && fell_at[i].is_none() {
                let prev = paths[i].last().map_or(0.0, |p: &[f64; 3]| p[2]);
                paths[i].push(pose(&env, i, prev));
            }
        }
    }
    (0..n)
        .map(|i| trial(commands[i], &paths[i], settle, decision_s, fell_at[i]))
        .collect()
}

/// Environment `i`'s base (x, y, unwrapped yaw).
fn pose(env: &LocoEnv, i: usize, prev_yaw: f64) -> [f64; 3] {
    let p = crate::walk::Sample::of(&env.world().states, i, 0.0, prev_yaw);
    [p.x, p.y, p.yaw]
}

/// The figures of one walk from its poses, one per decision from the start.
fn trial(
    command: [f32; 3],
    path: &[[f64; 3]],
    settle: usize,
    decision_s: f64,
    fell_at: Option<f64>,
) -> Trial {
    let first = settle.min(path.len() - 1);
    let (mut fwd, mut left) = (0.0, 0.0);
    for pair in path[first..].windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let (s, c) = b[2].sin_cos();
        fwd += c * dx + s * dy;
        left += -s * dx + c * dy;
    }
    let (a, b) = (path[first], *path.last().expect("a start"));
    let t = ((path.len() - 1 - first) as f64 * decision_s).max(1e-9);
    let start = path[0];
    Trial {
        command,
        family: Family::of(command),
        fell_at,
        speed: (fwd / t, left / t),
        yaw_rate: (b[2] - a[2]) / t,
        distance: (b[0] - start[0]).hypot(b[1] - start[1]),
        ahead: (b[0] - start[0]) * start[2].cos() + (b[1] - start[1]) * start[2].sin(),
        turned: b[2] - start[2],
    }
}

/// The figures of a set of trials: falls, and over those that stayed up the mean errors and
/// distance.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Trials.
    pub trials: usize,
    /// Trials that fell.
    pub falls: usize,
    /// Mean speed error over the trials that stayed up, m/s (NaN when none did).
    pub speed_error: f64,
    /// Mean yaw-rate error over the trials that stayed up, rad/s.
    pub yaw_rate_error: f64,
    /// Mean distance covered over the trials that stayed up, metres.
    pub distance: f64,
}

impl Summary {
    /// The summary of `trials`.
    pub fn of<'a>(trials: impl IntoIterator<Item = &'a Trial>) -> Summary {
        let (mut n, mut falls, mut ev, mut ew, mut dist) = (0, 0, 0.0, 0.0, 0.0);
        for t in trials {
            n += 1;
            if t.fell_at.is_some() {
                falls += 1;
            } else {
                ev += t.speed_error();
                ew += t.yaw_rate_error();
                dist += t.distance;
            }
        }
        let up = (n - falls) as f64;
        Summary {
            trials: n,
            falls,
            speed_error: ev / up,
            yaw_rate_error: ew / up,
            distance: dist / up,
        }
    }
}
