//! Shard I of N of a sweep ([`ShardSpec`]): which angles (and so which cases) one task of a
//! sharded sweep computes. The sweep loop ([`crate::sweep`]) runs the cases of a shard; the
//! shard part files and their merge are [`crate::shard`]'s.

use crate::error::ContactError;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Shard I of N: which 1/N of a sweep's cases a task computes. See the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ShardSpec {
    index: u32,
    count: u32,
}

impl ShardSpec {
    /// Shard `index` of `count`, 1 <= index <= count.
    pub fn new(index: u32, count: u32) -> Result<Self, ContactError> {
        let spec = ShardSpec { index, count };
        if count == 0 || index == 0 || index > count {
            return Err(ContactError::invalid(
                "--shard",
                format!(
                    "{spec}: give I/N with 1 <= I <= N, e.g. --shard 2/8 for the second of 8 shards"
                ),
            ));
        }
        Ok(spec)
    }

    /// Parse `I/N`, as given to `--shard`.
    pub fn parse(text: &str) -> Result<Self, ContactError> {
        let bad = || {
            ContactError::invalid(
                "--shard",
                format!("'{text}' is not I/N; give two whole numbers with 1 <= I <= N, e.g. 2/8"),
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let number = |s: &str| s.trim().parse::<u32>().map_err(|_| bad());
        Self::new(number(i)?, number(n)?)
    }

    /// I, from 1.
    pub fn index(self) -> u32 {
        self.index
    }

    /// N, the number of shards.
    pub fn count(self) -> u32 {
        self.count
    }

    /// Whether this shard owns the angle with index `angle_index` (0-based), and so all of
    /// that angle's cases.
    pub fn owns_angle(self, angle_index: usize) -> bool {
        angle_index % self.count as usize == (self.index - 1) as usize
    }

    /// The indices of the angles of a sweep with `angles` angles that this shard owns.
    pub fn angle_indices(self, angles: usize) -> impl Iterator<Item = usize> {
        ((self.index - 1) as usize..angles).step_by(self.count as usize)
    }

    /// The number of cases this shard owns in a sweep of `angles` x `loads` cases.
    pub fn case_count(self, angles: usize, loads: usize) -> usize {
        self.angle_indices(angles).count() * loads
    }

    /// Check that a sweep of `angles` angles can be split into this many shards: none of
    /// them may be empty.
    pub fn check_angles(self, angles: usize) -> Result<(), ContactError> {
        if self.count as usize > angles {
            return Err(ContactError::invalid(
                "--shard",
                format!(
                    "{self}: the sweep has {angles} angles and a shard owns whole angles, so it \
                     can be split into at most {angles} shards; use a smaller N (and job array)"
                ),
            ));
        }
        Ok(())
    }

    /// A shard spec read from a file is one [`ShardSpec::new`] accepts.
    pub(crate) fn is_valid(self) -> bool {
        self.count > 0 && (1..=self.count).contains(&self.index)
    }
}

impl fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_accepts_i_of_n_and_refuses_the_rest() {
        let s = ShardSpec::parse("2/8").unwrap();
        assert_eq!((s.index(), s.count()), (2, 8));
        assert_eq!(s.to_string(), "2/8");
        assert_eq!(
            ShardSpec::parse(" 1 / 1 ").unwrap(),
            ShardSpec::new(1, 1).unwrap()
        );
        for bad in [
            "", "3", "0/4", "5/4", "1/0", "-1/4", "a/b", "1/2/3", "1.5/4",
        ] {
            let e = ShardSpec::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains("I/N"), "{bad}: {e}");
        }
    }

    #[test]
    fn shards_own_whole_angles_round_robin_and_cover_each_angle_once() {
        for n in 1..=7u32 {
            let shards: Vec<ShardSpec> = (1..=n).map(|i| ShardSpec::new(i, n).unwrap()).collect();
            for angle in 0..23 {
                let owners = shards.iter().filter(|s| s.owns_angle(angle)).count();
                assert_eq!(owners, 1, "angle {angle} of {n} shards");
            }
            for s in &shards {
                let listed: Vec<usize> = s.angle_indices(23).collect();
                let owned: Vec<usize> = (0..23).filter(|&a| s.owns_angle(a)).collect();
                assert_eq!(listed, owned);
            }
        }
        let s = ShardSpec::new(2, 3).unwrap();
        assert_eq!(s.angle_indices(8).collect::<Vec<_>>(), [1, 4, 7]);
    }
}
