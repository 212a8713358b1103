//! Checkpoints: one file holding the networks, the optimiser state, the normaliser, every random
//! stream, the counters and a hash of the resolved configuration. Written to a temporary file and
//! renamed, so a crash never leaves a half-written checkpoint in place of the last good one.
//!
//! Layout: the magic line, then three length-prefixed (u64, little-endian) blocks: a JSON header,
//! the model (burnpack bytes), the optimiser state (burnpack bytes). The framing is
//! [`crate::run_folder::checkpoint_file`]'s; this module fills the blocks and reads them back.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};

use super::collective::{Collective, Solo};
use super::net::ActorCritic;
use super::normalizer::Normalizer;
use super::policy::Policy;
use super::ppo::ranks::Streams;
use super::ppo::{Counters, Shape, TrainSpec, Trainer};
use super::vec_task::VecTask;
use crate::config::locomotion::LocoLayout;
use crate::rng::{self, RngState};
use crate::run_folder::{checkpoint_file, write_atomic};
use crate::task::layout::PolicyLayout;

/// What a checkpoint says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// SHA-256 of the resolved configuration the run was started with.
    pub config_hash: String,
    /// The run's training settings.
    pub spec: TrainSpec,
    /// The networks' shape.
    pub shape: Shape,
    /// Steps, updates, episodes.
    pub counters: Counters,
    /// Observation normalisation.
    pub normalizer: Normalizer,
    /// The policy stream (action noise, shuffles); rank 0's in a data-parallel run.
    pub rng: RngState,
    /// The environments' streams at the checkpoint boundary, before its resets (every rank's,
    /// rank after rank, in a data-parallel run).
    pub env_rngs: Vec<RngState>,
    /// The ranks of a data-parallel run (absent for one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranks: Option<usize>,
    /// The policy streams of ranks 1.. of a data-parallel run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rank_rngs: Vec<RngState>,
    /// The observation and action layout the policy is bound to (absent in checkpoints of
    /// tasks other than the shooting task, and in those written before layouts were recorded:
    /// the paper's 59 observations and 12 residuals on the gait prior).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<PolicyLayout>,
    /// The locomotion layout a locomotion policy is bound to (absent for other tasks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locomotion_layout: Option<LocoLayout>,
    /// The commands a locomotion policy was trained on: the range it is known to cover (not
    /// checked on resume or `--init-from`, so that a curriculum may widen it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locomotion_commands: Option<crate::config::locomotion::CommandSpec>,
    /// The running statistics of the discounted return, in runs with `normalize_returns` (the
    /// critic's values are in its units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_normalizer: Option<Normalizer>,
    /// What an adaptive ball distribution has learnt (runs that draw their balls so).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_state: Option<crate::sampling::adaptive::AdaptiveState>,
}

/// Refuses a task whose layout differs from the stored policy's, naming both.
fn check_layout(stored: Option<&PolicyLayout>, task: Option<&PolicyLayout>) -> Result<(), String> {
    check_layout_by(stored, task, |a, b| a == b)
}

/// [`check_layout`] for a run started from a stored policy: the layouts `same` says start one
/// another ([`PolicyLayout::starts`]).
fn check_layout_by(
    stored: Option<&PolicyLayout>,
    task: Option<&PolicyLayout>,
    same: impl Fn(&PolicyLayout, &PolicyLayout) -> bool,
) -> Result<(), String> {
    match (stored, task) {
        (Some(a), Some(b)) if !same(a, b) => Err(format!(
            "the stored policy's layout ({}) differs from this run's ({}): a policy is bound to \
             the observation and action layout it was trained with",
            describe(a),
            describe(b)
        )),
        _ => Ok(()),
    }
}

/// Refuses a task of another kind or locomotion layout than the stored policy's: a locomotion
/// policy plays only the locomotion layout it was trained with, and no other task plays it.
fn check_locomotion(stored: Option<&LocoLayout>, task: Option<&LocoLayout>) -> Result<(), String> {
    check_locomotion_by(stored, task, |a, b| a == b)
}

/// [`check_locomotion`] for a run started from a stored policy: the layouts `same` says start
/// one another ([`LocoLayout::starts`]).
fn check_locomotion_by(
    stored: Option<&LocoLayout>,
    task: Option<&LocoLayout>,
    same: impl Fn(&LocoLayout, &LocoLayout) -> bool,
) -> Result<(), String> {
    let text = |l: Option<&LocoLayout>| match l {
        Some(l) => format!(
            "locomotion, {} observations {:?}, actions {}",
            l.observation_len(),
            l.observation,
            crate::config::to_ron("", &l.action)
                .replace('\n', " ")
                .chars()
                .take(200)
                .collect::<String>()
        ),
        None => "not a locomotion layout".to_owned(),
    };
    match (stored, task) {
        (Some(a), Some(b)) if same(a, b) => return Ok(()),
        (None, None) => return Ok(()),
        _ => {}
    }
    Err(format!(
        "the stored policy's layout ({}) differs from this run's ({}): a policy is bound to \
         the observation and action layout it was trained with",
        text(stored),
        text(task)
    ))
}

/// A layout in one line: sizes, prior and extras.
pub fn describe(l: &PolicyLayout) -> String {
    let prior = match &l.actions.prior {
        crate::control::Prior::Gait => "gait prior".to_owned(),
        crate::control::Prior::Walk(w) => format!("walk prior {w:?}"),
    };
    format!(
        "{} observations, {} actions, {prior}, extras {:?}, actions {}",
        l.observation_len(),
        l.action_len(),
        l.observation_extras,
        crate::config::to_ron("", &l.actions).replace('\n', " ")
    )
}

/// A checkpoint read back.
pub struct Stored {
    /// Its header.
    pub header: Header,
    model: Vec<u8>,
    optim: Vec<u8>,
}

/// Writes `trainer`'s state to `path` (temporary file + rename).
pub fn save<T: VecTask>(
    trainer: &Trainer<T>,
    path: &Path,
    config_hash: &str,
) -> Result<(), String> {
    let streams = Streams {
        policy: vec![RngState::of(&trainer.rng)],
        envs: trainer.boundary_rngs.iter().map(RngState::of).collect(),
    };
    save_streams(trainer, &streams, path, config_hash)
}

/// As [`save`], with every rank's `streams` ([`Trainer::all_streams`]): what rank 0 of a
/// data-parallel run writes.
pub fn save_streams<T: VecTask>(
    trainer: &Trainer<T>,
    streams: &Streams,
    path: &Path,
    config_hash: &str,
) -> Result<(), String> {
    let ranks = streams.policy.len();
    let header = Header {
        config_hash: config_hash.to_owned(),
        spec: trainer.spec.clone(),
        shape: Shape {
            net: trainer.spec.net.clone(),
            obs_dim: trainer.task.obs_dim(),
            act_dim: trainer.task.act_dim(),
        },
        counters: Counters {
            steps: trainer.steps,
            updates: trainer.updates,
            episodes: trainer.episodes,
        },
        normalizer: trainer.norm.clone(),
        rng: streams.policy[0].clone(),
        env_rngs: streams.envs.clone(),
        ranks: (ranks > 1).then_some(ranks),
        rank_rngs: streams.policy[1..].to_vec(),
        layout: trainer.task.layout(),
        locomotion_layout: trainer.task.locomotion_layout(),
        locomotion_commands: trainer.task.locomotion_commands(),
        return_normalizer: trainer
            .spec
            .ppo
            .normalize_returns
            .then(|| trainer.ret_norm.clone()),
        ball_state: trainer.task.ball_state(),
    };
    let json = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
    let model = trainer
        .model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| format!("cannot serialise the networks: {e:?}"))?;
    let optim = trainer
        .optim
        .into_bytes()
        .map_err(|e| format!("cannot serialise the optimiser: {e:?}"))?;
    write_atomic(path, &checkpoint_file::frame(&json, &model, &optim))
}

/// Reads the checkpoint or policy file at `path` (at most
/// [`checkpoint_file::MAX_CHECKPOINT_BYTES`]).
pub fn read(path: &Path) -> Result<Stored, String> {
    let blocks = checkpoint_file::read(path)?;
    if !blocks.checksummed {
        note_unchecked(path);
    }
    let header: Header = serde_json::from_slice(&blocks.header)
        .map_err(|e| checkpoint_file::malformed_header(path, &e))?;
    Ok(Stored {
        header,
        model: blocks.model,
        optim: blocks.optim,
    })
}

/// Says once per file on stderr that `path` carries no digests (a v1 checkpoint), and how to
/// give it them.
fn note_unchecked(path: &Path) {
    static NOTED: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    let mut noted = NOTED.lock().unwrap_or_else(|e| e.into_inner());
    if !noted.iter().any(|p| p == path) {
        noted.push(path.to_path_buf());
        eprintln!(
            "note: {} is a v1 checkpoint without block digests, so damage to it cannot be told; \
             `engine strip {} --out FILE` writes its policy with them",
            path.display(),
            path.display()
        );
    }
}

impl Stored {
    /// Whether the file holds a policy alone (written by [`Stored::write_policy`]).
    pub fn policy_only(&self) -> bool {
        self.optim.is_empty()
    }

    /// Writes the policy alone to `path` (temporary file + rename): the header without the
    /// random streams, the networks, and an empty optimiser block.
    pub fn write_policy(&self, path: &Path) -> Result<(), String> {
        let header = Header {
            rng: RngState::of(&rng::stream(0, rng::POLICY_STREAM)),
            env_rngs: Vec::new(),
            ranks: None,
            rank_rngs: Vec::new(),
            ball_state: None,
            ..self.header.clone()
        };
        let json = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
        write_atomic(path, &checkpoint_file::frame(&json, &self.model, &[]))
    }

    /// The networks, on `device`.
    pub fn model(&self, device: &Device) -> Result<ActorCritic, String> {
        let s = &self.header.shape;
        // The weights drawn here are overwritten by the stored ones.
        let mut scratch = rng::stream(0, rng::INIT_STREAM);
        let fresh = ActorCritic::new(&s.net, s.obs_dim, s.act_dim, &mut scratch, device);
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(self.model.clone()))
            .map_err(|e| format!("malformed networks: {e:?}"))?;
        fresh
            .try_load_record(record)
            .map_err(|e| format!("the stored networks do not fit their shape: {e:?}"))
    }

    /// The policy for acting (no gradients).
    pub fn policy(&self, device: &Device) -> Result<Policy, String> {
        let model = self.model(device)?.valid();
        Ok(Policy::from_parts(
            model,
            self.header.normalizer.clone(),
            self.header.shape.net.activation,
        ))
    }
}

/// Continues the run stored at `path` over `task`. Refused when the configuration's hash or the
/// task's shape differ from the stored run's.
pub fn resume<T: VecTask>(
    path: &Path,
    task: T,
    device: &Device,
    config_hash: &str,
) -> Result<Trainer<T>, String> {
    resume_ranked(path, task, device, config_hash, Box::new(Solo))
}

/// As [`resume`], as rank `comm.rank()` of a data-parallel run: refused unless the run was
/// stored by as many ranks.
pub fn resume_ranked<T: VecTask>(
    path: &Path,
    task: T,
    device: &Device,
    config_hash: &str,
    comm: Box<dyn Collective>,
) -> Result<Trainer<T>, String> {
    let stored = read(path)?;
    let h = &stored.header;
    let at = |what: String| format!("{}: {what}", path.display());
    if stored.policy_only() {
        return Err(at(
            "holds a policy alone (no optimiser state): start a new run from it with \
             --init-from"
                .to_owned(),
        ));
    }
    if h.config_hash != config_hash {
        return Err(at(format!(
            "written by a run whose configuration hashes to {}, but this run's hashes to {}: \
             refusing to resume a changed configuration (start a new run, or start from this \
             policy with --init-from)",
            h.config_hash, config_hash
        )));
    }
    let (rank, ranks) = (comm.rank(), comm.size());
    if h.ranks.unwrap_or(1) != ranks {
        return Err(at(format!(
            "stored by a run of {} rank(s); this one has {ranks}: a data-parallel run resumes \
             only with the ranks it was started with",
            h.ranks.unwrap_or(1)
        )));
    }
    if (h.shape.obs_dim, h.shape.act_dim, h.env_rngs.len())
        != (task.obs_dim(), task.act_dim(), task.envs() * ranks)
    {
        return Err(at(format!(
            "stored for {} environments of {} observations and {} actions; this run has {}, {} \
             and {}",
            h.env_rngs.len() / ranks,
            h.shape.obs_dim,
            h.shape.act_dim,
            task.envs(),
            task.obs_dim(),
            task.act_dim()
        )));
    }
    check_layout(h.layout.as_ref(), task.layout().as_ref()).map_err(at)?;
    check_locomotion(
        h.locomotion_layout.as_ref(),
        task.locomotion_layout().as_ref(),
    )
    .map_err(at)?;
    let ad = device.clone().autodiff();
    let model = stored.model(&ad).map_err(at)?;
    let optim = super::ppo::optimizer(&h.spec.ppo)
        .from_bytes(Bytes::from_bytes_vec(stored.optim.clone()))
        .map_err(|e| at(format!("malformed optimiser state: {e:?}")))?;
    let rng = match rank {
        0 => &h.rng,
        r => h
            .rank_rngs
            .get(r - 1)
            .ok_or_else(|| at(format!("holds no stream of rank {r}")))?,
    };
    let rng = rng.restore().map_err(at)?;
    let n = task.envs();
    let envs = h.env_rngs[rank * n..(rank + 1) * n]
        .iter()
        .map(RngState::restore)
        .collect::<Result<Vec<_>, _>>()
        .map_err(at)?;
    let c = &h.counters;
    let mut task = task;
    if let Some(state) = &h.ball_state {
        // Before the restored trainer's first resets, which draw with these weights.
        task.restore_ball_state(state.clone()).map_err(at)?;
    }
    Trainer::restored(
        h.spec.clone(),
        task,
        device,
        model,
        optim,
        (
            h.normalizer.clone(),
            h.return_normalizer
                .clone()
                .unwrap_or_else(|| Normalizer::new(1)),
        ),
        rng,
        envs,
        c,
        comm,
    )
}

/// A fresh run whose networks and normaliser start from the policy stored at `path` (a later
/// training stage continuing an earlier one's policy); the optimiser, counters and streams start
/// anew.
pub fn init_from<T: VecTask>(
    path: &Path,
    spec: TrainSpec,
    task: T,
    device: &Device,
) -> Result<Trainer<T>, String> {
    init_from_ranked(path, spec, task, device, Box::new(Solo))
}

/// As [`init_from`], as rank `comm.rank()` of a data-parallel run.
pub fn init_from_ranked<T: VecTask>(
    path: &Path,
    spec: TrainSpec,
    task: T,
    device: &Device,
    comm: Box<dyn Collective>,
) -> Result<Trainer<T>, String> {
    let stored = read(path)?;
    let at = |what: String| format!("{}: {what}", path.display());
    let s = &stored.header.shape;
    if (s.obs_dim, s.act_dim) != (task.obs_dim(), task.act_dim()) || s.net != spec.net {
        return Err(at(format!(
            "the stored policy ({} observations, {} actions, hidden {:?}) does not fit this run \
             ({}, {}, hidden {:?})",
            s.obs_dim,
            s.act_dim,
            s.net.hidden,
            task.obs_dim(),
            task.act_dim(),
            spec.net.hidden
        )));
    }
    check_layout_by(
        stored.header.layout.as_ref(),
        task.layout().as_ref(),
        PolicyLayout::starts,
    )
    .map_err(at)?;
    check_locomotion_by(
        stored.header.locomotion_layout.as_ref(),
        task.locomotion_layout().as_ref(),
        LocoLayout::starts,
    )
    .map_err(at)?;
    let model = stored.model(&device.clone().autodiff()).map_err(at)?;
    let mut t = Trainer::new_ranked(spec, task, device, comm)?;
    t.model = model;
    t.norm = stored.header.normalizer.clone();
    if let Some(r) = &stored.header.return_normalizer {
        // The critic continues in the units it learned.
        t.ret_norm = r.clone();
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::num::NonNegative;
    use crate::control::{Prior, WalkPrior};

    fn layout(prior: Prior) -> PolicyLayout {
        let scenario = crate::config::Scenario::load("scenarios/full_region.ron".as_ref())
            .expect("the shipped scenario loads");
        let mut l = scenario.spec().task.policy_layout();
        l.actions.prior = prior;
        l
    }

    #[test]
    fn a_policy_is_refused_on_another_layout_of_the_same_size() {
        let scale = |v: f64| NonNegative::new(v).expect("non-negative");
        let walk = |vx: f64| {
            Prior::Walk(WalkPrior {
                vx_gain: scale(vx),
                vy_gain: scale(0.1),
                yaw_rate_gain: scale(0.5),
                skill: None,
                rules: None,
                skill_sha256: None,
                clamp_command: false,
                kick: None,
                kick_sha256: None,
                approach: None,
                approach_sha256: None,
                mirror_left: false,
                mirror_right: false,
            })
        };
        let (a, b) = (layout(walk(0.2)), layout(walk(0.3)));
        assert_eq!(
            (a.observation_len(), a.action_len()),
            (b.observation_len(), b.action_len())
        );
        assert!(check_layout(Some(&a), Some(&a)).is_ok());
        let e = check_layout(Some(&a), Some(&b)).expect_err("another layout");
        assert!(e.contains("layout") && e.contains("vx_gain"), "{e}");
        let paper = layout(Prior::Gait);
        let e = check_layout(Some(&paper), Some(&a)).expect_err("gait vs walk prior");
        assert!(e.contains("gait prior") && e.contains("walk prior"), "{e}");
        // Checkpoints of other tasks record none: only their shapes are checked.
        assert!(check_layout(None, Some(&a)).is_ok());
    }

    #[test]
    fn a_policy_starts_a_run_that_clamps_its_command_or_rescales_its_residuals_but_does_not_resume_one()
     {
        let a = layout(Prior::Walk(WalkPrior {
            vx_gain: NonNegative::new(0.5).expect("non-negative"),
            vy_gain: NonNegative::new(0.5).expect("non-negative"),
            yaw_rate_gain: NonNegative::new(0.5).expect("non-negative"),
            skill: Some("skill.bin".into()),
            rules: None,
            skill_sha256: None,
            clamp_command: false,
            kick: None,
            kick_sha256: None,
            approach: None,
            approach_sha256: None,
            mirror_left: false,
            mirror_right: false,
        }));
        let mut clamped = a.clone();
        if let Prior::Walk(w) = &mut clamped.actions.prior {
            w.clamp_command = true;
        }
        assert!(check_layout_by(Some(&a), Some(&clamped), PolicyLayout::starts).is_ok());
        assert!(check_layout(Some(&a), Some(&clamped)).is_err());
        let mut faster = a.clone();
        if let Prior::Walk(w) = &mut faster.actions.prior {
            w.vx_gain = NonNegative::new(0.6).expect("non-negative");
        }
        assert!(check_layout_by(Some(&a), Some(&faster), PolicyLayout::starts).is_err());
        // The residuals' phase scales c_t weigh the same outputs: a policy starts a run with
        // its walking residuals off, but does not resume one.
        let mut kick_only = a.clone();
        kick_only.actions.approach_scale = NonNegative::new(0.0).expect("non-negative");
        kick_only.actions.kick_scale = NonNegative::new(1.5).expect("non-negative");
        assert!(check_layout_by(Some(&a), Some(&kick_only), PolicyLayout::starts).is_ok());
        assert!(check_layout(Some(&a), Some(&kick_only)).is_err());
        // ... and a kick policy plays through the scales of the layout it kicks for.
        assert!(kick_only.kicks_for(&a) && a.kicks_for(&kick_only));
        assert!(!faster.kicks_for(&a));
    }
}
