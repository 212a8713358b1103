//! Evaluation shards: an evaluation's trials split into N contiguous blocks, each played by its
//! own process (a Slurm array task, a Kubernetes Indexed Job pod, a shell loop), and the shard
//! files joined again into exactly the rows one process would have written.
//!
//! Every trial depends only on its position and the controller ([`crate::eval`]), so a shard's
//! rows are the unsharded rows of its trials, byte for byte. A shard file is those rows as CSV
//! (header included) after one line that says what they are a shard of:
//!
//! ```text
//! # soccer_engine eval shard: shard=1/4 trials=50..100 total=200 scenario=<sha256> controller=<id> time_limit_s=30
//! ```
//!
//! [`merge`] refuses shards of different scenarios, controllers, limits or splits, overlapping or
//! missing shards, and a shard whose rows are not its trials (a cut-off file).

use std::ops::Range;

use serde::{Deserialize, Serialize};

/// The first bytes of a shard file's first line.
pub const SHARD_LINE: &str = "# soccer_engine eval shard: ";

/// Shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, `0..count`.
    pub index: usize,
    /// How many shards the trials are split into.
    pub count: usize,
}

/// Where a process's shard comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShardSource {
    /// Written out: `I/N`.
    Explicit(Shard),
    /// A Slurm job array: `SLURM_ARRAY_TASK_ID` (from `SLURM_ARRAY_TASK_MIN` in steps of
    /// `SLURM_ARRAY_TASK_STEP`) of `SLURM_ARRAY_TASK_COUNT`.
    Slurm,
    /// A Kubernetes Indexed Job of this many completions: `JOB_COMPLETION_INDEX`.
    IndexedJob(usize),
}

impl Shard {
    /// Reads `I/N` (0 <= I < N); `slurm` is [`ShardSource::Slurm`].
    pub fn parse_source(text: &str) -> Result<ShardSource, String> {
        if text == "slurm" {
            return Ok(ShardSource::Slurm);
        }
        let expected =
            || format!("expected I/N (shard I of N, 0 <= I < N) or `slurm`, found `{text}`");
        let (i, n) = text.split_once('/').ok_or_else(expected)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| expected())?,
            n.trim().parse().map_err(|_| expected())?,
        );
        Shard::new(index, count).map(ShardSource::Explicit)
    }

    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "shard {index} of {count}: expected 0 <= index < count"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard `source` names, reading the environment through `var` where it says to.
    pub fn resolve(
        source: &ShardSource,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Shard, String> {
        let number = |name: &str, default: Option<usize>| -> Result<usize, String> {
            match var(name) {
                Some(v) => v
                    .trim()
                    .parse()
                    .map_err(|_| format!("{name}={v}: expected a whole number")),
                None => default.ok_or_else(|| format!("{name} is not set")),
            }
        };
        match source {
            ShardSource::Explicit(s) => Ok(*s),
            ShardSource::Slurm => {
                let id = number("SLURM_ARRAY_TASK_ID", None)
                    .map_err(|e| format!("--shard slurm: {e} (not inside a Slurm job array?)"))?;
                let count = number("SLURM_ARRAY_TASK_COUNT", None)
                    .map_err(|e| format!("--shard slurm: {e}"))?;
                let min = number("SLURM_ARRAY_TASK_MIN", Some(0))?;
                let step = number("SLURM_ARRAY_TASK_STEP", Some(1))?.max(1);
                if id < min || !(id - min).is_multiple_of(step) {
                    return Err(format!(
                        "--shard slurm: task {id} is not in the array {min}, {}, ...",
                        min + step
                    ));
                }
                Shard::new((id - min) / step, count).map_err(|e| format!("--shard slurm: {e}"))
            }
            ShardSource::IndexedJob(count) => {
                let index = number("JOB_COMPLETION_INDEX", None).map_err(|e| {
                    format!("--shards {count}: {e} (not inside a Kubernetes Indexed Job?)")
                })?;
                Shard::new(index, *count).map_err(|e| format!("--shards {count}: {e}"))
            }
        }
    }

    /// The shard the command-line flags name, if any: `--shard I/N` or `--shard slurm`
    /// (`source`), or `--shards N` (`indexed`: a Kubernetes Indexed Job), reading this process's
    /// environment where they say to.
    pub fn from_flags(
        source: Option<ShardSource>,
        indexed: Option<usize>,
    ) -> Result<Option<Shard>, String> {
        let source = match (source, indexed) {
            (Some(source), _) => source,
            (None, Some(n)) => ShardSource::IndexedJob(n),
            (None, None) => return Ok(None),
        };
        Shard::resolve(&source, |k| std::env::var(k).ok()).map(Some)
    }

    /// The trials of this shard among `total`: a contiguous block, the blocks of all shards
    /// covering `0..total` once, sizes differing by at most one.
    pub fn trials(self, total: usize) -> Range<usize> {
        self.index * total / self.count..(self.index + 1) * total / self.count
    }
}

/// What a shard file's rows are a shard of.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardHeader {
    /// Which shard.
    pub shard: Shard,
    /// The evaluation's trials in all.
    pub total: usize,
    /// The resolved scenario's SHA-256.
    pub scenario: String,
    /// Who played (no spaces): `policy:<sha256 of the file>`, `gait-only`, or
    /// `baseline:gains=<sha256>,rules=<sha256>,skill=<sha256 or none>`.
    pub controller: String,
    /// Seconds per trial.
    pub time_limit_s: f64,
}

impl ShardHeader {
    /// The header of shard `shard` of the evaluation of `scenario` by `controller` (see
    /// [`ShardHeader::controller`]) with `time_limit_s` per trial (the scenario's own limit when
    /// `None`).
    pub fn of(
        shard: Shard,
        scenario: &crate::config::Scenario,
        controller: String,
        time_limit_s: Option<f64>,
    ) -> ShardHeader {
        ShardHeader {
            shard,
            total: scenario.evaluation_trials().unwrap_or(0),
            scenario: scenario.hash(),
            controller,
            time_limit_s: time_limit_s.unwrap_or(scenario.spec().limits.episode_s.get()),
        }
    }

    /// The first line of the shard file (with its newline).
    pub fn line(&self) -> String {
        let t = self.shard.trials(self.total);
        format!(
            "{SHARD_LINE}shard={}/{} trials={}..{} total={} scenario={} controller={} \
             time_limit_s={}\n",
            self.shard.index,
            self.shard.count,
            t.start,
            t.end,
            self.total,
            self.scenario,
            self.controller,
            self.time_limit_s
        )
    }

    /// Reads a first line written by [`ShardHeader::line`].
    pub fn parse(line: &str) -> Result<ShardHeader, String> {
        let rest = line.strip_prefix(SHARD_LINE).ok_or_else(|| {
            format!("not a shard file: its first line does not start `{SHARD_LINE}`")
        })?;
        let fields: Vec<(&str, &str)> = rest
            .split_whitespace()
            .map(|kv| kv.split_once('=').unwrap_or((kv, "")))
            .collect();
        let get = |key: &str| {
            fields
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| *v)
                .ok_or_else(|| format!("its first line has no `{key}=`"))
        };
        let shard = match Shard::parse_source(get("shard")?)? {
            ShardSource::Explicit(s) => s,
            _ => return Err("its first line's `shard=` is not I/N".into()),
        };
        let total = get("total")?
            .parse()
            .map_err(|_| "its first line's `total=` is not a count".to_owned())?;
        let time_limit_s = get("time_limit_s")?
            .parse()
            .map_err(|_| "its first line's `time_limit_s=` is not a number".to_owned())?;
        let header = ShardHeader {
            shard,
            total,
            scenario: get("scenario")?.to_owned(),
            controller: get("controller")?.to_owned(),
            time_limit_s,
        };
        let t = shard.trials(total);
        if get("trials")? != format!("{}..{}", t.start, t.end) {
            return Err(format!(
                "its first line's `trials=` is not shard {}/{}'s {}..{} of {total}",
                shard.index, shard.count, t.start, t.end
            ));
        }
        Ok(header)
    }
}

/// A shard file: its header line, then `rows_csv` (the CSV header line and one line per trial).
pub fn shard_file(header: &ShardHeader, rows_csv: &str) -> String {
    header.line() + rows_csv
}

/// The order in which the shards `headers` (each with its file's name) make one evaluation:
/// the position in `headers` of shard 0, 1, ... Refuses shards of different evaluations (the
/// scenario, controller, time limit, trial count or number of shards differ) and a missing or
/// doubled shard, naming the files.
pub fn order(headers: &[(&str, &ShardHeader)]) -> Result<Vec<usize>, String> {
    let Some((first_name, first)) = headers.first() else {
        return Err("no shard files to merge".into());
    };
    for (name, h) in &headers[1..] {
        if let Some(what) = difference(h, first) {
            return Err(format!(
                "{name} and {first_name} are shards of different evaluations: their {what} \
                 differ"
            ));
        }
    }
    let count = first.shard.count;
    let mut by_index: Vec<Option<usize>> = vec![None; count];
    for (k, (name, h)) in headers.iter().enumerate() {
        if let Some(other) = by_index[h.shard.index].replace(k) {
            return Err(format!(
                "{name} and {} are both shard {}/{count}",
                headers[other].0, h.shard.index
            ));
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|&i| by_index[i].is_none())
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "shard {} of {count} missing (given {} of {count} shard files)",
            missing.join(", "),
            headers.len()
        ));
    }
    Ok(by_index.into_iter().flatten().collect())
}

/// What differs between the evaluations `a` and `b` are shards of, if anything (the shard's own
/// index aside).
pub fn difference(a: &ShardHeader, b: &ShardHeader) -> Option<&'static str> {
    [
        ("scenario", a.scenario != b.scenario),
        ("controller", a.controller != b.controller),
        ("time limit", a.time_limit_s != b.time_limit_s),
        ("trial count", a.total != b.total),
        ("number of shards", a.shard.count != b.shard.count),
    ]
    .into_iter()
    .find(|(_, d)| *d)
    .map(|(what, _)| what)
}

/// Checks that the trial indices `indices` of shard file `name` are its trials, in order.
pub fn check_rows(
    name: &str,
    h: &ShardHeader,
    indices: impl ExactSizeIterator<Item = Option<usize>>,
) -> Result<(), String> {
    let trials = h.shard.trials(h.total);
    let n = indices.len();
    if n != trials.len() || !indices.eq(trials.clone().map(Some)) {
        return Err(format!(
            "{name}: holds {n} rows, not trials {}..{} in order (a cut-off or edited file?)",
            trials.start, trials.end
        ));
    }
    Ok(())
}

/// The rows of an unsharded evaluation from its shard files `(name, text)`, given in any order:
/// the CSV header, then every trial's row in trial order. Every refusal names the file.
pub fn merge(files: &[(String, String)]) -> Result<String, String> {
    let mut shards: Vec<(&str, ShardHeader, &str, Vec<&str>)> = Vec::with_capacity(files.len());
    for (name, text) in files {
        let (first, rest) = text.split_once('\n').unwrap_or((text.as_str(), ""));
        let header = ShardHeader::parse(first).map_err(|e| format!("{name}: {e}"))?;
        let mut lines = rest.lines();
        let csv_header = lines
            .next()
            .ok_or_else(|| format!("{name}: no CSV header after its first line"))?;
        shards.push((name, header, csv_header, lines.collect()));
    }
    let headers: Vec<(&str, &ShardHeader)> = shards.iter().map(|(n, h, _, _)| (*n, h)).collect();
    let order = order(&headers)?;
    let (first_name, _, first_csv, _) = &shards[0];
    if let Some((name, ..)) = shards.iter().find(|(_, _, csv, _)| csv != first_csv) {
        return Err(format!(
            "{name} and {first_name} are shards of different evaluations: their CSV columns \
             differ"
        ));
    }
    let mut out = String::with_capacity(files.iter().map(|(_, t)| t.len()).sum());
    out.push_str(first_csv);
    out.push('\n');
    for k in order {
        let (name, h, _, rows) = &shards[k];
        let indices = rows
            .iter()
            .map(|r| r.split(',').next().and_then(|i| i.parse().ok()));
        check_rows(name, h, indices)?;
        for r in rows {
            out.push_str(r);
            out.push('\n');
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(index: usize, count: usize) -> ShardHeader {
        ShardHeader {
            shard: Shard::new(index, count).unwrap(),
            total: 7,
            scenario: "abc".into(),
            controller: "gait-only".into(),
            time_limit_s: 2.5,
        }
    }

    /// A shard file of `h` whose rows are its trials.
    fn file(h: &ShardHeader) -> (String, String) {
        let mut csv = String::from("index,x,y,outcome\n");
        for i in h.shard.trials(h.total) {
            csv.push_str(&format!("{i},0.5,1.5,goal\n"));
        }
        (format!("s{}.csv", h.shard.index), shard_file(h, &csv))
    }

    #[test]
    fn the_blocks_of_all_shards_cover_every_trial_once() {
        for total in [0, 1, 7, 200, 1001] {
            for count in 1..12 {
                let blocks: Vec<usize> = (0..count)
                    .flat_map(|i| Shard::new(i, count).unwrap().trials(total))
                    .collect();
                assert_eq!(blocks, (0..total).collect::<Vec<_>>(), "{total} in {count}");
            }
        }
    }

    #[test]
    fn a_shard_comes_from_the_flag_a_slurm_array_or_an_indexed_job() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            Shard::parse_source("2/5").unwrap(),
            ShardSource::Explicit(Shard { index: 2, count: 5 })
        );
        for bad in ["5/5", "1", "a/2", "1/0", "-1/3"] {
            assert!(Shard::parse_source(bad).is_err(), "{bad}");
        }
        let slurm = Shard::resolve(
            &ShardSource::Slurm,
            env(&[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ]),
        );
        assert_eq!(slurm.unwrap(), Shard { index: 2, count: 3 });
        let e = Shard::resolve(&ShardSource::Slurm, env(&[])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
        let job = Shard::resolve(
            &ShardSource::IndexedJob(4),
            env(&[("JOB_COMPLETION_INDEX", "3")]),
        );
        assert_eq!(job.unwrap(), Shard { index: 3, count: 4 });
        let e = Shard::resolve(
            &ShardSource::IndexedJob(4),
            env(&[("JOB_COMPLETION_INDEX", "4")]),
        )
        .unwrap_err();
        assert!(e.contains("expected 0 <= index < count"), "{e}");
    }

    #[test]
    fn shards_merge_in_any_order_into_the_unsharded_rows() {
        let files: Vec<_> = [2, 0, 1].iter().map(|&i| file(&header(i, 3))).collect();
        let merged = merge(&files).unwrap();
        let whole = file(&header(0, 1)).1;
        assert_eq!(merged, whole.split_once('\n').unwrap().1);
        assert_eq!(
            ShardHeader::parse(header(1, 3).line().trim_end()).unwrap(),
            header(1, 3)
        );
    }

    #[test]
    fn merge_refuses_mixed_missing_overlapping_and_cut_shards() {
        let ok: Vec<_> = (0..3).map(|i| file(&header(i, 3))).collect();
        let refused = |files: &[(String, String)], says: &str| {
            let e = merge(files).unwrap_err();
            assert!(e.contains(says), "{e}");
        };
        refused(&ok[..2], "shard 2 of 3 missing");
        refused(
            &[ok[0].clone(), ok[1].clone(), ok[1].clone()],
            "are both shard 1/3",
        );
        let mut other = header(2, 3);
        other.controller = "policy:ff".into();
        refused(
            &[ok[0].clone(), ok[1].clone(), file(&other)],
            "their controller differ",
        );
        let mut limit = header(2, 3);
        limit.time_limit_s = 3.0;
        refused(
            &[ok[0].clone(), ok[1].clone(), file(&limit)],
            "their time limit differ",
        );
        let (name, text) = ok[2].clone();
        let cut = text[..text.trim_end().rfind('\n').unwrap() + 1].to_owned();
        refused(
            &[ok[0].clone(), ok[1].clone(), (name, cut)],
            "s2.csv: holds 2 rows",
        );
        refused(
            &[("x.csv".into(), "index,x\n".into())],
            "x.csv: not a shard file",
        );
    }
}
