//! The periodic lattice of dimers: site occupancy, and for the rejection-free algorithm the
//! indexable sets of the places where an adsorption attempt can succeed and of the dimers
//! (vector + position map: O(1) insert, remove and uniform sampling).
//!
//! Pair `j` is the bond between sites `j` and `j + 1 (mod L)`; a dimer is named by its pair.
//! Where an attempt can succeed depends on the [`Convention`]: `text` needs an empty pair (the
//! set holds pairs), `thesis` an empty site with at least one empty neighbour (the set holds
//! such *open* sites).

use super::convention::Convention;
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

/// The lattice with its adsorption places and dimers indexed, for the rejection-free algorithm.
#[derive(Debug, Clone)]
pub struct IndexedLattice {
    sites: Vec<Site>,
    convention: Convention,
    /// `text`: the empty pairs; `thesis`: the open sites (empty, with an empty neighbour).
    adsorbing: IndexSet,
    dimers: IndexSet,
}

impl IndexedLattice {
    /// An empty lattice of `l` ≥ 3 sites (every pair empty, every site open).
    pub fn empty(l: usize, convention: Convention) -> Self {
        Self::from_sites(&vec![Site::Empty; l], convention)
    }

    /// The lattice with the occupancy `sites` (a valid dimer covering).
    pub fn from_sites(sites: &[Site], convention: Convention) -> Self {
        let l = sites.len();
        let mut lattice = Self {
            sites: sites.to_vec(),
            convention,
            adsorbing: IndexSet::new(l),
            dimers: IndexSet::new(l),
        };
        for j in 0..l as u32 {
            if lattice.can_adsorb(j) {
                lattice.adsorbing.insert(j);
            }
            if sites[j as usize] == Site::Left {
                lattice.dimers.insert(j);
            }
        }
        lattice
    }

    /// Site occupancy.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// The convention whose adsorption places are indexed.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// Number of places where an adsorption attempt succeeds: empty pairs (`text`) or open
    /// sites (`thesis`). Either way an attempt succeeds with probability (this count)/L.
    #[inline]
    pub fn adsorbing_count(&self) -> u64 {
        self.adsorbing.len() as u64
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

    #[inline]
    fn is_free(&self, j: u32) -> bool {
        self.sites[j as usize] == Site::Empty
    }

    /// Whether `j` belongs to the adsorption set: pair j empty (`text`), or site j open
    /// (`thesis`).
    #[inline]
    fn can_adsorb(&self, j: u32) -> bool {
        match self.convention {
            Convention::Text => self.is_free(j) && self.is_free(self.next(j)),
            Convention::Thesis => {
                self.is_free(j) && (self.is_free(self.prev(j)) || self.is_free(self.next(j)))
            }
        }
    }

    /// Brings `j`'s membership of the adsorption set up to date.
    #[inline]
    fn refresh(&mut self, j: u32) {
        match (self.can_adsorb(j), self.adsorbing.contains(j)) {
            (true, false) => self.adsorbing.insert(j),
            (false, true) => self.adsorbing.remove(j),
            _ => {}
        }
    }

    /// Places a dimer where a uniformly drawn successful adsorption attempt puts it (there is
    /// one): on a uniform empty pair (`text`); for `thesis`, at a uniform open site i, towards
    /// its empty neighbour, or, if both are empty, towards either with probability 1/2.
    #[inline]
    pub fn adsorb_random(&mut self, rng: &mut ChaCha20Rng) {
        let j = match self.convention {
            Convention::Text => self.adsorbing.sample(rng),
            Convention::Thesis => {
                let i = self.adsorbing.sample(rng);
                let (before, after) = (self.prev(i), self.next(i));
                let right = match (self.is_free(before), self.is_free(after)) {
                    (true, true) => below(rng, 2) == 0,
                    (left_empty, _) => !left_empty,
                };
                if right { i } else { before }
            }
        };
        let k = self.next(j);
        self.sites[j as usize] = Site::Left;
        self.sites[k as usize] = Site::Right;
        self.dimers.insert(j);
        match self.convention {
            Convention::Text => {
                // (this order fixes the set's layout, hence the `text` streams: keep it)
                self.adsorbing.remove(self.prev(j));
                self.adsorbing.remove(j);
                self.adsorbing.remove(k);
            }
            Convention::Thesis => {
                self.adsorbing.remove(j);
                self.adsorbing.remove(k);
                self.refresh(self.prev(j));
                self.refresh(self.next(k));
            }
        }
    }

    /// Removes a uniformly drawn dimer (there is one).
    #[inline]
    pub fn desorb_random(&mut self, rng: &mut ChaCha20Rng) {
        let j = self.dimers.sample(rng);
        let k = self.next(j);
        self.sites[j as usize] = Site::Empty;
        self.sites[k as usize] = Site::Empty;
        self.dimers.remove(j);
        let (before, after) = (self.prev(j), self.next(k));
        match self.convention {
            Convention::Text => {
                self.adsorbing.insert(j);
                if self.is_free(before) {
                    self.adsorbing.insert(before);
                }
                if self.is_free(after) {
                    self.adsorbing.insert(k);
                }
            }
            Convention::Thesis => {
                self.adsorbing.insert(j);
                self.adsorbing.insert(k);
                self.refresh(before);
                self.refresh(after);
            }
        }
    }

    /// Checks the indexes against the occupancy (tests).
    pub fn check(&self) -> Result<(), String> {
        let rebuilt = Self::from_sites(&self.sites, self.convention);
        let l = self.sites.len() as u32;
        for j in 0..l {
            if rebuilt.adsorbing.contains(j) != self.adsorbing.contains(j) {
                return Err(format!("adsorption place {j} misindexed"));
            }
            if rebuilt.dimers.contains(j) != self.dimers.contains(j) {
                return Err(format!("dimer {j} misindexed"));
            }
        }
        let pairs_ok = (0..l).all(|j| {
            (self.sites[j as usize] == Site::Left)
                == (self.sites[self.next(j) as usize] == Site::Right)
        });
        if !pairs_ok
            || rebuilt.dimers.len() * 2 != self.sites.iter().filter(|&&s| s != Site::Empty).count()
        {
            return Err("sites do not form dimers".into());
        }
        Ok(())
    }
}
