//! The forces of the scheme, one idea per file: direct gravity between all
//! pairs, the neighbour rule, and the pressure and viscosity between neighbours.

mod box_tree;
pub mod gravity;
pub mod gravity_active;
pub mod gravity_avx2;
pub mod gravity_avx512;
pub mod gravity_avx512_fast;
pub mod nearest;
pub mod neighbours;
pub mod pressure;
pub mod tree;

pub use pressure::PairForce;

/// The checks of an active set for the `accelerations_of` kernels: false
/// when it is empty (nothing to do); panics when an index is not below `n`
/// or the output holds fewer than `n` entries; in debug builds, checks the
/// indices are ascending and distinct.
pub(crate) fn check_active(active: &[u32], n: usize, acc_len: usize) -> bool {
    let Some(&last) = active.last() else {
        return false;
    };
    assert!(
        (last as usize) < n && acc_len >= n,
        "active body {last} of {n} (acc holds {acc_len})"
    );
    debug_assert!(
        active.windows(2).all(|w| w[0] < w[1]),
        "ascending, distinct"
    );
    true
}
