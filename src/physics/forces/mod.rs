//! The forces of the scheme, one idea per file: direct gravity between all
//! pairs, the neighbour rule, and the pressure and viscosity between neighbours.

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
