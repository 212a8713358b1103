//! The report's plots, each drawn once per backend (SVG text and an RGB buffer encoded as PNG):
//! the outcome map of every evaluation (successes red, failures blue at their ball positions,
//! with the field, the goal, the partition and the robot's start, as the paper's Fig. 4), the
//! per-cell success heatmaps of every comparison (before and after side by side) and the training
//! curves of every training stage. Text is set in DejaVu Sans, embedded in the binary, so the
//! PNGs need no system fonts and come out the same on every machine.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::tables::{CompareStats, Rate};
use super::{Evaluation, Report};
use crate::config::Scenario;
use crate::draw::{
    Area, Drawn, FAILURE, FAMILY, Plot, SUCCESS, cell_rects, err, goal_outline, register_font,
    render, start_of,
};
use crate::partition::CellRegion;

/// Size of the outcome maps, pixels.
pub const MAP_SIZE: (u32, u32) = (1000, 720);
/// Size of a comparison's heatmaps, pixels.
pub const CELLS_SIZE: (u32, u32) = (1200, 520);
/// Size of the training curves, pixels.
pub const TRAINING_SIZE: (u32, u32) = (1000, 700);

/// Points of one line, in data coordinates.
type Curve = Vec<(f64, f64)>;

/// Every plot of `report`.
pub fn plots(report: &Report) -> Result<Vec<Plot>, String> {
    register_font();
    let mut out = Vec::new();
    if !report.training.is_empty() {
        out.push(render("training".into(), TRAINING_SIZE, &|a| {
            training(a, report, &RETURN_AND_SUCCESS)
        })?);
    }
    if report.training.iter().any(|t| t.episodes.is_some()) {
        out.push(render("training_episodes".into(), TRAINING_SIZE, &|a| {
            training(a, report, &LENGTH_AND_FALLS)
        })?);
    }
    if report.training.iter().any(|t| t.evaluations.is_some()) {
        out.push(render(
            "training_evaluations".into(),
            TRAINING_SIZE,
            &|a| training(a, report, &EVALUATIONS),
        )?);
    }
    for t in &report.training {
        if let Some(w) = &t.ball_weights {
            out.push(render(
                format!("{}_ball_weights", t.stage),
                TRAINING_SIZE,
                &|a| ball_weights(a, t, w),
            )?);
        }
    }
    for c in &report.comparisons {
        let (Some(ea), Some(eb)) = (report.evaluation(&c.a), report.evaluation(&c.b)) else {
            continue;
        };
        if c.partition.is_none() {
            continue;
        }
        out.push(render(format!("{}_cells", c.stage), CELLS_SIZE, &|a| {
            cells(a, c, ea, eb)
        })?);
    }
    for e in &report.evaluations {
        let marks = std::cell::RefCell::new(Vec::new());
        let mut plot = render(format!("{}_outcomes", e.stats.stage), MAP_SIZE, &|a| {
            outcomes(a, e, &marks)
        })?;
        link_replays(&mut plot, e, &marks.borrow());
        out.push(plot);
    }
    Ok(out)
}

/// Calls the generic drawing function `$f` with the concrete area.
macro_rules! on_area {
    ($area:expr, $f:ident ( $($arg:expr),* )) => {
        match $area {
            Area::Svg(a) => $f(a, $($arg),*),
            Area::Bitmap(a) => $f(a, $($arg),*),
        }
    };
}

fn outcomes(
    area: Area<'_, '_>,
    e: &Evaluation,
    marks: &std::cell::RefCell<Vec<(i32, i32)>>,
) -> Drawn {
    on_area!(area, draw_outcomes(e, marks))
}

/// `s` as XML text.
fn escape_xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Makes each replay's ring on the SVG outcome map a link to its GIF (the pixel positions come
/// from the drawing, one per replay in order).
fn link_replays(plot: &mut Plot, e: &Evaluation, marks: &[(i32, i32)]) {
    let Some(end) = plot.svg.rfind("</svg>") else {
        return;
    };
    let mut links = String::new();
    for (r, (x, y)) in e.replays.iter().zip(marks) {
        links.push_str(&format!(
            "<a href=\"../{}\"><title>trial {}: {}</title><circle cx=\"{x}\" cy=\"{y}\" r=\"11\" \
             fill=\"white\" fill-opacity=\"0\" stroke=\"none\"/></a>\n",
            r.gif_path(&e.stats.stage),
            r.trajectory.row.index,
            escape_xml(&r.pick.text())
        ));
    }
    plot.svg.insert_str(end, &links);
}

fn cells(area: Area<'_, '_>, c: &CompareStats, a: &Evaluation, b: &Evaluation) -> Drawn {
    on_area!(area, draw_cells(c, a, b))
}

fn training(area: Area<'_, '_>, r: &Report, panels: &Panels) -> Drawn {
    on_area!(area, draw_training(r, panels))
}

fn ball_weights(area: Area<'_, '_>, t: &super::TrainLog, w: &BallWeights) -> Drawn {
    on_area!(area, draw_ball_weights(t, w))
}

/// An adaptive distribution's cells and their weights, update by update.
type BallWeights = (Vec<String>, Vec<Vec<f64>>);

/// `plots/<stage>_ball_weights`: each cell's draw weight after each update of the stage.
fn draw_ball_weights<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &super::TrainLog,
    (cells, rows): &BallWeights,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let x_max = (t.env_steps.last().copied().unwrap_or(0) as f64 * 1.03).max(1.0);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "{}: adaptive ball distribution, weight of each cell",
                t.stage
            ),
            (FAMILY, 18),
        )
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, 0.0..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("environment steps")
        .y_desc("draw weight")
        .label_style((FAMILY, 13))
        .x_label_formatter(&|v| steps_text(*v))
        .draw()
        .map_err(err)?;
    for (k, cell) in cells.iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let points: Curve = t
            .env_steps
            .iter()
            .zip(rows)
            .map(|(s, r)| (*s as f64, r[k]))
            .collect();
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(err)?
            .label(cell.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One panel of a training plot: its caption, the values of a stage's log, a scale and a
/// fixed range (fitted to the values when `None`).
struct Panel {
    desc: &'static str,
    values: fn(&super::TrainLog) -> Option<(&[u64], &[f64])>,
    scale: f64,
    range: Option<(f64, f64)>,
}

/// The top and bottom panels of a training plot.
type Panels = [Panel; 2];

/// `plots/training`: the mean return and the rollout success of every update.
const RETURN_AND_SUCCESS: Panels = [
    Panel {
        desc: "mean episode return",
        values: |t| Some((&t.env_steps, &t.mean_return)),
        scale: 1.0,
        range: None,
    },
    Panel {
        desc: "rollout success (%)",
        values: |t| Some((&t.env_steps, &t.success_rate)),
        scale: 100.0,
        range: Some((-2.0, 102.0)),
    },
];

/// `plots/training_episodes`: the mean episode length and the fall rate of every update.
const LENGTH_AND_FALLS: Panels = [
    Panel {
        desc: "mean episode length (decisions)",
        values: |t| t.episodes.as_ref().map(|e| (&t.env_steps[..], &e.0[..])),
        scale: 1.0,
        range: None,
    },
    Panel {
        desc: "rollout falls (%)",
        values: |t| t.episodes.as_ref().map(|e| (&t.env_steps[..], &e.1[..])),
        scale: 100.0,
        range: Some((-2.0, 102.0)),
    },
];

/// `plots/training_evaluations`: the periodic deterministic evaluations' success and falls.
const EVALUATIONS: Panels = [
    Panel {
        desc: "periodic evaluation: success (%)",
        values: |t| t.evaluations.as_ref().map(|e| (&e.0[..], &e.1[..])),
        scale: 100.0,
        range: Some((-2.0, 102.0)),
    },
    Panel {
        desc: "periodic evaluation: falls (%)",
        values: |t| t.evaluations.as_ref().map(|e| (&e.0[..], &e.2[..])),
        scale: 100.0,
        range: Some((-2.0, 102.0)),
    },
];

/// The plotted extent of a scenario: the ball region, the goal and the robot start, with a margin.
fn extent(s: &Scenario) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let f = s.field_bounds();
    let start = start_of(s);
    let mut xs = vec![f.x.lo, f.x.hi, start.0];
    let mut ys = vec![f.y.lo, f.y.hi, start.1];
    for p in goal_outline(s) {
        xs.push(p.0);
        ys.push(p.1);
    }
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min) - 0.5;
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.5;
    (lo(&xs)..hi(&xs), lo(&ys)..hi(&ys))
}

fn draw_outcomes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    e: &Evaluation,
    marks: &std::cell::RefCell<Vec<(i32, i32)>>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let s = &e.scenario;
    let (xr, yr) = extent(s);
    let o = &e.stats.overall;
    let title = format!(
        "{}: {}/{} goals ({:.1}%), red success, blue failure",
        e.stats.stage,
        o.goals,
        o.trials,
        100.0 * o.rate
    );
    let mut chart = field_axes(root, &title, 22, (xr, yr))?;
    let field = s.field_bounds();
    let grey = RGBColor(120, 120, 120);
    for (_, r) in s
        .partitions()
        .first()
        .map_or_else(Vec::new, |p| cell_rects(p, field))
    {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(r.x.lo, r.y.lo), (r.x.hi, r.y.hi)],
                grey.stroke_width(1),
            )))
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(field.x.lo, field.y.lo), (field.x.hi, field.y.hi)],
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            goal_outline(s),
            BLACK.stroke_width(3),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(TriangleMarker::new(
            start_of(s),
            9,
            BLACK.filled(),
        )))
        .map_err(err)?;
    chart
        .draw_series(e.rows.iter().map(|r| {
            let c = if r.scored() { SUCCESS } else { FAILURE };
            Circle::new((r.x, r.y), 4, c.mix(0.85).filled())
        }))
        .map_err(err)?;
    // The replayed trials: a ring and the trial's number.
    let mut at = Vec::new();
    for r in &e.replays {
        let row = &r.trajectory.row;
        chart
            .draw_series(std::iter::once(Circle::new(
                (row.x, row.y),
                9,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                row.index.to_string(),
                (row.x, row.y),
                (FAMILY, 14).into_font().color(&BLACK),
            )))
            .map_err(err)?;
        at.push(chart.backend_coord(&(row.x, row.y)));
    }
    *marks.borrow_mut() = at;
    Ok(())
}

/// Axes in metres over the field, without grid lines, under `title`.
fn field_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    title_px: u32,
    (xr, yr): (std::ops::Range<f64>, std::ops::Range<f64>),
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, title_px))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FAMILY, 14))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// A success rate's colour: blue at 0, pale yellow at one half, red at 1.
fn rate_colour(r: &Rate) -> RGBColor {
    if r.trials == 0 {
        return RGBColor(220, 220, 220);
    }
    let stops = [
        (49.0, 54.0, 149.0),
        (255.0, 255.0, 191.0),
        (165.0, 0.0, 38.0),
    ];
    let t = r.rate.clamp(0.0, 1.0) * 2.0;
    let (a, b, u) = if t <= 1.0 {
        (stops[0], stops[1], t)
    } else {
        (stops[1], stops[2], t - 1.0)
    };
    let mix = |x: f64, y: f64| (x + (y - x) * u).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn draw_cells<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &CompareStats,
    ea: &Evaluation,
    eb: &Evaluation,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (left, right) = root.split_horizontally(CELLS_SIZE.0 / 2);
    let s = &ea.scenario;
    let field = s.field_bounds();
    let part = c.partition.as_deref().unwrap_or("");
    let index = s.partitions().iter().position(|p| p.name() == part);
    for (area, e, pick) in [
        (
            &left,
            ea,
            (|x: &super::tables::CellChange| x.a) as fn(&_) -> Rate,
        ),
        (&right, eb, |x: &super::tables::CellChange| x.b),
    ] {
        let title = format!("{} on {part}", e.stats.stage);
        let ranges = (field.x.lo..field.x.hi, field.y.lo..field.y.hi);
        let mut chart = field_axes(area, &title, 20, ranges)?;
        let Some(k) = index else { continue };
        for (cell, r) in cell_rects(&s.partitions()[k], field) {
            let Some(change) = c.cells.iter().find(|x| x.cell == cell.name) else {
                continue;
            };
            let rate = pick(change);
            chart
                .draw_series([
                    Rectangle::new(
                        [(r.x.lo, r.y.lo), (r.x.hi, r.y.hi)],
                        rate_colour(&rate).filled(),
                    ),
                    Rectangle::new([(r.x.lo, r.y.lo), (r.x.hi, r.y.hi)], BLACK.stroke_width(1)),
                ])
                .map_err(err)?;
            if matches!(cell.region, CellRegion::Rect(_)) {
                let counts = if rate.trials == 0 {
                    "no trials".to_owned()
                } else {
                    format!("{}/{} ({:.0}%)", rate.goals, rate.trials, 100.0 * rate.rate)
                };
                let (cx, cy) = ((r.x.lo + r.x.hi) / 2.0, (r.y.lo + r.y.hi) / 2.0);
                let dy = 0.05 * field.y.width();
                let style = TextStyle::from((FAMILY, 15).into_font()).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ),
                );
                chart
                    .draw_series([
                        Text::new(cell.name.clone(), (cx, cy + dy), style.clone()),
                        Text::new(counts, (cx, cy - dy), style.clone()),
                    ])
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

fn draw_training<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &Report,
    panels: &Panels,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root.split_vertically(TRAINING_SIZE.1 / 2);
    // Stages one after another on the step axis.
    let mut offset = 0u64;
    let mut series: Vec<(String, Curve, Curve)> = Vec::new();
    for t in &r.training {
        let curve = |p: &Panel| -> Curve {
            let (steps, values) = (p.values)(t).unwrap_or((&[], &[]));
            steps
                .iter()
                .map(|s| (offset + s) as f64)
                .zip(values.iter().map(|v| p.scale * v))
                .collect()
        };
        series.push((t.stage.clone(), curve(&panels[0]), curve(&panels[1])));
        offset += t.env_steps.last().copied().unwrap_or(0);
    }
    let x_max = (offset as f64 * 1.03).max(1.0);
    let range = |which: usize, p: &Panel| {
        if let Some((lo, hi)) = p.range {
            return lo..hi;
        }
        let values = series
            .iter()
            .flat_map(|s| if which == 1 { &s.1 } else { &s.2 }.iter().map(|p| p.1));
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.1).max(0.05);
        (lo - pad)..(hi + pad)
    };
    for (area, which, range, desc) in [
        (&top, 1usize, range(1, &panels[0]), panels[0].desc),
        (&bottom, 2usize, range(2, &panels[1]), panels[1].desc),
    ] {
        let mut chart = ChartBuilder::on(area)
            .caption(desc, (FAMILY, 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, range)
            .map_err(err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(238, 238, 238))
            .x_desc("environment steps (stages in order)")
            .label_style((FAMILY, 13))
            .x_label_formatter(&|v| steps_text(*v))
            .draw()
            .map_err(err)?;
        for (i, (stage, ret, success)) in series.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let points = if which == 1 { ret } else { success };
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    colour.stroke_width(2),
                ))
                .map_err(err)?
                .label(stage.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
            // Markers, so that a stage of one update shows too.
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FAMILY, 13))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// A step count as `40k` or `1.5M`.
fn steps_text(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if v.abs() >= 1e3 {
        format!("{:.0}k", v / 1e3)
    } else {
        format!("{v:.0}")
    }
}
