//! Deterministic slices of the run list, for job arrays.
//!
//! Run `k` of the matrix (0-based, matrix order) belongs to shard `k mod count`. On the command
//! line shards are 1-based (`--shard 1/4` .. `--shard 4/4`); inside a Slurm job array the
//! shard is `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT`, so both
//! `--array=0-3` and `--array=1-4` work.
//!
//! ```
//! use pacc_runner::study::Shard;
//! let s = Shard::parse("2/3").unwrap();
//! assert_eq!((s.index, s.count), (1, 3));
//! assert!(s.contains(1) && s.contains(4) && !s.contains(0));
//! assert!(Shard::parse("0/3").is_err());
//! ```

use super::error::StudyError;

/// Slice `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based index, `< count`.
    pub index: usize,
    /// Number of slices, `>= 1`.
    pub count: usize,
}

impl Shard {
    /// The whole run list.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses the 1-based command-line form `I/N` (1 <= I <= N).
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let bad = |message: &str| StudyError::Shard {
            value: text.to_string(),
            message: message.to_string(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, e.g. 1/4 (1-based)"))?;
        let i: usize = i.trim().parse().map_err(|_| bad("I is not a number"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if n == 0 || i == 0 || i > n {
            return Err(bad("expected 1 <= I <= N (1-based)"));
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`
    /// and `SLURM_ARRAY_TASK_MIN` (0 when unset); `None` outside a job array.
    pub fn from_slurm_env() -> Result<Option<Shard>, StudyError> {
        let var = |k: &str| std::env::var(k).ok();
        Shard::from_slurm_values(
            var("SLURM_ARRAY_TASK_ID").as_deref(),
            var("SLURM_ARRAY_TASK_COUNT").as_deref(),
            var("SLURM_ARRAY_TASK_MIN").as_deref(),
        )
    }

    /// As [`Shard::from_slurm_env`], from the variables' values.
    pub fn from_slurm_values(
        id: Option<&str>,
        count: Option<&str>,
        min: Option<&str>,
    ) -> Result<Option<Shard>, StudyError> {
        let (Some(id), Some(count)) = (id, count) else {
            return Ok(None);
        };
        let value = format!("SLURM_ARRAY_TASK_ID={id} SLURM_ARRAY_TASK_COUNT={count}");
        let bad = |message: String| StudyError::Shard {
            value: value.clone(),
            message,
        };
        let num = |s: &str| s.trim().parse::<usize>();
        let id = num(id).map_err(|_| bad("task id is not a number".into()))?;
        let count = num(count).map_err(|_| bad("task count is not a number".into()))?;
        let min = match min {
            Some(m) => num(m).map_err(|_| bad("SLURM_ARRAY_TASK_MIN is not a number".into()))?,
            None => 0,
        };
        let index = id.checked_sub(min).filter(|i| *i < count).ok_or_else(|| {
            bad(format!(
                "task id minus SLURM_ARRAY_TASK_MIN ({min}) must be in [0, {count}); use a \
                 contiguous array such as --array=0-{}",
                count.saturating_sub(1)
            ))
        })?;
        if count == 0 {
            return Err(bad("task count must be >= 1".into()));
        }
        Ok(Some(Shard { index, count }))
    }

    /// Whether run `k` (0-based, matrix order) belongs to this shard.
    pub fn contains(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_slurm() {
        assert_eq!(Shard::parse("1/1").unwrap(), Shard::ALL);
        assert!(Shard::parse("3/2").is_err());
        assert!(Shard::parse("x/2").is_err());
        assert_eq!(
            Shard::from_slurm_values(None, Some("4"), None).unwrap(),
            None
        );
        let s = Shard::from_slurm_values(Some("7"), Some("4"), Some("5")).unwrap();
        assert_eq!(s, Some(Shard { index: 2, count: 4 }));
        assert!(Shard::from_slurm_values(Some("4"), Some("4"), None).is_err());
    }
}
