//! A kick of its own (beyond the paper): a shooting policy trained on kicks (a scenario's
//! `task.kick_drill`) plays the KickTrain and PostKick phases of another policy's episodes (a
//! walk prior's `kick`); for a kick drill, the other way round, a shooter's policy plays the
//! phases before them (`approach`). [`KickPlayer`] reads such a policy, checks that it was
//! trained on the same layout, and gives its actions for the environments in its phases; the
//! environment puts them in place of the actions it was given, before the smoothing of Eq. 1.

use std::path::Path;
use std::sync::Arc;

use super::layout::PolicyLayout;
use super::phases::Phase;
use crate::rl::policy::Policy;

/// Whether the kick policy plays in `phase`: from the line-up's end (KickTrain) until the next
/// attempt begins (PostKick's end).
pub fn kick_phase(phase: Phase) -> bool {
    matches!(phase, Phase::KickTrain | Phase::PostKick)
}

/// Refuses a kick policy (read from `path`, trained on `trained`) for environments of `layout`:
/// one that is no shooting policy, or one of another layout up to the kick itself and the
/// files' paths ([`PolicyLayout::kicks_for`]).
pub fn check_layout(
    path: &Path,
    trained: Option<&PolicyLayout>,
    layout: &PolicyLayout,
) -> Result<(), String> {
    let Some(trained) = trained else {
        return Err(format!(
            "{}: not a shooting policy (its checkpoint has no shooting layout)",
            path.display()
        ));
    };
    if layout.kicks_for(trained) {
        return Ok(());
    }
    Err(format!(
        "{}: trained on another layout ({}) than this scenario's ({}); a kick policy is trained \
         on the very action path and observation it plays",
        path.display(),
        crate::rl::checkpoint::describe(trained),
        crate::rl::checkpoint::describe(layout)
    ))
}

/// `layout` with the policy of `kick` (a file as read from the working directory) playing its
/// kick: the walk prior's `kick`, pinned by the file's SHA-256 (`engine eval --kick`, `engine
/// strip --kick`). Refused for a layout without a walk prior, an unreadable file, or a kick
/// policy of another layout ([`check_layout`]).
pub fn bundle(layout: &PolicyLayout, kick: &Path) -> Result<PolicyLayout, String> {
    bundled(layout, kick, true)
}

/// `layout` with the policy of `approach` (a file as read from the working directory) playing
/// every phase but the kick's (a kick drill's approach): the walk prior's `approach`, pinned by
/// the file's SHA-256 (`engine strip --approach`). Refused as [`bundle`] refuses.
pub fn bundle_approach(layout: &PolicyLayout, approach: &Path) -> Result<PolicyLayout, String> {
    bundled(layout, approach, false)
}

/// `layout` with the policy of `file` playing the kick phases (`kicks`) or all the others.
fn bundled(layout: &PolicyLayout, file: &Path, kicks: bool) -> Result<PolicyLayout, String> {
    let mut bundled = layout.clone();
    let crate::control::Prior::Walk(w) = &mut bundled.actions.prior else {
        return Err(format!(
            "the policy plays the gait prior; {} plays through a walk prior",
            if kicks {
                "a kick policy"
            } else {
                "an approach"
            }
        ));
    };
    let (named, sha) = if kicks {
        (&mut w.kick, &mut w.kick_sha256)
    } else {
        (&mut w.approach, &mut w.approach_sha256)
    };
    *named = Some(file.display().to_string());
    *sha = Some(crate::config::sha256_file_hex(file)?);
    let stored = crate::rl::checkpoint::read(file)?;
    check_layout(file, stored.header.layout.as_ref(), &bundled)?;
    Ok(bundled)
}

/// `layout` walking on the learned skill of `skill` (a locomotion policy file as read from the
/// working directory): the walk prior's `skill`, pinned by the file's SHA-256 (`engine strip
/// --walk-skill`), and the SHA-256 it had before (`None` without a skill). The same digest names
/// the same skill moved to another path, and every episode plays as before; another digest is
/// another skill, which the policy was not trained on. Refused for a layout without a walk prior
/// or a file that is no locomotion policy.
pub fn rebind_skill(
    layout: &PolicyLayout,
    skill: &Path,
) -> Result<(PolicyLayout, Option<String>), String> {
    let mut bound = layout.clone();
    let crate::control::Prior::Walk(w) = &mut bound.actions.prior else {
        return Err("the policy plays the gait prior; a walking skill plays a walk prior".into());
    };
    crate::run_folder::checkpoint_file::check_locomotion(skill)?;
    let before = w.skill_sha256.take();
    w.skill = Some(skill.display().to_string());
    w.skill_sha256 = Some(crate::config::sha256_file_hex(skill)?);
    Ok((bound, before))
}

/// Refuses `layout` when a kick or approach policy its walk prior names (as read from the
/// working directory) is not of its layout: after a new walking skill, a player that still
/// walks on the old one (rebind it first, then name it again).
pub fn check_players(layout: &PolicyLayout) -> Result<(), String> {
    let crate::control::Prior::Walk(w) = &layout.actions.prior else {
        return Ok(());
    };
    for (what, file) in [("kick", &w.kick), ("approach", &w.approach)] {
        if let Some(file) = file {
            let path = Path::new(file);
            let stored = crate::rl::checkpoint::read(path)?;
            check_layout(path, stored.header.layout.as_ref(), layout)
                .map_err(|why| format!("its {what} policy: {why}"))?;
        }
    }
    Ok(())
}

/// A policy that plays the kick phases, or the others, read from its file.
#[derive(Clone, Debug)]
pub struct KickPlayer {
    policy: Arc<Policy>,
    /// Whether it plays the kick phases ([`kick_phase`]) or all the others.
    kicks: bool,
}

impl KickPlayer {
    /// Reads the kick policy of `path` for environments of `layout`, refusing a file that holds
    /// no shooting policy or one of another layout (up to the kick itself and the files'
    /// paths, [`PolicyLayout::kicks_for`]).
    /// `kicks`: whether it plays the kick phases or all the others.
    pub fn load(path: &Path, layout: &PolicyLayout, kicks: bool) -> Result<KickPlayer, String> {
        let stored = crate::rl::checkpoint::read(path)?;
        check_layout(path, stored.header.layout.as_ref(), layout)?;
        let policy = stored.policy(&burn::tensor::Device::flex())?;
        Ok(KickPlayer {
            policy: Arc::new(policy),
            kicks,
        })
    }

    /// The policy's actions (its mean, in the action box) for the environments whose phase is
    /// one it plays, read from their observation rows; `None` for the others.
    pub fn actions(&self, phases: &[Phase], obs: &[Vec<f32>]) -> Vec<Option<Vec<f32>>> {
        let kicking: Vec<usize> = (0..phases.len())
            .filter(|&i| kick_phase(phases[i]) == self.kicks)
            .collect();
        let mut out = vec![None; phases.len()];
        if kicking.is_empty() {
            return out;
        }
        let rows: Vec<f32> = kicking
            .iter()
            .flat_map(|&i| obs[i].iter().copied())
            .collect();
        let acts = self.policy.act(&rows, kicking.len());
        let per = acts.len() / kicking.len();
        for (k, &i) in kicking.iter().enumerate() {
            out[i] = Some(acts[k * per..(k + 1) * per].to_vec());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kick_plays_from_kick_train_to_the_next_attempt() {
        assert!(!kick_phase(Phase::MoveToKickPoint));
        assert!(!kick_phase(Phase::FaceGoal));
        assert!(kick_phase(Phase::KickTrain));
        assert!(kick_phase(Phase::PostKick));
    }
}
