//! The periodic lattice of dimers: site occupancy, and for the rejection-free algorithm the
//! indexable sets of empty pairs and of dimers (vector + position map: O(1) insert, remove and
//! uniform sampling).
//!
//! Pair `j` is the bond between sites `j` and `j + 1 (mod L)`; a dimer is named by its pair.

use crate::uniform::below;
use rand_chacha::ChaCha20Rng;

/// Occupancy of one site.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Site {
    /// No dimer covers the site.
    Empty = 0,
    /// Left site of a dimer (its partner is the next site).
    Left = 1,
    /// Right site of a dimer (its partner is the previous site).
    Right = 2,
}

const NONE: u32 = u32::MAX;

/// A set of pair indices `0..L` with O(1) insert, remove and uniform sampling.
#[derive(Debug, Clone)]
pub struct IndexSet {
    items: Vec<u32>,
    position: Vec<u32>,
}

impl IndexSet {
    /// An empty set over `0..n`.
    pub fn new(n: usize) -> Self {
        Self {
            items: Vec::with_capacity(n),
            position: vec![NONE; n],
        }
    }

    /// Number of members.
    #[inline]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the set is empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Whether `j` is a member.
    #[inline]
    pub fn contains(&self, j: u32) -> bool {
        self.position[j as usize] != NONE
    }

    /// Adds `j` (not a member).
    #[inline]
    pub fn insert(&mut self, j: u32) {
        debug_assert!(!self.contains(j));
        self.position[j as usize] = self.items.len() as u32;
        self.items.push(j);
    }

    /// Removes `j` if it is a member.
    #[inline]
    pub fn remove(&mut self, j: u32) {
        let at = self.position[j as usize];
        if at == NONE {
            return;
        }
        let last = self.items.pop().expect("a member exists");
        if last != j {
            self.items[at as usize] = last;
            self.position[last as usize] = at;
        }
        self.position[j as usize] = NONE;
    }

    /// A member drawn uniformly (the set is not empty).
    #[inline]
    pub fn sample(&self, rng: &mut ChaCha20Rng) -> u32 {
        self.items[below(rng, self.items.len() as u64) as usize]
    }
}

/// The lattice with its empty pairs and dimers indexed, for the rejection-free algorithm.
#[derive(Debug, Clone)]
pub struct IndexedLattice {
    sites: Vec<Site>,
    empty_pairs: IndexSet,
    dimers: IndexSet,
}

impl IndexedLattice {
    /// An empty lattice of `l` ≥ 3 sites (every pair empty).
    pub fn empty(l: usize) -> Self {
        let mut empty_pairs = IndexSet::new(l);
        for j in 0..l {
            empty_pairs.insert(j as u32);
        }
        Self {
            sites: vec![Site::Empty; l],
            empty_pairs,
            dimers: IndexSet::new(l),
        }
    }

    /// The lattice with the occupancy `sites` (a valid dimer covering).
    pub fn from_sites(sites: &[Site]) -> Self {
        let l = sites.len();
        let mut lattice = Self {
            sites: sites.to_vec(),
            empty_pairs: IndexSet::new(l),
            dimers: IndexSet::new(l),
        };
        for j in 0..l {
            let k = (j + 1) % l;
            match (sites[j], sites[k]) {
                (Site::Empty, Site::Empty) => lattice.empty_pairs.insert(j as u32),
                (Site::Left, Site::Right) => lattice.dimers.insert(j as u32),
                _ => {}
            }
        }
        lattice
    }

    /// Site occupancy.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Number of empty pairs.
    #[inline]
    pub fn empty_pair_count(&self) -> u64 {
        self.empty_pairs.len() as u64
    }

    /// Number of dimers.
    #[inline]
    pub fn dimer_count(&self) -> u64 {
        self.dimers.len() as u64
    }

    #[inline]
    fn next(&self, j: u32) -> u32 {
        if j as usize + 1 == self.sites.len() {
            0
        } else {
            j + 1
        }
    }

    #[inline]
    fn prev(&self, j: u32) -> u32 {
        if j == 0 {
            self.sites.len() as u32 - 1
        } else {
            j - 1
        }
    }

    /// Places a dimer on a uniformly drawn empty pair (there is one).
    #[inline]
    pub fn adsorb_random(&mut self, rng: &mut ChaCha20Rng) {
        let j = self.empty_pairs.sample(rng);
        let k = self.next(j);
        self.sites[j as usize] = Site::Left;
        self.sites[k as usize] = Site::Right;
        self.empty_pairs.remove(self.prev(j));
        self.empty_pairs.remove(j);
        self.empty_pairs.remove(k);
        self.dimers.insert(j);
    }

    /// Removes a uniformly drawn dimer (there is one).
    #[inline]
    pub fn desorb_random(&mut self, rng: &mut ChaCha20Rng) {
        let j = self.dimers.sample(rng);
        let k = self.next(j);
        let before = self.prev(j);
        let after = self.next(k);
        self.sites[j as usize] = Site::Empty;
        self.sites[k as usize] = Site::Empty;
        self.dimers.remove(j);
        self.empty_pairs.insert(j);
        if self.sites[before as usize] == Site::Empty {
            self.empty_pairs.insert(before);
        }
        if self.sites[after as usize] == Site::Empty {
            self.empty_pairs.insert(k);
        }
    }

    /// Checks the indexes against the occupancy (tests).
    pub fn check(&self) -> Result<(), String> {
        let rebuilt = Self::from_sites(&self.sites);
        let l = self.sites.len() as u32;
        for j in 0..l {
            if rebuilt.empty_pairs.contains(j) != self.empty_pairs.contains(j) {
                return Err(format!("empty pair {j} misindexed"));
            }
            if rebuilt.dimers.contains(j) != self.dimers.contains(j) {
                return Err(format!("dimer {j} misindexed"));
            }
        }
        if rebuilt.dimers.len() * 2 != self.sites.iter().filter(|&&s| s != Site::Empty).count() {
            return Err("sites do not form dimers".into());
        }
        Ok(())
    }
}
