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

// The indexes are read and written at every event, and their indices are always in range by
// construction: every site number is < L (list members are sites; `prev`/`next` wrap into
// 0..L), a list's length never exceeds its capacity (L places, ⌊L/2⌋ dimers), and a position is
// a list index below its length. The bounds checks the compiler cannot remove cost about a
// tenth of an event (issue 32), so the two accessors below skip them in release builds. Debug
// builds and this crate's unit tests (also when compiled with `--release`, as CI does) check
// every index, and `IndexedLattice::check` rebuilds the indexes from the occupancy; the unit
// tests `indexes_stay_consistent_*` drive both conventions under every protocol through it.

/// `slice[i]`, with `i` in range (module comment above).
#[inline(always)]
pub(super) fn get<T: Copy>(slice: &[T], i: usize) -> T {
    if cfg!(any(test, debug_assertions)) {
        assert!(i < slice.len(), "index {i} of {}", slice.len());
    }
    #[allow(unsafe_code)]
    // SAFETY: i < slice.len() by the indexes' invariants (module comment above).
    unsafe {
        *slice.get_unchecked(i)
    }
}

/// `slice[i] = value`, with `i` in range (module comment above).
#[inline(always)]
pub(super) fn set<T>(slice: &mut [T], i: usize, value: T) {
    if cfg!(any(test, debug_assertions)) {
        assert!(i < slice.len(), "index {i} of {}", slice.len());
    }
    #[allow(unsafe_code)]
    // SAFETY: i < slice.len() by the indexes' invariants (module comment above).
    unsafe {
        *slice.get_unchecked_mut(i) = value;
    }
}

/// A set of sites as a list of fixed capacity: O(1) insert, swap-remove and uniform pick.
#[derive(Debug, Clone)]
struct List {
    items: Box<[u32]>,
    len: usize,
}

impl List {
    fn with_capacity(capacity: usize) -> Self {
        Self {
            items: vec![0; capacity].into_boxed_slice(),
            len: 0,
        }
    }

    #[inline(always)]
    fn len(&self) -> usize {
        self.len
    }

    /// The member at `at` < len.
    #[inline(always)]
    fn at(&self, at: usize) -> u32 {
        debug_assert!(at < self.len);
        get(&self.items, at)
    }

    fn members(&self) -> &[u32] {
        &self.items[..self.len]
    }

    /// Adds `j` (in no list) to the list.
    #[inline(always)]
    fn push(&mut self, position: &mut [u32], j: u32) {
        debug_assert_eq!(get(position, j as usize), NONE);
        if cfg!(any(test, debug_assertions)) {
            assert!(self.len < self.items.len(), "a list beyond its capacity");
        }
        set(position, j as usize, self.len as u32);
        set(&mut self.items, self.len, j);
        self.len += 1;
    }

    /// Removes `j`, a member, by moving the last member into its place.
    #[inline(always)]
    fn swap_remove(&mut self, position: &mut [u32], j: u32) {
        let at = get(position, j as usize);
        debug_assert!(at != NONE && self.at(at as usize) == j);
        self.len -= 1;
        let last = get(&self.items, self.len);
        if last != j {
            set(&mut self.items, at as usize, last);
            set(position, last as usize, at);
        }
        set(position, j as usize, NONE);
    }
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
    /// The last site, L − 1.
    last: u32,
    convention: Convention,
    /// Where site j stands in `adsorbing` (j empty) or in `dimers` (j a dimer's left site);
    /// `NONE` if in neither.
    position: Vec<u32>,
    /// `text`: the empty pairs; `thesis`: the open sites (empty, with an empty neighbour).
    adsorbing: List,
    dimers: List,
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
            last: l as u32 - 1,
            convention,
            position: vec![NONE; l],
            adsorbing: List::with_capacity(l),
            dimers: List::with_capacity(l / 2),
        };
        for j in 0..l as u32 {
            if lattice.can_adsorb(j) {
                lattice.adsorbing.push(&mut lattice.position, j);
            }
            if sites[j as usize] == Site::Left {
                lattice.dimers.push(&mut lattice.position, j);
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
        if j == self.last { 0 } else { j + 1 }
    }

    #[inline]
    fn prev(&self, j: u32) -> u32 {
        if j == 0 { self.last } else { j - 1 }
    }

    #[inline]
    fn is_free(&self, j: u32) -> bool {
        get(&self.sites, j as usize) == Site::Empty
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
        get(&self.position, j as usize) != NONE
    }

    #[inline]
    fn add_place(&mut self, j: u32) {
        self.adsorbing.push(&mut self.position, j);
    }

    #[inline]
    fn remove_place(&mut self, j: u32) {
        self.adsorbing.swap_remove(&mut self.position, j);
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
    /// `THESIS` is the lattice's convention (`thesis` if true, `text` if false), a parameter so
    /// that the event loop is compiled for each.
    #[inline(always)]
    pub fn adsorb<const THESIS: bool, R: Draws>(&mut self, rng: &mut R) {
        debug_assert_eq!(THESIS, self.convention == Convention::Thesis);
        let j = match THESIS {
            false => {
                let j = self.adsorbing.at(rng.index(self.adsorbing.len()));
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
            true => {
                let i = self.adsorbing.at(rng.index(self.adsorbing.len()));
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
        set(&mut self.sites, j as usize, Site::Left);
        set(&mut self.sites, k as usize, Site::Right);
        self.dimers.push(&mut self.position, j);
        if THESIS {
            self.refresh(self.prev(j));
            self.refresh(self.next(k));
        }
    }

    /// Removes a uniformly drawn dimer (there is one); `THESIS` as in [`Self::adsorb`].
    #[inline(always)]
    pub fn desorb<const THESIS: bool, R: Draws>(&mut self, rng: &mut R) {
        debug_assert_eq!(THESIS, self.convention == Convention::Thesis);
        let j = self.dimers.at(rng.index(self.dimers.len()));
        let k = self.next(j);
        set(&mut self.sites, j as usize, Site::Empty);
        set(&mut self.sites, k as usize, Site::Empty);
        self.dimers.swap_remove(&mut self.position, j);
        let (before, after) = (self.prev(j), self.next(k));
        match THESIS {
            false => {
                self.add_place(j);
                if self.is_free(before) {
                    self.add_place(before);
                }
                if self.is_free(after) {
                    self.add_place(k);
                }
            }
            true => {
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
            let listed = |list: &List| at != NONE && list.members().get(at as usize) == Some(&j);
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
