//! Shards: which of a batch's expanded jobs one process renders.
//!
//! Shard `I/N` (0 ≤ I < N) takes the jobs whose index is I modulo N: every job falls in exactly
//! one shard, the shards differ in size by at most one job, and consecutive frames spread over
//! the shards (expensive stretches of an animation are shared). Under a Slurm job array the
//! shard comes from the environment: I = (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`) /
//! `SLURM_ARRAY_TASK_STEP` (MIN 0 and STEP 1 when unset), N = `SLURM_ARRAY_TASK_COUNT`; so
//! `--array=1-4` and `--array=0-3` both give shards 0/4 to 3/4. Without the count, N is derived
//! from `SLURM_ARRAY_TASK_MAX` as (MAX − MIN) / STEP + 1, as sbatch documents the variables;
//! with neither, or a count without a task ID, the batch is refused rather than rendered whole
//! by every task.
//!
//! ```
//! use metarender::batch::shard::Shard;
//! let s: Shard = "1/3".parse().unwrap();
//! assert_eq!((0..7).filter(|&j| s.contains(j)).collect::<Vec<_>>(), [1, 4]);
//! ```

use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole batch.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether the job with index `job` is in this shard.
    pub fn contains(&self, job: usize) -> bool {
        job % self.count == self.index
    }

    /// The shard of a Slurm array task, read through `var`; `None` outside an array.
    ///
    /// # Errors
    /// A message when the variables are not numbers or give a task outside the array.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
        let num = |name: &str| {
            var(name)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("{name}={v:?} is not a whole number"))
                })
                .transpose()
        };
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        let count = match (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MAX")?) {
            (Some(count), _) => Some(count),
            (None, Some(max)) if step > 0 && max >= min => Some((max - min) / step + 1),
            (None, _) => None,
        };
        let (id, count) = match (num("SLURM_ARRAY_TASK_ID")?, count) {
            (None, None) => return Ok(None),
            (Some(id), Some(count)) => (id, count),
            (Some(id), None) => {
                return Err(format!(
                    "SLURM_ARRAY_TASK_ID={id} is set without SLURM_ARRAY_TASK_COUNT or \
                     SLURM_ARRAY_TASK_MAX, so the shard is unknown; use --shard I/N"
                ));
            }
            (None, Some(count)) => {
                return Err(format!(
                    "an array of {count} tasks is set without SLURM_ARRAY_TASK_ID; \
                     use --shard I/N"
                ));
            }
        };
        let offset = id.checked_sub(min).filter(|o| step > 0 && o % step == 0);
        let index = offset.map(|o| o / step).filter(|&i| i < count).ok_or_else(|| {
            format!(
                "SLURM_ARRAY_TASK_ID={id} is not one of the {count} tasks from {min} by {step}; \
                 use --shard I/N"
            )
        })?;
        Ok(Some(Shard { index, count }))
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("{s:?}: expected I/N with 0 ≤ I < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn slurm_arrays_at_any_offset_and_step() {
        let one = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(
            Shard::from_slurm(env(&one)),
            Ok(Some(Shard { index: 3, count: 4 }))
        );
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "17"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "7"),
            ("SLURM_ARRAY_TASK_STEP", "5"),
        ];
        assert_eq!(
            Shard::from_slurm(env(&stepped)),
            Ok(Some(Shard { index: 2, count: 3 }))
        );
        assert_eq!(Shard::from_slurm(env(&[])), Ok(None));
        let no_min = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert!(
            Shard::from_slurm(env(&no_min))
                .unwrap_err()
                .contains("use --shard")
        );
    }

    #[test]
    fn a_task_id_alone_is_refused_or_completed_from_the_maximum() {
        let alone = [("SLURM_ARRAY_TASK_ID", "2")];
        let e = Shard::from_slurm(env(&alone)).unwrap_err();
        assert!(
            e.contains("without SLURM_ARRAY_TASK_COUNT") && e.contains("--shard"),
            "{e}"
        );
        let count_alone = [("SLURM_ARRAY_TASK_COUNT", "4")];
        assert!(Shard::from_slurm(env(&count_alone)).is_err());
        // --array=1-7:3 gives tasks 1, 4, 7: three shards.
        let with_max = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_STEP", "3"),
        ];
        assert_eq!(
            Shard::from_slurm(env(&with_max)),
            Ok(Some(Shard { index: 1, count: 3 }))
        );
        let bad = [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        assert!(
            Shard::from_slurm(env(&bad))
                .unwrap_err()
                .contains("not a whole number")
        );
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("2/5".parse(), Ok(Shard { index: 2, count: 5 }));
        assert!("5/5".parse::<Shard>().is_err());
        assert!("1".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
    }
}
