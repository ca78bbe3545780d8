//! The studies: the Tables sweep (and on a Slurm cluster), the paper's
//! section-2 checks, speed against accuracy, and the paper's claims about
//! bound systems and the spectrum. One test binary, a module per subject
//! (`cargo test --test studies`).
//!
//! The Slurm tests (`slurm.rs`) need a running cluster and are `#[ignore]`d:
//! `cargo test --test studies -- --ignored slurm::` runs them alone.

#[path = "../common/mod.rs"]
mod common;

mod precision;
mod slurm;
mod sweep;
mod sweep_eta;
mod sweep_time_steps;
mod systems;
mod validate;
