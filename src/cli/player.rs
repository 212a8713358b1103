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

    /// Who plays, as an evaluation shard records it (no spaces): `policy:<sha256 of the file>`,
    /// `gait-only`, or `baseline:gains=<sha256>,rules=<sha256>,skill=<sha256 or none>`, the
    /// digests of the files' bytes.
    pub fn identity(&self) -> Result<String, Failure> {
        let digest =
            |p: &std::path::Path| crate::config::sha256_file_hex(p).map_err(Failure::Usage);
        Ok(match &self.policy {
            Some(p) => format!("policy:{}", digest(p)?),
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
        let scenario = Scenario::load(scenario)?;
        let robot = crate::robot::Robot::load(robot)?;
        let (controller, limit) = self.load(limit)?;
        if let crate::eval::Controller::Baseline(b) = &controller
            && let Some(skill) = &b.skill
        {
            skill
                .check_step(scenario.spec().physics.dt_s.get())
                .map_err(Failure::Usage)?;
        }
        if scenario.evaluation_trials().is_none() {
            return Err(Failure::Usage(format!(
                "{}: not an evaluation scenario (its protocol is Training)",
                scenario.spec().name
            )));
        }
        Ok((scenario, robot, controller, limit))
    }

    /// The controller and the time limit it plays with (`limit`, or the baseline's 80 s).
    fn load(&self, limit: Option<f64>) -> Result<(crate::eval::Controller, Option<f64>), Failure> {
        use crate::eval::Controller;
        Ok(match &self.policy {
            Some(path) => (
                Controller::from_checkpoint(path).map_err(Failure::Usage)?,
                limit,
            ),
            None if self.gait_only => (Controller::GaitOnly, limit),
            None if self.baseline => {
                let b = crate::baseline::Baseline {
                    walk: crate::walk::WalkGains::load(&self.walk_gains)?,
                    rules: crate::baseline::Rules::load(&self.rules)?,
                    skill: match &self.walk_skill {
                        Some(p) => {
                            Some(crate::baseline::LearnedSkill::load(p).map_err(Failure::Usage)?)
                        }
                        None => None,
                    },
                };
                (
                    Controller::Baseline(Box::new(b)),
                    Some(limit.unwrap_or(crate::baseline::TIME_LIMIT_S)),
                )
            }
            None => unreachable!("clap requires a controller"),
        })
    }
}
