//! Drawing shared by the report's plots ([`crate::report::plot`]) and the replays' pictures
//! ([`crate::replay::render`]): the embedded font, a picture drawn once on both backends (SVG
//! text and an RGB buffer encoded as PNG), the colours of success and failure, and the field
//! sketch (the goal's outline, a partition's cells as rectangles, the robot's start) both draw.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::config::Scenario;
use crate::geometry::Rect;
use crate::partition::{Cell, CellRegion, Partition};

/// DejaVu Sans (Bitstream Vera license, `assets/fonts/DejaVuSans.LICENSE`).
pub(crate) const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
/// The family name the plots ask for.
pub(crate) const FAMILY: &str = "sans-serif";

/// The colour of a success (a goal) in every picture.
pub(crate) const SUCCESS: RGBColor = RGBColor(214, 39, 40);
/// The colour of a failure (a fall, or any miss on an outcome map) in every picture.
pub(crate) const FAILURE: RGBColor = RGBColor(31, 119, 180);

/// One plot in both formats.
pub struct Plot {
    /// File stem under `plots/`.
    pub name: String,
    /// The SVG document.
    pub svg: String,
    /// The PNG file.
    pub png: Vec<u8>,
    /// Width and height, pixels.
    pub size: (u32, u32),
}

/// What a drawing function returns: nothing, or why it failed.
pub(crate) type Drawn = Result<(), String>;

/// Makes the embedded font the one [`FAMILY`] names (once per process).
pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded font parses"));
    });
}

/// Draws with `draw` on both backends (SVG, then an RGB buffer encoded as PNG).
pub(crate) fn render(
    name: String,
    size: (u32, u32),
    draw: &dyn Fn(Area<'_, '_>) -> Drawn,
) -> Result<Plot, String> {
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(Area::Svg(&area))?;
        area.present().map_err(|e| e.to_string())?;
    }
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(Area::Bitmap(&area))?;
        area.present().map_err(|e| e.to_string())?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&rgb).map_err(|e| e.to_string())?;
    }
    Ok(Plot {
        name,
        svg,
        png: png_bytes,
        size,
    })
}

/// The drawing area of either backend.
#[derive(Clone, Copy)]
pub(crate) enum Area<'r, 'b> {
    Svg(&'r DrawingArea<SVGBackend<'b>, Shift>),
    Bitmap(&'r DrawingArea<BitMapBackend<'b>, Shift>),
}

/// A drawing error as text.
pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The goal as a path: post, back of the net, back of the net, post.
pub(crate) fn goal_outline(s: &Scenario) -> Vec<(f64, f64)> {
    let g = &s.spec().field.goal;
    let (cx, cy, f) = (g.x_m.get(), g.y_m.get(), g.facing_deg.get().to_radians());
    let (w, d) = (g.mouth_width_m.get() / 2.0, g.depth_m.get());
    // Along the mouth (perpendicular to the facing) and into the net (against the facing).
    let (mx, my) = (-f.sin(), f.cos());
    let (nx, ny) = (-f.cos(), -f.sin());
    let post = |sign: f64| (cx + sign * w * mx, cy + sign * w * my);
    let (a, b) = (post(1.0), post(-1.0));
    vec![
        a,
        (a.0 + d * nx, a.1 + d * ny),
        (b.0 + d * nx, b.1 + d * ny),
        b,
    ]
}

/// The cells of `part` as rectangles clipped to `field`, the rest cell of a rectangle partition
/// (which is `field` itself) first, so that the rectangles drawn after it lie on top.
pub(crate) fn cell_rects(part: &Partition, field: Rect) -> Vec<(&Cell, Rect)> {
    let mut out: Vec<(&Cell, Rect)> = part
        .cells()
        .iter()
        .filter_map(|c| match &c.region {
            CellRegion::Rect(r) => r.intersect(&field).map(|r| (c, r)),
            CellRegion::Rest(_) => Some((c, field)),
        })
        .collect();
    out.sort_by_key(|(c, _)| !matches!(c.region, CellRegion::Rest(_)));
    out
}

/// The robot's start position in `s`.
pub(crate) fn start_of(s: &Scenario) -> (f64, f64) {
    let r = &s.spec().robot;
    (r.x_m.get(), r.y_m.get())
}
