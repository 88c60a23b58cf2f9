//! PNG charts with `plotters` (bitmap backend). Text is drawn with DejaVu Sans embedded from
//! the `dejavu` crate through `ab_glyph`, so no system font library is needed.
//!
//! For every chart group of the scenario file (runs listing the same `group`):
//! * `<group>_distance.png` — monitored distance `d(t)` of each run, with `d0` (Figs. 13-14);
//! * `<group>_joint.png` — the moving joint's angle and its plan (Fig. 12's motion);
//! * `<group>_topview.png` — seen from above: the moving arm's elbow and wrist-centre paths in
//!   each run, the other arm at its start pose and both bases (Figs. 15-16).

use crate::sim::Trace;
use dual_arm_guard::robot::puma560::{frames, BasePose};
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
            let p = out.join(format!("{g}_topview.png"));
            top_view(&members, &p, &format!("{g}: moving arm seen from above"))?;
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
    let plan: Vec<(f64, f64)> = traces[0]
        .records
        .iter()
        .step_by(STRIDE)
        .map(|r| (r.t, r.qd[arm][j].to_degrees()))
        .collect();
    for (i, t) in traces.iter().enumerate() {
        let pts: Vec<(f64, f64)> = t
            .records
            .iter()
            .step_by(STRIDE)
            .map(|r| (r.t, r.q[arm][j].to_degrees()))
            .collect();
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

fn base(arm: usize) -> BasePose {
    if arm == 0 {
        BasePose::ARM1
    } else {
        BasePose::ARM2
    }
}

/// The arm as a chain in the top view: base, shoulder (frame 1), elbow (frames 2, 3), wrist
/// centre (frame 6).
fn chain(arm: usize, q: &[f64; 6]) -> Vec<Vec3> {
    let f = frames(&base(arm), q);
    [0, 1, 2, 3, 6].iter().map(|&i| f.origin[i]).collect()
}

fn top_view(traces: &[&Trace], path: &Path, title: &str) -> Result<(), String> {
    let Some((arm, _)) = traces.iter().find_map(|t| t.scenario.moving()) else {
        return Ok(());
    };
    let other = 1 - arm;
    // World x to the right and y up, z out of the page: a true view from above, in which
    // clockwise on the page is clockwise seen from above.
    let xy = |p: &Vec3| (p.x, p.y);
    let mut paths = Vec::new();
    for t in traces {
        let mut elbow = Vec::new();
        let mut wrist = Vec::new();
        for r in t.records.iter().step_by(STRIDE) {
            let c = chain(arm, &r.q[arm]);
            elbow.push(xy(&c[3]));
            wrist.push(xy(&c[4]));
        }
        paths.push((t.scenario.title.clone(), elbow, wrist));
    }
    let still: Vec<(f64, f64)> = chain(other, &traces[0].scenario.q0[other])
        .iter()
        .map(xy)
        .collect();
    let mover0: Vec<(f64, f64)> = chain(arm, &traces[0].scenario.q0[arm])
        .iter()
        .map(xy)
        .collect();
    let mut all: Vec<(f64, f64)> = still.iter().chain(&mover0).copied().collect();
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
        .y_desc("world y [m]")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(LineSeries::new(still.clone(), grey.stroke_width(6)))
        .map_err(err)?
        .label(format!("arm {} (start pose)", other + 1))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(6)));
    let light = RGBColor(170, 170, 170);
    chart
        .draw_series(LineSeries::new(mover0, light.stroke_width(4)))
        .map_err(err)?
        .label(format!("arm {} (start pose)", arm + 1))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], light.stroke_width(4)));
    for a in 0..2 {
        let o = base(a).origin();
        chart
            .draw_series(std::iter::once(Circle::new(xy(&o), 6, BLACK.filled())))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("base {}", a + 1),
                (o.x + 0.02, o.y - 0.02),
                ("sans-serif", 16),
            )))
            .map_err(err)?;
    }
    for (i, (name, elbow, wrist)) in paths.into_iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(wrist, c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{name}: wrist centre"))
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
