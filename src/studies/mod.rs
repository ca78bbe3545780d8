//! Studies run the physics, many times, and may record and draw it:
//! [`sweep`] (Tables 1 and 2), [`checks`] (the paper's section-2 checks),
//! [`precision`] (work against precision) and [`bench`](mod@bench) (timings).

pub mod bench;
pub mod checks;
pub mod compare;
pub mod precision;
pub mod sweep;
