//! A curriculum run for several seeds (its `seeds: [..]`, or `engine run --seed S` per array
//! task): each seed's run is an ordinary run folder `seed_<S>` under one parent, holding the
//! curriculum with that seed ([`Curriculum::with_seed`]), so that it resumes, shards and reports
//! as any run; [`crate::report::seeds`] pools them.

use std::path::{Path, PathBuf};

use super::{RunError, RunOptions, RunSummary, run_curriculum, run_dir};
use crate::config::Curriculum;
use crate::run_folder::CURRICULUM_HASH;
use crate::train::Progress;

/// The first characters of a seed's run folder under its parent.
pub const SEED_FOLDER_PREFIX: &str = "seed_";

/// The run folder of seed `seed` under `parent`.
pub fn seed_folder(parent: &Path, seed: u64) -> PathBuf {
    parent.join(format!("{SEED_FOLDER_PREFIX}{seed}"))
}

/// The parent folder of a run of `curriculum` for several seeds (`opts.out`, or
/// `runs/<name>`).
pub fn parent_folder(curriculum: &Curriculum, opts: &RunOptions) -> PathBuf {
    run_dir(curriculum, opts)
}

/// Runs `curriculum` once per seed of `seeds`, in order, each into its folder under the parent
/// folder. With `opts.resume`, a seed whose folder holds a run resumes it and the others start;
/// without it, a seed whose folder holds a run is refused as any run would be.
pub fn run_seeds(
    curriculum: &Curriculum,
    seeds: &[u64],
    opts: &RunOptions,
    progress: &mut dyn FnMut(&str) -> Box<dyn Progress>,
) -> Result<Vec<RunSummary>, RunError> {
    let parent = parent_folder(curriculum, opts);
    std::fs::create_dir_all(&parent)
        .map_err(|e| RunError::Folder(format!("{}: {e}", parent.display())))?;
    let mut done = Vec::with_capacity(seeds.len());
    for (k, &seed) in seeds.iter().enumerate() {
        let dir = seed_folder(&parent, seed);
        eprintln!(
            "seed {seed} ({} of {}): {}",
            k + 1,
            seeds.len(),
            dir.display()
        );
        let one = RunOptions {
            resume: opts.resume && dir.join(CURRICULUM_HASH).exists(),
            out: Some(dir),
            ..opts.clone()
        };
        done.push(run_curriculum(&curriculum.with_seed(seed), &one, progress)?);
    }
    Ok(done)
}
