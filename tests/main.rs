//! The one integration-test crate (every file under `tests/` would otherwise link the whole
//! dependency tree again).

/// A counting allocator, installed for the whole test binary.
mod alloc;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

/// Helpers shared by the test modules.
mod util;

/// Every shipped scenario and curriculum loads.
mod shipped;

/// Every invalid fixture fails with the message it expects, at its line and column.
mod errors;

/// Broken copies of the shipped files: loaded or refused with a file and position, never a panic
/// or a hang (a property test).
mod mutate;

/// Snapshots of the resolved scenarios, their first points and the resolved curricula.
mod snapshots;

/// The `engine` command: exit statuses, `sample` output, `--resolved` round trips, resumes.
mod cli;

/// Kills at random moments that resume to the uninterrupted run, and Ctrl-C with status 130.
mod stops;

/// Command-line numbers: each bad flag exits 2 naming itself; a rounded one says so.
mod flags;

/// The R1 robot file and URDF loading.
mod robot;

/// The physics world: standing, the ball, the goal, isolation, determinism.
mod sim;

/// Evaluation shards merged into the unsharded rows.
mod shard;

/// A curriculum run for several seeds and its pooled report.
mod seeds;

/// The observation and action layout: the contract a trained policy is bound to.
mod layout;

/// The shooting environment: a scripted episode.
mod env;

/// Reports: the paper's tables from fixture rows, plots, rebuilding, resuming a run.
mod report;

/// The shipped policy's pinned rows.
mod policy;

/// `engine bench kick`: kick starts behind the ball, shot figures, rows independent of waves.
mod kick;

/// The baseline's walking skill (stand, walk, turn) and its rules scoring from P1.
mod walk;

/// Episode replays: rows equal to eval's, GIF frames, filmstrips, the report's picks.
mod replay;

/// ONNX export checked in a real ONNX runtime, and its contract.
mod export;

/// `cargo build` and `cargo test` resolve the same dependency features.
mod build;

/// The documentation's relative links resolve and the scenarios and curricula it names load.
mod docs;

/// The locomotion task: validation, training and exact resume, seeded pushes and commands, the
/// walking bench on scripted commands.
mod locomotion;

/// Data-parallel training: virtual ranks, MPI processes (feature `mpi`), resumes, stalls.
mod ranks;

/// The adaptive ball distribution in training: logged weights, exact resume.
mod adaptive;

/// One writer per run folder: a second writer exits 2, a killed run's lock blocks nothing.
mod writers;

/// Episodes played in the mirror image (a walk prior's `mirror_left`).
mod mirror;
