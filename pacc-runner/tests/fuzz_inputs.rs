//! Fuzzing the scenario and study parsers with mutations of the shipped files (bounded: a few
//! seconds). Every mutant is either accepted, and then survives a round trip, or refused with
//! one line naming the file; a sample of the refused ones goes through the binary, which must
//! exit 2 and write nothing.

mod study_support;

use pacc_runner::study::Study;
use pacc_sim::scenario::Scenario;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use study_support::runner;

/// The shipped scenario and study files: (file name, text, is a study).
/// The shipped input files: (file name, text, is a study file). Study files with an impedance
/// grid are left out: every accepted grid study designs its springs with the arm linearised in
/// MuJoCo (about a second a file), so they have their own, smaller property below.
fn seeds() -> &'static [(String, String, bool)] {
    static SEEDS: OnceLock<Vec<(String, String, bool)>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        assert!(files.len() >= 5, "{files:?}");
        files
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).unwrap();
                let study = text.lines().any(|l| l.trim_start().starts_with("gaits"));
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, text, study)
            })
            .filter(|(_, text, _)| !is_grid(text))
            .collect()
    })
}

fn is_grid(text: &str) -> bool {
    text.lines().any(|l| l.trim() == "[impedance]")
}

/// The shipped grid study files.
fn grid_seeds() -> &'static [(String, String)] {
    static SEEDS: OnceLock<Vec<(String, String)>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read_to_string(&p).unwrap())
            })
            .filter(|(_, text)| is_grid(text))
            .collect();
        files.sort();
        assert!(!files.is_empty(), "no grid study in scenarios/");
        files
    })
}

/// Pieces a hostile or careless user puts into a file.
const TOKENS: &[&str] = &[
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    ",",
    ".",
    "\n",
    "#",
    "\\",
    "\u{0}",
    "é",
    "-1",
    "0",
    "1e999",
    "nan",
    "-inf",
    "9223372036854775808",
    "18446744073709551615",
    "0x10",
    "1_000",
    "true",
    "\"\"\"",
    "'''",
    "\"../../x\"",
    "\"/tmp/x\"",
    "\"a/b\"",
    "\"\\u0001\"",
    "name = ",
    "gait = ",
    "payload_kg = ",
    "seed = ",
    "duration_s = 1e-9",
    "[arm]",
    "[base]",
    "[base.output]",
    "[sim]",
    "scene = \"/dev/zero\"",
    "preset = \"custom\"",
    "k_nm_per_rad = [0, 10, 10]",
    "repetitions = 0",
    "gaits = []",
    "2000-01-01T00:00:00Z",
];

/// One edit at a relative position of the text.
#[derive(Debug, Clone)]
enum Edit {
    Insert(f64, usize),
    Delete(f64, usize),
    ReplaceByte(f64, u8),
    DuplicateLine(f64),
    Truncate(f64),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0, 0..TOKENS.len()).prop_map(|(p, t)| Edit::Insert(p, t)),
        (0.0..1.0, 1usize..12).prop_map(|(p, n)| Edit::Delete(p, n)),
        (0.0..1.0, any::<u8>()).prop_map(|(p, b)| Edit::ReplaceByte(p, b)),
        (0.0..1.0).prop_map(Edit::DuplicateLine),
        (0.0..1.0).prop_map(Edit::Truncate),
    ]
}

/// Applies the edits to the bytes of `text` (the result may be invalid UTF-8, read lossily as
/// the binary would refuse it).
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut b = text.as_bytes().to_vec();
    let at = |p: f64, len: usize| ((p * len as f64) as usize).min(len);
    for e in edits {
        match *e {
            Edit::Insert(p, t) => {
                let i = at(p, b.len());
                b.splice(i..i, TOKENS[t].bytes());
            }
            Edit::Delete(p, n) => {
                let i = at(p, b.len());
                b.drain(i..(i + n).min(b.len()));
            }
            Edit::ReplaceByte(p, v) if !b.is_empty() => {
                let i = at(p, b.len() - 1);
                b[i] = v;
            }
            Edit::ReplaceByte(..) => {}
            Edit::DuplicateLine(p) => {
                let i = at(p, b.len());
                let start = b[..i]
                    .iter()
                    .rposition(|c| *c == b'\n')
                    .map_or(0, |k| k + 1);
                let end = b[i..]
                    .iter()
                    .position(|c| *c == b'\n')
                    .map_or(b.len(), |k| i + k + 1);
                let line = b[start..end].to_vec();
                b.splice(end..end, line);
            }
            Edit::Truncate(p) => b.truncate(at(p, b.len())),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Refused mutants also run through the binary, up to this many.
const BINARY_SAMPLE: usize = 40;
static BINARY_RUNS: AtomicUsize = AtomicUsize::new(0);

/// The binary refuses `text` (a scenario, or a study for `sweep`) with exit 2 and one line
/// naming the file, and writes nothing.
fn binary_refuses(text: &str, study: bool, expected: &str) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mutant.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let mut c = runner();
    if study {
        c.arg("sweep");
    }
    let r = c
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    prop_assert_eq!(r.status.code(), Some(2), "{}", stderr);
    prop_assert_eq!(stderr.trim().lines().count(), 1, "{}", stderr);
    prop_assert!(stderr.contains("mutant.toml"), "{}", stderr);
    prop_assert!(stderr.contains(expected), "{} lacks {}", stderr, expected);
    prop_assert!(!out.exists(), "output written");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    prop_assert_eq!(names.len(), 1, "files written beside the input");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 40,
        max_shrink_iters: 20,
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    /// Grid study files: accepted whole or refused with one line naming the file.
    #[test]
    fn mutated_grid_studies_are_accepted_whole_or_refused_with_one_line(
        seed in 0usize..8,
        edits in proptest::collection::vec(edit(), 1..5),
    ) {
        let (name, text) = &grid_seeds()[seed % grid_seeds().len()];
        let mutant = mutate(text, &edits);
        if let Err(e) = Study::from_toml_str(&mutant, name) {
            let message = e.to_string();
            prop_assert!(message.starts_with(name.as_str()), "{}", message);
            prop_assert_eq!(message.lines().count(), 1, "{}", message);
            prop_assert!(message.len() < 1000, "{} bytes", message.len());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 20_000,
        max_shrink_iters: 200,
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    #[test]
    fn mutated_input_files_are_accepted_whole_or_refused_with_one_line(
        seed in 0usize..64,
        edits in proptest::collection::vec(edit(), 1..5),
    ) {
        let (name, text, study) = &seeds()[seed % seeds().len()];
        let mutant = mutate(text, &edits);
        let refusal = if *study {
            Study::from_toml_str(&mutant, name).err().map(|e| e.to_string())
        } else {
            match Scenario::from_toml_str(&mutant, name) {
                Ok(s) => {
                    // Accepted: what is stored in the summary and the log parses back the same.
                    let back = Scenario::from_toml_str(&s.to_toml(), name);
                    prop_assert_eq!(back.as_ref(), Ok(&s));
                    None
                }
                Err(e) => Some(e.to_string()),
            }
        };
        if let Some(message) = refusal {
            prop_assert!(message.starts_with(name.as_str()), "{}", message);
            prop_assert_eq!(message.lines().count(), 1, "{}", message);
            prop_assert!(message.len() < 1000, "{} bytes", message.len());
            if BINARY_RUNS.fetch_add(1, Ordering::Relaxed) < BINARY_SAMPLE {
                // The binary's message names its own path for the file, with the same reason.
                let reason = message[name.len()..].trim_start_matches(": ");
                let reason: String = reason.chars().take(30).collect();
                binary_refuses(&mutant, *study, &reason)?;
            }
        }
    }
}

/// Every fixed-length array setting of a scenario: (table, key, length, valid elements).
const FIXED_ARRAYS: &[(&str, &str, usize, &[&str])] = &[
    ("arm", "k_nm_per_rad", 3, &["10"; 3]),
    ("arm", "d_nms_per_rad", 3, &["1"; 3]),
    ("controller.weights", "position_per_m2", 3, &["1"; 3]),
    ("controller.weights", "velocity_s2_per_m2", 3, &["1"; 3]),
    ("controller.weights", "attitude_per_rad2", 3, &["1"; 3]),
    (
        "controller.weights",
        "angular_velocity_s2_per_rad2",
        3,
        &["1"; 3],
    ),
    ("controller.swing", "kp_n_per_m", 3, &["500"; 3]),
    ("controller.swing", "kd_ns_per_m", 3, &["10"; 3]),
    (
        "controller.gait",
        "phase_offsets",
        4,
        &["0", "0.5", "0.75", "0.25"],
    ),
];

/// A scenario with `key` set to `elements` (the arm made custom when the key is the arm's).
fn with_array(table: &str, key: &str, elements: &[String]) -> String {
    let mut text = String::from("name = \"a\"\ngait = \"cdc\"\npayload_kg = 2.0\n");
    let list = format!("[{}]", elements.join(", "));
    if table == "arm" {
        let other = if key == "k_nm_per_rad" {
            "d_nms_per_rad"
        } else {
            "k_nm_per_rad"
        };
        text += &format!("[arm]\npreset = \"custom\"\n{key} = {list}\n{other} = [1, 1, 1]\n");
    } else {
        text += &format!("[{table}]\n{key} = {list}\n");
    }
    text
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 400,
        max_shrink_iters: 50,
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    /// A fixed-length array of any other length, whatever its extra elements, is refused with
    /// its key and both lengths; of the right length it is taken as given.
    #[test]
    fn fixed_length_arrays_of_every_other_length_are_refused(
        which in 0..FIXED_ARRAYS.len(),
        len in 0usize..12,
        junk in proptest::collection::vec(
            prop_oneof![Just("nan"), Just("\"x\""), Just("{a = 1}"), Just("[9]"), Just("-5"), Just("inf")],
            12,
        ),
    ) {
        let (table, key, n, good) = FIXED_ARRAYS[which];
        let elements: Vec<String> = (0..len)
            .map(|i| if i < n { good[i].to_string() } else { junk[i].to_string() })
            .collect();
        let result = Scenario::from_toml_str(&with_array(table, key, &elements), "a.toml");
        if len == n {
            prop_assert!(result.is_ok(), "{:?}", result.err());
        } else {
            let message = result.err().map(|e| e.to_string()).unwrap_or_default();
            prop_assert!(message.contains(&format!("`{table}.{key}`")), "{}", message);
            prop_assert!(
                message.contains(&format!("exactly {n} numbers, found {len}")),
                "{}", message
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        max_shrink_iters: 50,
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    /// A matrix beyond the bound, however its factors make it up (a grid of up to 100 x 100
    /// points, up to 1000 repetitions, many payloads and controllers), is refused at once from
    /// the factors' counts, naming their product: nothing is expanded.
    #[test]
    fn matrices_beyond_the_bound_are_refused_from_their_counts(
        gaits in 1usize..=7,
        payloads in 1usize..=40,
        controllers in 1usize..=4,
        repetitions in 1u32..=1000,
        axes in (2u32..=100, 2u32..=100),
    ) {
        const GAITS: [&str; 7] = ["bdc", "cdc", "cc", "trot", "bdc_lab", "cdc_lab", "cc_lab"];
        const PROFILES: [&str; 4] = ["pacc", "robust", "pacc_upstream", "pacc"];
        let points = u64::from(axes.0) * u64::from(axes.1);
        let runs = gaits as u64 * payloads as u64 * points * controllers as u64
            * u64::from(repetitions);
        prop_assume!(runs > pacc_runner::study::spec::MAX_STUDY_RUNS);
        let gait_list: Vec<String> = GAITS[..gaits].iter().map(|g| format!("{g:?}")).collect();
        let payload_list: Vec<String> =
            (0..payloads).map(|i| format!("{}", i as f64 * 0.25)).collect();
        let controller_list: Vec<String> = (0..controllers)
            .map(|i| format!("{{ name = \"c{i}\", profile = \"{}\" }}", PROFILES[i]))
            .collect();
        let text = format!(
            "name = \"h\"\ngaits = [{}]\npayloads_kg = [{}]\nrepetitions = {repetitions}\n\
             controllers = [{}]\n[impedance]\nk_nm_per_rad = {{ from = 1, to = 100, n = {} }}\n\
             d_nms_per_rad = {{ from = 0.1, to = 10, n = {} }}\n",
            gait_list.join(", "),
            payload_list.join(", "),
            controller_list.join(", "),
            axes.0,
            axes.1
        );
        let t0 = std::time::Instant::now();
        let e = Study::from_toml_str(&text, "h.toml").err().map(|e| e.to_string());
        prop_assert!(t0.elapsed().as_secs_f64() < 0.5, "{:?}", t0.elapsed());
        let e = e.unwrap_or_default();
        prop_assert!(
            e.contains(&format!("the matrix has {runs} runs")) && e.contains("more than the 100000"),
            "{}", e
        );
    }
}
