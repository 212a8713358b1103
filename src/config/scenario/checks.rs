//! The checks of a resolved scenario, one function per section, run in the order written here:
//! the first mistake found is the one reported.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;

use super::{MAX_TRIALS, Origins, Protocol, Scenario, ScenarioSpec, Trials};
use crate::config::source::Source;
use crate::error::{ConfigError, ErrorKind, Problem};
use crate::geometry::Rect;
use crate::partition::{Partition, check_label, check_path_name};
use crate::sampling::BallSampler;

impl Origins<'_> {
    /// The file of the chain that gave section `i`.
    fn at(&self, i: usize) -> &Source {
        &self.sources[i]
    }
}

impl Scenario {
    /// Checks every section of `spec` and builds its partitions and ball sampler.
    pub(super) fn check(
        spec: ScenarioSpec,
        o: &Origins<'_>,
        files: Vec<PathBuf>,
    ) -> Result<Scenario, ConfigError> {
        check_path_name(&spec.name, "scenario name", &[]).map_err(|p| p.locate(o.at(0)))?;
        rewards(&spec, o)?;
        possible(&spec, o)?;
        walls(&spec, o)?;
        limits(&spec, o)?;
        training(&spec, o)?;
        let field = Rect::new(
            spec.field.ball_x_m.interval(),
            spec.field.ball_y_m.interval(),
        );
        let partitions = partitions(&spec, o, &field)?;
        let sampler = ball(&spec, o, field, &partitions)?;
        protocol(&spec, o)?;
        let mut spec = spec;
        let walk_prior = walk_prior(&mut spec.task.actions.prior, o.at(o.task))?;
        if let (Some(f), crate::control::Prior::Walk(w)) = (&walk_prior, &spec.task.actions.prior) {
            let players = [
                ("kick policy", &w.kick, &f.kick),
                ("approach policy", &w.approach, &f.approach),
            ];
            for (what, written, path) in players {
                if let (Some(written), Some(path)) = (written, path) {
                    kick_layout(&spec.task, (what, written, path), o.at(o.task))?;
                }
            }
        }
        Ok(Scenario {
            spec,
            partitions,
            sampler,
            files,
            training_file: o.at(o.training).path.clone(),
            walk_prior,
        })
    }
}

/// Rewards: unique, well-formed labels.
fn rewards(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    reward_labels(spec.rewards.iter().map(|e| e.name.as_str()))
        .map_err(|p| p.locate(o.at(o.rewards)))
}

/// Reward term labels (of a scenario or a locomotion task): each well-formed, none twice.
pub(in crate::config) fn reward_labels<'a>(
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), Problem> {
    let mut labels = HashSet::new();
    for name in names {
        check_label(name, "reward term label")?;
        if !labels.insert(name) {
            return Err(Problem::at_nth(
                name,
                1,
                ErrorKind::Duplicate {
                    what: "reward term label".into(),
                    name: name.to_owned(),
                },
            ));
        }
    }
    Ok(())
}

/// Impossible tasks: the goal outside the ball region, every start in play.
fn possible(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    let (bx, by) = (
        spec.field.ball_x_m.interval(),
        spec.field.ball_y_m.interval(),
    );
    let g = &spec.field.goal;
    if bx.contains_closed(g.x_m.get()) && by.contains_closed(g.y_m.get()) {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "the goal mouth's centre ({}, {}) lies inside the ball region x ∈ [{}, {}], y ∈ \
             [{}, {}]: a ball could start in the goal",
            g.x_m.get(),
            g.y_m.get(),
            bx.lo,
            bx.hi,
            by.lo,
            by.hi
        )))
        .or_near("goal:")
        .locate(o.at(o.field)));
    }
    if let Some(a) = &spec.task.ball_out_of {
        let (ax, ay) = (a.x_m.interval(), a.y_m.interval());
        if !(ax.lo <= bx.lo && bx.hi <= ax.hi && ay.lo <= by.lo && by.hi <= ay.hi) {
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "task: ball_out_of x ∈ [{}, {}], y ∈ [{}, {}] does not hold the ball region \
                 x ∈ [{}, {}], y ∈ [{}, {}]: balls could start out of play",
                ax.lo, ax.hi, ay.lo, ay.hi, bx.lo, bx.hi, by.lo, by.hi
            )))
            .or_near("ball_out_of")
            .locate(o.at(o.task)));
        }
    }
    Ok(())
}

/// Walls: around the ball region, the robot's start and the goal.
fn walls(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    if let Some(w) = &spec.field.walls {
        let (x, y) = (w.x_m.interval(), w.y_m.interval());
        let g = &spec.field.goal;
        let inside = [
            (
                "the ball region's corner",
                spec.field.ball_x_m.lo(),
                spec.field.ball_y_m.lo(),
            ),
            (
                "the ball region's corner",
                spec.field.ball_x_m.hi(),
                spec.field.ball_y_m.hi(),
            ),
            (
                "the robot's start",
                spec.robot.x_m.get(),
                spec.robot.y_m.get(),
            ),
            ("the goal's centre", g.x_m.get(), g.y_m.get()),
        ];
        for (what, px, py) in inside {
            if !(x.contains_closed(px) && y.contains_closed(py)) {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "the walls x ∈ [{}, {}], y ∈ [{}, {}] must enclose the field: {what} \
                     ({px}, {py}) lies outside",
                    x.lo, x.hi, y.lo, y.hi
                )))
                .or_near("walls:")
                .locate(o.at(o.field)));
            }
        }
    }
    Ok(())
}

/// Limits against the action path: an episode holds at least one decision, and a decision is
/// at most a second of physics (beyond that it is not control).
fn limits(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    let decision_s = spec.physics.dt_s.get() * spec.task.actions.decision_period.get() as f64;
    if decision_s > 1.0 {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "task: a decision period of {} physics steps of {} s is {decision_s} s; expected \
             at most 1 s per decision",
            spec.task.actions.decision_period.get(),
            spec.physics.dt_s.get()
        )))
        .or_near("decision_period")
        .locate(o.at(o.task)));
    }
    if spec.limits.episode_s.get() < decision_s {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "limits: an episode of {} s is shorter than one decision ({decision_s} s)",
            spec.limits.episode_s.get()
        )))
        .or_near("episode_s")
        .locate(o.at(o.limits)));
    }
    if let Some(drill) = &spec.task.kick_drill {
        drill.check().map_err(|why| {
            Problem::new(ErrorKind::Invalid(format!("task: kick_drill: {why}")))
                .or_near("kick_drill")
                .locate(o.at(o.task))
        })?;
    }
    Ok(())
}

/// Training: its budget, threads, checkpoints, networks and PPO settings, and the periodic
/// evaluation's file.
fn training(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    let t = &spec.training;
    training_settings(t).map_err(|p| p.locate(o.at(o.training)))?;
    if let Some(e) = &t.evaluate {
        let file = crate::config::relative_to(&o.at(o.training).path, &e.scenario);
        if !file.is_file() {
            return Err(Problem::at(
                &e.scenario,
                ErrorKind::Invalid(format!(
                    "the evaluation scenario `{}` is not a file",
                    file.display()
                )),
            )
            .locate(o.at(o.training)));
        }
    }
    Ok(())
}

/// The walking prior's files: a learned skill (a locomotion policy file, its SHA-256 filled in)
/// and a rules file, read from `source`'s folder; the rules read and the paths as read from the
/// working directory, when either is given.
fn walk_prior(
    prior: &mut crate::control::Prior,
    source: &Source,
) -> Result<Option<Arc<super::WalkPriorFiles>>, ConfigError> {
    let crate::control::Prior::Walk(w) = prior else {
        return Ok(None);
    };
    if w.clamp_command && w.skill.is_none() {
        return Err(Problem::new(ErrorKind::Invalid(
            "the walk prior's clamp_command clamps to a learned skill's trained ranges: \
                 name the skill (`skill: \"FILE\"`)"
                .into(),
        ))
        .or_near("clamp_command")
        .locate(source));
    }
    if let Err(why) = crate::task::mirror::Side::of(w) {
        return Err(Problem::new(ErrorKind::Invalid(why))
            .or_near("mirror_right")
            .locate(source));
    }
    if w.skill.is_none() && w.rules.is_none() && w.kick.is_none() && w.approach.is_none() {
        return Ok(None);
    }
    let mut files = super::WalkPriorFiles::default();
    if let Some(rules) = &w.rules {
        let path = crate::config::relative_to(&source.path, rules);
        if !path.is_file() {
            return Err(Problem::at(
                rules,
                ErrorKind::Invalid(format!(
                    "the walk prior's rules `{}` are not a file",
                    path.display()
                )),
            )
            .locate(source));
        }
        let read = crate::config::rules::Rules::load(&path)
            .map_err(|e| e.reached_from("the walk prior's rules in", &source.path))?;
        files.rules = Some(read);
        files.rules_path = Some(path);
    }
    if let Some(skill) = w.skill.clone() {
        let check = crate::run_folder::checkpoint_file::check_locomotion;
        files.skill = Some(pinned(
            &skill,
            &mut w.skill_sha256,
            ("skill", check),
            source,
        )?);
    }
    let players = [
        (
            "approach policy",
            &w.approach,
            &mut w.approach_sha256,
            &mut files.approach,
        ),
        ("kick policy", &w.kick, &mut w.kick_sha256, &mut files.kick),
    ];
    for (what, written, sha, file) in players {
        if let Some(written) = written {
            let check = crate::run_folder::checkpoint_file::check;
            *file = Some(pinned(written, sha, (what, check), source)?);
        }
    }
    Ok(Some(Arc::new(files)))
}

/// A policy a walk prior names to play some phases (its `kick` or `approach`, `written`, read
/// as `path`; `what` names it): a shooting policy trained on the layout of `task`, up to those
/// players and the files' paths.
fn kick_layout(
    task: &crate::config::scenario::TaskSpec,
    (what, written, path): (&str, &str, &std::path::Path),
    source: &Source,
) -> Result<(), ConfigError> {
    let stored = crate::rl::checkpoint::read(path);
    stored
        .and_then(|s| {
            crate::task::kick::check_layout(path, s.header.layout.as_ref(), &task.policy_layout())
        })
        .map_err(|why| {
            Problem::at(
                written,
                ErrorKind::Invalid(format!("the walk prior's {what}: {why}")),
            )
            .locate(source)
        })
}

/// A policy file the walk prior names (`written`, relative to the scenario file), checked by
/// `check` and pinned by its SHA-256: a value already in `sha` must match the file, else it is
/// filled in. `what` names it in errors.
fn pinned(
    written: &str,
    sha: &mut Option<String>,
    (what, check): (&str, fn(&std::path::Path) -> Result<(), String>),
    source: &Source,
) -> Result<std::path::PathBuf, ConfigError> {
    let path = crate::config::relative_to(&source.path, written);
    let invalid = |why: String| {
        Problem::at(
            written,
            ErrorKind::Invalid(format!("the walk prior's {what}: {why}")),
        )
        .locate(source)
    };
    check(&path).map_err(invalid)?;
    let bytes = std::fs::read(&path).map_err(|e| invalid(e.to_string()))?;
    let found = crate::config::sha256_bytes_hex(&bytes);
    match sha {
        Some(w) if *w != found => Err(Problem::at(
            w,
            ErrorKind::Invalid(format!(
                "the walk prior's {what} `{}` has SHA-256 {found}, not the {w} written here: \
                 the file changed since",
                path.display()
            )),
        )
        .locate(source)),
        _ => {
            *sha = Some(found);
            Ok(path)
        }
    }
}

/// The walking prior of `prior` read from the working directory (a policy's layout, whose paths
/// were written so), or `None` for the shipped baseline.
pub(in crate::config) fn walk_prior_as_written(
    prior: &crate::control::Prior,
) -> Result<Option<Arc<super::WalkPriorFiles>>, String> {
    let mut prior = prior.clone();
    walk_prior(&mut prior, &Source::from_text("", "")).map_err(|e| e.to_string())
}

/// The budget, threads, checkpoints, networks and PPO settings of a `training` section (of a
/// scenario or a locomotion task).
pub(in crate::config) fn training_settings(
    t: &crate::config::scenario::TrainingSpec,
) -> Result<(), Problem> {
    if t.threads == 0 || t.checkpoint_every == 0 || t.steps == 0 {
        return Err(Problem::new(ErrorKind::Invalid(
            "training needs at least 1 step, 1 thread and checkpoint_every of at least 1".into(),
        ))
        .or_near("training:"));
    }
    t.net.check().map_err(|why| {
        Problem::new(ErrorKind::Invalid(format!("training: net: {why}")))
            .or_near("net:")
            .or_near("training:")
    })?;
    t.ppo.check(t.envs).map_err(|why| {
        Problem::new(ErrorKind::Invalid(format!("training: {why}"))).or_near("training:")
    })
}

/// Partitions: unique names, each resolved against the field.
fn partitions(
    spec: &ScenarioSpec,
    o: &Origins<'_>,
    field: &Rect,
) -> Result<Vec<Arc<Partition>>, ConfigError> {
    let mut partitions: Vec<Arc<Partition>> = Vec::new();
    for p in &spec.partitions {
        if partitions.iter().any(|q| q.name() == p.name) {
            return Err(Problem::at_nth(
                &p.name,
                1,
                ErrorKind::Duplicate {
                    what: "partition name".into(),
                    name: p.name.clone(),
                },
            )
            .locate(o.at(o.partitions)));
        }
        partitions.push(Arc::new(
            Partition::resolve(p, field).map_err(|e| e.locate(o.at(o.partitions)))?,
        ));
    }
    Ok(partitions)
}

/// Ball: the distribution resolved against the field, the start, the goal and the partitions.
fn ball(
    spec: &ScenarioSpec,
    o: &Origins<'_>,
    field: Rect,
    partitions: &[Arc<Partition>],
) -> Result<BallSampler, ConfigError> {
    spec.ball
        .resolve(&super::sampling_context(spec, field, partitions))
        .map_err(|e| e.or_near("ball:").locate(o.at(o.ball)))
}

/// Protocol: the number of trials, the start perturbation, and `Rounds` over a finite set.
fn protocol(spec: &ScenarioSpec, o: &Origins<'_>) -> Result<(), ConfigError> {
    if let Some(n) = Scenario::trials(spec).filter(|&n| n > MAX_TRIALS) {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "an evaluation runs at most {MAX_TRIALS} trials, found {n}"
        )))
        .or_near("trials:")
        .locate(o.at(o.protocol)));
    }
    if let Protocol::Evaluation {
        perturb: Some(p), ..
    } = &spec.protocol
        && (p.robot_xy_m.get() > 0.5 || p.ball_xy_m.get() > 0.5 || p.robot_yaw_deg.get() > 30.0)
    {
        return Err(Problem::new(ErrorKind::Invalid(
            "a start perturbation is small: at most 0.5 m for `robot_xy_m` and `ball_xy_m`, 30° for `robot_yaw_deg`".into(),
        ))
        .or_near("perturb")
        .locate(o.at(o.protocol)));
    }
    if matches!(spec.protocol, Protocol::Evaluation { .. })
        && matches!(spec.ball, crate::sampling::Distribution::Adaptive(_))
    {
        return Err(Problem::new(ErrorKind::Invalid(
            "`Adaptive` follows the training rollouts' outcomes, so it is a training distribution: an evaluation draws its balls from a fixed one".into(),
        ))
        .or_near("Adaptive")
        .locate(o.at(o.ball)));
    }
    if let Protocol::Evaluation {
        trials: Trials::Rounds(_),
        ..
    } = &spec.protocol
        && spec.ball.finite_set_len().is_none()
    {
        return Err(Problem::new(ErrorKind::Invalid(
                "`Rounds` repeats a finite ordered set of positions: the ball must be `Points` in order or `Frozen`; use `Count(n)` for other distributions".into(),
            ))
            .or_near("Rounds")
            .locate(o.at(o.protocol)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::num::NonZeroUsize;
    use std::path::Path;

    use super::*;
    use crate::config::num::{Bounds, Finite, NonNegative, Positive, Share};
    use crate::config::scenario::{Perturbation, Walls};

    /// The shipped full-region scenario, every section filled in.
    fn spec() -> ScenarioSpec {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/full_region.ron");
        Scenario::load(&path).unwrap().spec().clone()
    }

    /// A chain of two files: `top.ron` gives every section but the field, which `base.ron` gives.
    fn sources() -> [Source; 2] {
        [
            Source::from_text(
                "top.ron",
                "Scenario(\n  name: \"t\",\n  base: \"base.ron\",\n)\n",
            ),
            Source::from_text(
                "base.ron",
                "Scenario(\n  name: \"b\",\n  field: (\n    walls: Some(()),\n  ),\n)\n",
            ),
        ]
    }

    fn origins(sources: &[Source]) -> Origins<'_> {
        Origins {
            sources,
            field: 1,
            training: 0,
            ball: 0,
            partitions: 0,
            protocol: 0,
            rewards: 0,
            limits: 0,
            task: 0,
        }
    }

    fn walls(half: f64) -> Walls {
        Walls {
            x_m: Bounds::new(-half, half).unwrap(),
            y_m: Bounds::new(-half, half).unwrap(),
            height_m: Positive::new(0.5).unwrap(),
            restitution: Share::new(0.5).unwrap(),
        }
    }

    #[test]
    fn walls_must_hold_the_start_and_the_mistake_is_shown_in_the_file_of_the_field() {
        let sources = sources();
        let o = origins(&sources);
        let mut s = spec();
        s.field.walls = Some(walls(20.0));
        assert!(super::walls(&s, &o).is_ok());
        s.robot.x_m = Finite::new(25.0).unwrap();
        let e = super::walls(&s, &o).unwrap_err();
        assert_eq!(e.path, Path::new("base.ron"));
        assert_eq!(
            e.position.map(|p| (p.line, p.col)),
            Some((4, 5)),
            "at `walls:`"
        );
        let text = e.kind.to_string();
        assert!(
            text.contains("the robot's start (25, 0) lies outside"),
            "{text}"
        );
    }

    #[test]
    fn a_decision_is_at_most_a_second_and_an_episode_at_least_one_decision() {
        let sources = sources();
        let o = origins(&sources);
        let mut s = spec();
        // 0.01 s steps: 100 steps are a second, 101 are more.
        s.task.actions.decision_period = NonZeroUsize::new(100).unwrap();
        assert!(limits(&s, &o).is_ok());
        s.task.actions.decision_period = NonZeroUsize::new(101).unwrap();
        let text = limits(&s, &o).unwrap_err().kind.to_string();
        assert!(text.contains("expected at most 1 s per decision"), "{text}");
        s.task.actions.decision_period = NonZeroUsize::new(50).unwrap();
        s.limits.episode_s = Positive::new(0.4).unwrap();
        let text = limits(&s, &o).unwrap_err().kind.to_string();
        assert!(text.contains("shorter than one decision (0.5 s)"), "{text}");
    }

    #[test]
    fn a_start_perturbation_may_reach_its_bounds_but_not_pass_them() {
        let sources = sources();
        let o = origins(&sources);
        let mut s = spec();
        let perturb = |robot_xy_m: f64, robot_yaw_deg: f64| Protocol::Evaluation {
            seed: 1,
            trials: Trials::Count(NonZeroUsize::new(8).unwrap()),
            perturb: Some(Perturbation {
                robot_xy_m: NonNegative::new(robot_xy_m).unwrap(),
                robot_yaw_deg: NonNegative::new(robot_yaw_deg).unwrap(),
                ball_xy_m: NonNegative::new(0.5).unwrap(),
            }),
        };
        s.protocol = perturb(0.5, 30.0);
        assert!(protocol(&s, &o).is_ok());
        for (xy, yaw) in [(0.51, 30.0), (0.5, 30.5)] {
            s.protocol = perturb(xy, yaw);
            let text = protocol(&s, &o).unwrap_err().kind.to_string();
            assert!(
                text.contains("a start perturbation is small"),
                "{xy} {yaw}: {text}"
            );
        }
    }

    #[test]
    fn the_sections_are_checked_in_order_and_the_first_mistake_is_reported() {
        let sources = sources();
        let o = origins(&sources);
        let mut s = spec();
        s.field.walls = Some(walls(0.5)); // the walls leave out the ball region
        s.training.threads = 0; // and training has no thread
        let e = Scenario::check(s.clone(), &o, Vec::new()).unwrap_err();
        assert!(e.kind.to_string().contains("must enclose the field"), "{e}");
        s.field.walls = None;
        let e = Scenario::check(s.clone(), &o, Vec::new()).unwrap_err();
        assert!(
            e.kind.to_string().contains("at least 1 step, 1 thread"),
            "{e}"
        );
        s.training.threads = 2;
        let checked = Scenario::check(s.clone(), &o, vec!["top.ron".into()]).unwrap();
        assert_eq!(checked.spec(), &s);
        assert_eq!(checked.files(), [Path::new("top.ron")]);
    }
}
