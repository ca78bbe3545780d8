//! `larson`: R. B. Larson's (1978) finite-particle scheme for the isothermal
//! collapse and fragmentation of a rotating cloud — direct gravity, pressure
//! C²/r and shock viscosity Q u_r²/r between nearest neighbours, merging
//! inside a capture radius — with recorders that observe every step.
//!
//! The physics core ([`simulation`], [`forces`], [`integrator`], [`merge`], …)
//! never imports a recorder; recorders implement [`recorder::Recorder`].

#![warn(missing_docs)]

pub mod bench;
pub mod bodies;
pub mod chart;
pub mod diagnostics;
pub mod disc;
pub mod error;
pub mod events;
pub mod field;
pub mod figure;
pub mod forces;
pub mod initial;
pub mod integrator;
pub mod merge;
pub mod objects;
pub mod params;
pub mod precision;
pub mod record;
pub mod recorder;
pub mod run;
pub mod scenes;
pub mod simulation;
pub mod sweep;
pub mod timers;
pub mod timestep;
pub mod units;
pub mod validate;
pub mod wall;

pub use error::{Error, Result};
pub use params::Params;
pub use simulation::{InitialConditions, Simulation};
