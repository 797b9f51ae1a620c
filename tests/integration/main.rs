//! The integration tests, one module per subject, linked into one test binary (one optimised
//! link instead of one per file). `cargo test --release --test integration MODULE::` runs one.

mod common;

mod arms;
mod bad_inputs;
mod band;
mod cli_check;
mod cli_inspect;
mod collision;
mod columnar;
mod contact;
mod derivatives;
mod determinism;
#[cfg(unix)]
mod interrupt;
mod kernel;
mod newcomer;
mod optimize;
mod other_arms;
mod outputs_stable;
mod pinocchio_reference;
mod planning;
mod properties;
mod robust;
mod run;
mod shard;
mod show;
mod srdf;
mod station;
mod stations;
mod task_files;
mod timing;
mod vibration;
mod wrap;
