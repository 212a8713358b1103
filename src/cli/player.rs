//! Who plays an evaluation's trials (`engine eval`, `engine replay`), and what they play.

use std::path::PathBuf;

use super::failure::Failure;
use crate::config::Scenario;

/// Who plays an evaluation's trials (`engine eval`, `engine replay`).
#[derive(Debug, clap::Args)]
pub struct Player {
    /// A checkpoint whose policy plays the trials.
    #[arg(long, required_unless_present_any = ["gait_only", "baseline"], conflicts_with_all = ["gait_only", "baseline"])]
    policy: Option<PathBuf>,
    /// The gait prior alone (zero residuals).
    #[arg(long, conflicts_with = "baseline")]
    gait_only: bool,
    /// The rule-driven baseline (walking skill plus chasing and contact rules; 80 s per trial
    /// unless --time-limit says otherwise).
    #[arg(long)]
    baseline: bool,
    /// The baseline's walking skill.
    #[arg(long, default_value = "assets/walking/r1_walk.ron")]
    walk_gains: PathBuf,
    /// The baseline's chasing and contact rules.
    #[arg(long, default_value = "assets/walking/baseline_rules.ron")]
    rules: PathBuf,
    /// A learned walking skill (a locomotion policy file) that walks the baseline's commands in
    /// place of the hand-written walker.
    #[arg(long, requires = "baseline")]
    walk_skill: Option<PathBuf>,
    /// A kick policy (a shooting policy of --policy's layout, trained on a kick drill) that
    /// plays the KickTrain and PostKick phases in place of --policy: the walk prior's `kick`,
    /// set (or replaced) in the layout --policy is played with.
    #[arg(long, requires = "policy")]
    kick: Option<PathBuf>,
    /// Play the trials whose ball starts left of the goal's axis in the mirror image: every
    /// controller of --policy reads the world reflected in the goal's axis and its joint targets
    /// are reflected back (the walk prior's `mirror_left`, set in the layout --policy is played
    /// with).
    #[arg(long, requires = "policy", conflicts_with = "mirror_right")]
    mirror_left: bool,
    /// The same for the trials whose ball starts right of the goal's axis (the walk prior's
    /// `mirror_right`).
    #[arg(long, requires = "policy")]
    mirror_right: bool,
}

impl Player {
    /// The side a flag asks to mirror, if any.
    fn mirror(&self) -> Option<crate::task::mirror::Side> {
        crate::task::mirror::Side::of_flags(self.mirror_left, self.mirror_right)
    }
}

/// What `engine eval` and `engine replay` play: the evaluation scenario, the robot, the
/// controller and its time limit.
pub type Play = (
    Scenario,
    crate::robot::Robot,
    crate::eval::Controller,
    Option<f64>,
);

impl Player {
    /// The policy file, when a policy plays.
    pub fn policy(&self) -> Option<&std::path::Path> {
        self.policy.as_deref()
    }

    /// Who plays, in words: the policy file, the gait prior, or the baseline's rules and walker.
    pub fn describe(&self) -> String {
        match &self.policy {
            Some(p) => format!(
                "the policy {}{}",
                p.display(),
                how_played(With {
                    kick: self.kick.as_deref(),
                    mirror: self.mirror(),
                    ..With::default()
                })
            ),
            None if self.gait_only => "the gait prior alone".to_owned(),
            None => format!(
                "the rules {} on {}",
                self.rules.display(),
                match &self.walk_skill {
                    Some(p) => format!("the learned skill {}", p.display()),
                    None => format!("the walker {}", self.walk_gains.display()),
                }
            ),
        }
    }

    /// Who plays, as an evaluation shard records it (no spaces): `policy:<sha256 of the file>`
    /// (with `,kick=<sha256>` when a kick policy plays the kick, `,mirror_left` or
    /// `,mirror_right` when it plays one side mirrored), `gait-only`, or `baseline:gains=<sha256>,rules=<sha256>,skill=<sha256 or none>`, the
    /// digests of the files' bytes.
    pub fn identity(&self) -> Result<String, Failure> {
        let digest =
            |p: &std::path::Path| crate::config::sha256_file_hex(p).map_err(Failure::Usage);
        Ok(match &self.policy {
            Some(p) => {
                let mut id = format!("policy:{}", digest(p)?);
                if let Some(k) = &self.kick {
                    id += &format!(",kick={}", digest(k)?);
                }
                if let Some(side) = self.mirror() {
                    id += &format!(",mirror_{}", side.word());
                }
                id
            }
            None if self.gait_only => "gait-only".to_owned(),
            None => format!(
                "baseline:gains={},rules={},skill={}",
                digest(&self.walk_gains)?,
                digest(&self.rules)?,
                match &self.walk_skill {
                    Some(p) => digest(p)?,
                    None => "none".to_owned(),
                }
            ),
        })
    }

    /// Loads the evaluation scenario at `scenario` (refusing a training one), the robot and the
    /// controller.
    pub fn load_evaluation(
        &self,
        scenario: &std::path::Path,
        robot: &std::path::Path,
        limit: Option<f64>,
    ) -> Result<Play, Failure> {
        let (scenario, robot, controller) = self.load_with(scenario, robot)?;
        // The baseline plays 80 s unless told otherwise (paper section IV-E).
        let limit = match &controller {
            crate::eval::Controller::Baseline(_) => {
                Some(limit.unwrap_or(crate::baseline::TIME_LIMIT_S))
            }
            _ => limit,
        };
        if scenario.evaluation_trials().is_none() {
            return Err(Failure::Usage(format!(
                "{}: not an evaluation scenario (its protocol is Training)",
                scenario.spec().name
            )));
        }
        Ok((scenario, robot, controller, limit))
    }

    /// Loads the scenario at `scenario` (of either protocol), the robot and the controller; a
    /// learned walking skill trained at another physics step than the scenario's is refused.
    pub fn load_with(
        &self,
        scenario: &std::path::Path,
        robot: &std::path::Path,
    ) -> Result<(Scenario, crate::robot::Robot, crate::eval::Controller), Failure> {
        let scenario = Scenario::load(scenario)?;
        let robot = crate::robot::Robot::load(robot)?;
        let controller = self.load()?;
        if let crate::eval::Controller::Baseline(b) = &controller
            && let Some(skill) = &b.skill
        {
            skill
                .check_step(scenario.spec().physics.dt_s.get())
                .map_err(Failure::Usage)?;
        }
        Ok((scenario, robot, controller))
    }

    /// The controller.
    fn load(&self) -> Result<crate::eval::Controller, Failure> {
        use crate::eval::Controller;
        Ok(match &self.policy {
            Some(path) => {
                let mut played = Controller::from_checkpoint(path).map_err(Failure::Usage)?;
                let layout = match &mut played {
                    Controller::Policy(_, layout) => layout.as_deref_mut(),
                    _ => None,
                };
                let with = With {
                    kick: self.kick.as_deref(),
                    mirror: self.mirror(),
                    ..With::default()
                };
                played_as(layout, path, with)?;
                played
            }
            None if self.gait_only => Controller::GaitOnly,
            None if self.baseline => Controller::Baseline(Box::new(crate::baseline::Baseline {
                walk: crate::walk::WalkGains::load(&self.walk_gains)?,
                rules: crate::baseline::Rules::load(&self.rules)?,
                skill: match &self.walk_skill {
                    Some(p) => {
                        Some(crate::baseline::LearnedSkill::load(p).map_err(Failure::Usage)?)
                    }
                    None => None,
                },
            })),
            None => unreachable!("clap requires a controller"),
        })
    }
}

/// The files a policy may be played with beyond its own (`engine eval --kick --mirror-left`,
/// `engine strip --walk-skill --approach --kick`).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct With<'a> {
    /// A learned walking skill in place of the one the layout names.
    pub skill: Option<&'a std::path::Path>,
    /// A policy playing the phases before the kick.
    pub approach: Option<&'a std::path::Path>,
    /// A policy playing the kick.
    pub kick: Option<&'a std::path::Path>,
    /// The side of the goal's axis played in the mirror image.
    pub mirror: Option<crate::task::mirror::Side>,
}

/// `layout` (the shooting layout of the policy read from `path`, if it has one) played with
/// `with`: walking on its skill ([`crate::task::kick::rebind_skill`]; a note on standard error
/// when it is another skill than the layout's), its approach and kick playing their phases
/// ([`crate::task::kick::bundle`]) and the episodes on its mirror's side of the goal's axis
/// mirrored ([`crate::task::mirror::mirror_side`]): what `engine eval --kick --mirror-left`
/// plays and `engine strip` writes.
pub(super) fn played_as(
    layout: Option<&mut crate::task::layout::PolicyLayout>,
    path: &std::path::Path,
    with: With<'_>,
) -> Result<(), Failure> {
    let usage =
        |flag: &str, why: String| Failure::Usage(format!("{flag}: {}: {why}", path.display()));
    let Some(layout) = layout else {
        let flag = [
            (with.skill.is_some(), "--walk-skill"),
            (with.approach.is_some(), "--approach"),
            (with.kick.is_some(), "--kick"),
        ]
        .into_iter()
        .find_map(|(given, flag)| given.then_some(flag));
        return match (flag, with.mirror) {
            (Some(flag), _) => Err(usage(flag, "no shooting layout to play it in".into())),
            (None, Some(side)) => Err(usage(
                &format!("--mirror-{}", side.word()),
                "no shooting layout to mirror".into(),
            )),
            (None, None) => Ok(()),
        };
    };
    if let Some(skill) = with.skill {
        let (bound, before) = crate::task::kick::rebind_skill(layout, skill)
            .map_err(|why| usage("--walk-skill", why))?;
        *layout = bound;
        let crate::control::Prior::Walk(w) = &layout.actions.prior else {
            unreachable!("a skill is bound to a walk prior")
        };
        if before != w.skill_sha256 {
            eprintln!(
                "note: --walk-skill: {} is another walking skill (SHA-256 {}) than the one {} was \
                 trained on ({}): its episodes change",
                skill.display(),
                w.skill_sha256.as_deref().unwrap_or("-"),
                path.display(),
                before.as_deref().unwrap_or("none")
            );
        }
    }
    if let Some(approach) = with.approach {
        *layout = crate::task::kick::bundle_approach(layout, approach)
            .map_err(|why| usage("--approach", why))?;
    }
    if let Some(kick) = with.kick {
        *layout = crate::task::kick::bundle(layout, kick).map_err(|why| usage("--kick", why))?;
    }
    if with.skill.is_some() {
        crate::task::kick::check_players(layout).map_err(|why| {
            usage(
                "--walk-skill",
                format!(
                    "{why}: rebind it to the skill first and name it with --kick or --approach"
                ),
            )
        })?;
    }
    if let Some(side) = with.mirror {
        crate::task::mirror::mirror_side(layout, side)
            .map_err(|why| usage(&format!("--mirror-{}", side.word()), why))?;
    }
    Ok(())
}

/// How a policy is played beyond itself, in words (`" walking on S, with the kick K, mirrored
/// left of the goal's axis"`; empty when it plays alone).
pub(super) fn how_played(with: With<'_>) -> String {
    let mut parts = Vec::new();
    if let Some(s) = with.skill {
        parts.push(format!(" walking on {}", s.display()));
    }
    if let Some(a) = with.approach {
        parts.push(format!(" with the approach {}", a.display()));
    }
    if let Some(k) = with.kick {
        parts.push(format!(" with the kick {}", k.display()));
    }
    if let Some(side) = with.mirror {
        parts.push(format!(" mirrored {} of the goal's axis", side.word()));
    }
    parts.join(",")
}
