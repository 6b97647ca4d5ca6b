//! A study folder written before the metric renames (`tests/data/study_format1`: summaries and
//! tables with `ee_force_*` and `pct_time_*_below_0*` names) still loads: a sweep finds its
//! runs finished and rewrites its tables with the same values under the new column names, and
//! the report draws from it.

mod study_support;

use std::path::Path;
use study_support::run;

/// Column renames from the format of the committed folder to today's.
const RENAMED: [(&str, &str); 10] = [
    ("ee_force_xy_rms_n", "hook_force_xy_rms_n"),
    ("ee_force_xy_peak_n", "hook_force_xy_peak_n"),
    (
        "pct_time_margin_below_0_04",
        "pct_time_margin_near_boundary",
    ),
    ("pct_time_margin_below_0", "pct_time_margin_violation"),
    (
        "pct_time_cop_margin_below_0_04",
        "pct_time_cop_margin_near_boundary",
    ),
    (
        "pct_time_static_hook_margin_below_0_04",
        "pct_time_static_hook_margin_near_boundary",
    ),
    (
        "pct_time_static_hook_margin_below_0",
        "pct_time_static_hook_margin_violation",
    ),
    (
        "cart_zmp_pct_time_margin_below_0_04",
        "cart_zmp_pct_time_margin_near_boundary",
    ),
    (
        "cart_zmp_pct_time_margin_below_0",
        "cart_zmp_pct_time_margin_violation",
    ),
    (
        "ee_force_est_error_rms_n",
        "hook_force_estimate_error_rms_n",
    ),
];

/// A table's header with the old names replaced (a column keeps its place), and its rows. A
/// column is a metric or a metric with a statistic suffix (`_mean`, `_std`, ...); the longest
/// old name that starts it wins (`..._below_0_04` before `..._below_0`).
fn renamed(text: &str) -> (Vec<String>, Vec<String>) {
    let mut by_length = RENAMED;
    by_length.sort_by_key(|(old, _)| std::cmp::Reverse(old.len()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|column| {
            for (old, new) in by_length {
                if let Some(rest) = column.strip_prefix(old) {
                    if rest.is_empty() || rest.starts_with('_') {
                        return format!("{new}{rest}");
                    }
                }
            }
            column.to_string()
        })
        .collect();
    (header, lines.map(str::to_string).collect())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

#[test]
fn a_study_folder_of_the_previous_format_loads_with_the_same_values() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/study_format1");
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study");
    copy_dir(&fixture, &study);
    let study_file = study.join("study.toml");
    let out = run(&[
        "sweep",
        study_file.to_str().unwrap(),
        "--out",
        study.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("ran 0 of 0 runs"), "{stdout}");

    for table in ["runs.csv", "table.csv"] {
        let old = std::fs::read_to_string(fixture.join(table)).unwrap();
        let new = std::fs::read_to_string(study.join(table)).unwrap();
        let (old_header, old_rows) = renamed(&old);
        let new_header: Vec<String> = new
            .lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect();
        assert_eq!(new_header, old_header, "{table}: header");
        let new_rows: Vec<String> = new.lines().skip(1).map(String::from).collect();
        assert_eq!(new_rows, old_rows, "{table}: values");
        for (old_name, _) in RENAMED {
            assert!(
                !new_header.iter().any(|c| c == old_name),
                "{table} still has {old_name}"
            );
        }
    }

    let out = run(&["report", study.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(study.join("report/report.md")).unwrap();
    assert!(report.contains("cdc"), "{report}");
}
