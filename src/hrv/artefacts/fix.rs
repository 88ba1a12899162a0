//! Correction of one pass's artefacts on integer peak positions, in NeuroKit2 0.3.0's order and
//! arithmetic (`_correct_artifacts`): delete extra peaks, insert a peak in the middle of each
//! missed interval, then move each ectopic and each long/short peak to the middle of its
//! neighbours; new positions are truncated to whole samples as numpy's `astype(int)` does.
//!
//! Every peak carries where it came from (`origin`: its index in the caller's peak list, or
//! none if it was inserted or moved), so the caller can give untouched beats back their exact
//! times instead of the sample grid.

use super::classify::Found;
use super::{BeatClass, Corrections};

/// A peak position [samples] and the index of the input peak it still is, if any.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Peak {
    pub(super) sample: i64,
    pub(super) origin: Option<usize>,
}

/// The pass's indices per correction kind, each ascending.
#[derive(Debug, Default)]
struct Lists {
    extra: Vec<usize>,
    missed: Vec<usize>,
    ectopic: Vec<usize>,
    longshort: Vec<usize>,
}

impl Lists {
    fn from_found(found: &Found) -> Lists {
        let mut lists = Lists::default();
        for &(i, class) in found {
            match class {
                BeatClass::Extra => lists.extra.push(i),
                BeatClass::Missed => lists.missed.push(i),
                BeatClass::Ectopic => lists.ectopic.push(i),
                BeatClass::Long | BeatClass::Short => lists.longshort.push(i),
                BeatClass::Normal => {}
            }
        }
        lists
    }
}

/// NeuroKit2's `_update_indices`: for each source index in turn, shift every later index by
/// `delta`, then sort and de-duplicate. Applied source by source against the already shifted
/// values (so two adjacent deletions shift a later index by one only); kept as is.
fn update_indices(source: &[usize], update: &mut Vec<usize>, delta: isize) {
    if update.is_empty() {
        return;
    }
    for &s in source {
        for u in update.iter_mut() {
            if *u > s {
                *u = u
                    .checked_add_signed(delta)
                    .expect("index stays non-negative");
            }
        }
    }
    update.sort_unstable();
    update.dedup();
}

/// Applies one pass's corrections to `peaks` and returns how many were applied of each kind
/// (artefacts whose index NeuroKit2's validity filters reject are detected but not applied).
pub(super) fn correct_pass(found: &Found, peaks: &mut Vec<Peak>) -> Corrections {
    let mut lists = Lists::from_found(found);
    let mut applied = Corrections::default();
    if !lists.extra.is_empty() {
        applied.extra_deleted = delete(&lists.extra, peaks);
        update_indices(&lists.extra, &mut lists.missed, -1);
        update_indices(&lists.extra, &mut lists.ectopic, -1);
        update_indices(&lists.extra, &mut lists.longshort, -1);
    }
    if !lists.missed.is_empty() {
        applied.missed_inserted = insert_missed(&lists.missed, peaks);
        update_indices(&lists.missed, &mut lists.ectopic, 1);
        update_indices(&lists.missed, &mut lists.longshort, 1);
    }
    applied.ectopic_moved = realign(&lists.ectopic, peaks);
    applied.long_short_moved = realign(&lists.longshort, peaks);
    applied
}

/// `np.delete(peaks, idx)`: removes the peaks at the given (in-range) indices.
fn delete(idx: &[usize], peaks: &mut Vec<Peak>) -> usize {
    let mut k = 0;
    let mut pos = 0;
    peaks.retain(|_| {
        let drop = idx.get(k) == Some(&pos);
        if drop {
            k += 1;
        }
        pos += 1;
        !drop
    });
    k
}

/// `_correct_missed`: for each index `m` with `1 < m < len`, a new peak halfway between
/// peaks `m - 1` and `m`, truncated to a sample, inserted before `m`.
fn insert_missed(idx: &[usize], peaks: &mut Vec<Peak>) -> usize {
    let len = peaks.len();
    let valid: Vec<usize> = idx.iter().copied().filter(|&m| m > 1 && m < len).collect();
    if valid.is_empty() {
        return 0;
    }
    let mut out = Vec::with_capacity(len + valid.len());
    let mut next = valid.iter().peekable();
    for (pos, p) in peaks.iter().enumerate() {
        if next.peek() == Some(&&pos) {
            next.next();
            let (prev, cur) = (peaks[pos - 1].sample, p.sample);
            out.push(Peak {
                sample: midpoint(prev, cur),
                origin: None,
            });
        }
        out.push(*p);
    }
    *peaks = out;
    valid.len()
}

/// `prev + (next - prev) / 2` in float64, truncated toward zero as numpy's int cast does.
fn midpoint(prev: i64, next: i64) -> i64 {
    (prev as f64 + (next - prev) as f64 / 2.0) as i64
}

/// `_correct_misaligned`: each index `i` with `1 < i < len - 1` moves to the middle of its
/// neighbours (taken before any is moved); the moved peaks are appended and the whole list is
/// stable-sorted (numpy's mergesort), as NeuroKit2 does.
fn realign(idx: &[usize], peaks: &mut Vec<Peak>) -> usize {
    let len = peaks.len();
    let valid: Vec<usize> = idx
        .iter()
        .copied()
        .filter(|&i| i > 1 && i + 1 < len)
        .collect();
    if valid.is_empty() {
        return 0;
    }
    let moved: Vec<Peak> = valid
        .iter()
        .map(|&i| Peak {
            sample: midpoint(peaks[i - 1].sample, peaks[i + 1].sample),
            origin: None,
        })
        .collect();
    delete(&valid, peaks);
    peaks.extend(moved);
    peaks.sort_by_key(|p| p.sample);
    valid.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peaks(samples: &[i64]) -> Vec<Peak> {
        samples
            .iter()
            .enumerate()
            .map(|(i, &s)| Peak {
                sample: s,
                origin: Some(i),
            })
            .collect()
    }

    fn samples(p: &[Peak]) -> Vec<i64> {
        p.iter().map(|p| p.sample).collect()
    }

    #[test]
    fn index_updates_shift_source_by_source_like_neurokit2() {
        let mut u = vec![12, 3];
        update_indices(&[10, 11], &mut u, -1);
        // 12 -> 11 after source 10, then not > 11: stays 11 (a true re-index would give 10).
        assert_eq!(u, vec![3, 11]);
    }

    #[test]
    fn missed_splits_the_interval_and_truncates_to_a_sample() {
        let mut p = peaks(&[0, 1000, 2000, 4001, 5000]);
        let n = insert_missed(&[3], &mut p);
        assert_eq!(n, 1);
        assert_eq!(samples(&p), vec![0, 1000, 2000, 3000, 4001, 5000]);
        assert_eq!(p[3].origin, None);
        assert_eq!(p[4].origin, Some(3));
        // Indices 0 and 1 are never corrected (NeuroKit2's `> 1`).
        assert_eq!(insert_missed(&[1], &mut p), 0);
    }

    #[test]
    fn realign_moves_to_the_middle_of_the_old_neighbours() {
        let mut p = peaks(&[0, 1000, 2000, 2500, 4001, 5000]);
        assert_eq!(realign(&[3], &mut p), 1);
        assert_eq!(samples(&p), vec![0, 1000, 2000, 3000, 4001, 5000]);
        // The last peak cannot move (no right neighbour).
        assert_eq!(realign(&[5], &mut p), 0);
    }

    #[test]
    fn extra_deletes_the_peak() {
        let mut p = peaks(&[0, 1000, 1400, 2000]);
        assert_eq!(delete(&[2], &mut p), 1);
        assert_eq!(samples(&p), vec![0, 1000, 2000]);
        assert_eq!(p[2].origin, Some(3));
    }
}
