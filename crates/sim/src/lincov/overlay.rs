//! The overlay figure of `nadir lincov --overlay-runs N`
//! (docs/model.md#lincov): LinCov's ensemble mean ± 3σ over time on the
//! time series of N runs of the full nonlinear simulation (the scenario's
//! dispersions drawn per run as the Monte Carlo and the budget draw them,
//! seeds `seed + i`), per axis, for the knowledge error (AKE) and the
//! pointing error (APE), over the steady window (where the indices are
//! taken). Each run's series is its `timeseries.csv` columns
//! `{roll,pitch,yaw}_err_deg` and `{roll,pitch,yaw}_true_deg` at the output
//! interval, thinned to at most [`MAX_POINTS`] per line. Below the figure's
//! panels the fraction of the runs' samples outside the band is counted
//! ([`Overlay::outside`]): about 0.27 % for a Gaussian ensemble that the
//! band describes.

use super::engine::EnvelopeRow;
use crate::outputs::figures::{Figure, Panel, Series};
use crate::outputs::Col;
use crate::run::{self as runner, Flow, RunError};
use crate::scenario::Scenario;
use nadir_geometry::consts::RAD_PER_DEG;

/// Most points per line.
pub const MAX_POINTS: usize = 1500;
/// `figures/lincov_overlay.png`.
pub const OVERLAY_PNG: &str = "figures/lincov_overlay.png";
/// `figures/lincov_overlay.svg`.
pub const OVERLAY_SVG: &str = "figures/lincov_overlay.svg";

/// One run's series: per quantity (knowledge, pointing) and axis, (t_s, value deg).
pub type RunSeries = [[Vec<(f64, f64)>; 3]; 2];

/// The ensemble's time series over the steady window.
#[derive(Clone, Debug, Default)]
pub struct Ensemble {
    /// `runs[i][q][axis]`.
    pub runs: Vec<RunSeries>,
    /// Wall time of the runs, s.
    pub wall_time_s: f64,
}

const COLS: [[Col; 3]; 2] = [
    [Col::ROLL_ERR, Col::PITCH_ERR, Col::YAW_ERR],
    [Col::ROLL_TRUE, Col::PITCH_TRUE, Col::YAW_TRUE],
];

/// `n` runs of `scn` (dispersed per seed `scn.seed + i`) on `jobs` threads,
/// their time series from `t_from_s`.
pub fn ensemble(
    scn: &Scenario,
    n: usize,
    jobs: usize,
    t_from_s: f64,
) -> Result<Ensemble, RunError> {
    let t0 = std::time::Instant::now();
    let out = std::sync::Mutex::new(vec![None; n]);
    let err = std::sync::Mutex::new(None);
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = scn
                    .dispersed(scn.seed + i as u64)
                    .map_err(RunError::from)
                    .and_then(|(s, _)| runner::run(&s, true, &mut |_| Flow::Continue(())));
                match r {
                    Ok(r) => {
                        let ts = &r.timeseries;
                        let keep: Vec<usize> = (0..ts.rows.len())
                            .filter(|&k| ts.rows[k][Col::T as usize] >= t_from_s)
                            .collect();
                        let stride = keep.len().div_ceil(MAX_POINTS).max(1);
                        let series = COLS.map(|q| {
                            q.map(|c| {
                                keep.iter()
                                    .step_by(stride)
                                    .map(|&k| (ts.rows[k][Col::T as usize], ts.rows[k][c as usize]))
                                    .collect()
                            })
                        });
                        out.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(series);
                    }
                    Err(e) => {
                        next.store(n, std::sync::atomic::Ordering::Relaxed);
                        err.lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .get_or_insert(e);
                        break;
                    }
                }
            });
        }
    });
    if let Some(e) = err.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    Ok(Ensemble {
        runs: out
            .into_inner()
            .unwrap_or_else(|p| p.into_inner())
            .into_iter()
            .flatten()
            .collect(),
        wall_time_s: t0.elapsed().as_secs_f64(),
    })
}

/// What the overlay shows, per quantity and axis.
#[derive(Clone, Debug)]
pub struct Overlay {
    /// The figure.
    pub figure: Figure,
    /// `outside[q][axis]`: the fraction of the runs' samples (at LinCov's
    /// rows) outside mean ± 3σ.
    pub outside: [[f64; 3]; 2],
}

/// LinCov's band (`envelopes`, SI, one row per `interval_s`) on the
/// ensemble, from `t_from_s`. A run's sample is compared with the envelope
/// row of the same output interval (the row is the first update at or
/// after it, within 0.25 s).
pub fn overlay(
    envelopes: &[EnvelopeRow],
    ens: &Ensemble,
    t_from_s: f64,
    interval_s: f64,
    title: &str,
) -> Overlay {
    let k = 1.0 / RAD_PER_DEG;
    let rows: Vec<&EnvelopeRow> = envelopes.iter().filter(|r| r.t_s >= t_from_s).collect();
    let slot = |t: f64| (t / interval_s).floor() as i64;
    let by_slot: std::collections::HashMap<i64, &EnvelopeRow> =
        rows.iter().map(|r| (slot(r.t_s), *r)).collect();
    let stride = rows.len().div_ceil(MAX_POINTS).max(1);
    let mut panels = Vec::new();
    let mut outside = [[0.0; 3]; 2];
    let names = ["knowledge error (AKE)", "pointing error (APE)"];
    let axes = ["roll", "pitch", "yaw"];
    for q in 0..2 {
        for a in 0..3 {
            let mut series: Vec<Series> = ens
                .runs
                .iter()
                .enumerate()
                .map(|(i, r)| Series {
                    label: if i == 0 {
                        format!("{} runs, nonlinear simulation", ens.runs.len())
                    } else {
                        String::new()
                    },
                    color: 5,
                    points: r[q][a].clone(),
                })
                .collect();
            let band = |sign: f64| -> Vec<(f64, f64)> {
                rows.iter()
                    .step_by(stride)
                    .map(|r| {
                        let (m, s) = r.values[q][a];
                        (r.t_s, (m + sign * 3.0 * s) * k)
                    })
                    .collect()
            };
            series.push(Series {
                label: "LinCov mean ± 3σ".into(),
                color: 1,
                points: band(1.0),
            });
            series.push(Series {
                label: String::new(),
                color: 1,
                points: band(-1.0),
            });
            // The runs' samples at LinCov's rows (the same 10 s grid).
            let (mut n, mut out) = (0usize, 0usize);
            for r in &ens.runs {
                for &(t, v) in &r[q][a] {
                    if let Some(e) = by_slot.get(&slot(t + 1e-6)) {
                        let (m, s) = e.values[q][a];
                        n += 1;
                        if (v - m * k).abs() > 3.0 * s * k {
                            out += 1;
                        }
                    }
                }
            }
            outside[q][a] = if n > 0 {
                out as f64 / n as f64
            } else {
                f64::NAN
            };
            panels.push(Panel {
                y_label: format!("{} {}, deg", axes[a], names[q]),
                series,
                hlines: Vec::new(),
            });
        }
    }
    Overlay {
        figure: Figure {
            stem: "lincov_overlay".into(),
            title: title.into(),
            x_label: "t, s".into(),
            panels,
            columns: 3,
        },
        outside,
    }
}
