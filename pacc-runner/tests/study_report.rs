//! `report` on a synthetic study folder: fake summaries (known values) and two small MCAP logs
//! give every figure as valid SVG and PNG, with the design map's values printed, and the runs
//! that did not complete listed instead of averaged (a condition without any shows `n/a`).

mod study_support;

use pacc_runner::study::{Study, StudyFolder};
use pacc_sim::summary::Outcome;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;
use study_support::*;

const STUDY: &str = "name = \"synthetic\"\ngaits = [\"bdc\", \"cdc\", \"cc\", \"trot\"]\n\
    payloads_kg = [2.0, 5.0]\nrepetitions = 2\nduration_s = 20.0\ntransient_s = 5.0\n";

/// Writes an MCAP with `/arm` and `/zmp` JSON messages of a 1 s run at 100 Hz.
fn write_mcap(path: &Path, amplitude_rad: f64) {
    let file = std::fs::File::create(path).unwrap();
    let mut w = mcap::Writer::new(BufWriter::new(file)).unwrap();
    let schema = w.add_schema("any", "jsonschema", b"{}").unwrap();
    let arm = w
        .add_channel(schema, "/arm", "json", &BTreeMap::new())
        .unwrap();
    let zmp = w
        .add_channel(schema, "/zmp", "json", &BTreeMap::new())
        .unwrap();
    // 20 s at 100 Hz, as the study's runs log them.
    for i in 0..2000u32 {
        let t = f64::from(i) * 0.01;
        let q = amplitude_rad * (6.0 * t).sin();
        let margin = if i % 25 < 3 { None } else { Some(0.05 + q) };
        for (channel, msg) in [
            (
                arm,
                serde_json::json!({"time_s": t, "arm_q_rad": [q, 0.4 + q, -0.2 - q]}),
            ),
            (
                zmp,
                serde_json::json!({"time_s": t, "zmp_margin_m": margin}),
            ),
        ] {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i,
                log_time: u64::from(i) * 10_000_000,
                publish_time: u64::from(i) * 10_000_000,
            };
            w.write_to_known_channel(&header, msg.to_string().as_bytes())
                .unwrap();
        }
    }
    w.finish().unwrap();
}

/// Checks that `text` is one `<svg>` element with balanced tags.
fn assert_balanced_svg(text: &str, file: &str) {
    assert!(text.trim_start().starts_with("<svg"), "{file}");
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        let end = rest[start..]
            .find('>')
            .unwrap_or_else(|| panic!("{file}: open tag"))
            + start;
        let tag = &rest[start + 1..end];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "{file}: unbalanced"
            );
        } else if !tag.ends_with('/') && !tag.starts_with('?') && !tag.starts_with('!') {
            stack.push(tag.split_whitespace().next().unwrap().to_string());
        }
        rest = &rest[end + 1..];
    }
    assert!(stack.is_empty(), "{file}: unclosed {stack:?}");
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn report_draws_every_panel_from_summaries_and_logs() {
    let dir = tempfile::tempdir().unwrap();
    let study = Study::from_toml_str(STUDY, "synthetic.toml").unwrap();
    let folder = StudyFolder::prepare(dir.path(), &study).unwrap();
    for run in study.runs() {
        let s = &run.scenario;
        let name = s.name.as_str();
        if name == "bdc_2kg_D_r1" || name.starts_with("cc_2kg_UD") {
            continue; // missing
        }
        let ud = run.condition.arm.label() == "UD";
        // A13: D = hypot(0.06, 0.08) = 0.1, UD = hypot(0.18, 0.24) = 0.3 -> Delta = +0.200.
        let f = if ud { 3.0 } else { 1.0 };
        let rms = [0.06 * f, 0.01 + 0.001 * f64::from(run.repetition), 0.08 * f];
        let crawl = s.gait != "trot";
        let pct04 = crawl.then_some(if ud { 30.0 } else { 20.0 } + f64::from(run.repetition));
        let pct0 = crawl.then_some(if ud { 2.5 } else { 0.5 });
        let outcome = if name == "cdc_5kg_UD_r0" {
            Outcome::Fell
        } else {
            Outcome::Completed
        };
        let run_dir = folder.run_dir(name);
        std::fs::create_dir_all(&run_dir).unwrap();
        fake_summary(s, outcome, rms, pct04, pct0)
            .write(&run_dir.join("summary.json"))
            .unwrap();
        if s.gait == "cc" && s.payload_kg == 5.0 && run.repetition == 0 {
            write_mcap(&run_dir.join("run.mcap"), if ud { 0.3 } else { 0.1 });
        }
    }

    drop(folder); // the writer is done: the report locks the folder itself
    let out = run(&["report", dir.path().to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = dir.path().join("report");
    let expected = [
        (
            "crawl_margin",
            (1290, 520),
            vec!["bdc", "cdc", "cc", "2 kg", "5 kg", "n/a"],
        ),
        (
            "arm_rms_2kg",
            (1290, 520),
            vec!["q1 (yaw)", "q2 (pitch)", "q3 (pitch)", "trot"],
        ),
        (
            "design_map",
            (1680, 460),
            vec![
                "Δ A13 (rad)",
                "Δ time (percentage points)",
                "payload",
                "gait",
                "+0.200",
                "+10.",
                "+2.00",
                "trot",
            ],
        ),
        (
            "time_series",
            (1300, 1080),
            vec!["arm joint q1", "ZMP margin", "cc, 5 kg", "transient"],
        ),
        (
            "time_series_zoom",
            (1300, 1080),
            vec!["arm joint q1", "ZMP margin", "3 strides from t = 5 s"],
        ),
    ];
    for (stem, size, texts) in expected {
        let svg = std::fs::read_to_string(report.join(format!("{stem}.svg"))).unwrap();
        assert_balanced_svg(&svg, stem);
        for t in texts {
            assert!(svg.contains(t), "{stem}.svg lacks {t:?}");
        }
        // The text is drawn as glyph outlines (no font needed to view it), each with its
        // text as a title; no negative zero anywhere ("-0", "-0.0", ...).
        assert!(!svg.contains("<text"), "{stem}.svg has a <text> element");
        let titles: Vec<&str> = svg
            .split("<title>")
            .skip(1)
            .map(|t| &t[..t.find("</title>").unwrap()])
            .collect();
        assert!(titles.len() > 20, "{stem}.svg: {} titles", titles.len());
        for t in &titles {
            let negative_zero =
                t.starts_with("-0") && t[1..].bytes().all(|b| b == b'0' || b == b'.');
            assert!(!negative_zero, "{stem}.svg prints {t:?}");
        }
        let png = std::fs::read(report.join(format!("{stem}.png"))).unwrap();
        assert_eq!(png_size(&png), size, "{stem}.png");
        assert!(png.len() > 10_000, "{stem}.png is nearly empty");
    }
    // The time series has two lines (D, UD) per panel, the margin broken at its gaps.
    let ts = std::fs::read_to_string(report.join("time_series.svg")).unwrap();
    assert!(
        ts.matches("<polyline").count() >= 3 * 2 + 2 * 4,
        "too few lines"
    );

    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    for stem in [
        "crawl_margin",
        "arm_rms_2kg",
        "design_map",
        "time_series",
        "time_series_zoom",
    ] {
        assert!(md.contains(&format!("![{stem}]({stem}.png)")), "{md}");
    }
    assert!(md.contains("28 of 32 runs completed"), "{md}");
    // The design map by stability metric and the metrics compared, for the one variant.
    assert!(
        md.contains("![design_map_stability](design_map_stability.png)"),
        "{md}"
    );
    assert!(report.join("design_map_stability.svg").exists());
    assert!(md.contains("| pacc, text orders | 2 kg |"), "{md}");
    assert!(md.contains("`bdc_2kg_D_r1`: missing"), "{md}");
    assert!(md.contains("`cdc_5kg_UD_r0`: fell"), "{md}");
    // Design-map cells: bdc 2 kg D has one repetition left (20.0), UD two (30.0, 31.0).
    // Percentages of time to 0.01 percentage point.
    assert!(md.contains("| bdc | +10.50 |"), "{md}");
    // cdc 5 kg UD keeps only its completed repetition (31.0): Delta = 31.0 - 20.5.
    // With it, Welch's interval and p-value of the two-repetition side.
    assert!(
        md.contains("| cdc | +10.00 ± 0.71 [+6.96, +13.04] p = 0.0050 | +10.50 |"),
        "{md}"
    );
    assert!(
        md.contains("| trot | +0.2000 ± 0.0000 | +0.2000 ± 0.0000 |"),
        "{md}"
    );
    assert!(stdout.contains("not completed: cdc_5kg_UD_r0"), "{stdout}");
}

#[test]
fn report_without_logs_still_draws_the_summary_figures() {
    let dir = tempfile::tempdir().unwrap();
    let study = Study::from_toml_str(STUDY, "synthetic.toml").unwrap();
    let folder = StudyFolder::prepare(dir.path(), &study).unwrap();
    for run in study.runs().iter().filter(|r| r.condition.gait == "trot") {
        let d = folder.run_dir(&run.scenario.name);
        std::fs::create_dir_all(&d).unwrap();
        fake_summary(&run.scenario, Outcome::Completed, [0.1; 3], None, None)
            .write(&d.join("summary.json"))
            .unwrap();
    }
    let r = pacc_runner::study::report(dir.path()).unwrap();
    assert!(r
        .time_series_missing
        .as_deref()
        .unwrap()
        .contains("has no summary"));
    assert_eq!(r.not_completed.len(), 24);
    assert_eq!(r.files.len(), 4 * 2 + 1); // the three preset figures, the stability map, report.md
    assert!(!dir.path().join("report/time_series.svg").exists());
}

/// A grid study: the circular crawl and the trot at 2 kg, D, UD and a 2 x 2 grid, under
/// `pacc_upstream` (its 0.5 Hz crawl puts a ratio of 2 above the distal joint's gravity floor).
const GRID_STUDY: &str = "name = \"grid\"\ngaits = [\"cc\", \"trot\"]\npayloads_kg = [2.0]\n\
    arms = [\"damped\", \"underdamped\"]\nrepetitions = 1\nduration_s = 20.0\ntransient_s = 5.0\n\
    [impedance]\nfrequency_ratio = [2, 4]\ndamping_ratio = [0.05, 0.5]\n\
    [base.controller]\nprofile = \"pacc_upstream\"\n";

/// Per arm label: A13 (rad), % time < 0.04 m, minimum margin (m).
fn grid_values(arm: &str) -> (f64, f64, f64) {
    match arm {
        // The least time near an edge, but more arm motion than the bound allows.
        "fr2_z0.05" => (0.15, 10.0, 0.005),
        "fr2_z0.5" => (0.05, 30.0, 0.015),
        // A tie on the time near an edge: the larger minimum margin wins.
        "fr4_z0.05" => (0.03, 25.0, 0.01),
        "fr4_z0.5" => (0.02, 25.0, 0.02),
        "D" => (0.04, 40.0, 0.012),
        _ => (0.12, 50.0, -0.004),
    }
}

#[test]
fn report_of_an_impedance_grid_maps_the_grid_and_recommends_a_point() {
    let dir = tempfile::tempdir().unwrap();
    let study = Study::from_toml_str(GRID_STUDY, "grid.toml").unwrap();
    assert_eq!(study.runs().len(), 12);
    let folder = StudyFolder::prepare(dir.path(), &study).unwrap();
    for (i, run) in study.runs().iter().enumerate() {
        let s = &run.scenario;
        let (a13, pct, min_margin) = grid_values(run.condition.arm.label());
        let trot = s.gait == "trot";
        // The trot swings less; its margin statistics are few samples and not ranked.
        let a13 = if trot { a13 / 2.0 } else { a13 };
        let mut summary = fake_summary(
            s,
            Outcome::Completed,
            [a13, 0.01, 0.0],
            Some(if trot { 1.0 } else { pct }),
            Some(0.0),
        );
        summary.metrics.zmp_margin_min_m = Some(min_margin);
        summary.metrics.rms_q_about_equilibrium_rad = Some([0.9 * a13, 0.01, 0.003]);
        if run.condition.arm.grid_point().is_some() {
            let measured = [0.01 * (i + 1) as f64, 0.005, 0.002 * (i + 1) as f64];
            summary.excitation = Some(pacc_sim::episode::ExcitationSummary {
                sample_period_s: 0.01,
                samples: 1500,
                stride_frequency_hz: run.condition.stride_frequency_hz,
                spectra: Vec::new(),
                arm: Some(pacc_sim::episode::ArmPrediction {
                    equilibrium_rad: [0.0, 0.5, -0.1],
                    joint_frequency_hz: [1.0, 1.3, 1.5],
                    joint_damping_ratio: [0.05, 0.4, 0.5],
                    joint_decay_time_s: [Some(3.18), Some(0.306), Some(0.212)],
                    frequency_ratio: [2.0, 2.6, 3.0],
                    modal_frequency_hz: [1.0, 1.3, 1.6],
                    rms_q_predicted_rad: [1.1 * measured[0], 0.005, 0.9 * measured[2]],
                    rms_q_measured_rad: measured,
                    hook_force_rms_predicted_n: [1.0; 3],
                    hook_force_rms_measured_n: [1.0; 3],
                    harmonics_hz: vec![0.5, 1.0, 1.5],
                    q_amplitude_predicted_rad: [
                        vec![0.01, 0.02, 0.004],
                        vec![0.0; 3],
                        vec![0.01, 0.03, 0.002],
                    ],
                    q_amplitude_measured_rad: [
                        vec![0.01, 0.01, 0.002],
                        vec![0.0; 3],
                        vec![0.01, 0.02, 0.002],
                    ],
                }),
            });
        }
        let run_dir = folder.run_dir(&s.name);
        std::fs::create_dir_all(&run_dir).unwrap();
        summary.write(&run_dir.join("summary.json")).unwrap();
    }
    drop(folder); // the writer is done: the report locks the folder itself
    let out = run(&["report", dir.path().to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = dir.path().join("report");
    for (stem, texts) in [
        (
            "grid_a13",
            vec![
                "A13 (rad)",
                "cc, 2 kg",
                "trot, 2 kg",
                "0.150",
                "D q1 (yaw)",
                "UD q3 (pitch)",
                "f_n / stride frequency (log)",
                "damping ratio ζ (log)",
            ],
        ),
        (
            "grid_rms_eq_q1",
            vec!["RMS q1 about equilibrium (rad)", "0.135"],
        ),
        ("grid_rms_eq_q3", vec!["RMS q3 about equilibrium (rad)"]),
        (
            "grid_margin_below_0_04",
            vec!["time with margin &lt; 0.04 m (%)", "10.0", "30.0"],
        ),
        (
            "grid_margin_min",
            vec!["minimum margin (m)", "0.0050", "0.0200"],
        ),
        (
            "grid_prediction",
            vec![
                "RMS of q1 (yaw)",
                "1:1",
                "r = 1.000, median predicted / simulated = 1.100",
                "median predicted / simulated = 0.900",
            ],
        ),
        (
            "grid_transmissibility",
            vec![
                "ζ = 0.05",
                "ζ = 0.5",
                "resonance",
                "k f_stride / f_n of the joint",
            ],
        ),
    ] {
        let svg = std::fs::read_to_string(report.join(format!("{stem}.svg"))).unwrap();
        assert_balanced_svg(&svg, stem);
        assert!(!svg.contains("<text"), "{stem}.svg has a <text> element");
        for t in texts {
            assert!(svg.contains(t), "{stem}.svg lacks {t:?}");
        }
        let titles: Vec<&str> = svg
            .split("<title>")
            .skip(1)
            .map(|t| &t[..t.find("</title>").unwrap()])
            .collect();
        for t in &titles {
            let negative_zero =
                t.starts_with("-0") && t[1..].bytes().all(|b| b == b'0' || b == b'.');
            assert!(!negative_zero, "{stem}.svg prints {t:?}");
        }
        let png = std::fs::read(report.join(format!("{stem}.png"))).unwrap();
        assert!(png_size(&png).0 >= 760, "{stem}.png");
    }
    // The margin maps have the crawls only: one panel.
    let margin = std::fs::read_to_string(report.join("grid_margin_min.svg")).unwrap();
    assert!(!margin.contains("trot, 2 kg"));
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    for stem in [
        "grid_a13",
        "grid_margin_below_0_04",
        "grid_prediction",
        "grid_transmissibility",
        "crawl_margin",
        "design_map",
    ] {
        assert!(
            md.contains(&format!("![{stem}]({stem}.png)")),
            "{stem}: {md}"
        );
    }
    // The tuning guide: fr2_z0.05 is above the A13 bound; fr4_z0.5 wins the tie on its minimum
    // margin; D spends 15 points more near an edge, UD 25.
    let row = md
        .lines()
        .find(|l| l.starts_with("| cc | 2 kg | % < 0.04 m |"))
        .expect(&md);
    assert!(row.contains("| `fr4_z0.5` |"), "{row}");
    assert!(
        row.contains("| 25.00 | 0.0200 | 0.0200 | 3 of 4 | 40.00 (+15.00) | 50.00 (+25.00) |"),
        "{row}"
    );
    // The trot is ranked by A13: fr4_z0.5 again (0.01 rad), D 0.02 rad.
    let row = md
        .lines()
        .find(|l| l.starts_with("| trot | 2 kg | A13 |"))
        .expect(&md);
    assert!(
        row.contains("| `fr4_z0.5` |") && row.contains("0.0200 (+0.0100)"),
        "{row}"
    );
    // Its springs and dampers are those of the run.
    let c = &study
        .conditions()
        .iter()
        .find(|c| c.gait == "cc" && c.arm.label() == "fr4_z0.5")
        .unwrap();
    let k1 = pacc_runner::study::grid::label_number(c.k_nm_per_rad[0]);
    assert!(md.contains(&format!("| {k1}, 10, ")), "{md}");
    // Where the presets sit: D's joints inside the crawl's grid, UD's yaw joint below it.
    assert!(
        md.contains("| cc | 2 kg | D | q1 (yaw) | 1.194 | 0.3752 | 2.389 | yes |"),
        "{md}"
    );
    assert!(
        md.contains("| cc | 2 kg | UD | q1 (yaw) | 0.224 | 0.0704 | 0.448 | no |"),
        "{md}"
    );
    // The linear model's check: 8 grid runs, predictions 1.1 / 0.9 times the simulation.
    assert!(
        md.contains("| q1 (yaw) | 8 | 1.000 | 1.000 | 1.100 | 1.000, 2.000, 2.000, n/a, n/a |"),
        "{md}"
    );
    assert!(
        md.contains("| q3 (pitch) | 8 | 1.000 | 1.000 | 0.900 | 1.000, 1.500, 1.000, n/a, n/a |"),
        "{md}"
    );
}

#[test]
fn report_of_a_grid_alone_leaves_the_preset_figures_out() {
    let dir = tempfile::tempdir().unwrap();
    let study = grid_alone_folder(dir.path());
    assert_eq!(study.runs().len(), 8);
    let r = pacc_runner::study::report(dir.path()).unwrap();
    assert_eq!(r.completed, 8);
    for stem in [
        "crawl_margin",
        "design_map",
        "time_series",
        "grid_prediction",
    ] {
        assert!(
            !dir.path().join(format!("report/{stem}.svg")).exists(),
            "{stem}"
        );
    }
    assert!(dir.path().join("report/grid_a13.svg").exists());
    let md = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    assert!(md.contains("runs no preset"), "{md}");
    assert!(
        md.contains("Not drawn: no completed grid run's summary has the linear model's prediction"),
        "{md}"
    );
    // Without preset runs the guide compares with the grid points nearest the presets.
    let row = md
        .lines()
        .find(|l| l.starts_with("| cc | 2 kg | % < 0.04 m |"))
        .expect(&md);
    assert!(
        row.contains("*at `fr2_z0.5`*") && row.contains("*at `fr2_z0.05`*"),
        "{row}"
    );
}

/// A folder of the grid study without preset runs, set up as `sweep` does, with a completed
/// summary of every run.
fn grid_alone_folder(dir: &Path) -> Study {
    let text = GRID_STUDY.replace("arms = [\"damped\", \"underdamped\"]\n", "");
    let study = Study::from_toml_str(&text, "grid.toml").unwrap();
    let folder = StudyFolder::prepare(dir, &study).unwrap();
    for run in study.runs() {
        let (a13, pct, _) = grid_values(run.condition.arm.label());
        let d = folder.run_dir(&run.scenario.name);
        std::fs::create_dir_all(&d).unwrap();
        fake_summary(
            &run.scenario,
            Outcome::Completed,
            [a13, 0.01, 0.0],
            Some(pct),
            Some(0.0),
        )
        .write(&d.join("summary.json"))
        .unwrap();
    }
    study
}

#[test]
fn the_presets_on_a_grid_report_come_from_the_folders_presets_csv() {
    let dir = tempfile::tempdir().unwrap();
    grid_alone_folder(dir.path());
    let path = dir.path().join("presets.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(pacc_runner::study::presets::PRESETS_HEADER)
    );
    // One payload x D, UD x three joints, each linearised.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 6, "{text}");
    assert!(rows[0].starts_with("2,D,1,10,1,1.19"), "{text}");
    assert!(rows[3].starts_with("2,UD,1,0.5,0.05,0.22"), "{text}");
    assert!(rows.iter().all(|r| r.ends_with(',')), "{text}");
    // The report reads the recorded values, not the arm's model: a value changed in the file
    // is the value reported.
    let edited = text.replacen("2,D,1,10,1,1.19", "2,D,1,10,1,3.19", 1);
    std::fs::write(&path, edited).unwrap();
    let out = run(&["report", dir.path().to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("presets"), "{stderr}");
    let md = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    assert!(
        md.contains("as recorded in the study folder's `presets.csv`"),
        "{md}"
    );
    let row = md
        .lines()
        .find(|l| l.starts_with("| cc | 2 kg | D | q1 (yaw) |"))
        .expect(&md);
    // 3.194 Hz is a ratio of 6.39 to the 0.5 Hz crawl: outside the grid.
    assert!(
        row.starts_with("| cc | 2 kg | D | q1 (yaw) | 3.194 | 0.3752 | 6.3")
            && row.ends_with(" no |"),
        "{row}"
    );
    assert!(
        md.contains("| cc | 2 kg | UD | q1 (yaw) | 0.224 | 0.0704 | 0.448 | no |"),
        "{md}"
    );
}

#[test]
fn a_grid_folder_without_presets_csv_reports_without_the_preset_marks() {
    let dir = tempfile::tempdir().unwrap();
    grid_alone_folder(dir.path());
    // A folder set up by an older version has no presets.csv.
    std::fs::remove_file(dir.path().join("presets.csv")).unwrap();
    let out = run(&["report", dir.path().to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("note: the presets are not marked on the grid maps: ")
            && stderr.contains("presets.csv is missing (a study folder set up by an older version"),
        "{stderr}"
    );
    assert!(!dir.path().join("presets.csv").exists());
    let report = dir.path().join("report");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(
        md.contains("Not known: ")
            && md.contains("The maps are drawn without the presets' markers"),
        "{md}"
    );
    assert!(!md.contains("| cc | 2 kg | D | q1 (yaw) |"), "{md}");
    // The maps are drawn, without markers or their legend.
    let svg = std::fs::read_to_string(report.join("grid_a13.svg")).unwrap();
    assert!(
        svg.contains("cc, 2 kg") && !svg.contains("D q1 (yaw)"),
        "{svg}"
    );
    // The guide still ranks the grid; D and UD, not run, have no nearest point.
    let row = md
        .lines()
        .find(|l| l.starts_with("| cc | 2 kg | % < 0.04 m |"))
        .expect(&md);
    assert!(
        row.contains("| `fr4_z0.05` |") && row.ends_with("| n/a (n/a) | n/a (n/a) |"),
        "{row}"
    );
    // The library says the same.
    let r = pacc_runner::study::report(dir.path()).unwrap();
    assert!(r
        .presets_missing
        .unwrap()
        .contains("presets.csv is missing"));
}
