//! Episode replays: one evaluation trial played again alone and recorded decision by decision
//! ([`Trajectory`]: base pose, joint angles, body poses, ball, phase, actions and reward terms),
//! then drawn headless ([`render`]): an animated GIF of a top-down field view beside a
//! perspective view of the robot's collision shapes, or a filmstrip of key frames as SVG or PNG.
//!
//! A trajectory carries everything its pictures need (the field, the goal, the partition lines,
//! the robot's shapes), so `engine report` redraws a stored one without the robot's files, and
//! the same trajectory always gives byte-identical pictures.

pub mod anim;
pub mod render;

use serde::{Deserialize, Serialize};

use crate::config::Scenario;
use crate::eval::{Controller, Recorded, TrialRow};
use crate::robot::{Geometry, Robot};
use crate::task::phases::Phase;

/// The `format` field of a trajectory file.
pub const FORMAT: &str = "soccer_engine trajectory 1";

/// One trial, decision by decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    /// [`FORMAT`].
    pub format: String,
    /// The evaluation scenario's name.
    pub scenario: String,
    /// Who played: `policy`, `baseline` or `gait_only`.
    pub controller: String,
    /// The trial's row, as `engine eval` gives it.
    pub row: TrialRow,
    /// The time limit the trial was played with, seconds.
    pub time_limit_s: f64,
    /// Seconds between two steps of [`Trajectory::steps`] (the decision period, or a multiple of
    /// it in a thinned trajectory; the last step is the episode's end).
    pub step_s: f64,
    /// What the pictures draw besides the robot and the ball.
    pub field: FieldSketch,
    /// The actuated joints, in the order of [`Step::q`].
    pub joints: Vec<String>,
    /// The action values, in the order of [`Step::action`].
    pub actions: Vec<String>,
    /// The reward terms, in the order of [`Step::term_sums`].
    pub terms: Vec<String>,
    /// The robot's rigid bodies, in the order of [`Step::bodies`].
    pub bodies: Vec<String>,
    /// The robot's collision shapes as wire segments in their bodies' frames.
    pub wires: Vec<Wire>,
    /// The states, from the start to the end.
    pub steps: Vec<Step>,
}

/// The field as the pictures draw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSketch {
    /// Field x range (min, max), metres.
    pub x: (f64, f64),
    /// Field y range (min, max), metres.
    pub y: (f64, f64),
    /// The goal as a path: post, back of the net, back of the net, post.
    pub goal: Vec<(f64, f64)>,
    /// The first partition's cells as rectangles (min corner, max corner), clipped to the field.
    pub cells: Vec<((f64, f64), (f64, f64))>,
    /// The robot's nominal start (x, y).
    pub start: (f64, f64),
    /// The ball's radius, metres.
    pub ball_radius_m: f64,
}

/// A collision shape as segments in its body's frame, drawn `thickness_m` wide.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wire {
    /// Index into [`Trajectory::bodies`].
    pub body: usize,
    /// Segments (from, to), body frame, metres.
    pub segments: Vec<([f32; 3], [f32; 3])>,
    /// Drawn width, metres.
    pub thickness_m: f32,
}

/// The state after one decision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// Episode time, seconds.
    pub t: f64,
    /// Base position, field frame, metres.
    pub base_pos: [f32; 3],
    /// Base orientation quaternion (x, y, z, w).
    pub base_quat: [f32; 4],
    /// Actuated joint angles, radians, in the order of [`Trajectory::joints`].
    pub q: Vec<f32>,
    /// Every body's pose: position (metres) then quaternion (x, y, z, w).
    pub bodies: Vec<[f32; 7]>,
    /// Ball position, metres.
    pub ball: [f32; 3],
    /// Ball velocity, m/s.
    pub ball_vel: [f32; 3],
    /// The phase.
    pub phase: Phase,
    /// The behind-ball point p_k (x, y), metres.
    pub kick_point: (f64, f64),
    /// The controller's action (clipped to [-1, 1]; zeros for the first state and where no
    /// policy plays).
    pub action: Vec<f32>,
    /// The smoothed action u (Eq. 1).
    pub smoothed: Vec<f32>,
    /// The baseline's walk command (vx, vy, yaw rate), where the walking skill plays; the
    /// command of a locomotion episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<[f32; 3]>,
    /// A push the base took in the decision that led here: its horizontal velocity change (m/s,
    /// field frame), in a locomotion episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub push: Option<[f32; 2]>,
    /// The reward of the decision that led here.
    pub reward: f32,
    /// Per-term reward sums so far.
    pub term_sums: Vec<f64>,
    /// Attempts started so far.
    pub attempts: u32,
    /// First effective touches so far.
    pub touches: u32,
}

impl Trajectory {
    /// Whether this is a locomotion episode (no goal to draw).
    pub fn is_locomotion(&self) -> bool {
        self.field.goal.is_empty()
    }
}

impl Step {
    /// The return so far: the sum of the term sums.
    pub fn return_so_far(&self) -> f64 {
        self.term_sums.iter().sum()
    }
}

/// The controller's short name, as trajectories and reports write it.
pub fn controller_name(c: &Controller) -> &'static str {
    match c {
        Controller::Policy(..) => "policy",
        Controller::GaitOnly => "gait_only",
        Controller::Baseline(_) => "baseline",
    }
}

/// Plays trial `trial` of `scenario` with `controller` and records it (see
/// [`crate::eval::replay_trial`]).
pub fn record(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    time_limit_s: Option<f64>,
    trial: usize,
) -> Result<Trajectory, String> {
    let (row, frames) =
        crate::eval::replay_trial(scenario, robot, controller, time_limit_s, trial)?;
    let spec = scenario.spec();
    let layout = match controller {
        Controller::Policy(_, Some(layout)) => (**layout).clone(),
        _ => scenario.policy_layout(),
    };
    let decision_s = crate::sim::SimParams::from_scenario(spec).dt_seconds()
        * spec.task.actions.decision_period.get() as f64;
    Ok(Trajectory {
        format: FORMAT.to_owned(),
        scenario: spec.name.clone(),
        controller: controller_name(controller).to_owned(),
        row,
        time_limit_s: time_limit_s.unwrap_or(spec.limits.episode_s.get()),
        step_s: decision_s,
        field: sketch(scenario),
        joints: robot
            .model
            .actuated_names()
            .into_iter()
            .map(str::to_owned)
            .collect(),
        actions: layout
            .action_names()
            .into_iter()
            .map(str::to_owned)
            .collect(),
        terms: spec.rewards.iter().map(|r| r.name.clone()).collect(),
        bodies: robot.model.bodies.iter().map(|b| b.name.clone()).collect(),
        wires: wires(robot),
        steps: frames.iter().map(|f| step(robot, f)).collect(),
    })
}

/// The field, goal, first partition and start of `scenario`.
pub fn sketch(scenario: &Scenario) -> FieldSketch {
    use crate::draw::{cell_rects, goal_outline, start_of};
    let field = scenario.field_bounds();
    let cells = scenario
        .partitions()
        .first()
        .map(|p| {
            cell_rects(p, field)
                .into_iter()
                .map(|(_, r)| ((r.x.lo, r.y.lo), (r.x.hi, r.y.hi)))
                .collect()
        })
        .unwrap_or_default();
    FieldSketch {
        x: (field.x.lo, field.x.hi),
        y: (field.y.lo, field.y.hi),
        goal: goal_outline(scenario),
        cells,
        start: start_of(scenario),
        ball_radius_m: scenario.spec().physics.ball.radius_m.get(),
    }
}

/// One recorded decision with the bodies' world poses.
/// Every body's pose (position, then quaternion x, y, z, w) of `robot` at joint angles `q`,
/// its base at `base_pos` turned by `base_quat`.
pub fn body_poses(
    robot: &Robot,
    q: &[f32],
    base_pos: [f32; 3],
    base_quat: [f32; 4],
) -> Vec<[f32; 7]> {
    let angles: Vec<f64> = q.iter().map(|&v| f64::from(v)).collect();
    let [qx, qy, qz, qw] = base_quat.map(f64::from);
    let [px, py, pz] = base_pos.map(f64::from);
    let base = crate::robot::Iso::new(
        bevy::math::DQuat::from_xyzw(qx, qy, qz, qw).normalize(),
        bevy::math::DVec3::new(px, py, pz),
    );
    robot
        .model
        .forward_kinematics(&angles)
        .into_iter()
        .map(|local| {
            let w = base * local;
            [
                w.pos.x as f32,
                w.pos.y as f32,
                w.pos.z as f32,
                w.rot.x as f32,
                w.rot.y as f32,
                w.rot.z as f32,
                w.rot.w as f32,
            ]
        })
        .collect()
}

fn step(robot: &Robot, f: &Recorded) -> Step {
    let s = &f.state;
    let bodies = body_poses(robot, &s.q, s.base_pos, s.base_quat);
    Step {
        t: s.t,
        base_pos: s.base_pos,
        base_quat: s.base_quat,
        q: s.q.clone(),
        bodies,
        ball: s.ball,
        ball_vel: s.ball_vel,
        phase: s.phase,
        kick_point: (s.kick_point.x, s.kick_point.y),
        action: f.action.clone(),
        smoothed: s.smoothed.clone(),
        command: s.command,
        push: None,
        reward: s.reward,
        term_sums: s.term_sums.clone(),
        attempts: s.attempts,
        touches: s.touches,
    }
}

/// Every collision shape of `robot` as wire segments: a box's 12 edges, a cylinder's or
/// capsule's axis at its diameter, a sphere as a point at its diameter, a mesh hull as its
/// bounding box.
pub fn wires(robot: &Robot) -> Vec<Wire> {
    use bevy::math::DVec3;
    let mut out = Vec::new();
    for (b, body) in robot.model.bodies.iter().enumerate() {
        for shape in &body.shapes {
            let at = |p: DVec3| {
                let w = shape.pose.transform_point(p);
                [w.x as f32, w.y as f32, w.z as f32]
            };
            let cuboid = |lo: DVec3, hi: DVec3| {
                let corner = |k: usize| {
                    DVec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        if k & 4 == 0 { lo.z } else { hi.z },
                    )
                };
                let mut segs = Vec::new();
                for k in 0..8usize {
                    for bit in [1usize, 2, 4] {
                        if k & bit == 0 {
                            segs.push((at(corner(k)), at(corner(k | bit))));
                        }
                    }
                }
                segs
            };
            let (segments, thickness_m) = match &shape.geometry {
                Geometry::Cuboid(h) => (cuboid(-*h, *h), 0.01),
                Geometry::Sphere(r) => (vec![(at(DVec3::ZERO), at(DVec3::ZERO))], 2.0 * r),
                Geometry::Cylinder(r, h) | Geometry::Capsule(r, h) => (
                    vec![(at(DVec3::new(0.0, 0.0, -h)), at(DVec3::new(0.0, 0.0, *h)))],
                    2.0 * r,
                ),
                Geometry::ConvexHull(points) => {
                    let lo = points.iter().copied().reduce(DVec3::min);
                    let hi = points.iter().copied().reduce(DVec3::max);
                    match (lo, hi) {
                        (Some(lo), Some(hi)) => (cuboid(lo, hi), 0.01),
                        _ => continue,
                    }
                }
            };
            out.push(Wire {
                body: b,
                segments,
                thickness_m: thickness_m as f32,
            });
        }
    }
    out
}

impl Trajectory {
    /// Reads a trajectory file written by [`Trajectory::to_json`].
    pub fn from_json(text: &str) -> Result<Trajectory, String> {
        let t: Trajectory = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if t.format != FORMAT {
            return Err(format!("expected format `{FORMAT}`, found `{}`", t.format));
        }
        if t.steps.is_empty() {
            return Err("a trajectory needs at least one step".into());
        }
        Ok(t)
    }

    /// The trajectory as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a trajectory serialises")
    }

    /// Every `k`-th step and the last (what a picture at `k` decisions per frame needs).
    pub fn thinned(&self, k: usize) -> Trajectory {
        let k = k.max(1);
        let last = self.steps.len() - 1;
        let steps = self
            .steps
            .iter()
            .enumerate()
            .filter(|(i, _)| i % k == 0 || *i == last)
            .map(|(_, s)| s.clone())
            .collect();
        Trajectory {
            steps,
            step_s: self.step_s * k as f64,
            ..self.clone()
        }
    }

    /// What pictures need and no more, as a report stores it: every step at the GIF's frame
    /// rate ([`render::FPS`]) and the last, without joint angles, actions, the ball's velocity
    /// and the walk command (the bodies' poses carry the robot's shape).
    pub fn for_pictures(&self) -> Trajectory {
        let k = ((1.0 / render::FPS) / self.step_s).round().max(1.0) as usize;
        let mut t = self.thinned(k);
        for s in &mut t.steps {
            s.q.clear();
            s.action.clear();
            s.smoothed.clear();
            s.ball_vel = [0.0; 3];
            s.command = None;
        }
        t
    }

    /// The step at or just before `t` seconds.
    pub fn at(&self, t: f64) -> &Step {
        let k = self.steps.partition_point(|s| s.t <= t + 1e-9);
        &self.steps[k.saturating_sub(1)]
    }

    /// The times of the key frames of a filmstrip: the start, the first entry into each phase
    /// after the first, the first touch, and the end (at most `max`, in time order).
    pub fn key_times(&self, max: usize) -> Vec<f64> {
        let mut times = vec![self.steps[0].t];
        let mut seen = vec![self.steps[0].phase];
        let mut touched = false;
        for w in self.steps.windows(2) {
            if w[1].phase != w[0].phase && !seen.contains(&w[1].phase) {
                seen.push(w[1].phase);
                times.push(w[1].t);
            }
            if !touched && w[1].touches > w[0].touches {
                touched = true;
                times.push(w[1].t);
            }
            // A locomotion episode's events: each new command and each push.
            if w[1].command != w[0].command && self.is_locomotion() || w[1].push.is_some() {
                times.push(w[1].t);
            }
        }
        let end = self.steps[self.steps.len() - 1].t;
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        times.retain(|&t| (t - end).abs() > 1e-9);
        times.truncate(max.max(2) - 1);
        times.push(end);
        times
    }
}

/// A replay a report shows: why, and what to draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredReplay {
    /// Why it was picked.
    pub pick: Pick,
    /// The trajectory, thinned for pictures ([`Trajectory::for_pictures`]).
    pub trajectory: Trajectory,
}

impl StoredReplay {
    /// The GIF's path relative to the run folder.
    pub fn gif_path(&self, stage: &str) -> String {
        format!(
            "{}/{stage}_trial_{}.gif",
            crate::run_folder::REPLAY_GIFS,
            self.trajectory.row.index
        )
    }
}

/// Records the picked trials of an evaluation (see [`picks`]) for its report; each replay's row
/// must equal the evaluation's (else the engine is not deterministic, which is an error).
pub fn record_picks(
    scenario: &Scenario,
    robot: &Robot,
    controller: &Controller,
    time_limit_s: Option<f64>,
    rows: &[TrialRow],
) -> Result<Vec<StoredReplay>, String> {
    picks(scenario, rows)
        .into_iter()
        .map(|(trial, pick)| {
            let t = record(scenario, robot, controller, time_limit_s, trial)?;
            let row = rows
                .iter()
                .find(|r| r.index == trial)
                .expect("a picked row");
            if &t.row != row {
                return Err(format!(
                    "the replay of trial {trial} ended {:?} at {:.2} s, its evaluation {:?} at \
                     {:.2} s: the trial is not reproducible",
                    t.row.outcome, t.row.time_s, row.outcome, row.time_s
                ));
            }
            Ok(StoredReplay {
                pick,
                trajectory: t.for_pictures(),
            })
        })
        .collect()
}

/// Why a report shows a trial's replay.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pick {
    /// The first trial that scored.
    FirstSuccess,
    /// The first trial that ended in a fall.
    FirstFall,
    /// The first trial that ran out of time.
    FirstTimeout,
    /// The first failed trial in the cell of the first partition with the lowest success rate.
    WeakestCellFailure(String),
}

impl Pick {
    /// As the report writes it.
    pub fn text(&self) -> String {
        match self {
            Pick::FirstSuccess => "first success".into(),
            Pick::FirstFall => "first fall".into(),
            Pick::FirstTimeout => "first timeout".into(),
            Pick::WeakestCellFailure(cell) => format!("first failure in the weakest cell, {cell}"),
        }
    }
}

/// The trials a report replays, by rule: the first success, the first fall, the first timeout,
/// and the first failure in the weakest cell of the first partition (lowest rate; the first
/// such cell in the partition's order), each trial once, in that order.
pub fn picks(scenario: &Scenario, rows: &[TrialRow]) -> Vec<(usize, Pick)> {
    use crate::task::rewards::End;
    let first = |f: &dyn Fn(&TrialRow) -> bool| rows.iter().find(|r| f(r)).map(|r| r.index);
    let mut out: Vec<(usize, Pick)> = Vec::new();
    let add = |trial: Option<usize>, pick: Pick, out: &mut Vec<(usize, Pick)>| {
        if let Some(t) = trial
            && out.iter().all(|(u, _)| *u != t)
        {
            out.push((t, pick));
        }
    };
    add(first(&|r| r.scored()), Pick::FirstSuccess, &mut out);
    add(
        first(&|r| r.outcome == End::Fall),
        Pick::FirstFall,
        &mut out,
    );
    add(
        first(&|r| r.outcome == End::Timeout),
        Pick::FirstTimeout,
        &mut out,
    );
    if let Some(part) = scenario.partitions().first()
        && let Ok(cells) = crate::diagnose::cell_results(scenario, rows, part.name())
        && let Some(weak) = cells
            .iter()
            .filter(|c| c.trials > 0 && c.goals < c.trials)
            .min_by(|a, b| {
                let rate = |c: &crate::diagnose::CellResult| c.goals as f64 / c.trials as f64;
                rate(a).total_cmp(&rate(b))
            })
    {
        let name = weak.cell.clone();
        add(
            first(&|r| !r.scored() && r.cells.first() == Some(&name)),
            Pick::WeakestCellFailure(name.clone()),
            &mut out,
        );
    }
    out
}
