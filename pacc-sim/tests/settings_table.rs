//! The README's table of `[controller]` settings is the one generated from their declaration:
//! a new or changed setting fails here until the table is regenerated
//! (`cargo run -p pacc-sim --example settings_table`).

use pacc_sim::controller_spec::{settings_markdown, ROOT_SETTINGS, TABLES};

const START: &str = "<!-- generated from the libraries' settings declarations: \
                     cargo run -p pacc-sim --example settings_table -->\n";
const END: &str = "<!-- end of the generated table -->";

#[test]
fn the_readme_table_is_the_generated_one() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let start = readme
        .find(START)
        .expect("the README marks the generated table")
        + START.len();
    let end = start + readme[start..].find(END).expect("the table's end marker");
    let generated = settings_markdown(&ROOT_SETTINGS);
    assert!(
        readme[start..end] == generated,
        "README.md's settings table is stale: regenerate it with \
         `cargo run -p pacc-sim --example settings_table`\n{generated}"
    );
}

#[test]
fn every_declared_key_is_accepted_by_the_scenario_parser() {
    // Each key of the declaration, set to its resolved value, parses and builds.
    for (table_name, s) in TABLES
        .iter()
        .flat_map(|(t, keys)| keys.iter().map(move |k| (*t, k)))
    {
        let resolved = pacc_sim::controller_spec::ControllerSpec::default()
            .resolved(pacc_sim::scenario::GaitName::Cdc, 0.002)
            .unwrap();
        let table = toml::Value::try_from(&resolved).unwrap();
        let Some(value) = table.get(table_name).and_then(|t| t.get(s.key)) else {
            continue; // a key without a value in this profile (a margin with the support off)
        };
        let text = format!("[{table_name}]\n{} = {}\n", s.key, value);
        let spec: pacc_sim::controller_spec::ControllerSpec =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        spec.build(pacc_sim::scenario::GaitName::Cdc, 0.002)
            .unwrap_or_else(|e| panic!("{text}: {e}"));
    }
}
