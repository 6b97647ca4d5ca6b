//! Closed-loop episodes of the passive-arm carrying study: a scenario file in, a run folder out.
//!
//! `pacc-sim` is the simulation library under the `pacc-runner` application. It is the only
//! place besides `mujoco-sys` that touches MuJoCo, and it puts the embeddable controller
//! (`pacc-mpc`) and the study's measurements (`pacc-metrics`) in one loop:
//!
//! - [`scenario`]: the scenario file (gait, payload, arm, command, noise, controller) and its
//!   validation;
//! - [`controller_spec`]: the `[controller]` table, its profiles and the resolved configuration;
//! - [`plant`]: the MuJoCo scene configured for a scenario, its sensors and its truth;
//! - [`arm_model`]: the arm linearised at its carrying equilibrium, and springs and dampers
//!   designed for target frequencies;
//! - [`events`]: disturbances during a run (pushes, hook impulses, payload changes);
//! - [`noise`]: the seeded sensor model;
//! - [`robot`]: the controller's robot description read from the model;
//! - [`episode`]: one run from the standing pose to its end, with its termination rules;
//! - [`summary`]: the run's `summary.json`;
//! - [`log`]: the MCAP log and the live Foxglove view;
//! - [`output`]: run folders, locks, atomic files and stop signals;
//! - [`fixed_array`]: fixed-length arrays of input files, refused at any other length.
//!
//! # Example
//! ```no_run
//! use pacc_sim::episode::{run_episode, EpisodeOptions};
//! use pacc_sim::scenario::Scenario;
//!
//! let scenario = Scenario::from_file("scenarios/cdc_2kg.toml".as_ref())?;
//! let summary = run_episode(&scenario, EpisodeOptions::headless(&scenario))?;
//! println!("{:?}", summary.outcome);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod arm_model;
pub mod controller_spec;
pub mod episode;
pub mod events;
pub use pacc_check::fixed_array;
pub mod keys;
pub mod log;
pub mod noise;
pub mod output;
pub mod plant;
pub mod robot;
pub mod scenario;
pub mod step;
pub mod summary;
