//! The curriculum language: a named, seeded sequence of stages that train, evaluate, diagnose
//! and compare, referring to scenario files by path (relative to the curriculum file) and to each
//! other by name.

use std::collections::HashMap;
use std::num::{NonZeroU64, NonZeroUsize};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::locomotion::Locomotion;
use super::num::Positive;
use super::scenario::{Protocol, Scenario, check_kind};
use super::source::Source;
use crate::error::{ConfigError, ErrorKind, Problem};
use crate::partition::check_path_name;
use crate::run_folder::{RUN_ENTRIES, checkpoint_file};
use crate::sampling::{Distribution, Region};

/// A curriculum file as written; `engine validate --resolved` prints it back with every default
/// filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Curriculum", deny_unknown_fields)]
pub struct CurriculumFile {
    /// The curriculum's label (the default run folder name).
    pub name: String,
    /// Seed of the run; every stage derives its streams from it.
    pub seed: u64,
    /// Seeds to run the curriculum for, each into its own run folder `seed_<S>` under one
    /// parent, the run's seed replacing `seed` (see [`Curriculum::with_seed`]); `engine report`
    /// over the parent pools them. One run of `seed` when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<Vec<u64>>,
    /// The stages, run in order.
    pub stages: Vec<Stage>,
}

/// One stage of a curriculum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Stage {
    /// Train a policy with PPO on a training scenario.
    Train {
        /// Stage label.
        name: String,
        /// Training scenario, path relative to the curriculum file.
        scenario: String,
        /// Environment-step budget.
        env_steps: NonZeroU64,
        /// An earlier `Train` stage whose final policy this one starts from; from scratch when
        /// omitted.
        #[serde(default)]
        init_from: Option<String>,
        /// A checkpoint file (path relative to the curriculum file) whose policy this stage
        /// starts from, instead of an earlier stage's: a curriculum that continues a shipped
        /// policy. Not with `init_from`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        init_checkpoint: Option<String>,
        /// A ball distribution replacing the scenario's, which may use `Chosen(..)` to train on
        /// the cell a `Diagnose` stage chose; the scenario's own when omitted.
        #[serde(default)]
        ball: Option<Distribution>,
        /// An earlier `Train` stage (on a kick drill, usually) whose final policy plays the kick
        /// of this one: the walk prior's `kick` of the scenario, set to that stage's checkpoint
        /// (beyond the paper). The scenario's own kick, if any, when omitted.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        kick: Option<String>,
    },
    /// Evaluate a controller on an evaluation scenario's positions.
    Evaluate {
        /// Stage label.
        name: String,
        /// Evaluation scenario (its protocol gives the positions and the number of trials), path
        /// relative to the curriculum file.
        scenario: String,
        /// What plays.
        controller: ControllerSpec,
        /// Time limit per trial, seconds; the scenario's `limits.episode_s` when omitted.
        #[serde(default)]
        time_limit_s: Option<Positive>,
    },
    /// Choose a weak region from an earlier evaluation's per-cell results.
    Diagnose {
        /// Stage label.
        name: String,
        /// The `Evaluate` stage whose trials are diagnosed.
        evaluation: String,
        /// A partition of that evaluation's scenario.
        partition: String,
        /// How the cell is chosen.
        rule: SelectionRule,
    },
    /// Compare two evaluations of the same positions in the same order (paired outcomes).
    Compare {
        /// Stage label.
        name: String,
        /// The first `Evaluate` stage (the reference).
        a: String,
        /// The second `Evaluate` stage.
        b: String,
    },
}

/// What plays in an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ControllerSpec {
    /// The final policy of an earlier `Train` stage, by name.
    Policy(String),
    /// A policy checkpoint file, path relative to the curriculum file.
    Checkpoint(String),
    /// The rule-driven baseline (walking skill plus chasing and contact rules).
    Baseline,
    /// The periodic gait prior alone, with zero residuals.
    GaitOnly,
}

/// How a `Diagnose` stage chooses its cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SelectionRule {
    /// The cell of lowest success rate among cells with at least `min_trials` trials.
    LowestSuccessRate {
        /// Fewest trials a cell needs to be considered.
        min_trials: NonZeroUsize,
    },
    /// The cell of lowest upper bound of the 95 % Wilson interval, among cells with at least
    /// `min_trials` trials.
    LowestWilsonUpper {
        /// Fewest trials a cell needs to be considered.
        min_trials: NonZeroUsize,
    },
    /// A cell named by hand, as the paper did.
    Named(String),
    /// Beyond the paper: a weakness confirmed on a holdout set. `holdout` is an earlier
    /// `Evaluate` stage of the same controller on positions drawn with another seed. Among the
    /// cells with at least `min_trials` trials in both evaluations whose holdout rate is below
    /// the holdout's overall rate, the one of lowest Wilson upper bound on the diagnosed
    /// evaluation is chosen; when no cell is confirmed, the lowest on the diagnosed evaluation is
    /// chosen and the stage reports it unconfirmed. A later `Compare` of two evaluations on the
    /// holdout positions then tests the chosen cell on positions the diagnosis never saw.
    ConfirmedOnHoldout {
        /// The holdout `Evaluate` stage.
        holdout: String,
        /// Fewest trials a cell needs in each evaluation to be considered.
        min_trials: NonZeroUsize,
    },
}

impl Stage {
    /// The stage's label.
    pub fn name(&self) -> &str {
        match self {
            Stage::Train { name, .. }
            | Stage::Evaluate { name, .. }
            | Stage::Diagnose { name, .. }
            | Stage::Compare { name, .. } => name,
        }
    }

    /// The stage kind, as written in RON.
    pub fn kind(&self) -> &'static str {
        match self {
            Stage::Train { .. } => "Train",
            Stage::Evaluate { .. } => "Evaluate",
            Stage::Diagnose { .. } => "Diagnose",
            Stage::Compare { .. } => "Compare",
        }
    }
}

/// A loaded, checked curriculum.
#[derive(Clone, Debug)]
pub struct Curriculum {
    file: CurriculumFile,
    path: PathBuf,
    scenarios: HashMap<String, Scenario>,
    /// The locomotion tasks `Train` stages name, by the path written in the stage.
    locomotion: HashMap<String, Locomotion>,
}

impl Curriculum {
    /// Loads and checks the curriculum file `path` and every scenario it names.
    pub fn load(path: &Path) -> Result<Curriculum, ConfigError> {
        let source = Source::read(path)?;
        check_kind(&source, "Curriculum")?;
        let file: CurriculumFile = source.parse()?;
        let mut checker = Checker {
            source: &source,
            path,
            scenarios: HashMap::new(),
            locomotion: HashMap::new(),
        };
        let file = checker.check(file)?;
        Ok(Curriculum {
            file,
            path: path.to_owned(),
            scenarios: checker.scenarios,
            locomotion: checker.locomotion,
        })
    }

    /// The curriculum with every default filled in.
    pub fn file(&self) -> &CurriculumFile {
        &self.file
    }

    /// The curriculum file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The seeds the file lists to run it for, if it lists any.
    pub fn seeds(&self) -> Option<&[u64]> {
        self.file.seeds.as_deref()
    }

    /// This curriculum as one run of `seed`: its seed replaced, its list of seeds left out (a
    /// seed's run folder holds it so, and resumes and reports as any run).
    pub fn with_seed(&self, seed: u64) -> Curriculum {
        let mut one = self.clone();
        one.file.seed = seed;
        one.file.seeds = None;
        one
    }

    /// The stages, in order.
    pub fn stages(&self) -> &[Stage] {
        &self.file.stages
    }

    /// The loaded scenario a stage names, by the path written in the stage.
    pub fn scenario(&self, written: &str) -> Option<&Scenario> {
        self.scenarios.get(written)
    }

    /// The loaded locomotion task a `Train` stage names, by the path written in the stage.
    pub fn locomotion(&self, written: &str) -> Option<&Locomotion> {
        self.locomotion.get(written)
    }

    /// The resolved curriculum as RON.
    pub fn to_ron(&self) -> String {
        super::to_ron("Curriculum", &self.file)
    }

    /// SHA-256 of the resolved curriculum and of every scenario it names, with every `Train`
    /// stage's `env_steps` left out: a run resumes with a grown budget (its stage trains on and
    /// the stages after it run again), any other change is refused.
    pub fn hash(&self) -> String {
        let mut file = self.file.clone();
        for stage in &mut file.stages {
            if let Stage::Train { env_steps, .. } = stage {
                *env_steps = NonZeroU64::MIN;
            }
        }
        self.hash_of(super::to_ron("Curriculum", &file))
    }

    /// [`Curriculum::hash`] as runs started before budgets could grow stored it (the budgets
    /// included), so that such a run still resumes unchanged.
    pub fn hash_with_budgets(&self) -> String {
        self.hash_of(self.to_ron())
    }

    fn hash_of(&self, mut text: String) -> String {
        let mut names: Vec<&String> = self.scenarios.keys().collect();
        names.sort();
        for n in names {
            text.push_str(&self.scenarios[n].to_ron());
        }
        let mut names: Vec<&String> = self.locomotion.keys().collect();
        names.sort();
        for n in names {
            text.push_str(&self.locomotion[n].to_ron());
        }
        super::sha256_hex(&text)
    }
}

struct Checker<'a> {
    source: &'a Source,
    path: &'a Path,
    scenarios: HashMap<String, Scenario>,
    locomotion: HashMap<String, Locomotion>,
}

impl Checker<'_> {
    fn check(&mut self, mut file: CurriculumFile) -> Result<CurriculumFile, ConfigError> {
        let src = self.source;
        check_path_name(&file.name, "curriculum name", &[]).map_err(|p| p.locate(src))?;
        if let Some(seeds) = &file.seeds {
            let mut seen = std::collections::HashSet::new();
            let twice = seeds.iter().find(|s| !seen.insert(**s));
            if seeds.is_empty() || twice.is_some() {
                let what = match twice {
                    Some(s) => format!("seeds: {s} is listed twice"),
                    None => "seeds: expected at least one seed".to_owned(),
                };
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "{what}; expected distinct seeds, each a run of its own"
                )))
                .or_near("seeds")
                .locate(src));
            }
        }
        if file.stages.is_empty() {
            return Err(
                Problem::new(ErrorKind::Invalid("the curriculum has no stages".into()))
                    .or_near("stages:")
                    .locate(src),
            );
        }
        for k in 0..file.stages.len() {
            let (earlier, rest) = file.stages.split_at_mut(k);
            let stage = &mut rest[0];
            check_path_name(stage.name(), "stage name", &RUN_ENTRIES).map_err(|p| p.locate(src))?;
            if earlier.iter().any(|s| s.name() == stage.name()) {
                return Err(Problem::at_nth(
                    stage.name(),
                    1,
                    ErrorKind::Duplicate {
                        what: "stage name".into(),
                        name: stage.name().to_owned(),
                    },
                )
                .locate(src));
            }
            self.check_stage(earlier, stage)?;
        }
        Ok(file)
    }

    fn check_stage(&mut self, earlier: &[Stage], stage: &mut Stage) -> Result<(), ConfigError> {
        let src = self.source;
        let owner = stage.name().to_owned();
        let refer = |name: &str, kind: &str| {
            find_stage(earlier, &owner, name, kind).map_err(|p| p.locate(src))
        };
        match stage {
            Stage::Train {
                scenario,
                init_from,
                init_checkpoint,
                ball,
                kick,
                ..
            } => {
                if self.is_locomotion(&owner, scenario)? {
                    let rest = (&*init_from, &*ball, &*kick);
                    return self.check_locomotion_train(earlier, &owner, scenario, rest);
                }
                let s = self.scenario(&owner, scenario, false)?;
                if let Some(from) = init_from {
                    refer(from, "Train")?;
                    self.same_task(earlier, &owner, from, false)?;
                }
                if let Some(k) = kick {
                    self.kick_fits(earlier, &owner, &s, k)?;
                }
                if let Some(file) = init_checkpoint {
                    let invalid = |why: String| {
                        Err(Problem::in_owner(&owner, file, ErrorKind::Invalid(why)).locate(src))
                    };
                    if init_from.is_some() {
                        return invalid(
                            "a Train stage starts from `init_from` or from `init_checkpoint`, \
                             not both"
                                .to_owned(),
                        );
                    }
                    let p = super::relative_to(self.path, file);
                    if let Err(why) = checkpoint_file::check(&p) {
                        return invalid(format!("checkpoint: {why}"));
                    }
                }
                if let Some(ball) = ball {
                    let concrete = self.without_chosen(earlier, &owner, ball, &s)?;
                    let scenario = &self.scenarios[s.as_str()];
                    concrete
                        .resolve(&scenario.sampling_context())
                        .map_err(|p| p.or_near("ball:").locate(src))?;
                }
            }
            Stage::Evaluate {
                scenario,
                controller,
                time_limit_s,
                ..
            } => {
                let s = self.scenario(&owner, scenario, true)?;
                match controller {
                    ControllerSpec::Policy(from) => {
                        refer(from, "Train")?;
                        self.same_task(earlier, &owner, from, false)?;
                    }
                    ControllerSpec::Checkpoint(file) => {
                        let p = super::relative_to(self.path, file);
                        if let Err(why) = checkpoint_file::check(&p) {
                            return Err(Problem::in_owner(
                                &owner,
                                file,
                                ErrorKind::Invalid(format!("checkpoint: {why}")),
                            )
                            .locate(src));
                        }
                    }
                    ControllerSpec::Baseline | ControllerSpec::GaitOnly => {}
                }
                if time_limit_s.is_none() {
                    *time_limit_s = Some(self.scenarios[s.as_str()].spec().limits.episode_s);
                }
            }
            Stage::Diagnose {
                evaluation,
                partition,
                rule,
                ..
            } => self.check_diagnose(&refer, &owner, evaluation, partition, rule)?,
            Stage::Compare { a, b, .. } => self.check_compare(&refer, &owner, a, b)?,
        }
        Ok(())
    }

    /// Diagnose stage `owner` (`refer` finds the earlier stages it names): the evaluation it
    /// diagnoses, the partition (its scenario must define it) and the rule: a holdout of the same
    /// controller on other positions with the same cells, or a cell of the partition.
    fn check_diagnose<'s>(
        &self,
        refer: impl Fn(&str, &str) -> Result<&'s Stage, ConfigError>,
        owner: &str,
        evaluation: &str,
        partition: &str,
        rule: &SelectionRule,
    ) -> Result<(), ConfigError> {
        let src = self.source;
        let Stage::Evaluate {
            scenario,
            controller: ec,
            ..
        } = refer(evaluation, "Evaluate")?
        else {
            unreachable!("find_stage checks the kind")
        };
        let scenario = &self.scenarios[scenario.as_str()];
        let Some(part) = scenario.partition(partition) else {
            return Err(Problem::in_owner(
                owner,
                partition,
                ErrorKind::UnknownName {
                    what: format!("partition of scenario `{}`", scenario.name()),
                    found: partition.to_owned(),
                    known: scenario
                        .partitions()
                        .iter()
                        .map(|p| p.name().to_owned())
                        .collect(),
                },
            )
            .locate(src));
        };
        if let SelectionRule::ConfirmedOnHoldout { holdout, .. } = rule {
            let Stage::Evaluate {
                scenario: hs,
                controller: hc,
                ..
            } = refer(holdout, "Evaluate")?
            else {
                unreachable!("find_stage checks the kind")
            };
            let held = &self.scenarios[hs.as_str()];
            let why = if hc != ec {
                Some(format!(
                    "the holdout `{holdout}` must evaluate the same controller as `{evaluation}`"
                ))
            } else if held.evaluation_positions().and_then(Result::ok)
                == scenario.evaluation_positions().and_then(Result::ok)
            {
                Some(format!(
                    "the holdout `{holdout}` evaluates the same positions as `{evaluation}`: draw it with another seed"
                ))
            } else if held.partition(partition).map(|p| p.cell_names()) != Some(part.cell_names()) {
                Some(format!(
                    "the holdout's scenario `{}` must define partition `{partition}` with the same cells",
                    held.name()
                ))
            } else {
                None
            };
            if let Some(why) = why {
                return Err(Problem::in_owner(owner, holdout, ErrorKind::Invalid(why)).locate(src));
            }
        }
        if let SelectionRule::Named(cell) = rule
            && part.cell_index(cell).is_none()
        {
            return Err(Problem::in_owner(
                owner,
                cell,
                ErrorKind::UnknownName {
                    what: format!("cell of partition `{partition}`"),
                    found: cell.clone(),
                    known: part.cell_names(),
                },
            )
            .locate(src));
        }
        Ok(())
    }

    /// Compare stage `owner` (`refer` finds the earlier stages it names): two different
    /// evaluations of the same positions in the same order.
    fn check_compare<'s>(
        &self,
        refer: impl Fn(&str, &str) -> Result<&'s Stage, ConfigError>,
        owner: &str,
        a: &str,
        b: &str,
    ) -> Result<(), ConfigError> {
        let src = self.source;
        let Stage::Evaluate { scenario: sa, .. } = refer(a, "Evaluate")? else {
            unreachable!()
        };
        let Stage::Evaluate { scenario: sb, .. } = refer(b, "Evaluate")? else {
            unreachable!()
        };
        if a == b {
            return Err(Problem::in_owner(
                owner,
                b,
                ErrorKind::Invalid(format!("Compare `{owner}` compares `{a}` with itself")),
            )
            .locate(src));
        }
        let positions = |s: &str| {
            self.scenarios[s]
                .evaluation_positions()
                .and_then(Result::ok)
        };
        if positions(sa) != positions(sb) {
            return Err(Problem::in_owner(
                owner,
                b,
                ErrorKind::Invalid(format!(
                    "Compare `{owner}` needs paired outcomes, but `{a}` (scenario `{sa}`) and `{b}` (scenario `{sb}`) do not evaluate the same positions in the same order"
                )),
            )
            .locate(src));
        }
        Ok(())
    }

    /// Whether the file a `Train` stage names is a locomotion task (`Locomotion(..)`), loading it
    /// (once per path) when it is.
    fn is_locomotion(&mut self, owner: &str, written: &str) -> Result<bool, ConfigError> {
        if self.locomotion.contains_key(written) {
            return Ok(true);
        }
        let path = super::relative_to(self.path, written);
        if crate::run_folder::file_problem(&path).is_some() {
            return Ok(false); // `scenario` reports it
        }
        let source = Source::read(&path)?;
        if source.top_level_name().as_deref() != Some("Locomotion") {
            return Ok(false);
        }
        let task = Locomotion::from_source(&source)
            .map_err(|e| e.reached_from("scenario of", &self.source.path))?;
        if matches!(task.spec().protocol, Protocol::Evaluation { .. }) {
            return Err(Problem::in_owner(
                owner,
                written,
                ErrorKind::Invalid(format!(
                    "a Train stage needs a task whose protocol is `Training(..)`, but `{}` has \
                     `Evaluation(..)`",
                    path.display()
                )),
            )
            .locate(self.source));
        }
        self.locomotion.insert(written.to_owned(), task);
        Ok(true)
    }

    /// A `Train` stage on a locomotion task: no ball distribution, and it starts (if it starts
    /// from an earlier stage) from a locomotion stage.
    fn check_locomotion_train(
        &self,
        earlier: &[Stage],
        owner: &str,
        written: &str,
        (init_from, ball, kick): (&Option<String>, &Option<Distribution>, &Option<String>),
    ) -> Result<(), ConfigError> {
        let absent = [("ball", ball.is_some()), ("kick", kick.is_some())];
        if let Some((what, _)) = absent.iter().find(|(_, given)| *given) {
            return Err(Problem::in_owner(
                owner,
                written,
                ErrorKind::Invalid(format!(
                    "a Train stage on a locomotion task has no {what}: leave out `{what}`"
                )),
            )
            .locate(self.source));
        }
        if let Some(from) = init_from {
            find_stage(earlier, owner, from, "Train").map_err(|p| p.locate(self.source))?;
            self.same_task(earlier, owner, from, true)?;
        }
        Ok(())
    }

    /// Refuses a reference from stage `owner` to the `Train` stage `from` when one trains the
    /// locomotion task and the other wants the shooting one (`locomotion` is what `owner` needs).
    /// Refuses a `kick` stage (`from`) whose scenario's layout is not that of `owner`'s scenario
    /// (`scenario`, loaded) without the kick, or an `owner` whose scenario has no walk prior to
    /// play a kick through.
    fn kick_fits(
        &self,
        earlier: &[Stage],
        owner: &str,
        scenario: &str,
        from: &str,
    ) -> Result<(), ConfigError> {
        find_stage(earlier, owner, from, "Train").map_err(|p| p.locate(self.source))?;
        self.same_task(earlier, owner, from, false)?;
        let kicking = earlier.iter().find_map(|s| match s {
            Stage::Train { name, scenario, .. } if name == from => {
                self.scenarios.get(scenario.as_str())
            }
            _ => None,
        });
        let layout = self.scenarios[scenario].policy_layout();
        let why = if !matches!(layout.actions.prior, crate::control::Prior::Walk(_)) {
            Some(format!(
                "`{owner}`'s scenario plays the gait prior; a kick plays through a walk prior"
            ))
        } else {
            kicking
                .filter(|k| !layout.kicks_for(&k.policy_layout()))
                .map(|_| {
                    format!(
                        "stage `{from}` trains on another layout than `{owner}`'s scenario; a \
                         kick policy is trained on the very action path and observation it plays"
                    )
                })
        };
        match why {
            Some(why) => {
                Err(Problem::in_owner(owner, from, ErrorKind::Invalid(why)).locate(self.source))
            }
            None => Ok(()),
        }
    }

    fn same_task(
        &self,
        earlier: &[Stage],
        owner: &str,
        from: &str,
        locomotion: bool,
    ) -> Result<(), ConfigError> {
        let trains_locomotion = earlier.iter().any(|s| match s {
            Stage::Train { name, scenario, .. } => {
                name == from && self.locomotion.contains_key(scenario.as_str())
            }
            _ => false,
        });
        if trains_locomotion == locomotion {
            return Ok(());
        }
        let (what, other) = if locomotion {
            ("a locomotion task", "the shooting task")
        } else {
            ("the shooting task", "a locomotion task")
        };
        Err(Problem::in_owner(
            owner,
            from,
            ErrorKind::Invalid(format!(
                "stage `{from}` trains {other}; `{owner}` needs a policy of {what}"
            )),
        )
        .locate(self.source))
    }

    /// Loads the scenario a stage names (once per path) and checks its protocol.
    fn scenario(
        &mut self,
        owner: &str,
        written: &str,
        evaluation: bool,
    ) -> Result<String, ConfigError> {
        let path = super::relative_to(self.path, written);
        if !self.scenarios.contains_key(written) {
            if let Some(problem) = crate::run_folder::file_problem(&path) {
                return Err(Problem::in_owner(
                    owner,
                    written,
                    ErrorKind::Invalid(format!("scenario file `{}` {problem}", path.display())),
                )
                .locate(self.source));
            }
            self.scenarios.insert(
                written.to_owned(),
                Scenario::load(&path)
                    .map_err(|e| e.reached_from("scenario of", &self.source.path))?,
            );
        }
        let s = &self.scenarios[written];
        let ok = matches!(s.spec().protocol, Protocol::Evaluation { .. }) == evaluation;
        if !ok {
            let (stage, want, found) = if evaluation {
                ("an Evaluate", "Evaluation", "Training")
            } else {
                ("a Train", "Training", "Evaluation")
            };
            return Err(Problem::in_owner(
                owner,
                written,
                ErrorKind::Invalid(format!(
                    "{stage} stage needs a scenario whose protocol is `{want}(..)`, but `{}` has `{found}(..)`",
                    path.display()
                )),
            )
            .locate(self.source));
        }
        Ok(written.to_owned())
    }

    /// The distribution with each `Chosen(..)` replaced by the cells it may take (every cell of
    /// the diagnosed partition), after checking the `Diagnose` stage it names.
    fn without_chosen(
        &self,
        earlier: &[Stage],
        owner: &str,
        d: &Distribution,
        train_scenario: &str,
    ) -> Result<Distribution, ConfigError> {
        let src = self.source;
        Ok(match d {
            Distribution::Chosen { diagnosis, .. } => {
                let Stage::Diagnose { partition, .. } =
                    find_stage(earlier, owner, diagnosis, "Diagnose").map_err(|p| p.locate(src))?
                else {
                    unreachable!("find_stage checks the kind")
                };
                let s = &self.scenarios[train_scenario];
                let Some(part) = s.partition(partition) else {
                    return Err(Problem::in_owner(
                        owner,
                        diagnosis,
                        ErrorKind::Invalid(format!(
                            "Diagnose `{diagnosis}` chooses a cell of partition `{partition}`, which this stage's scenario `{}` does not define",
                            s.name()
                        )),
                    )
                    .locate(src));
                };
                Distribution::Uniform(Region::Cells {
                    partition: partition.clone(),
                    cells: part.cell_names(),
                })
            }
            Distribution::Mixture(parts) => Distribution::Mixture(
                parts
                    .iter()
                    .map(|c| {
                        Ok(crate::sampling::Component {
                            weight: c.weight,
                            of: self.without_chosen(earlier, owner, &c.of, train_scenario)?,
                        })
                    })
                    .collect::<Result<_, ConfigError>>()?,
            ),
            Distribution::Difference { from, minus } => Distribution::Difference {
                from: Box::new(self.without_chosen(earlier, owner, from, train_scenario)?),
                minus: minus.clone(),
            },
            Distribution::Frozen { n, seed, from } => Distribution::Frozen {
                n: *n,
                seed: *seed,
                from: Box::new(self.without_chosen(earlier, owner, from, train_scenario)?),
            },
            other => other.clone(),
        })
    }
}

/// The earlier stage `name` of kind `kind`, referred to from stage `owner`.
fn find_stage<'s>(
    earlier: &'s [Stage],
    owner: &str,
    name: &str,
    kind: &str,
) -> Result<&'s Stage, Problem> {
    match earlier.iter().find(|s| s.name() == name) {
        Some(s) if s.kind() == kind => Ok(s),
        Some(s) => Err(Problem::in_owner(
            owner,
            name,
            ErrorKind::Invalid(format!(
                "stage `{owner}` refers to `{name}`, a {} stage, where {} {kind} stage is expected",
                s.kind(),
                if kind.starts_with(['A', 'E', 'I', 'O', 'U']) {
                    "an"
                } else {
                    "a"
                }
            )),
        )),
        None => Err(Problem::in_owner(
            owner,
            name,
            ErrorKind::UnknownName {
                what: format!("{kind} stage (stages may only refer to earlier stages)"),
                found: name.to_owned(),
                known: earlier
                    .iter()
                    .filter(|s| s.kind() == kind)
                    .map(|s| s.name().to_owned())
                    .collect(),
            },
        )),
    }
}
