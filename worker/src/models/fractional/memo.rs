//! A thread's memo of one value made from a key (flip tables, bin grids): a unit runs its
//! realizations one after another with the same parameters, so each is built once.

use std::cell::RefCell;
use std::rc::Rc;

/// A thread's memo of one value made from a key: the latest key and its value.
pub(super) type Memo<K, V> = RefCell<Option<(K, Rc<V>)>>;

/// The value of `key` from `cell` when it holds the same key; else made and kept.
pub(super) fn memo<K: PartialEq + Clone, V>(
    cell: &'static std::thread::LocalKey<Memo<K, V>>,
    key: &K,
    make: impl FnOnce() -> V,
) -> Rc<V> {
    cell.with_borrow_mut(|cached| match cached {
        Some((k, v)) if k == key => Rc::clone(v),
        _ => {
            let v = Rc::new(make());
            *cached = Some((key.clone(), Rc::clone(&v)));
            v
        }
    })
}
