//! Drawing a [`Trajectory`]: each frame has a top-down view of the field (cells, goal, the
//! robot's path coloured by phase, the ball's path, p_k) beside a perspective view of the robot's
//! collision shapes from their poses, with the clock, the phase, touches, attempts and the
//! return so far; the last frame gives the outcome. Drawn with plotters on any backend, so the
//! same code makes the GIF's frames and the SVG or PNG filmstrip.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::anim::GifWriter;
use super::{Step, Trajectory};
use crate::draw::{Area, Drawn, FAILURE, Plot, SUCCESS, err, register_font};
use crate::task::phases::Phase;

/// Size of one GIF frame, pixels.
pub const FRAME_SIZE: (u32, u32) = (720, 360);
/// Frames per second of simulated time in a GIF (it plays in real time).
pub const FPS: f64 = 10.0;
/// Size of one frame of a filmstrip, pixels.
const STRIP_FRAME: (u32, u32) = (600, 300);
/// Key frames in a filmstrip, at most.
pub const STRIP_FRAMES: usize = 8;

/// The colour of each phase, in paths and captions.
pub fn phase_colour(p: Phase) -> RGBColor {
    match p {
        Phase::MoveToKickPoint => RGBColor(31, 119, 180),
        Phase::FaceGoal => RGBColor(255, 127, 14),
        Phase::KickTrain => RGBColor(214, 39, 40),
        Phase::PostKick => RGBColor(44, 160, 44),
    }
}

/// The phase's name.
fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::MoveToKickPoint => "MoveToKickPoint",
        Phase::FaceGoal => "FaceGoal",
        Phase::KickTrain => "KickTrain",
        Phase::PostKick => "PostKick",
    }
}

/// Yaw of a quaternion (x, y, z, w), radians.
fn yaw_of(q: [f32; 4]) -> f64 {
    let [x, y, z, w] = q.map(f64::from);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Rotates `v` by the unit quaternion (x, y, z, w).
fn rotate(q: [f32; 4], v: [f32; 3]) -> [f64; 3] {
    let [x, y, z, w] = q.map(f64::from);
    let v = v.map(f64::from);
    // t = 2 q × v; v' = v + w t + q × t
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

/// A pixel rectangle: left, top, width, height.
#[derive(Clone, Copy)]
struct Panel {
    x: i32,
    y: i32,
    w: i32,
    h: i32,
}

impl Panel {
    /// `seg` clipped to the panel (Liang-Barsky), or `None` where it lies outside.
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((i32, i32), (i32, i32))> {
        let (x0, y0, x1, y1) = (
            f64::from(self.x),
            f64::from(self.y),
            f64::from(self.x + self.w - 1),
            f64::from(self.y + self.h - 1),
        );
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    lo = lo.max(r);
                } else {
                    hi = hi.min(r);
                }
            }
        }
        if lo > hi || !lo.is_finite() || !hi.is_finite() {
            return None;
        }
        let at = |s: f64| ((a.0 + s * dx).round() as i32, (a.1 + s * dy).round() as i32);
        Some((at(lo), at(hi)))
    }

    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= f64::from(self.x)
            && p.0 < f64::from(self.x + self.w)
            && p.1 >= f64::from(self.y)
            && p.1 < f64::from(self.y + self.h)
    }
}

/// The top view's map from field metres to pixels.
struct TopMap {
    x_lo: f64,
    y_hi: f64,
    scale: f64,
    origin: (f64, f64),
}

impl TopMap {
    fn new(t: &Trajectory, panel: Panel, caption_px: i32) -> TopMap {
        let f = &t.field;
        let mut xs = vec![f.x.0, f.x.1, f.start.0];
        let mut ys = vec![f.y.0, f.y.1, f.start.1];
        for p in &f.goal {
            xs.push(p.0);
            ys.push(p.1);
        }
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min) - 0.3;
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.3;
        let (x_lo, x_hi, y_lo, y_hi) = (lo(&xs), hi(&xs), lo(&ys), hi(&ys));
        let (w, h) = (f64::from(panel.w - 8), f64::from(panel.h - caption_px - 8));
        let scale = (w / (x_hi - x_lo)).min(h / (y_hi - y_lo));
        let used = ((x_hi - x_lo) * scale, (y_hi - y_lo) * scale);
        let origin = (
            f64::from(panel.x) + 4.0 + (w - used.0) / 2.0,
            f64::from(panel.y + caption_px) + 4.0 + (h - used.1) / 2.0,
        );
        TopMap {
            x_lo,
            y_hi,
            scale,
            origin,
        }
    }

    fn px(&self, x: f64, y: f64) -> (i32, i32) {
        (
            (self.origin.0 + (x - self.x_lo) * self.scale).round() as i32,
            (self.origin.1 + (self.y_hi - y) * self.scale).round() as i32,
        )
    }
}

/// The perspective view's camera: orthographic, from the side of the field and a little above,
/// following the robot's base.
struct Camera {
    centre: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    depth: [f64; 3],
    scale: f64,
    origin: (f64, f64),
}

impl Camera {
    fn new(base: [f32; 3], panel: Panel) -> Camera {
        let (az, el) = (-20f64.to_radians(), 15f64.to_radians());
        let right = [az.cos(), az.sin(), 0.0];
        let fwd = [-az.sin(), az.cos(), 0.0];
        let up = [-el.sin() * fwd[0], -el.sin() * fwd[1], el.cos()];
        let depth = [el.cos() * fwd[0], el.cos() * fwd[1], el.sin()];
        Camera {
            centre: [f64::from(base[0]), f64::from(base[1]), 0.0],
            right,
            up,
            depth,
            scale: f64::from(panel.h) / 2.2,
            origin: (
                f64::from(panel.x) + f64::from(panel.w) / 2.0,
                f64::from(panel.y) + 0.8 * f64::from(panel.h),
            ),
        }
    }

    /// Pixel position and depth (larger is farther) of a world point.
    fn project(&self, p: [f64; 3]) -> ((f64, f64), f64) {
        let d = [
            p[0] - self.centre[0],
            p[1] - self.centre[1],
            p[2] - self.centre[2],
        ];
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        (
            (
                self.origin.0 + self.scale * dot(self.right),
                self.origin.1 - self.scale * dot(self.up),
            ),
            dot(self.depth),
        )
    }
}

/// Draws frame `k` of `t` into `panel` of `area`.
fn draw_frame<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    k: usize,
    panel: Panel,
) -> Drawn {
    let half = Panel {
        w: panel.w / 2,
        ..panel
    };
    let right = Panel {
        x: panel.x + panel.w / 2,
        w: panel.w - panel.w / 2,
        ..panel
    };
    let white = Rectangle::new(
        [(panel.x, panel.y), (panel.x + panel.w, panel.y + panel.h)],
        WHITE.filled(),
    );
    area.draw(&white).map_err(err)?;
    draw_robot_view(area, t, k, right)?;
    draw_top_view(area, t, k, half)?;
    let frame = Rectangle::new(
        [
            (panel.x, panel.y),
            (panel.x + panel.w - 1, panel.y + panel.h - 1),
        ],
        RGBColor(200, 200, 200).stroke_width(1),
    );
    area.draw(&frame).map_err(err)?;
    Ok(())
}

fn font_px(panel: Panel) -> i32 {
    (panel.h / 24).max(10)
}

fn draw_top_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    k: usize,
    panel: Panel,
) -> Drawn {
    let fs = font_px(panel);
    let map = TopMap::new(t, panel, fs + 8);
    let f = &t.field;
    let grey = RGBColor(150, 150, 150);
    let line = |a: (f64, f64), b: (f64, f64), style: ShapeStyle| {
        area.draw(&PathElement::new(
            vec![map.px(a.0, a.1), map.px(b.0, b.1)],
            style,
        ))
        .map_err(err)
    };
    let rect = |lo: (f64, f64), hi: (f64, f64), style: ShapeStyle| {
        area.draw(&Rectangle::new(
            [map.px(lo.0, hi.1), map.px(hi.0, lo.1)],
            style,
        ))
        .map_err(err)
    };
    for &(lo, hi) in &f.cells {
        rect(lo, hi, grey.stroke_width(1))?;
    }
    rect((f.x.0, f.y.0), (f.x.1, f.y.1), BLACK.stroke_width(2))?;
    for w in f.goal.windows(2) {
        line(w[0], w[1], BLACK.stroke_width(3))?;
    }
    let s = map.px(f.start.0, f.start.1);
    area.draw(&TriangleMarker::new(s, 6, BLACK.filled()))
        .map_err(err)?;
    let steps = &t.steps[..=k];
    let walking = t.is_locomotion();
    // The ball's path, then the robot's, in runs of one phase.
    if !walking {
        let ball_path: Vec<(i32, i32)> = steps
            .iter()
            .map(|s| map.px(f64::from(s.ball[0]), f64::from(s.ball[1])))
            .collect();
        area.draw(&PathElement::new(
            ball_path,
            RGBColor(120, 120, 120).stroke_width(1),
        ))
        .map_err(err)?;
    }
    let mut run_start = 0;
    for i in 1..=steps.len() {
        if i == steps.len() || steps[i].phase != steps[run_start].phase {
            let end = i.min(steps.len() - 1);
            let path: Vec<(i32, i32)> = steps[run_start..=end]
                .iter()
                .map(|s| map.px(f64::from(s.base_pos[0]), f64::from(s.base_pos[1])))
                .collect();
            let c = phase_colour(steps[run_start].phase);
            area.draw(&PathElement::new(path, c.stroke_width(2)))
                .map_err(err)?;
            run_start = i;
        }
    }
    let now = &t.steps[k];
    let c = phase_colour(now.phase);
    let (bx, by) = (f64::from(now.base_pos[0]), f64::from(now.base_pos[1]));
    let yaw = yaw_of(now.base_quat);
    if walking {
        draw_walk_marks(area, &map, steps, (bx, by, yaw))?;
    } else {
        draw_ball_and_target(area, &map, now, f.ball_radius_m)?;
    }
    let head = 0.45;
    line(
        (bx, by),
        (bx + head * yaw.cos(), by + head * yaw.sin()),
        BLACK.stroke_width(2),
    )?;
    area.draw(&Circle::new(map.px(bx, by), 5, c.filled()))
        .map_err(err)?;
    area.draw(&Circle::new(map.px(bx, by), 5, BLACK.stroke_width(1)))
        .map_err(err)?;
    let caption = match now.command {
        Some([vx, vy, w]) if walking => format!(
            "episode {} · command ({vx:+.2}, {vy:+.2}) m/s, {w:+.2} rad/s",
            t.row.index
        ),
        _ => format!(
            "trial {} · {} · ball ({:.2}, {:.2})",
            t.row.index, t.controller, t.row.x, t.row.y
        ),
    };
    area.draw(&Text::new(
        caption,
        (panel.x + 6, panel.y + 4),
        (crate::draw::FAMILY, fs).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    Ok(())
}

/// A locomotion episode's marks on the top view: every push so far where it came (red, 1.5 m
/// per m/s) and the command now in the heading frame (green, 1 m per m/s), the robot at
/// `(x, y, yaw)`.
fn draw_walk_marks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &TopMap,
    steps: &[Step],
    (bx, by, yaw): (f64, f64, f64),
) -> Drawn {
    let arrow = |from: (f64, f64), tip: (f64, f64), width: u32, c: RGBColor| {
        area.draw(&PathElement::new(
            vec![map.px(from.0, from.1), map.px(tip.0, tip.1)],
            c.stroke_width(width),
        ))
        .map_err(err)?;
        area.draw(&Circle::new(
            map.px(tip.0, tip.1),
            width as i32 + 1,
            c.filled(),
        ))
        .map_err(err)
    };
    for s in steps {
        if let Some([px, py]) = s.push {
            let (x, y) = (f64::from(s.base_pos[0]), f64::from(s.base_pos[1]));
            let tip = (x + 1.5 * f64::from(px), y + 1.5 * f64::from(py));
            arrow((x, y), tip, 2, RGBColor(214, 39, 40))?;
        }
    }
    if let Some([vx, vy, _]) = steps.last().and_then(|s| s.command) {
        let (vx, vy) = (f64::from(vx), f64::from(vy));
        let (sy, cy) = yaw.sin_cos();
        let tip = (bx + cy * vx - sy * vy, by + sy * vx + cy * vy);
        arrow((bx, by), tip, 3, RGBColor(44, 160, 44))?;
    }
    Ok(())
}

/// The shooting task's marks on the top view: the behind-ball point p_k and the ball now.
fn draw_ball_and_target<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &TopMap,
    now: &Step,
    ball_radius_m: f64,
) -> Drawn {
    let pk = map.px(now.kick_point.0, now.kick_point.1);
    area.draw(&Cross::new(pk, 5, phase_colour(now.phase).stroke_width(2)))
        .map_err(err)?;
    let ball = map.px(f64::from(now.ball[0]), f64::from(now.ball[1]));
    let r = ((ball_radius_m * map.scale).round() as i32).max(3);
    area.draw(&Circle::new(ball, r, RGBColor(250, 170, 30).filled()))
        .map_err(err)?;
    area.draw(&Circle::new(ball, r, BLACK.stroke_width(1)))
        .map_err(err)
}

/// Something the perspective view draws, farthest first.
enum Piece {
    Line((f64, f64), (f64, f64), u32, RGBColor),
    Disc((f64, f64), i32, RGBColor),
}

fn draw_robot_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    k: usize,
    panel: Panel,
) -> Drawn {
    let now = &t.steps[k];
    let cam = Camera::new(now.base_pos, panel);
    draw_ground(area, t, &cam, panel)?;
    draw_bodies(area, t, now, &cam, panel)?;
    draw_captions(area, t, k, panel)
}

/// The ground of the robot's view: a grid every half metre around the robot, then the field's
/// lines and the goal.
fn draw_ground<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    cam: &Camera,
    panel: Panel,
) -> Drawn {
    let ground = |x: f64, y: f64| cam.project([x, y, 0.0]).0;
    let grid = RGBColor(225, 225, 225);
    let (cx, cy) = (cam.centre[0], cam.centre[1]);
    let span = 3.0;
    let mut g = (2.0 * (cx - span)).floor() / 2.0;
    while g <= cx + span {
        segment(
            area,
            panel,
            ground(g, cy - span),
            ground(g, cy + span),
            1,
            grid,
        )?;
        g += 0.5;
    }
    let mut g = (2.0 * (cy - span)).floor() / 2.0;
    while g <= cy + span {
        segment(
            area,
            panel,
            ground(cx - span, g),
            ground(cx + span, g),
            1,
            grid,
        )?;
        g += 0.5;
    }
    let f = &t.field;
    let corners = [
        (f.x.0, f.y.0),
        (f.x.1, f.y.0),
        (f.x.1, f.y.1),
        (f.x.0, f.y.1),
        (f.x.0, f.y.0),
    ];
    for w in corners.windows(2) {
        segment(
            area,
            panel,
            ground(w[0].0, w[0].1),
            ground(w[1].0, w[1].1),
            1,
            RGBColor(120, 120, 120),
        )?;
    }
    for w in f.goal.windows(2) {
        segment(
            area,
            panel,
            ground(w[0].0, w[0].1),
            ground(w[1].0, w[1].1),
            2,
            BLACK,
        )?;
    }
    Ok(())
}

/// The robot's collision shapes and the ball, drawn far to near.
fn draw_bodies<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    now: &Step,
    cam: &Camera,
    panel: Panel,
) -> Drawn {
    let f = &t.field;
    let mut pieces: Vec<(f64, Piece)> = Vec::new();
    for wire in &t.wires {
        let pose = now.bodies[wire.body];
        let at = |p: [f32; 3]| {
            let r = rotate([pose[3], pose[4], pose[5], pose[6]], p);
            [
                r[0] + f64::from(pose[0]),
                r[1] + f64::from(pose[1]),
                r[2] + f64::from(pose[2]),
            ]
        };
        let name = &t.bodies[wire.body];
        let colour = if name.starts_with("left") {
            RGBColor(70, 110, 175)
        } else if name.starts_with("right") {
            RGBColor(175, 95, 60)
        } else {
            RGBColor(70, 75, 90)
        };
        let width = ((f64::from(wire.thickness_m) * cam.scale).round() as u32).max(1);
        for &(a, b) in &wire.segments {
            let ((pa, da), (pb, db)) = (cam.project(at(a)), cam.project(at(b)));
            let piece = if a == b {
                Piece::Disc(pa, (width / 2).max(1) as i32, colour)
            } else {
                Piece::Line(pa, pb, width, colour)
            };
            pieces.push(((da + db) / 2.0, piece));
        }
    }
    let ball = now.ball.map(f64::from);
    let (pb, db) = cam.project(ball);
    let r = ((f.ball_radius_m * cam.scale).round() as i32).max(2);
    pieces.push((db, Piece::Disc(pb, r, RGBColor(250, 170, 30))));
    pieces.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, piece) in &pieces {
        match *piece {
            Piece::Line(a, b, w, c) => segment(area, panel, a, b, w, c)?,
            Piece::Disc(p, r, c) if panel.contains(p) => {
                let at = (p.0.round() as i32, p.1.round() as i32);
                area.draw(&Circle::new(at, r, c.filled())).map_err(err)?;
            }
            Piece::Disc(..) => {}
        }
    }
    Ok(())
}

/// The captions of frame `k`: the clock and the phase, the counts, and at the end the outcome.
fn draw_captions<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trajectory,
    k: usize,
    panel: Panel,
) -> Drawn {
    let now = &t.steps[k];
    let fs = font_px(panel);
    let font = |size: i32, c: RGBColor| (crate::draw::FAMILY, size).into_font().color(&c);
    let x = panel.x + 8;
    let (first, second) = if t.is_locomotion() {
        let pushes = t.steps[..=k].iter().filter(|s| s.push.is_some()).count();
        (
            format!("t {:5.2} s   walking", now.t),
            format!("pushes {pushes} · return {:+.2}", now.return_so_far()),
        )
    } else {
        (
            format!("t {:5.2} s   {}", now.t, phase_name(now.phase)),
            format!(
                "touches {} · attempts {} · return {:+.2}",
                now.touches,
                now.attempts,
                now.return_so_far()
            ),
        )
    };
    area.draw(&Text::new(
        first,
        (x, panel.y + 4),
        font(fs, phase_colour(now.phase)),
    ))
    .map_err(err)?;
    area.draw(&Text::new(second, (x, panel.y + 8 + fs), font(fs, BLACK)))
        .map_err(err)?;
    if k + 1 == t.steps.len() {
        let (text, c) = outcome_caption(t);
        area.draw(&Text::new(
            text,
            (x, panel.y + 14 + 2 * fs),
            font(fs * 3 / 2, c),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The last frame's caption and colour.
fn outcome_caption(t: &Trajectory) -> (String, RGBColor) {
    use crate::task::rewards::End;
    let (word, c) = match t.row.outcome {
        End::Goal => ("GOAL", SUCCESS),
        End::Fall => ("FALL", FAILURE),
        End::Timeout => ("TIMEOUT", RGBColor(90, 90, 90)),
        End::Failure => ("BALL OUT", RGBColor(90, 90, 90)),
    };
    (format!("{word} at {:.2} s", t.row.time_s), c)
}

/// A line from `a` to `b` (pixels) clipped to `panel`.
fn segment<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: Panel,
    a: (f64, f64),
    b: (f64, f64),
    width: u32,
    colour: RGBColor,
) -> Drawn {
    if let Some((p, q)) = panel.clip(a, b) {
        area.draw(&PathElement::new(vec![p, q], colour.stroke_width(width)))
            .map_err(err)?;
    }
    Ok(())
}

/// The step shown at each GIF frame: every step at [`FPS`] frames per second of simulated
/// time, and the last.
pub fn frame_steps(t: &Trajectory) -> Vec<usize> {
    let end = t.steps[t.steps.len() - 1].t;
    let count = (end * FPS).floor() as usize + 1;
    let mut out: Vec<usize> = (0..count)
        .map(|f| {
            let at = f as f64 / FPS;
            t.steps
                .partition_point(|s| s.t <= at + 1e-9)
                .saturating_sub(1)
        })
        .collect();
    if out.last() != Some(&(t.steps.len() - 1)) {
        out.push(t.steps.len() - 1);
    }
    out
}

/// The replay as an animated GIF at [`FRAME_SIZE`], playing in real time, holding the last
/// frame for two seconds; returns the file and its frame count.
pub fn gif(t: &Trajectory) -> Result<(Vec<u8>, usize), String> {
    register_font();
    let (w, h) = FRAME_SIZE;
    let mut writer = GifWriter::new(w, h)?;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    let panel = Panel {
        x: 0,
        y: 0,
        w: w as i32,
        h: h as i32,
    };
    let steps = frame_steps(t);
    let delay = (100.0 / FPS).round() as u16;
    for (n, &k) in steps.iter().enumerate() {
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            draw_frame(&area, t, k, panel)?;
            area.present().map_err(err)?;
        }
        let last = n + 1 == steps.len();
        writer.frame(&rgb, if last { 200 } else { delay })?;
    }
    let frames = writer.frames();
    Ok((writer.finish()?, frames))
}

/// A filmstrip of the key frames ([`Trajectory::key_times`]), two per row, as SVG and PNG.
pub fn filmstrip(t: &Trajectory) -> Result<Plot, String> {
    register_font();
    let keys: Vec<usize> = t
        .key_times(STRIP_FRAMES)
        .into_iter()
        .map(|at| {
            t.steps
                .partition_point(|s| s.t <= at + 1e-9)
                .saturating_sub(1)
        })
        .collect();
    let (fw, fh) = STRIP_FRAME;
    let rows = keys.len().div_ceil(2) as u32;
    let size = (2 * fw, rows * fh);
    crate::draw::render(format!("trial_{}", t.row.index), size, &|area: Area<
        '_,
        '_,
    >| {
        // A white ground, so that an odd number of key frames leaves no black panel.
        let ground = Rectangle::new([(0, 0), (size.0 as i32, size.1 as i32)], WHITE.filled());
        match area {
            Area::Svg(a) => a.draw(&ground).map_err(err)?,
            Area::Bitmap(a) => a.draw(&ground).map_err(err)?,
        }
        for (n, &k) in keys.iter().enumerate() {
            let p = Panel {
                x: (n as i32 % 2) * fw as i32,
                y: (n as i32 / 2) * fh as i32,
                w: fw as i32,
                h: fh as i32,
            };
            match area {
                Area::Svg(a) => draw_frame(a, t, k, p)?,
                Area::Bitmap(a) => draw_frame(a, t, k, p)?,
            }
        }
        Ok(())
    })
}
