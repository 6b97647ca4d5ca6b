//! `presets.csv`: the arm presets' facts that the report of a study with an `[impedance]` grid
//! needs to mark where D and UD sit on its maps, recorded in the study folder when the folder
//! is set up (by `sweep` and `merge`), so that `report` reads them instead of linearising the
//! arm itself.
//!
//! One row per payload of the study, preset (`D`, `UD`) and arm joint (1..3), in that order:
//!
//! ```text
//! payload_kg,arm,joint,k_nm_per_rad,d_nms_per_rad,frequency_hz,damping_ratio,linearisation_error
//! 2,D,1,10,1,1.19...,0.375...,
//! ```
//!
//! `k_nm_per_rad`, `d_nms_per_rad`: the preset's spring and damper at that payload (joint 2's
//! spring follows the payload rule); `frequency_hz`, `damping_ratio`: the joint's undamped
//! natural frequency and damping ratio, held alone at the arm's carrying equilibrium in the
//! study's scene ([`pacc_sim::arm_model::linearise_arm`]; a damping ratio is `inf` for a joint
//! without total stiffness); both empty, and `linearisation_error` saying why, when the arm
//! could not be linearised. Numbers are written in full (they read back exactly).

use super::csv::{field, read_field};
use super::spec::Study;
use pacc_sim::output::read::{read_text_capped, Links, ReadError};
use pacc_sim::scenario::{printable, ArmImpedance, ArmPreset, ArmSpec, Scenario};
use std::fmt;
use std::path::Path;

/// The file of the presets' facts, in the study folder.
pub const PRESETS_FILE: &str = "presets.csv";

/// The header line of [`PRESETS_FILE`].
pub const PRESETS_HEADER: &str = "payload_kg,arm,joint,k_nm_per_rad,d_nms_per_rad,frequency_hz,\
                                  damping_ratio,linearisation_error";

/// The presets recorded, in file order.
pub const PRESETS: [ArmPreset; 2] = [ArmPreset::Damped, ArmPreset::Underdamped];

/// Largest `presets.csv` read, bytes (a study has at most a few hundred payloads).
const MAX_PRESETS_BYTES: u64 = 1 << 20;

/// Longest reason of a failed linearisation kept, characters.
const MAX_REASON_CHARS: usize = 500;

/// What the arm's linearisation says of a preset's joints.
#[derive(Debug, Clone, PartialEq)]
pub enum PresetModes {
    /// Each joint held alone at the carrying equilibrium.
    Linearised {
        /// Undamped natural frequency of joints 1..3, Hz.
        frequency_hz: [f64; 3],
        /// Damping ratio of joints 1..3.
        damping_ratio: [f64; 3],
    },
    /// The arm could not be linearised: why.
    NotLinearised(String),
}

/// One preset at one payload.
#[derive(Debug, Clone, PartialEq)]
pub struct PresetArm {
    /// Payload, kg.
    pub payload_kg: f64,
    /// The preset (D or UD).
    pub preset: ArmPreset,
    /// Its springs and dampers at this payload.
    pub impedance: ArmImpedance,
    /// Its joints' natural frequencies and damping ratios.
    pub modes: PresetModes,
}

/// A scenario of the study at `payload_kg` with the arm of `preset` (the study's first run at
/// that payload, its arm replaced); `None` when the study has no run at that payload.
pub fn preset_scenario(study: &Study, payload_kg: f64, preset: ArmPreset) -> Option<Scenario> {
    let mut s = study
        .runs()
        .iter()
        .find(|r| r.condition.payload_kg == payload_kg)?
        .scenario
        .clone();
    s.arm = ArmSpec {
        preset,
        ..ArmSpec::default()
    };
    Some(s)
}

/// The facts of D and UD at every payload of the study: their springs and dampers, and their
/// joints linearised in the study's scene (which builds the arm's MuJoCo model; a failure is
/// recorded, not returned).
pub fn preset_arms(study: &Study) -> Vec<PresetArm> {
    use pacc_sim::arm_model::linearise_arm;
    let mut out = Vec::new();
    for &payload_kg in &study.spec.payloads_kg {
        for preset in PRESETS {
            let Some(s) = preset_scenario(study, payload_kg, preset) else {
                continue;
            };
            let scene = pacc_sim::episode::resolve_scene(&s.sim.scene);
            let linearised = pacc_sim::plant::configured_model(&scene, &s)
                .map_err(|e| e.to_string())
                .and_then(|model| {
                    linearise_arm(&std::sync::Arc::new(model)).map_err(|e| e.to_string())
                });
            let modes = match linearised {
                Ok(lin) => PresetModes::Linearised {
                    frequency_hz: lin.joint_frequency_hz,
                    damping_ratio: lin.joint_damping_ratio,
                },
                Err(why) => PresetModes::NotLinearised(printable(&why, MAX_REASON_CHARS)),
            };
            out.push(PresetArm {
                payload_kg,
                preset,
                impedance: s.arm_impedance(),
                modes,
            });
        }
    }
    out
}

/// Text of `presets.csv`.
pub fn presets_csv(arms: &[PresetArm]) -> String {
    let mut out = format!("{PRESETS_HEADER}\n");
    for a in arms {
        for j in 0..3 {
            let (f, z, why) = match &a.modes {
                PresetModes::Linearised {
                    frequency_hz,
                    damping_ratio,
                } => (
                    frequency_hz[j].to_string(),
                    damping_ratio[j].to_string(),
                    String::new(),
                ),
                PresetModes::NotLinearised(why) => (
                    String::new(),
                    String::new(),
                    field(&printable(why, MAX_REASON_CHARS)),
                ),
            };
            out.push_str(&format!(
                "{},{},{},{},{},{f},{z},{why}\n",
                a.payload_kg,
                a.preset.label(),
                j + 1,
                a.impedance.k_nm_per_rad[j],
                a.impedance.d_nms_per_rad[j],
            ));
        }
    }
    out
}

/// Why `presets.csv` cannot be used.
#[derive(Debug)]
pub enum PresetsFileError {
    /// The folder has no `presets.csv` (a folder set up by an older version).
    Missing {
        /// The file.
        file: String,
    },
    /// The file cannot be read (not a regular file, too large, not text, an OS error).
    Unreadable {
        /// The file.
        file: String,
        /// The underlying error.
        source: ReadError,
    },
    /// The file's header is not [`PRESETS_HEADER`].
    Header {
        /// The file.
        file: String,
        /// The header found.
        found: String,
    },
    /// A line of the file is malformed.
    Line {
        /// The file.
        file: String,
        /// The line number, from 1.
        line: usize,
        /// What is wrong, naming the field and its value.
        message: String,
    },
}

impl fmt::Display for PresetsFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PresetsFileError::Missing { file } => write!(
                f,
                "{file} is missing (a study folder set up by an older version; `sweep` or \
                 `merge` into the folder writes it)"
            ),
            PresetsFileError::Unreadable { file, source } => write!(f, "{file} {source}"),
            PresetsFileError::Header { file, found } => write!(
                f,
                "{file}, line 1: header {found:?}, expected {PRESETS_HEADER:?}"
            ),
            PresetsFileError::Line {
                file,
                line,
                message,
            } => write!(f, "{file}, line {line}: {message}"),
        }
    }
}

impl std::error::Error for PresetsFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PresetsFileError::Unreadable { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Parses `presets.csv` (`file` names it in errors); the rows of one preset and payload are
/// gathered into one [`PresetArm`].
pub fn parse_presets_csv(text: &str, file: &str) -> Result<Vec<PresetArm>, PresetsFileError> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header != PRESETS_HEADER {
        return Err(PresetsFileError::Header {
            file: file.to_string(),
            found: printable(header, 200),
        });
    }
    let mut out: Vec<PresetArm> = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        if line.trim().is_empty() {
            continue;
        }
        let bad = |message: String| PresetsFileError::Line {
            file: file.to_string(),
            line: n,
            message,
        };
        // The reason of a failed linearisation is the last field: it may hold commas.
        let f: Vec<&str> = line.splitn(8, ',').collect();
        if f.len() != 8 {
            return Err(bad(format!("{} fields, expected 8", f.len())));
        }
        let number = |k: usize, name: &str| -> Result<f64, PresetsFileError> {
            f[k].parse::<f64>().map_err(|_| {
                bad(format!(
                    "`{name}` = {:?} is not a number",
                    printable(f[k], 40)
                ))
            })
        };
        let optional = |k: usize, name: &str| -> Result<Option<f64>, PresetsFileError> {
            if f[k].is_empty() {
                Ok(None)
            } else {
                number(k, name).map(Some)
            }
        };
        let payload_kg = number(0, "payload_kg")?;
        let preset = match f[1] {
            "D" => ArmPreset::Damped,
            "UD" => ArmPreset::Underdamped,
            other => {
                return Err(bad(format!(
                    "`arm` = {:?}, expected \"D\" or \"UD\"",
                    printable(other, 40)
                )))
            }
        };
        let joint = match f[2] {
            "1" => 0,
            "2" => 1,
            "3" => 2,
            other => {
                return Err(bad(format!(
                    "`joint` = {:?}, expected 1, 2 or 3",
                    printable(other, 40)
                )))
            }
        };
        let k = number(3, "k_nm_per_rad")?;
        let d = number(4, "d_nms_per_rad")?;
        let frequency = optional(5, "frequency_hz")?;
        let ratio = optional(6, "damping_ratio")?;
        let why = read_field(f[7]);
        let index = match out
            .iter()
            .position(|a| a.payload_kg == payload_kg && a.preset == preset)
        {
            Some(index) => index,
            None => {
                out.push(PresetArm {
                    payload_kg,
                    preset,
                    impedance: ArmImpedance {
                        k_nm_per_rad: [f64::NAN; 3],
                        d_nms_per_rad: [f64::NAN; 3],
                    },
                    modes: PresetModes::Linearised {
                        frequency_hz: [f64::NAN; 3],
                        damping_ratio: [f64::NAN; 3],
                    },
                });
                out.len() - 1
            }
        };
        let arm = &mut out[index];
        if !arm.impedance.k_nm_per_rad[joint].is_nan() {
            return Err(bad(format!(
                "joint {} of {} at {payload_kg} kg is listed twice",
                joint + 1,
                f[1]
            )));
        }
        arm.impedance.k_nm_per_rad[joint] = k;
        arm.impedance.d_nms_per_rad[joint] = d;
        match (frequency, ratio, &mut arm.modes) {
            (_, _, PresetModes::NotLinearised(_)) => {}
            (
                Some(fr),
                Some(z),
                PresetModes::Linearised {
                    frequency_hz,
                    damping_ratio,
                },
            ) if why.is_empty() => {
                frequency_hz[joint] = fr;
                damping_ratio[joint] = z;
            }
            (None, None, modes) if !why.is_empty() => {
                *modes = PresetModes::NotLinearised(why);
            }
            _ => {
                return Err(bad(
                    "expected `frequency_hz` and `damping_ratio`, or `linearisation_error` alone"
                        .into(),
                ))
            }
        }
    }
    for a in &out {
        if let Some(j) = (0..3).find(|j| a.impedance.k_nm_per_rad[*j].is_nan()) {
            return Err(PresetsFileError::Line {
                file: file.to_string(),
                line: text.lines().count(),
                message: format!(
                    "no row of joint {} of {} at {} kg",
                    j + 1,
                    a.preset.label(),
                    a.payload_kg
                ),
            });
        }
    }
    Ok(out)
}

/// Reads the `presets.csv` of the study folder `dir`.
pub fn read_presets(dir: &Path) -> Result<Vec<PresetArm>, PresetsFileError> {
    let path = dir.join(PRESETS_FILE);
    let file = path.display().to_string();
    if std::fs::symlink_metadata(&path).is_err() {
        return Err(PresetsFileError::Missing { file });
    }
    let text = read_text_capped(&path, MAX_PRESETS_BYTES, Links::Refuse).map_err(|source| {
        PresetsFileError::Unreadable {
            file: file.clone(),
            source,
        }
    })?;
    parse_presets_csv(&text, &file)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arms() -> Vec<PresetArm> {
        vec![
            PresetArm {
                payload_kg: 2.0,
                preset: ArmPreset::Damped,
                impedance: ArmImpedance {
                    k_nm_per_rad: [10.0, 10.0, 10.0],
                    d_nms_per_rad: [1.0, 1.5, 1.0],
                },
                modes: PresetModes::Linearised {
                    frequency_hz: [1.1937, 2.5, 1.6123456789012345],
                    damping_ratio: [0.375, f64::INFINITY, 0.33],
                },
            },
            PresetArm {
                payload_kg: 2.0,
                preset: ArmPreset::Underdamped,
                impedance: ArmImpedance {
                    k_nm_per_rad: [0.5, 10.0, 0.1],
                    d_nms_per_rad: [0.05, 1.5, 0.05],
                },
                modes: PresetModes::NotLinearised(
                    "cannot linearise the arm: a \"quoted\", comma\nand a line break".into(),
                ),
            },
        ]
    }

    #[test]
    fn the_file_reads_back_exactly() {
        let text = presets_csv(&arms());
        assert_eq!(text.lines().count(), 1 + 6);
        assert!(text.starts_with(&format!("{PRESETS_HEADER}\n2,D,1,10,1,1.1937,0.375,\n")));
        let mut expected = arms();
        expected[1].modes = PresetModes::NotLinearised(
            "cannot linearise the arm: a \"quoted\", comma\\nand a line break".into(),
        );
        assert_eq!(parse_presets_csv(&text, "p.csv").unwrap(), expected);
    }

    #[test]
    fn a_bad_file_names_the_line_and_the_field() {
        let good = presets_csv(&arms());
        for (text, expected) in [
            ("payload_kg,arm\n".to_string(), "p.csv, line 1: header"),
            (
                good.replacen("2,D,1,10,", "2,D,1,ten,", 1),
                "p.csv, line 2: `k_nm_per_rad` = \"ten\" is not a number",
            ),
            (
                good.replacen("2,D,2,", "2,X,2,", 1),
                "p.csv, line 3: `arm` = \"X\", expected \"D\" or \"UD\"",
            ),
            (
                good.replacen("2,D,2,", "2,D,1,", 1),
                "p.csv, line 3: joint 1 of D at 2 kg is listed twice",
            ),
            (
                good.replacen("2,D,3,", "2,D,4,", 1),
                "p.csv, line 4: `joint` = \"4\", expected 1, 2 or 3",
            ),
            (
                good.replacen(",1.1937,0.375,", ",,0.375,", 1),
                "p.csv, line 2: expected `frequency_hz` and `damping_ratio`",
            ),
            (
                good.lines().take(3).collect::<Vec<_>>().join("\n"),
                "p.csv, line 3: no row of joint 3 of D at 2 kg",
            ),
        ] {
            let e = parse_presets_csv(&text, "p.csv").unwrap_err().to_string();
            assert!(e.starts_with(expected), "{e}");
        }
    }
}
