//! Prints the README's table of `[controller]` settings, generated from the settings the
//! libraries declare (see `pacc-sim/src/controller_spec/mod.rs`); `cargo test -p pacc-sim --test settings_table`
//! fails when the README's copy is stale.
//!
//! ```text
//! cargo run -p pacc-sim --example settings_table
//! ```

use pacc_sim::controller_spec::{settings_markdown, ROOT_SETTINGS};

fn main() {
    print!("{}", settings_markdown(&ROOT_SETTINGS));
}
