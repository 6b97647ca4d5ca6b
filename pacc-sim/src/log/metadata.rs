//! What identifies a run in its log file.

/// What identifies a run, written once into the file as the MCAP metadata records `scenario`
/// (keys `name`, `toml`, `seed`) and `software` (keys `name`, `version`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMetadata {
    /// Scenario name (for example the file stem `cdc_2kg`).
    pub scenario_name: String,
    /// Full text of the scenario TOML file as run.
    pub scenario_toml: String,
    /// Seed of the run.
    pub seed: u64,
    /// Name of the program that wrote the file.
    pub software_name: String,
    /// Version of the program that wrote the file.
    pub software_version: String,
}

impl LogMetadata {
    /// Metadata for a run of this crate's version.
    ///
    /// ```
    /// use pacc_sim::log::LogMetadata;
    /// let meta = LogMetadata::new("cdc_2kg", "gait = \"crawl\"\n", 7);
    /// assert_eq!(meta.software_name, "pacc-sim");
    /// assert_eq!(meta.seed, 7);
    /// ```
    pub fn new(scenario_name: &str, scenario_toml: &str, seed: u64) -> Self {
        Self {
            scenario_name: scenario_name.to_owned(),
            scenario_toml: scenario_toml.to_owned(),
            seed,
            software_name: env!("CARGO_PKG_NAME").to_owned(),
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
        }
    }
}
