//! # pneu: the closed loop, the paper's experiments and their metrics
//!
//! The root package of the pneu workspace (std). It puts the simulated rig
//! (`pneu-model`), the estimator (`rlse`) and the synchronization controller
//! (`diarc`) into one closed loop and reproduces the experiments of Meng,
//! Tao et al. (docs/model.md §6):
//!
//! * [`scenario`]: the paper's scenarios as data, with its published figures;
//! * [`runner`]: the closed loop and the parallel suite runner;
//! * [`record`]: every signal of a run, and CSV output;
//! * [`metrics`]: the paper's metrics (L2 = rms and max of e and sigma after
//!   a settling window), end-of-dwell and load-phase errors, valve activity
//!   and air use;
//! * [`table`]: the text table and the JSON document of the `pneu` command;
//! * [`tune`]: the gain tuner (Nelder-Mead over the closed loop);
//! * [`maps`]: robustness maps over valve bandwidth and friction;
//! * [`axis_io`]: the measurement / command interface of a rig (real or
//!   simulated) and the supervisor of experiments on it;
//! * [`plumbing`]: the plumbing / movement check (swapped tubes, inverted
//!   valve, dead sensors);
//! * [`identify`]: identification of every axis through that interface;
//! * [`family`]: a family of rigs around a nominal one, sampled with a seed;
//! * [`verify`]: candidate configurations run on the rig itself through
//!   that interface, compared by the tuning objective.

pub mod axis_io;
pub mod commission;
pub mod controllers;
pub mod family;
pub mod files;
pub mod identify;
pub mod maps;
pub mod metrics;
pub mod plumbing;
pub mod record;
pub mod reference;
pub mod runner;
pub mod scenario;
pub mod table;
pub mod tune;
pub mod verify;
