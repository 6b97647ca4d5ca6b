//! The README's table of the `[controller]` settings ([`settings_markdown`]), generated from
//! the settings the libraries declare (each subtable is one library struct, see `mod.rs`).

use pacc_gait::GaitName;
use pacc_mpc::ControllerProfile;

use crate::keys::show_number;

/// Markdown of a resolved value for the README's table.
fn show(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(f) => show_number(*f),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => format!("`{s}`"),
        toml::Value::Array(items) => {
            let items: Vec<String> = items
                .iter()
                .map(|v| match v {
                    toml::Value::Float(f) => show_number(*f),
                    other => show(other),
                })
                .collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The first sentence of a doc comment (the table's meaning; the rest gives defaults and
/// reasons).
fn first_sentence(doc: &str) -> &str {
    let doc = doc.trim();
    match doc.find(". ") {
        Some(end) => &doc[..end],
        None => doc,
    }
}

/// A doc comment's first word lower-cased for a table cell, unless it is an acronym (`CoM`,
/// `QP`).
fn sentence_case(text: &str) -> String {
    let word_end = text
        .find(|c: char| !c.is_alphanumeric())
        .unwrap_or(text.len());
    let mut chars = text[..word_end].chars();
    match chars.next() {
        Some(first) if chars.all(|c| !c.is_uppercase()) => first
            .to_lowercase()
            .chain(text[first.len_utf8()..].chars())
            .collect(),
        _ => text.to_string(),
    }
}

/// The README's table of `[controller]` settings: every key, its value in the `pacc` and
/// `robust` profiles (per gait where the gaits differ), its allowed values and meaning.
/// `root` lists the keys of the table itself (before the subtables) as (key, allowed, meaning).
pub fn settings_markdown(root: &[(&str, &str, &str)]) -> String {
    use super::ControllerSpec;
    // Each profile resolved once per gait; every row reads its value from these tables.
    const GAITS: [GaitName; 4] = [GaitName::Bdc, GaitName::Cdc, GaitName::Cc, GaitName::Trot];
    let resolved: Vec<(&str, &str, toml::Value)> =
        [ControllerProfile::Pacc, ControllerProfile::Robust]
            .iter()
            .flat_map(|&profile| GAITS.iter().map(move |&gait| (profile, gait)))
            .map(|(profile, gait)| {
                let spec = ControllerSpec {
                    profile,
                    ..ControllerSpec::default()
                };
                let r = spec.resolved(gait, 0.002).expect("a profile resolves");
                let table = toml::Value::try_from(r).expect("a resolved table serialises");
                (profile.name(), gait.as_str(), table)
            })
            .collect();
    let value = |profile: &str, path: &[&str]| -> String {
        let at = |gait: &str| {
            let (_, _, table) = resolved
                .iter()
                .find(|(p, g, _)| *p == profile && *g == gait)
                .expect("every profile and gait is resolved");
            path.iter()
                .try_fold(table, |v, key| v.get(key))
                .map_or("off".to_string(), show)
        };
        let crawls = [at("bdc"), at("cdc"), at("cc")];
        let trot = at("trot");
        if crawls.iter().all(|c| *c == trot) {
            trot
        } else if crawls.iter().all(|c| *c == crawls[0]) {
            format!("crawls {}, trot {trot}", crawls[0])
        } else {
            "the gait's".to_string()
        }
    };
    let mut out =
        String::from("| key | `pacc` | `robust` | allowed | meaning |\n|---|---|---|---|---|\n");
    let row = |out: &mut String, key: &str, path: &[&str], allowed: &str, meaning: &str| {
        let (pacc, robust) = if key == "profile" {
            (String::new(), String::new())
        } else {
            (value("pacc", path), value("robust", path))
        };
        let meaning = meaning.split_whitespace().collect::<Vec<_>>().join(" ");
        let meaning = sentence_case(meaning.trim_end_matches('.')).replace('|', "\\|");
        out.push_str(&format!(
            "| `{key}` | {pacc} | {robust} | {allowed} | {meaning} |\n"
        ));
    };
    for (key, allowed, meaning) in root {
        row(&mut out, key, &[key], allowed, meaning);
    }
    for (table, settings) in super::TABLES {
        for s in settings.iter() {
            let key = format!("{table}.{}", s.key);
            row(
                &mut out,
                &key,
                &[table, s.key],
                &s.allowed_text(),
                first_sentence(s.doc),
            );
        }
    }
    out
}
