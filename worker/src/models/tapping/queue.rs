//! The event queue of the tapping engine: an indexed binary min-heap holding at most one entry
//! per disk (its earliest predicted event), keyed by (time, disk index) so equal times are
//! popped in index order and the run is deterministic. Re-keying a disk is O(log N); the
//! smallest entries other than one or two given disks are read in O(1) (they lie within the
//! top three levels).

const ABSENT: u32 = u32::MAX;

/// Indexed binary min-heap of disks keyed by their predicted event time.
#[derive(Debug, Clone, Default)]
pub struct EventQueue {
    heap: Vec<(f64, u32)>,
    pos: Vec<u32>,
}

#[inline]
fn before(a: (f64, u32), b: (f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

impl EventQueue {
    /// An empty queue for disks `0..n`.
    pub fn new(n: usize) -> Self {
        Self {
            heap: Vec::with_capacity(n),
            pos: vec![ABSENT; n],
        }
    }

    /// Number of disks queued.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether no disk is queued.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// The disk with the earliest event and its time.
    #[inline]
    pub fn top(&self) -> Option<(f64, u32)> {
        self.heap.first().copied()
    }

    /// The earliest event time among disks other than `a` and `b` (∞ if none).
    pub fn earliest_excluding(&self, a: u32, b: u32) -> f64 {
        let mut best = f64::INFINITY;
        for &(t, i) in self.heap.iter().take(7) {
            if i != a && i != b && t < best {
                best = t;
            }
        }
        best
    }

    /// Inserts disk `i` with event time `t`, or re-keys it if present.
    pub fn set(&mut self, i: u32, t: f64) {
        let p = self.pos[i as usize];
        if p == ABSENT {
            let k = self.heap.len();
            self.heap.push((t, i));
            self.pos[i as usize] = k as u32;
            self.sift_up(k);
        } else {
            let k = p as usize;
            let old = self.heap[k];
            self.heap[k] = (t, i);
            if before((t, i), old) {
                self.sift_up(k);
            } else {
                self.sift_down(k);
            }
        }
    }

    /// Removes disk `i` if present.
    pub fn remove(&mut self, i: u32) {
        let p = self.pos[i as usize];
        if p == ABSENT {
            return;
        }
        let k = p as usize;
        self.pos[i as usize] = ABSENT;
        let last = self.heap.pop().expect("non-empty");
        if k < self.heap.len() {
            let old = self.heap[k];
            self.heap[k] = last;
            self.pos[last.1 as usize] = k as u32;
            if before(last, old) {
                self.sift_up(k);
            } else {
                self.sift_down(k);
            }
        }
    }

    fn sift_up(&mut self, mut k: usize) {
        let item = self.heap[k];
        while k > 0 {
            let parent = (k - 1) / 2;
            if !before(item, self.heap[parent]) {
                break;
            }
            self.heap[k] = self.heap[parent];
            self.pos[self.heap[k].1 as usize] = k as u32;
            k = parent;
        }
        self.heap[k] = item;
        self.pos[item.1 as usize] = k as u32;
    }

    fn sift_down(&mut self, mut k: usize) {
        let n = self.heap.len();
        let item = self.heap[k];
        loop {
            let l = 2 * k + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && before(self.heap[r], self.heap[l]) {
                r
            } else {
                l
            };
            if !before(self.heap[c], item) {
                break;
            }
            self.heap[k] = self.heap[c];
            self.pos[self.heap[k].1 as usize] = k as u32;
            k = c;
        }
        self.heap[k] = item;
        self.pos[item.1 as usize] = k as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uniform::below;

    /// Random sets, re-keys and removals against a plain list: the top, the heap order and
    /// `earliest_excluding` agree after every operation (keys drawn from few values, so ties
    /// broken by index are exercised).
    #[test]
    fn agrees_with_a_sorted_list() {
        let n = 300;
        let mut rng = proto::seed::realization_rng(7, 0, 0);
        let mut q = EventQueue::new(n);
        let mut keys: Vec<Option<f64>> = vec![None; n];
        for step in 0..20_000 {
            let i = below(&mut rng, n as u64) as u32;
            if below(&mut rng, 4) == 0 {
                q.remove(i);
                keys[i as usize] = None;
            } else {
                let t = below(&mut rng, 50) as f64 * 0.25;
                q.set(i, t);
                keys[i as usize] = Some(t);
            }
            let mut live: Vec<(f64, u32)> = keys
                .iter()
                .enumerate()
                .filter_map(|(k, t)| t.map(|t| (t, k as u32)))
                .collect();
            live.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            assert_eq!(q.len(), live.len(), "step {step}");
            assert_eq!(q.top(), live.first().copied(), "step {step}");
            for (k, &(t, i)) in q.heap.iter().enumerate() {
                assert_eq!(q.pos[i as usize] as usize, k);
                if k > 0 {
                    assert!(!before((t, i), q.heap[(k - 1) / 2]), "heap order");
                }
            }
            let a = below(&mut rng, n as u64) as u32;
            let b = below(&mut rng, n as u64) as u32;
            let want = live
                .iter()
                .filter(|&&(_, i)| i != a && i != b)
                .map(|&(t, _)| t)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(q.earliest_excluding(a, b), want, "step {step}");
        }
    }
}
