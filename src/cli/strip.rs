//! `engine strip`: write a checkpoint's policy alone.

use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine strip`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The file plays with `engine eval --policy` and starts runs with `engine train --init-from` or a
curriculum's `init_checkpoint`, exactly as the checkpoint would; it cannot be resumed.

With --kick the policy file plays with that kick policy (as `engine eval --policy CHECKPOINT
--kick KICK` would): its layout's walk prior names the kick file as given (as read from the
working directory, so give it as the file will be found from there) and pins its SHA-256. A kick
policy of another layout is refused. With --mirror-left it plays the trials whose ball starts
left of the goal's axis in the mirror image (as `engine eval --mirror-left` would: the walk
prior's `mirror_left`); --mirror-right those right of it.

With --walk-skill the policy walks on that learned walking skill (a locomotion policy file,
named as --kick names its file, its SHA-256 pinned): a skill moved to another path keeps every
episode as it was (the same SHA-256); another skill is one the policy was not trained on, and a
note says so. Rebind a kick policy first, then the policy that plays it (a kick must walk on
the same skill as its shooter). With --approach a kick drill's policy has that shooting policy
play the phases before the kick (the walk prior's `approach`).

With --walker a walking skill of residuals on the hand-written walker plays them on that gains
file's walker instead of the one it was trained on (its layout names the new gains); measure it
with `engine bench walk --skill FILE` (or before writing it, `--skill CHECKPOINT --walker
GAINS`).

Examples:
  engine strip runs/walk_prior/weak_region/checkpoint.bin --out policies/walk_prior.bin
  engine strip runs/control/checkpoint.bin --kick policies/skill_kick.bin --mirror-left --out policies/skill_shooter.bin
  engine strip policies/skill_kick.bin --walk-skill policies/walk_skill_stepping.bin --out policies/skill_kick.bin")]
pub struct Args {
    /// The checkpoint.
    checkpoint: PathBuf,
    /// Where to write the policy.
    #[arg(long)]
    out: PathBuf,
    /// A kick policy (a shooting policy of the checkpoint's layout, trained on a kick drill) to
    /// play the KickTrain and PostKick phases: the walk prior's `kick` of the written layout.
    #[arg(long)]
    kick: Option<PathBuf>,
    /// A learned walking skill (a locomotion policy file) for the walk prior to walk on: the
    /// walk prior's `skill` of the written layout.
    #[arg(long)]
    walk_skill: Option<PathBuf>,
    /// A shooting policy of the checkpoint's layout to play every phase before the kick (a kick
    /// drill's): the walk prior's `approach` of the written layout.
    #[arg(long)]
    approach: Option<PathBuf>,
    /// For a walking skill of residuals on the hand-written walker: the walker's gains file the
    /// written skill plays its residuals on, in place of the gains it was trained on.
    #[arg(long, conflicts_with_all = ["kick", "walk_skill", "approach", "mirror_left", "mirror_right"])]
    walker: Option<PathBuf>,
    /// Play the trials whose ball starts left of the goal's axis in the mirror image: the walk
    /// prior's `mirror_left` of the written layout.
    #[arg(long, conflicts_with = "mirror_right")]
    mirror_left: bool,
    /// The same for the trials whose ball starts right of the goal's axis (`mirror_right`).
    #[arg(long)]
    mirror_right: bool,
}

/// Reads the checkpoint of `args` and writes its policy to `--out`.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    let Args {
        checkpoint,
        out,
        kick,
        walk_skill,
        approach,
        walker,
        mirror_left,
        mirror_right,
    } = args;
    let with = super::player::With {
        skill: walk_skill.as_deref(),
        approach: approach.as_deref(),
        kick: kick.as_deref(),
        mirror: crate::task::mirror::Side::of_flags(mirror_left, mirror_right),
    };
    let mut stored = crate::rl::checkpoint::read(&checkpoint).map_err(Failure::Usage)?;
    let layout = stored.header.layout.as_mut();
    super::player::played_as(layout, &checkpoint, with)?;
    let mut with = super::player::how_played(with);
    if let Some(w) = &walker {
        let gains = crate::walk::WalkGains::load(w)?;
        let on = |why: &str| Failure::Usage(format!("--walker: {}: {why}", checkpoint.display()));
        let loco = stored
            .header
            .locomotion_layout
            .as_mut()
            .ok_or_else(|| on("not a locomotion policy"))?;
        loco.set_walker(gains).map_err(|why| on(&why))?;
        with = format!(" on the walker of {}", w.display());
    }
    stored.write_policy(&out).map_err(Failure::Failed)?;
    eprintln!(
        "wrote the policy of {} ({} updates){with} to {}",
        checkpoint.display(),
        stored.header.counters.updates,
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
