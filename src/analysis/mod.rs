//! Pure functions of a state: they read bodies and return what they find,
//! with no I/O. Today the accretion disc around the largest body ([`disc`]).

pub mod disc;
