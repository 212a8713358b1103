//! One locomotion episode played again and recorded for `engine replay`: the episode `trial` of a
//! locomotion task (its commands and pushes drawn from the task's seed and the trial's stream, as
//! training draws environment `trial`'s), played by a skill with mean actions, as a
//! [`Trajectory`] whose steps carry the command and the pushes.

use super::{LocoEnv, Skill};
use crate::config::locomotion::Locomotion;
use crate::replay::{FORMAT, FieldSketch, Step, Trajectory, body_poses, wires};
use crate::robot::Robot;
use crate::task::phases::Phase;
use crate::task::rewards::End;

/// Plays episode `trial` of `task` with `skill` for at most `limit_s` (the task's limit when
/// `None`) and records it decision by decision.
pub fn record(
    task: &Locomotion,
    skill: &Skill,
    robot: &Robot,
    trial: usize,
    limit_s: Option<f64>,
) -> Result<Trajectory, String> {
    if skill.layout() != task.layout() {
        return Err(format!(
            "the policy's layout differs from the layout of `{}`: a policy plays the task it was \
             trained on",
            task.spec().name
        ));
    }
    let spec = task.spec();
    let limit = limit_s.unwrap_or(spec.limits.episode_s.get());
    let mut env = LocoEnv::new(task, robot, 1);
    env.set_time_limit(limit);
    env.keep_end_states();
    let seed = spec.protocol.seed();
    let mut rngs = vec![crate::rng::env_stream(seed, crate::rng::BALL_STREAM, trial)];
    env.reset_all(&mut rngs);
    let decision_s = spec.physics.dt_s.get() * spec.actions.decision_period.get() as f64;
    let s = &env.world().states;
    let mut steps = vec![step(
        robot,
        &env,
        0.0,
        (s.base_pos[0], s.base_quat[0], s.q.clone()),
    )];
    let mut action = vec![0.0f32; 12];
    let (fell, end_t) = loop {
        let a = skill.act(env.observation(0), 1);
        env.step_each(&[&a], &mut rngs);
        action.copy_from_slice(&a);
        let t = steps.len() as f64 * decision_s;
        if let Some(e) = env.take_episode(0) {
            let last = env
                .take_end_state(0)
                .map(|e| (e.base_pos, e.base_quat, e.q));
            if let Some(last) = last {
                let mut st = step(robot, &env, e.time_s, last);
                st.action = action.clone();
                st.term_sums = e.term_sums.clone();
                steps.push(st);
            }
            break (e.fell, e.time_s);
        }
        let s = &env.world().states;
        let mut st = step(robot, &env, t, (s.base_pos[0], s.base_quat[0], s.q.clone()));
        st.action = action.clone();
        steps.push(st);
    };
    let names = |v: Vec<&str>| v.into_iter().map(str::to_owned).collect::<Vec<_>>();
    Ok(Trajectory {
        format: FORMAT.to_owned(),
        scenario: spec.name.clone(),
        controller: "policy".to_owned(),
        row: crate::eval::TrialRow {
            index: trial,
            x: spec.robot.x_m.get(),
            y: spec.robot.y_m.get(),
            cells: Vec::new(),
            outcome: if fell { End::Fall } else { End::Timeout },
            time_s: end_t,
            attempts: 0,
            touches: 0,
        },
        time_limit_s: limit,
        step_s: decision_s,
        field: sketch(task, &steps),
        joints: names(robot.model.actuated_names()),
        actions: names(robot.model.actuated_names()),
        terms: spec.rewards.iter().map(|r| r.name.clone()).collect(),
        bodies: robot.model.bodies.iter().map(|b| b.name.clone()).collect(),
        wires: wires(robot),
        steps,
    })
}

/// The recorded step of environment 0 at `t`, its robot at `(base_pos, base_quat, q)`.
fn step(
    robot: &Robot,
    env: &LocoEnv,
    t: f64,
    (base_pos, base_quat, q): ([f32; 3], [f32; 4], Vec<f32>),
) -> Step {
    Step {
        t,
        base_pos,
        base_quat,
        bodies: body_poses(robot, &q, base_pos, base_quat),
        q,
        ball: env.world().states.ball_pos[0],
        ball_vel: [0.0; 3],
        phase: Phase::MoveToKickPoint,
        kick_point: (f64::from(base_pos[0]), f64::from(base_pos[1])),
        action: vec![0.0; 12],
        smoothed: Vec::new(),
        command: Some(env.command(0)),
        push: env.last_push(0),
        reward: env.rewards()[0],
        term_sums: env.term_sums(0).to_vec(),
        attempts: 0,
        touches: 0,
    }
}

/// The ground the pictures draw: the walked path's extent and a metre around it, no goal, no
/// cells.
fn sketch(task: &Locomotion, steps: &[Step]) -> FieldSketch {
    let start = (task.spec().robot.x_m.get(), task.spec().robot.y_m.get());
    let (mut x, mut y) = ((start.0, start.0), (start.1, start.1));
    for s in steps {
        let (px, py) = (f64::from(s.base_pos[0]), f64::from(s.base_pos[1]));
        x = (x.0.min(px), x.1.max(px));
        y = (y.0.min(py), y.1.max(py));
    }
    FieldSketch {
        x: (x.0 - 1.0, x.1 + 1.0),
        y: (y.0 - 1.0, y.1 + 1.0),
        goal: Vec::new(),
        cells: Vec::new(),
        start,
        ball_radius_m: 0.11,
    }
}
