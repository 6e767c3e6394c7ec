//! `--shard I/K`: one of K parts of a study's work (samples of a Monte Carlo,
//! points of a sweep), `I` counted from 0, so that a Slurm array task
//! (`SLURM_ARRAY_TASK_ID`) or a Kubernetes indexed job
//! (`JOB_COMPLETION_INDEX`) passes its index as it is.

use std::ops::Range;

/// Why a `--shard` value is refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not `I/K` with whole numbers.
    #[error("--shard `{0}`: expected I/K, whole numbers with 0 ≤ I < K")]
    Syntax(String),
    /// `I ≥ K` or `K = 0`.
    #[error("--shard `{0}`: I must be below K (I counts from 0) and K at least 1")]
    OutOfRange(String),
}

/// Part `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// `I`, from 0.
    pub index: usize,
    /// `K`, at least 1.
    pub count: usize,
}

impl Shard {
    /// The whole work, as one part.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/K`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(text.to_string());
        let (i, k) = text.split_once('/').ok_or_else(syntax)?;
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| syntax());
        let (index, count) = (number(i)?, number(k)?);
        if count == 0 || index >= count {
            return Err(ShardError::OutOfRange(text.to_string()));
        }
        Ok(Shard { index, count })
    }

    /// The items of this part among `0..n`: the contiguous block
    /// `[I·n/K, (I+1)·n/K)`, so that the parts in order are `0..n` in order.
    pub fn range(&self, n: usize) -> Range<usize> {
        let at = |i: usize| (i as u128 * n as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_cover_every_item_once_in_order() {
        for n in [0, 1, 5, 10, 101] {
            for k in [1, 2, 3, 7] {
                let all: Vec<usize> = (0..k)
                    .flat_map(|i| Shard { index: i, count: k }.range(n))
                    .collect();
                assert_eq!(all, (0..n).collect::<Vec<_>>(), "n {n} k {k}");
            }
        }
        assert_eq!(Shard::parse("2/7"), Ok(Shard { index: 2, count: 7 }));
        for bad in ["", "1", "3/3", "0/0", "-1/2", "a/b", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
