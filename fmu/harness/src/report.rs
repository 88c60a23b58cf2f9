//! What a run is judged on: the summary numbers, the CSV and the printed table.

use crate::sim::{Signal, Trace};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Hysteresis of the oscillation counter (m): a minimum counts once the distance has risen this
/// far above it. Integration noise in `d` is orders of magnitude below it; a real rebound of the
/// arm is not.
pub const MINIMUM_HYSTERESIS: f64 = 1e-3;

/// Size (N) of a sample-to-sample force change that counts towards [`force_reversals`].
pub const REVERSAL_STEP: f64 = 1.0;

/// Chatter of a sampled force: how often it changes direction between two consecutive changes
/// of more than `step` each (a rise then a fall, or a fall then a rise). A smooth force, however
/// steep, and a lone step that then decays have none; a force swinging from sample to sample
/// has one per sample.
pub fn force_reversals(f: &[f64], step: f64) -> usize {
    f.windows(3)
        .filter(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            a.abs() > step && b.abs() > step && a * b < 0.0
        })
        .count()
}

/// Length (s) of the final stretch a run must be still in to end [`Summary::at_rest`], and the
/// largest joint speed (rad/s) that counts as still.
pub const REST_WINDOW: f64 = 1.0;
/// See [`REST_WINDOW`].
pub const REST_SPEED: f64 = 1e-3;

/// Local minima of `x(t)` below `below`, with hysteresis `h`, as `(index, value)`.
///
/// A minimum is the lowest value between the signal's fall by more than `h` from a running
/// maximum (or the start) and its next rise by more than `h` from that lowest value. A run that
/// ends while falling, or at its lowest point (a contact held to the end), ends at a minimum
/// too. Plateaus count once, at their first sample.
pub fn local_minima(x: &[f64], below: f64, h: f64) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    let Some(&first) = x.first() else {
        return out;
    };
    let (mut lo, mut lo_i, mut hi) = (first, 0, first);
    let mut falling = true;
    for (i, &v) in x.iter().enumerate() {
        if falling {
            if v < lo {
                lo = v;
                lo_i = i;
            } else if v > lo + h {
                if lo < below {
                    out.push((lo_i, lo));
                }
                falling = false;
                hi = v;
            }
        } else if v > hi {
            hi = v;
        } else if v < hi - h {
            falling = true;
            lo = v;
            lo_i = i;
        }
    }
    if falling && lo < below {
        out.push((lo_i, lo));
    }
    out
}

/// The numbers of one run's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Run name.
    pub name: String,
    /// Whether `Δτ` was applied.
    pub guarded: bool,
    /// Smallest monitored distance (m) and when (s).
    pub min_distance: f64,
    /// Time of [`Summary::min_distance`] (s).
    pub min_time: f64,
    /// Whether the arms touched at any step.
    pub collision: bool,
    /// Links `(arm 1, arm 2)` at the first contact, or at the minimum distance (the guard's
    /// numbering, see [`crate::sim::Record::links`]).
    pub links: (u8, u8),
    /// The same two bodies by name: link names (`link2` … for the PUMA), or an obstacle's.
    pub link_names: (String, String),
    /// Time of the first contact (s).
    pub first_contact: Option<f64>,
    /// Local minima of the distance below `d0` (with [`MINIMUM_HYSTERESIS`]).
    pub oscillations: usize,
    /// Largest tracking error of any joint of either arm at the end of the run (rad).
    pub final_error: f64,
    /// Whether every joint of both arms moved slower than [`REST_SPEED`] over the last
    /// [`REST_WINDOW`] of the run.
    pub at_rest: bool,
    /// [`force_reversals`] of the guard's force at its samples over the run (with
    /// [`REVERSAL_STEP`]).
    pub force_reversals: usize,
    /// Largest repulsion the guard produced (N).
    pub max_force: f64,
    /// Mean and largest wall time of one guard call (s).
    pub guard_mean: f64,
    /// 99th percentile of the guard call's wall time (s): the largest single call mostly
    /// measures the shared machine's scheduler, not the guard.
    pub guard_p99: f64,
    /// See [`Summary::guard_mean`].
    pub guard_max: f64,
    /// Communication step (s).
    pub comm_step: f64,
    /// Joints beyond their limits at any time, per arm (bit `i` for joint `i + 1`).
    pub limit_mask: [u64; 2],
    /// Joints of arm 1 and arm 2.
    pub dof: [usize; 2],
    /// Smallest distance of either arm to an obstacle of the cell (m); `+∞` without obstacles.
    pub obstacle_min: f64,
}

impl Summary {
    /// Summarises a trace.
    pub fn of(trace: &Trace) -> Self {
        let sc = &trace.scenario;
        let r = &trace.records;
        let d: Vec<f64> = r.iter().map(|x| x.d_true).collect();
        let (imin, dmin) = d
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (i, v)| if v < acc.1 { (i, v) } else { acc },
            );
        let first = r.iter().position(|x| x.contact);
        let last = r.len().saturating_sub(1);
        let final_error = (0..2)
            .flat_map(|a| trace.q(last, a).iter().zip(trace.qd(last, a)))
            .map(|(q, qd)| (q - qd).abs())
            .fold(0.0, f64::max);
        let n = trace.guard_times.len().max(1) as f64;
        let window = (REST_WINDOW / sc.dt).round() as usize;
        let at_rest = (r.len().saturating_sub(window)..r.len())
            .all(|k| (0..2).all(|a| trace.dq(k, a).iter().all(|v| v.abs() < REST_SPEED)));
        let at = first.unwrap_or(imin);
        // The force as sampled: between samples the held value would hide a swing.
        let forces: Vec<f64> = r
            .iter()
            .filter(|x| x.sampled)
            .map(|x| x.guard.force)
            .collect();
        Summary {
            name: sc.name.clone(),
            guarded: sc.guard.apply,
            min_distance: dmin,
            min_time: r[imin].t,
            collision: first.is_some(),
            links: r[at].links,
            link_names: trace.body_names(at),
            first_contact: first.map(|k| r[k].t),
            oscillations: local_minima(&d, sc.guard.d0, MINIMUM_HYSTERESIS).len(),
            final_error,
            at_rest,
            force_reversals: force_reversals(&forces, REVERSAL_STEP),
            max_force: r.iter().map(|x| x.guard.force).fold(0.0, f64::max),
            guard_mean: trace.guard_times.iter().sum::<f64>() / n,
            guard_p99: {
                let mut v = trace.guard_times.clone();
                v.sort_by(f64::total_cmp);
                v.get((v.len() * 99 / 100).min(v.len().saturating_sub(1)))
                    .copied()
                    .unwrap_or(0.0)
            },
            guard_max: trace.guard_times.iter().copied().fold(0.0, f64::max),
            comm_step: sc.steps_per_sample() as f64 * sc.dt,
            limit_mask: trace.limit_mask,
            dof: trace.dof,
            obstacle_min: r.iter().map(|x| x.d_obstacle).fold(f64::INFINITY, f64::min),
        }
    }
}

/// The printed table of several runs.
pub fn table(rows: &[Summary]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<17} {:>5} {:>6} {:>9} {:>7} {:>9} {:>7} {:>5} {:>9} {:>4} {:>8} {:>6} {:>9} {:>8} {:>8} {:>13} {:>9}  bodies",
        "run",
        "guard",
        "comm",
        "d_min[mm]",
        "at[s]",
        "collision",
        "links",
        "osc",
        "err[deg]",
        "rest",
        "F_max[N]",
        "F_rev",
        "step[us]",
        "p99[us]",
        "max[us]",
        "limits",
        "obst[mm]",
    );
    for r in rows {
        let collision = match r.first_contact {
            Some(t) => format!("yes@{t:.2}"),
            None => "no".into(),
        };
        let limits = if r.limit_mask == [0, 0] {
            "ok".to_string()
        } else {
            format!(
                "{:0w1$b}/{:0w2$b}",
                r.limit_mask[0],
                r.limit_mask[1],
                w1 = r.dof[0],
                w2 = r.dof[1]
            )
        };
        let _ = writeln!(
            s,
            "{:<17} {:>5} {:>4}ms {:>9.1} {:>7.3} {:>9} {:>3}-{:<3} {:>5} {:>9.2} {:>4} {:>8.1} {:>6} {:>9.1} {:>8.1} {:>8.1} {:>13} {:>9}  {} - {}",
            r.name,
            if r.guarded { "on" } else { "off" },
            (r.comm_step * 1e3).round(),
            r.min_distance * 1e3,
            r.min_time,
            collision,
            r.links.0,
            r.links.1,
            r.oscillations,
            r.final_error.to_degrees(),
            if r.at_rest { "yes" } else { "no" },
            r.max_force,
            r.force_reversals,
            r.guard_mean * 1e6,
            r.guard_p99 * 1e6,
            r.guard_max * 1e6,
            limits,
            if r.obstacle_min.is_finite() {
                format!("{:.1}", r.obstacle_min * 1e3)
            } else {
                "-".into()
            },
            r.link_names.0,
            r.link_names.1,
        );
    }
    s
}

/// Writes a run's CSV: one row per integration step.
///
/// Columns: `t`; for arm `a` in 1, 2: `q{a}_{j}`, `dq{a}_{j}`, `qd{a}_{j}`, `tau_cmd{a}_{j}`,
/// `dtau{a}_{j}` (j = 1..n of that arm; rad, rad/s, N·m); then the guard's `d`, `link1`, `link2`, `force`,
/// `collision`, `sampled` (1 where the guard was called with this row's q, dq), `applied` (1 if
/// `Δτ` enters the plant), and the monitor's `d_true`, `contact` (arm to arm), and for a cell
/// with obstacles `d_obstacle` (either arm to the nearest obstacle). `dtau` is the guard's output
/// held since its last sample, so with `applied = 0` it is what the guard *would* have added.
pub fn write_csv(trace: &Trace, path: &Path) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let mut head = String::from("t");
    for a in 1..=2 {
        for s in Signal::ALL {
            for j in 1..=trace.dof[a - 1] {
                let _ = write!(head, ",{}{a}_{j}", s.column());
            }
        }
    }
    head.push_str(",d,link1,link2,force,collision,sampled,applied,d_true,contact");
    let obstacles = trace.world.monitor_obstacles.is_some();
    if obstacles {
        head.push_str(",d_obstacle");
    }
    let io = |e: std::io::Error| format!("{}: {e}", path.display());
    writeln!(w, "{head}").map_err(io)?;
    let applied = trace.scenario.guard.apply as u8;
    let mut line = String::with_capacity(1600);
    for (k, r) in trace.records.iter().enumerate() {
        line.clear();
        let _ = write!(line, "{}", r.t);
        for a in 0..2 {
            for s in Signal::ALL {
                for x in trace.signal(s, k, a) {
                    let _ = write!(line, ",{x:e}");
                }
            }
        }
        let g = &r.guard;
        let _ = write!(
            line,
            ",{:e},{},{},{:e},{},{},{},{:e},{}",
            g.distance,
            g.link1,
            g.link2,
            g.force,
            g.collision as u8,
            r.sampled as u8,
            applied,
            r.d_true,
            r.contact as u8
        );
        if obstacles {
            let _ = write!(line, ",{:e}", r.d_obstacle);
        }
        writeln!(w, "{line}").map_err(io)?;
    }
    w.flush().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn damped(n: usize, cycles: f64, decay: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                0.1 + 0.05 * (-decay * t).exp() * (2.0 * std::f64::consts::PI * cycles * t).cos()
            })
            .collect()
    }

    #[test]
    fn force_reversals_count_swings_not_ramps_or_lone_steps() {
        let ramp: Vec<f64> = (0..100).map(|i| 5.0 * i as f64).collect();
        assert_eq!(force_reversals(&ramp, 1.0), 0);
        // A step of 100 N that then decays: one reversal at most, at the step's top.
        let step: Vec<f64> = (0..100)
            .map(|i| {
                if i < 50 {
                    10.0
                } else {
                    10.0 + 100.0 * (-(i as f64 - 50.0) / 5.0).exp()
                }
            })
            .collect();
        assert!(force_reversals(&step, 1.0) <= 1);
        // 0, 500, 0, 500, …: one per interior sample.
        let swing: Vec<f64> = (0..100).map(|i| 500.0 * (i % 2) as f64).collect();
        assert_eq!(force_reversals(&swing, 1.0), 98);
        // Wiggles below the step do not count.
        let small: Vec<f64> = (0..100).map(|i| 0.5 * (i % 2) as f64).collect();
        assert_eq!(force_reversals(&small, 1.0), 0);
    }

    #[test]
    fn counts_each_dip_of_a_ringing_signal_once() {
        // Starts at a maximum: 4 full cycles give 4 minima, all below 0.2.
        let x = damped(4000, 4.0, 0.5);
        assert_eq!(local_minima(&x, 0.2, 1e-3).len(), 4);
        // Only those below the threshold count.
        assert_eq!(local_minima(&x, 0.0, 1e-3).len(), 0);
    }

    #[test]
    fn ignores_noise_smaller_than_the_hysteresis() {
        let x: Vec<f64> = damped(4000, 1.0, 0.0)
            .iter()
            .enumerate()
            .map(|(i, v)| v + 2e-4 * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(local_minima(&x, 0.2, 1e-3).len(), 1);
    }

    #[test]
    fn a_single_dip_and_a_fall_to_contact_are_one_minimum_each() {
        let dip: Vec<f64> = (0..1000)
            .map(|i| 0.05 + ((i as f64 - 500.0) / 500.0).powi(2) * 0.2)
            .collect();
        assert_eq!(local_minima(&dip, 0.2, 1e-3), vec![(500, 0.05)]);
        let fall: Vec<f64> = (0..1000)
            .map(|i| (0.3 - i as f64 * 1e-3).max(0.0))
            .collect();
        let m = local_minima(&fall, 0.2, 1e-3);
        assert_eq!(m, vec![(300, 0.0)]);
        let flat = vec![0.1; 100];
        assert_eq!(local_minima(&flat, 0.2, 1e-3).len(), 1);
    }
}
