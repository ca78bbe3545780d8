//! The command line end to end: output, JSON, recordings read back, signals,
//! and refusals of bad input, a module per command or concern. One test
//! binary (`cargo test --test cli`; a module's tests alone: `cargo test
//! --test cli signals::`).

#[path = "../common/mod.rs"]
mod common;

mod child;

mod bench;
mod branch;
mod cadence;
mod figure;
mod help;
mod input;
mod outputs;
mod readback;
mod run;
mod signals;
