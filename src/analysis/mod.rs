//! Pure functions of a state: they read bodies and return what they find,
//! with no I/O: the accretion disc around the largest body ([`disc`]) and the
//! bound systems among the objects ([`systems`]) and their mass spectrum
//! ([`spectrum`]).

pub mod disc;
pub mod spectrum;
pub mod systems;
