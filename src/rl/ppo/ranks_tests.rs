//! Data-parallel PPO on the built-in task: K ranks as threads, their rows and networks
//! compared with each other, with the single-process run, and across a stop and resume.

use std::time::Duration;

use super::tests::{comparable, toy, toy_spec};
use super::*;
use crate::rl::collective::{VirtualRank, virtual_ranks};
use crate::rl::toy::PointReach;

/// Observations to compare policies on.
fn probe() -> Vec<f32> {
    (0..30).map(|k| (k as f32 * 0.37).sin()).collect()
}

/// What one rank of a run ends with: its rows, its actions on [`probe`], its normalisers.
type RankEnd = (Vec<UpdateRow>, Vec<f32>, Normalizer, Normalizer);

/// Runs `f` on every rank of `k`, each on its own thread with its own trainer.
fn on_ranks(
    k: usize,
    f: impl Fn(VirtualRank) -> Result<RankEnd, String> + Sync,
) -> Vec<Result<RankEnd, String>> {
    let handles = virtual_ranks(k, Duration::from_secs(60));
    std::thread::scope(|s| {
        let f = &f;
        let threads: Vec<_> = handles.into_iter().map(|h| s.spawn(move || f(h))).collect();
        threads
            .into_iter()
            .map(|t| t.join().expect("joins"))
            .collect()
    })
}

fn finish(mut t: Trainer<PointReach>, mut rows: Vec<UpdateRow>) -> Result<RankEnd, String> {
    while !t.finished() {
        rows.push(t.update()?);
    }
    Ok((rows, t.policy().act(&probe(), 10), t.norm, t.ret_norm))
}

fn spec() -> TrainSpec {
    let mut s = toy_spec(12 * 2048);
    s.ppo.normalize_returns = true;
    s.checkpoint_every = 2;
    s
}

#[test]
fn ranks_keep_identical_networks_and_learn_the_point_task() {
    let spec = spec();
    let ends = on_ranks(2, |h| {
        let t = Trainer::new_ranked(spec.clone(), toy(16), &Device::flex(), Box::new(h))?;
        finish(t, Vec::new())
    });
    let ends: Vec<RankEnd> = ends.into_iter().map(|e| e.expect("a rank")).collect();
    assert_eq!(
        comparable(&ends[0].0),
        comparable(&ends[1].0),
        "the same rows"
    );
    assert_eq!(ends[0].1, ends[1].1, "the same networks");
    assert_eq!((&ends[0].2, &ends[0].3), (&ends[1].2, &ends[1].3));
    let rows = &ends[0].0;
    // 12 × 2048 steps over two ranks of 2048 per update: 6 updates.
    assert_eq!(rows.len(), 6);
    assert_eq!(rows.last().map(|r| r.env_steps), Some(12 * 2048));
    let end = rows.last().expect("rows");
    assert!(end.success_rate > 0.9, "success {}", end.success_rate);
    // Both ranks' episodes are counted: as many as one process over all 32 environments.
    assert!(rows.iter().all(|r| r.rollout_episodes > 0));
    // The two ranks step different environments, so the run differs from one rank's.
    let mut solo = Trainer::new(spec.clone(), toy(16), &Device::flex()).expect("trainer");
    let first = solo.update().expect("update");
    assert_ne!(comparable(&[first]), comparable(&rows[..1]));
}

#[test]
fn a_stopped_data_parallel_run_resumes_to_the_same_rows_and_networks() {
    let spec = spec();
    let dir = std::env::temp_dir().join(format!("soccer_ranks_resume_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("ckpt.bin");
    let whole = on_ranks(2, |h| {
        let t = Trainer::new_ranked(spec.clone(), toy(16), &Device::flex(), Box::new(h))?;
        finish(t, Vec::new())
    });
    // Stopped at the checkpoint after update 2 (and an update past it, lost with the stop).
    let first = on_ranks(2, |h| {
        let mut t = Trainer::new_ranked(spec.clone(), toy(16), &Device::flex(), Box::new(h))?;
        let rows = vec![t.update()?, t.update()?];
        let streams = t.all_streams()?;
        if t.rank() == 0 {
            crate::rl::checkpoint::save_streams(&t, &streams, &path, "hash")?;
        }
        t.update()?;
        Ok((rows, Vec::new(), t.norm, t.ret_norm))
    });
    let rest = on_ranks(2, |h| {
        let t = crate::rl::checkpoint::resume_ranked(
            &path,
            toy(16),
            &Device::flex(),
            "hash",
            Box::new(h),
        )?;
        finish(t, Vec::new())
    });
    for r in 0..2 {
        let (w, f, x) = (
            whole[r].as_ref().expect("whole"),
            first[r].as_ref().expect("first"),
            rest[r].as_ref().expect("rest"),
        );
        let mut rows = f.0.clone();
        rows.extend(x.0.iter().cloned());
        assert_eq!(comparable(&rows), comparable(&w.0), "rank {r}'s rows");
        assert_eq!(x.1, w.1, "rank {r}'s networks");
        assert_eq!((&x.2, &x.3), (&w.2, &w.3), "rank {r}'s normalisers");
    }
    // Another number of ranks is refused.
    let alone = crate::rl::checkpoint::resume(&path, toy(16), &Device::flex(), "hash");
    let e = alone.err().expect("refused");
    assert!(
        e.contains("2 rank(s)") && e.contains("this one has 1"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_rank_that_fails_stops_the_others_with_its_error() {
    let spec = spec();
    let ends = on_ranks(2, |h| {
        let mut t = Trainer::new_ranked(spec.clone(), toy(16), &Device::flex(), Box::new(h))?;
        let rows = vec![t.update()?];
        if t.rank() == 1 {
            return Err("rank 1 broke".to_owned());
        }
        finish(t, rows)
    });
    assert_eq!(
        ends[1].as_ref().err().map(String::as_str),
        Some("rank 1 broke")
    );
    let e = ends[0].as_ref().err().expect("rank 0 stops too");
    assert!(e.contains("rank 1 of 2 has stopped"), "{e}");
}
