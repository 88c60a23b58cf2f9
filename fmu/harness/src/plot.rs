//! PNG charts with `plotters` (bitmap backend). Text is drawn with DejaVu Sans embedded from
//! the `dejavu` crate through `ab_glyph`, so no system font library is needed.
//!
//! For every chart group of the scenario file (runs listing the same `group`):
//! * `<group>_distance.png` — monitored distance `d(t)` of each run, with `d0` (Figs. 13-14);
//! * `<group>_joint.png` — the moving joint's angle and its plan (Fig. 12's motion);
//! * `<group>_topview.png` — seen from above: each moving arm's elbow and wrist-centre (PUMA) or
//!   tip (cell arm) paths in each run, a still arm at its start pose and both bases (Figs. 15-16);
//!   for a cell file's arms, `<group>_sideview.png` instead (seen along +y, x to the right, z up)
//!   when the paths span more height than width across, as arms reaching forward and down do.

use crate::sim::Trace;
use dual_arm_guard::Vec3;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::Once;

const COLORS: [RGBColor; 6] = [
    RGBColor(200, 30, 30),
    RGBColor(30, 80, 200),
    RGBColor(20, 140, 60),
    RGBColor(170, 60, 170),
    RGBColor(220, 130, 0),
    RGBColor(0, 0, 0),
];
/// Draw one point in this many integration steps: 10 ms is finer than any feature of `d(t)`.
const STRIDE: usize = 10;

fn font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid TrueType; failure here would be a packaging bug.
        if register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_err() {
            panic!("the embedded DejaVu Sans does not parse");
        }
    });
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// Draws every chart of every group into `out` and returns the files written.
pub fn all(traces: &[Trace], out: &Path) -> Result<Vec<PathBuf>, String> {
    font();
    let mut groups: Vec<&str> = Vec::new();
    for t in traces {
        for g in &t.scenario.groups {
            if !groups.contains(&g.as_str()) {
                groups.push(g);
            }
        }
    }
    let mut files = Vec::new();
    for g in groups {
        let members: Vec<&Trace> = traces
            .iter()
            .filter(|t| t.scenario.groups.iter().any(|x| x == g))
            .collect();
        let p = out.join(format!("{g}_distance.png"));
        distance(&members, &p, &format!("{g}: distance between the arms"))?;
        files.push(p);
        if members.iter().any(|t| t.scenario.moving().is_some()) {
            let p = out.join(format!("{g}_joint.png"));
            joint(&members, &p, &format!("{g}: moving joint"))?;
            files.push(p);
            let side = prefers_side_view(&members);
            let (file, seen) = if side {
                ("sideview", "from the side")
            } else {
                ("topview", "from above")
            };
            let p = out.join(format!("{g}_{file}.png"));
            let two = members
                .iter()
                .any(|t| t.scenario.motions.iter().any(|m| m.arm == 0))
                && members
                    .iter()
                    .any(|t| t.scenario.motions.iter().any(|m| m.arm == 1));
            let arms = if two { "arms" } else { "arm" };
            top_view(
                &members,
                &p,
                &format!("{g}: moving {arms} seen {seen}"),
                side,
            )?;
            files.push(p);
        }
    }
    Ok(files)
}

/// One line of a chart: legend, points, colour, dashed.
type Series = (String, Vec<(f64, f64)>, RGBColor, bool);

fn line_chart(
    path: &Path,
    title: &str,
    y_desc: &str,
    x_max: f64,
    y: (f64, f64),
    series: &[Series],
) -> Result<(), String> {
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0..x_max, y.0..y.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_desc)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    for (name, pts, color, dashed) in series {
        let color = *color;
        let style = color.stroke_width(if *dashed { 1 } else { 2 });
        let s = if *dashed {
            chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 8, 5, style))
        } else {
            chart.draw_series(LineSeries::new(pts.iter().copied(), style))
        };
        s.map_err(err)?.label(name.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
        });
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
    root.present().map_err(err)
}

/// The series legend, boxed on a translucent white ground, at `position`.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font_size))
        .position(position)
        .draw()
        .map_err(err)
}

fn t_max(traces: &[&Trace]) -> f64 {
    traces
        .iter()
        .map(|t| t.scenario.duration)
        .fold(0.0, f64::max)
}

fn distance(traces: &[&Trace], path: &Path, title: &str) -> Result<(), String> {
    let mut series = Vec::new();
    let mut y_max: f64 = 0.0;
    for (i, t) in traces.iter().enumerate() {
        let pts: Vec<(f64, f64)> = t
            .records
            .iter()
            .step_by(STRIDE)
            .map(|r| (r.t, r.d_true * 1e3))
            .collect();
        y_max = pts.iter().map(|p| p.1).fold(y_max, f64::max);
        series.push((
            t.scenario.title.clone(),
            pts,
            COLORS[i % COLORS.len()],
            false,
        ));
    }
    let d0 = traces[0].scenario.guard.d0 * 1e3;
    series.push((
        format!("d0 = {d0:.0} mm"),
        vec![(0.0, d0), (t_max(traces), d0)],
        BLACK,
        true,
    ));
    let y_max = y_max.max(d0) * 1.08;
    line_chart(
        path,
        title,
        "minimum distance d [mm]",
        t_max(traces),
        (0.0, y_max),
        &series,
    )
}

fn joint(traces: &[&Trace], path: &Path, title: &str) -> Result<(), String> {
    let Some((arm, j)) = traces.iter().find_map(|t| t.scenario.moving()) else {
        return Ok(());
    };
    let mut series = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let angle = |t: &Trace, plan: bool| -> Vec<(f64, f64)> {
        (0..t.records.len())
            .step_by(STRIDE)
            .filter_map(|k| {
                let q = if plan { t.qd(k, arm) } else { t.q(k, arm) };
                q.get(j).map(|x| (t.records[k].t, x.to_degrees()))
            })
            .collect()
    };
    let plan = angle(traces[0], true);
    for (i, t) in traces.iter().enumerate() {
        let pts = angle(t, false);
        for p in pts.iter().chain(&plan) {
            lo = lo.min(p.1);
            hi = hi.max(p.1);
        }
        series.push((
            t.scenario.title.clone(),
            pts,
            COLORS[i % COLORS.len()],
            false,
        ));
    }
    series.push(("plan".to_string(), plan, BLACK, true));
    let pad = (hi - lo).max(1.0) * 0.08;
    line_chart(
        path,
        title,
        &format!("arm {} joint {} [deg]", arm + 1, j + 1),
        t_max(traces),
        (lo - pad, hi + pad),
        &series,
    )
}

/// One traced path of the top view: legend, elbow points, end points.
type ArmPath = (String, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Whether the moving arms' traced points (elbow, wrist or tip) span more in z than in y over
/// the runs (then the paths are best seen from the side).
fn prefers_side_view(traces: &[&Trace]) -> bool {
    // The paper's PUMA figures are top views, whatever the paths do.
    if traces.iter().any(|t| !t.world.from_cell_file) {
        return false;
    }
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for t in traces {
        let arms: Vec<usize> = t.scenario.motions.iter().map(|m| m.arm).collect();
        for k in (0..t.records.len()).step_by(STRIDE * 10) {
            for &a in &arms {
                let c = t.world.skeleton(a, t.q(k, a));
                let (ie, iw) = t.world.traced_points(a);
                for p in [c.get(ie), c.get(iw)].into_iter().flatten() {
                    lo = lo.inf(p);
                    hi = hi.sup(p);
                }
            }
        }
    }
    let span = hi - lo;
    span.z > span.y
}

fn top_view(traces: &[&Trace], path: &Path, title: &str, side: bool) -> Result<(), String> {
    let Some(first) = traces.iter().find(|t| t.scenario.moving().is_some()) else {
        return Ok(());
    };
    let world = &first.world;
    // The arms any run of the group moves; the first is the one the paper's figures follow.
    let mut movers: Vec<usize> = Vec::new();
    for t in traces {
        for m in &t.scenario.motions {
            if !movers.contains(&m.arm) {
                movers.push(m.arm);
            }
        }
    }
    // World x to the right and y up, z out of the page: a true view from above, in which
    // clockwise on the page is clockwise seen from above.
    let xy = |p: &Vec3| (p.x, if side { p.z } else { p.y });
    let mut paths: Vec<ArmPath> = Vec::new();
    for &arm in &movers {
        let (ie, iw) = world.traced_points(arm);
        let label = |t: &Trace| {
            if movers.len() > 1 {
                format!("{} (arm {})", t.scenario.title, arm + 1)
            } else {
                t.scenario.title.clone()
            }
        };
        for t in traces {
            let mut elbow = Vec::new();
            let mut end = Vec::new();
            for k in (0..t.records.len()).step_by(STRIDE) {
                let c = t.world.skeleton(arm, t.q(k, arm));
                if let (Some(e), Some(w)) = (c.get(ie), c.get(iw)) {
                    elbow.push(xy(e));
                    end.push(xy(w));
                }
            }
            paths.push((label(t), elbow, end));
        }
    }
    let start_pose = |arm: usize| -> Vec<(f64, f64)> {
        world
            .skeleton(arm, &first.scenario.q0[arm])
            .iter()
            .map(xy)
            .collect()
    };
    let starts: Vec<(usize, Vec<(f64, f64)>)> = (0..2).map(|a| (a, start_pose(a))).collect();
    let mut all: Vec<(f64, f64)> = starts.iter().flat_map(|(_, s)| s.iter().copied()).collect();
    for (_, e, w) in &paths {
        all.extend(e.iter().chain(w));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in &all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // Equal scales on both axes, so that circles stay circles.
    let span = (x1 - x0).max(y1 - y0) * 1.15;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let root = BitMapBackend::new(path, (850, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(
            (cx - span / 2.0)..(cx + span / 2.0),
            (cy - span / 2.0)..(cy + span / 2.0),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("world x [m]")
        .y_desc(if side { "world z [m]" } else { "world y [m]" })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    // Still arms dark and wide, moving arms' start poses light.
    for (a, pts) in starts {
        let (c, w) = if movers.contains(&a) {
            (RGBColor(170, 170, 170), 4)
        } else {
            (RGBColor(90, 90, 90), 6)
        };
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(w)))
            .map_err(err)?
            .label(format!("arm {} (start pose)", a + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(w)));
    }
    for a in 0..2 {
        let o = xy(&world.base_pose(a).trans);
        chart
            .draw_series(std::iter::once(Circle::new(o, 6, BLACK.filled())))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("base {}", a + 1),
                (o.0 + 0.02, o.1 - 0.02),
                ("sans-serif", 16),
            )))
            .map_err(err)?;
    }
    for (i, (name, elbow, wrist)) in paths.into_iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let end = world.end_label(movers[i / traces.len().max(1)]);
        chart
            .draw_series(LineSeries::new(wrist, c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{name}: {end}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
        chart
            .draw_series(DashedLineSeries::new(elbow, 6, 4, c.stroke_width(1)))
            .map_err(err)?
            .label(format!("{name}: elbow"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(1)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight, 14)?;
    root.present().map_err(err)
}
