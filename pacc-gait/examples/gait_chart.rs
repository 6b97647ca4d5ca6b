//! Prints the footfall chart of a named gait over two cycles from a start
//! (`#` stance, `.` swing) and the cost of one control tick.
//!
//! `cargo run --release -p pacc-gait --example gait_chart -- bdc`

use std::time::Instant;

use pacc_gait::{GaitParams, GaitScheduler, Leg};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "bdc".to_owned());
    let params = GaitParams::from_name(&name)?;
    let mut gait = GaitScheduler::new(params.clone())?;
    gait.start();

    let columns = 80;
    let dt_s = 2.0 * params.period_s() / columns as f64;
    let mut rows: [String; 4] = Default::default();
    for _ in 0..columns {
        for (row, in_stance) in rows.iter_mut().zip(gait.contact()) {
            row.push(if in_stance { '#' } else { '.' });
        }
        gait.advance(dt_s);
    }
    println!(
        "{} ({} Hz, duty {}), two cycles from start, {:.3} s per column",
        params.name(),
        params.frequency_hz(),
        params.duty_factor(),
        dt_s
    );
    for leg in Leg::ALL {
        println!("{} {}", leg.study_name(), rows[leg.index()]);
    }

    // One tick at 500 Hz: advance, per-leg state and a 20 x 0.04 s plan.
    let mut gait = GaitScheduler::new(params)?;
    gait.start();
    let mut plan = [[false; 4]; 20];
    let ticks = 200_000;
    let mut checksum = 0.0;
    let started = Instant::now();
    for _ in 0..ticks {
        gait.advance(0.002);
        checksum += gait.leg_phases()[0].phase;
        gait.contact_plan(0.002, 0.04, &mut plan);
        checksum += plan[19][0] as u8 as f64;
    }
    let per_tick_ns = started.elapsed().as_nanos() as f64 / ticks as f64;
    println!("tick (advance + leg_phases + 20-step plan): {per_tick_ns:.0} ns [{checksum:.1}]");
    Ok(())
}
