//! Checked numbers for the flags. Every numeric flag parses through one of these (a clap
//! `value_parser`), so that `nan`, `inf`, a negative time or a count of 0 is refused before any
//! work, as bad input: exit status 2 and an error naming the flag, the way the RON files refuse
//! such numbers ([`crate::config::num`]). Seeds, trial indices and `sample -n` (where 0 gives no
//! points) are plain unsigned integers: clap's own parser already refuses anything else. The
//! commands with numeric flags let a value start with `-` (`allow_negative_numbers`), so that
//! `--time-limit -5` is refused by its check, naming the flag, not taken for an unknown flag.

use crate::config::num::{Finite, NonNegative, Positive};

/// The text as a number (`nan` and `inf` parse; the checks below refuse them).
fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("expected a number, found `{s}`"))
}

/// A finite number greater than 0: seconds of a time limit, a duration or a sampling interval.
pub fn positive(s: &str) -> Result<f64, String> {
    Positive::new(number(s)?).map(Positive::get)
}

/// [`positive`] for the benchmarks' `f32` seconds (a number too large for an `f32` is refused).
pub fn positive_f32(s: &str) -> Result<f32, String> {
    let v = s
        .trim()
        .parse::<f32>()
        .map_err(|_| format!("expected a number, found `{s}`"))?;
    Positive::new(f64::from(v)).map(|_| v)
}

/// A finite number of 0 or more: seconds that may be none.
pub fn non_negative(s: &str) -> Result<f64, String> {
    NonNegative::new(number(s)?).map(NonNegative::get)
}

/// A number in [0, 1]: a share.
pub fn share(s: &str) -> Result<f64, String> {
    crate::config::num::Share::new(number(s)?).map(crate::config::num::Share::get)
}

/// A finite number: a speed or a turn rate of either sign.
pub fn finite(s: &str) -> Result<f64, String> {
    Finite::new(number(s)?).map(Finite::get)
}

/// A whole number of 1 or more: environments, threads, steps, commands, decisions, iterations.
pub fn count<T>(s: &str) -> Result<T, String>
where
    T: std::str::FromStr + Default + PartialEq,
{
    match s.trim().parse::<T>() {
        Ok(n) if n != T::default() => Ok(n),
        _ => Err(format!("expected a whole number of 1 or more, found `{s}`")),
    }
}

/// Two numbers `a,b`, each checked by `each`.
fn pair(s: &str, each: fn(&str) -> Result<f64, String>) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected two numbers `a,b`, found `{s}`"))?;
    Ok((each(a)?, each(b)?))
}

/// A range `min,max` of finite numbers with min < max (a command range).
pub fn range(s: &str) -> Result<crate::config::num::Bounds, String> {
    let (lo, hi) = pair(s, finite)?;
    crate::config::num::Bounds::new(lo, hi)
}

/// Pushes `speed,every` or `speed,every,every_max`: a speed of 0 or more (m/s) and a positive
/// period (s), or gaps drawn in `[every, every_max]` (s).
pub fn push(s: &str) -> Result<crate::config::locomotion::Pushes, String> {
    use crate::config::locomotion::{PushSpeed, Pushes};
    let (speed, rest) = s
        .split_once(',')
        .ok_or_else(|| format!("expected `speed,every` or `speed,every,every_max`, found `{s}`"))?;
    let speed = non_negative(speed)?;
    let (every, every_max) = match rest.split_once(',') {
        Some((lo, hi)) => (positive(lo)?, Some(positive(hi)?)),
        None => (positive(rest)?, None),
    };
    if every_max.is_some_and(|m| m < every) {
        return Err(format!(
            "expected the longest gap at least the shortest, found `{s}`"
        ));
    }
    Ok(Pushes {
        every_s: Positive::new(every)?,
        every_max_s: every_max.map(Positive::new).transpose()?,
        speed_m_s: PushSpeed {
            lo: speed,
            hi: speed,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_refuses_what_it_names() {
        assert!(positive("nan").is_err());
        assert!(positive("inf").is_err());
        assert!(positive("0").is_err());
        assert_eq!(positive("2.5"), Ok(2.5));
        assert!(positive_f32("1e39").is_err(), "too large for an f32");
        assert_eq!(positive_f32("5"), Ok(5.0));
        assert!(non_negative("-0.5").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(finite("NaN").is_err());
        assert_eq!(finite("-0.3"), Ok(-0.3));
        assert!(count::<usize>("0").is_err());
        assert!(count::<usize>("-1").is_err());
        assert!(count::<usize>("1.5").is_err());
        assert_eq!(count::<u64>("20480"), Ok(20_480));
        assert!(
            count::<usize>("0")
                .unwrap_err()
                .contains("1 or more, found `0`")
        );
        assert_eq!(range("-0.5,1").map(|b| (b.lo(), b.hi())), Ok((-0.5, 1.0)));
        assert!(range("1,1").is_err() && range("0.5").is_err() && range("nan,1").is_err());
        let p = push("0.5,4").expect("a push");
        assert_eq!(
            (p.speed_m_s.lo, p.every_s.get(), p.every_max_s),
            (0.5, 4.0, None)
        );
        let p = push("0.5,3,5").expect("pushes at drawn gaps");
        assert_eq!(p.every_max_s.map(|m| m.get()), Some(5.0));
        assert!(push("0.5,0").is_err() && push("-1,4").is_err() && push("0.5").is_err());
        assert!(
            push("0.5,5,3")
                .unwrap_err()
                .contains("at least the shortest")
        );
    }
}
