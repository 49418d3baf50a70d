//! The periodic lattice of dimers: site occupancy, and for the rejection-free algorithm the
//! indexable sets of the places where an adsorption attempt can succeed and of the dimers
//! (lists + one position map: O(1) insert, remove and uniform sampling).
//!
//! Pair `j` is the bond between sites `j` and `j + 1 (mod L)`; a dimer is named by its pair.
//! Where an attempt can succeed depends on the [`Convention`]: `text` needs an empty pair (the
//! set holds pairs), `thesis` an empty site with at least one empty neighbour (the set holds
//! such *open* sites).

use super::convention::Convention;
use super::stream::Draws;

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

/// Adds `j` to `list` (it is in no list).
#[inline]
fn push(list: &mut Vec<u32>, position: &mut [u32], j: u32) {
    debug_assert_eq!(position[j as usize], NONE);
    position[j as usize] = list.len() as u32;
    list.push(j);
}

/// Removes `j`, a member of `list`, by moving the last member into its place.
#[inline]
fn swap_remove(list: &mut Vec<u32>, position: &mut [u32], j: u32) {
    let at = position[j as usize];
    debug_assert!(at != NONE && list[at as usize] == j);
    let last = list.pop().expect("a member exists");
    if last != j {
        list[at as usize] = last;
        position[last as usize] = at;
    }
    position[j as usize] = NONE;
}

/// The lattice with its adsorption places and dimers indexed, for the rejection-free algorithm.
///
/// Both sets are lists with O(1) insert, swap-remove and uniform sampling. They share one
/// position array: an adsorption place is an empty site (`text`: the left site of an empty
/// pair), a dimer is named by its left site, so no site is in both, and the site's occupancy
/// says which list its position is in. (The lists' orders, hence the streams of every stream
/// version, are those of two separate sets: keep the order of the operations on each list.)
#[derive(Debug, Clone)]
pub struct IndexedLattice {
    sites: Vec<Site>,
    convention: Convention,
    /// Where site j stands in `adsorbing` (j empty) or in `dimers` (j a dimer's left site);
    /// `NONE` if in neither.
    position: Vec<u32>,
    /// `text`: the empty pairs; `thesis`: the open sites (empty, with an empty neighbour).
    adsorbing: Vec<u32>,
    dimers: Vec<u32>,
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
            position: vec![NONE; l],
            adsorbing: Vec::with_capacity(l),
            dimers: Vec::with_capacity(l / 2 + 1),
        };
        for j in 0..l as u32 {
            if lattice.can_adsorb(j) {
                push(&mut lattice.adsorbing, &mut lattice.position, j);
            }
            if sites[j as usize] == Site::Left {
                push(&mut lattice.dimers, &mut lattice.position, j);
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

    /// Whether the empty site `j` is in the adsorption set.
    #[inline]
    fn listed(&self, j: u32) -> bool {
        debug_assert!(self.is_free(j));
        self.position[j as usize] != NONE
    }

    #[inline]
    fn add_place(&mut self, j: u32) {
        push(&mut self.adsorbing, &mut self.position, j);
    }

    #[inline]
    fn remove_place(&mut self, j: u32) {
        swap_remove(&mut self.adsorbing, &mut self.position, j);
    }

    /// Brings the membership of site `j` (`thesis`) up to date.
    #[inline(always)]
    fn refresh(&mut self, j: u32) {
        if !self.is_free(j) {
            return; // an occupied site is in no adsorption set
        }
        let open = self.is_free(self.prev(j)) || self.is_free(self.next(j));
        match (open, self.listed(j)) {
            (true, false) => self.add_place(j),
            (false, true) => self.remove_place(j),
            _ => {}
        }
    }

    /// Places a dimer where a uniformly drawn successful adsorption attempt puts it (there is
    /// one): on a uniform empty pair (`text`); for `thesis`, at a uniform open site i, towards
    /// its empty neighbour, or, if both are empty, towards either with probability 1/2.
    #[inline]
    pub fn adsorb_random<R: Draws>(&mut self, rng: &mut R) {
        let j = match self.convention {
            Convention::Text => {
                let j = self.adsorbing[rng.index(self.adsorbing.len())];
                let (before, k) = (self.prev(j), self.next(j));
                // (this order fixes the list's layout, hence the `text` streams: keep it)
                if self.is_free(before) && self.listed(before) {
                    self.remove_place(before);
                }
                self.remove_place(j);
                if self.listed(k) {
                    self.remove_place(k);
                }
                j
            }
            Convention::Thesis => {
                let i = self.adsorbing[rng.index(self.adsorbing.len())];
                let (before, after) = (self.prev(i), self.next(i));
                let right = match (self.is_free(before), self.is_free(after)) {
                    (true, true) => rng.coin(),
                    (left_empty, _) => !left_empty,
                };
                let (j, k) = if right { (i, after) } else { (before, i) };
                // both are open: each is empty with the other empty beside it
                self.remove_place(j);
                self.remove_place(k);
                j
            }
        };
        let k = self.next(j);
        self.sites[j as usize] = Site::Left;
        self.sites[k as usize] = Site::Right;
        push(&mut self.dimers, &mut self.position, j);
        if self.convention == Convention::Thesis {
            self.refresh(self.prev(j));
            self.refresh(self.next(k));
        }
    }

    /// Removes a uniformly drawn dimer (there is one).
    #[inline]
    pub fn desorb_random<R: Draws>(&mut self, rng: &mut R) {
        let j = self.dimers[rng.index(self.dimers.len())];
        let k = self.next(j);
        self.sites[j as usize] = Site::Empty;
        self.sites[k as usize] = Site::Empty;
        swap_remove(&mut self.dimers, &mut self.position, j);
        let (before, after) = (self.prev(j), self.next(k));
        match self.convention {
            Convention::Text => {
                self.add_place(j);
                if self.is_free(before) {
                    self.add_place(before);
                }
                if self.is_free(after) {
                    self.add_place(k);
                }
            }
            Convention::Thesis => {
                self.add_place(j);
                self.add_place(k);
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
            let at = self.position[j as usize];
            let listed = |list: &[u32]| at != NONE && list.get(at as usize) == Some(&j);
            let (place, dimer) = match self.sites[j as usize] {
                Site::Empty => (listed(&self.adsorbing), false),
                Site::Left => (false, listed(&self.dimers)),
                Site::Right => (false, false),
            };
            if self.sites[j as usize] == Site::Right && at != NONE {
                return Err(format!("site {j} (right of a dimer) has a position"));
            }
            if rebuilt.can_adsorb(j) != place {
                return Err(format!("adsorption place {j} misindexed"));
            }
            if (self.sites[j as usize] == Site::Left) != dimer {
                return Err(format!("dimer {j} misindexed"));
            }
        }
        let pairs_ok = (0..l).all(|j| {
            (self.sites[j as usize] == Site::Left)
                == (self.sites[self.next(j) as usize] == Site::Right)
        });
        if rebuilt.adsorbing.len() != self.adsorbing.len()
            || rebuilt.dimers.len() != self.dimers.len()
        {
            return Err("a list holds a member twice or a stranger".into());
        }
        if !pairs_ok
            || rebuilt.dimers.len() * 2 != self.sites.iter().filter(|&&s| s != Site::Empty).count()
        {
            return Err("sites do not form dimers".into());
        }
        Ok(())
    }
}
