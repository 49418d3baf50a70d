//! The event queue of the tapping engine: a tournament (winner) tree holding at most one entry
//! per disk (its earliest predicted event), keyed by (time, disk index) so equal times are
//! popped in index order and the run is deterministic. The leaves are the disks, padded to a
//! power of two; every inner node holds the index of the smaller of its children's winners,
//! whose times are read from one flat array. Re-keying or removing a disk recomputes the
//! winners on its path to the root — O(log N), without data-dependent branches, and with every
//! sibling read known in advance; the earliest entry other than one or two given disks is the
//! smallest winner among the siblings of their paths. The minimum under this total order is
//! unique, so the queue pops the same disk as any other structure keyed the same way (it
//! replaced an indexed binary heap without changing a trajectory).

/// Indexed min-queue of disks keyed by (predicted event time, index).
#[derive(Debug, Clone, Default)]
pub struct EventQueue {
    /// Number of leaves, a power of two ≥ the number of disks; also the index of the
    /// sentinel "no disk", whose time is ∞ and which loses every tie (its index is the largest).
    leaves: usize,
    /// `winner[k]` for node k in `1..2·leaves` (children 2k and 2k + 1; leaf of disk i at
    /// `leaves + i`): the disk with the smallest (time, index) in k's subtree, or the sentinel.
    winner: Vec<u32>,
    /// Event time of each disk (meaningful only while it is queued), and ∞ for the sentinel.
    time: Vec<f64>,
    len: usize,
}

/// A time's bits mapped so that their unsigned order is the floating-point order (negative
/// times reversed below the positive ones). Compared so, (time, index) pairs are ordered as by
/// `(ta < tb) || (ta == tb && a < b)` for all times except the pair −0, +0 (here −0 comes
/// first) and NaN (here after ∞) — neither of which the engine makes: its times are
/// `now + dt` with `now ≥ +0` and `dt ≥ 0`, never −0.
#[inline(always)]
fn ordered(t: f64) -> u64 {
    let b = t.to_bits();
    b ^ ((((b as i64) >> 63) as u64) | (1 << 63))
}

impl EventQueue {
    /// An empty queue for disks `0..n`.
    pub fn new(n: usize) -> Self {
        let leaves = n.next_power_of_two();
        Self {
            leaves,
            winner: vec![leaves as u32; 2 * leaves],
            time: vec![f64::INFINITY; leaves + 1],
            len: 0,
        }
    }

    /// Number of disks queued.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no disk is queued.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The disk with the earliest event and its time.
    #[inline]
    pub fn top(&self) -> Option<(f64, u32)> {
        let w = self.winner[1];
        if w as usize == self.leaves {
            None
        } else {
            Some((self.time[w as usize], w))
        }
    }

    /// The earliest event time among disks other than `a` and `b` (∞ if none).
    pub fn earliest_excluding(&self, a: u32, b: u32) -> f64 {
        // Leaf positions; an index past the leaves excludes nothing (node 0 is no subtree's).
        let leaf = |i: u32| {
            if (i as usize) < self.leaves {
                self.leaves + i as usize
            } else {
                0
            }
        };
        self.min_excluding(1, leaf(a), leaf(b))
    }

    /// The smallest time in the subtree of node `k` over disks other than those at leaves
    /// `la` and `lb`: the winner's time when the subtree holds neither, else the smaller of
    /// the children's answers (only the nodes on the two paths are opened).
    fn min_excluding(&self, k: usize, la: usize, lb: usize) -> f64 {
        let w = self.winner[k] as usize;
        if w == self.leaves {
            return f64::INFINITY;
        }
        // Whether `leaf` lies in k's subtree: k is `leaf` without its last few bits.
        let holds = |leaf: usize| {
            let shift = k.leading_zeros() as i64 - leaf.leading_zeros() as i64;
            leaf != 0 && shift >= 0 && leaf >> shift == k
        };
        if !holds(la) && !holds(lb) {
            return self.time[w];
        }
        if k >= self.leaves {
            return f64::INFINITY; // the leaf of `a` or `b`
        }
        let l = self.min_excluding(2 * k, la, lb);
        let r = self.min_excluding(2 * k + 1, la, lb);
        if r < l { r } else { l }
    }

    /// Inserts disk `i` with event time `t`, or re-keys it if present.
    #[inline]
    pub fn set(&mut self, i: u32, t: f64) {
        let leaf = self.leaves + i as usize;
        if self.winner[leaf] as usize == self.leaves {
            self.len += 1;
        }
        self.time[i as usize] = t;
        self.winner[leaf] = i;
        self.replay(leaf);
    }

    /// Removes disk `i` if present.
    #[inline]
    pub fn remove(&mut self, i: u32) {
        let leaf = self.leaves + i as usize;
        if self.winner[leaf] as usize == self.leaves {
            return;
        }
        self.len -= 1;
        self.winner[leaf] = self.leaves as u32;
        self.replay(leaf);
    }

    /// Recomputes the winners on the path from node `k` to the root. The choice at each level
    /// is made by integer comparisons of [`ordered`] times and conditional moves rather than
    /// a branch: which child wins is unpredictable.
    #[inline]
    fn replay(&mut self, mut k: usize) {
        let winner = &mut self.winner[..];
        let time = &self.time[..];
        let mut w = winner[k];
        let mut tw = ordered(time[w as usize]);
        while k > 1 {
            let s = winner[k ^ 1];
            let ts = ordered(time[s as usize]);
            let take = (ts < tw) | ((ts == tw) & (s < w));
            tw = std::hint::select_unpredictable(take, ts, tw);
            w = std::hint::select_unpredictable(take, s, w);
            k >>= 1;
            winner[k] = w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uniform::below;

    /// Random sets, re-keys and removals against a plain list, for queue sizes that are and are
    /// not powers of two: the length, the top, every inner node's winner and
    /// `earliest_excluding` (with the two disks equal, queued or not, and an index past the
    /// disks) agree after every operation. Keys are drawn from few values, ∞ included, so ties
    /// broken by index are exercised — also against the sentinel.
    #[test]
    fn agrees_with_a_sorted_list() {
        let mut rng = proto::seed::realization_rng(7, 0, 0);
        for (n, steps) in [(1, 500), (2, 500), (5, 2000), (64, 5000), (300, 20_000)] {
            let mut q = EventQueue::new(n);
            let mut keys: Vec<Option<f64>> = vec![None; n];
            assert_eq!(q.top(), None);
            assert_eq!(q.earliest_excluding(0, 0), f64::INFINITY);
            for step in 0..steps {
                let i = below(&mut rng, n as u64) as u32;
                if below(&mut rng, 4) == 0 {
                    q.remove(i);
                    keys[i as usize] = None;
                } else {
                    // Negative times too: the integer keys must order them as well.
                    let v = below(&mut rng, 51);
                    let t = if v == 50 {
                        f64::INFINITY
                    } else {
                        (v as f64 - 10.0) * 0.25
                    };
                    q.set(i, t);
                    keys[i as usize] = Some(t);
                }
                let mut live: Vec<(f64, u32)> = keys
                    .iter()
                    .enumerate()
                    .filter_map(|(k, t)| t.map(|t| (t, k as u32)))
                    .collect();
                live.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                assert_eq!(q.len(), live.len(), "n {n} step {step}");
                assert_eq!(q.top(), live.first().copied(), "n {n} step {step}");
                for k in 1..q.leaves {
                    let (l, r) = (q.winner[2 * k], q.winner[2 * k + 1]);
                    let (tl, tr) = (q.time[l as usize], q.time[r as usize]);
                    let want = if tr < tl || (tr == tl && r < l) { r } else { l };
                    assert_eq!(q.winner[k], want, "n {n} step {step} node {k}");
                }
                let a = below(&mut rng, n as u64 + 1) as u32;
                let b = if below(&mut rng, 5) == 0 {
                    a
                } else {
                    below(&mut rng, n as u64) as u32
                };
                let want = live
                    .iter()
                    .filter(|&&(_, i)| i != a && i != b)
                    .map(|&(t, _)| t)
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(q.earliest_excluding(a, b), want, "n {n} step {step}");
            }
        }
    }
}
