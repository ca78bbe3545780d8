//! `larson`: R. B. Larson's (1978) finite-particle scheme for the isothermal
//! collapse and fragmentation of a rotating cloud — direct gravity, pressure
//! C²/r and shock viscosity Q u_r²/r between nearest neighbours, merging
//! inside a capture radius — with recorders that observe every step.
//!
//! The tree shows the layers, and arrows point down only:
//! - [`physics`]: the scheme and its state, the step, the run driver and the
//!   [`physics::observer::Observer`] trait it calls after every step;
//! - [`analysis`]: pure functions of a state (the accretion disc);
//! - [`record`]: the Rerun and MCAP recorders (observers) and their readers;
//! - [`render`]: charts and figures of data they are given;
//! - [`studies`]: sweeps, the section-2 checks, the work-precision study and
//!   benchmarks, which run the physics and may record and draw it.
//!
//! `physics` imports none of the layers above it, nor clap, rerun, mcap or
//! plotters (`tests/layering.rs` holds every layer to its rule).

#![warn(missing_docs)]

pub mod analysis;
pub mod choice;
pub mod error;
pub mod physics;
pub mod record;
pub mod render;
pub mod studies;

pub use error::{Error, Result};
pub use physics::params::Params;
pub use physics::simulation::{InitialConditions, Simulation};
