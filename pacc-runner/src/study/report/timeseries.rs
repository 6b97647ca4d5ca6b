//! Arm joint angles (`/arm` `arm_q_rad`) and ZMP margin (`/zmp` `zmp_margin_m`) read back from
//! a run's MCAP log.

use crate::study::error::StudyError;
use pacc_sim::output::read::Links;
use serde::Deserialize;
use std::path::Path;

/// The two time series of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunTimeSeries {
    /// (t, [q1, q2, q3]) in s and rad.
    pub arm_q_rad: Vec<(f64, [f64; 3])>,
    /// (t, margin) in s and m; `None` where the support is not a polygon.
    pub zmp_margin_m: Vec<(f64, Option<f64>)>,
}

#[derive(Deserialize)]
struct ArmMsg {
    time_s: f64,
    arm_q_rad: [f64; 3],
}

#[derive(Deserialize)]
struct ZmpMsg {
    time_s: f64,
    zmp_margin_m: Option<f64>,
}

/// Reads the `/arm` and `/zmp` channels of `path` (a regular file, never through a link).
pub fn read_time_series(path: &Path) -> Result<RunTimeSeries, StudyError> {
    let fail = |message: String| StudyError::Report {
        what: path.display().to_string(),
        message,
    };
    // A log of an hour-long run is a few hundred megabytes; a link or a device is refused.
    let bytes = pacc_sim::output::read::read_capped(path, 4 << 30, Links::Refuse)
        .map_err(|e| fail(e.to_string()))?;
    let mut out = RunTimeSeries::default();
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| fail(e.to_string()))?;
    for message in stream {
        let message = message.map_err(|e| fail(e.to_string()))?;
        match message.channel.topic.as_str() {
            "/arm" => {
                let m: ArmMsg = serde_json::from_slice(&message.data)
                    .map_err(|e| fail(format!("/arm: {e}")))?;
                out.arm_q_rad.push((m.time_s, m.arm_q_rad));
            }
            "/zmp" => {
                let m: ZmpMsg = serde_json::from_slice(&message.data)
                    .map_err(|e| fail(format!("/zmp: {e}")))?;
                out.zmp_margin_m.push((m.time_s, m.zmp_margin_m));
            }
            _ => {}
        }
    }
    out.arm_q_rad.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.zmp_margin_m.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}
