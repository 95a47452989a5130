//! The report's plots: plotters draws the axes, grid, lines and markers into an RGB buffer (no
//! font backend: the build needs no system fonts), and the text (title, axis names, tick labels,
//! legend) is drawn with the tool's own bitmap font (`vitreous_render::font`).
use std::path::Path;

use plotters::prelude::*;
use vitreous::render::font;

/// A marker shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Dot,
    /// A hollow circle.
    Ring,
    /// A cross.
    Cross,
    /// No marker (a line only).
    None,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    /// Its points, in data coordinates.
    pub points: Vec<(f64, f64)>,
    /// Its colour.
    pub color: [u8; 3],
    /// Join the points with a line.
    pub line: bool,
    /// The marker.
    pub marker: Marker,
}

/// A chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// The title.
    pub title: String,
    /// The x axis's name.
    pub x_label: String,
    /// The y axis's name.
    pub y_label: String,
    /// Logarithmic x.
    pub log_x: bool,
    /// Logarithmic y.
    pub log_y: bool,
    /// The series.
    pub series: Vec<Series>,
}

/// Colours that tell series apart.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [23, 190, 207],
    [127, 127, 127],
    [188, 189, 34],
    [227, 119, 194],
];

const W: u32 = 860;
const H: u32 = 540;
const LEFT: u32 = 96;
const RIGHT: u32 = 250;
const TOP: u32 = 44;
const BOTTOM: u32 = 64;

fn axis_value(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

/// The ticks of an axis over `[lo, hi]` (in axis units: log10 for a log axis): positions and labels.
fn ticks(lo: f64, hi: f64, log: bool) -> Vec<(f64, String)> {
    if log {
        let (a, b) = (lo.floor() as i32, hi.ceil() as i32);
        let step = ((b - a) / 8).max(1);
        (a..=b)
            .step_by(step as usize)
            .filter(|&k| k as f64 >= lo - 1e-9 && k as f64 <= hi + 1e-9)
            .map(|k| (k as f64, format!("1E{k}")))
            .collect()
    } else {
        let span = (hi - lo).max(1e-300);
        let raw = span / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(raw);
        let mut out = Vec::new();
        let mut t = (lo / step).ceil() * step;
        while t <= hi + 1e-9 * span {
            // No "-0.0".
            let t0 = if t.abs() < 1e-9 * span { 0.0 } else { t };
            let label = if step >= 1.0 {
                format!("{t0:.0}")
            } else {
                let digits = (-step.log10().floor()) as usize;
                format!("{t0:.digits$}")
            };
            out.push((t, label));
            t += step;
        }
        out
    }
}

/// Draws a chart into a PNG.
pub fn draw(chart: &Chart, path: &Path) -> Result<(), String> {
    // The data's range, in axis units.
    let pts: Vec<(f64, f64)> = chart
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter_map(|&(x, y)| Some((axis_value(x, chart.log_x)?, axis_value(y, chart.log_y)?)))
        .collect();
    if pts.is_empty() {
        return Err(format!("{}: nothing to plot", chart.title));
    }
    let range = |f: fn(&(f64, f64)) -> f64, log: bool| {
        let lo = pts.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let pad = if log { 0.1 } else { 0.05 * (hi - lo).max(1e-12) };
        let (lo, hi) = (lo - pad, hi + pad);
        if hi - lo < 1e-9 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    };
    let (x0, x1) = range(|p| p.0, chart.log_x);
    let (y0, y1) = range(|p| p.1, chart.log_y);
    let mut rgb = vec![255u8; (W * H * 3) as usize];
    let mut coords: Vec<(String, [u8; 3], (i32, i32))> = Vec::new();
    let mut tick_px: Vec<(bool, i32, String)> = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (W, H)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let mut ch = ChartBuilder::on(&root)
            .margin_left(LEFT)
            .margin_right(RIGHT)
            .margin_top(TOP)
            .margin_bottom(BOTTOM)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        let grid = RGBColor(225, 225, 225);
        for (t, label) in ticks(x0, x1, chart.log_x) {
            ch.draw_series(LineSeries::new([(t, y0), (t, y1)], grid))
                .map_err(e)?;
            tick_px.push((true, ch.backend_coord(&(t, y0)).0, label));
        }
        for (t, label) in ticks(y0, y1, chart.log_y) {
            ch.draw_series(LineSeries::new([(x0, t), (x1, t)], grid))
                .map_err(e)?;
            tick_px.push((false, ch.backend_coord(&(x0, t)).1, label));
        }
        let frame = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
        ch.draw_series(LineSeries::new(frame, BLACK)).map_err(e)?;
        for s in &chart.series {
            let c = RGBColor(s.color[0], s.color[1], s.color[2]);
            let p: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter_map(|&(x, y)| Some((axis_value(x, chart.log_x)?, axis_value(y, chart.log_y)?)))
                .collect();
            if s.line {
                ch.draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
                    .map_err(e)?;
            }
            match s.marker {
                Marker::Dot => {
                    ch.draw_series(p.iter().map(|q| Circle::new(*q, 4, c.filled())))
                        .map_err(e)?;
                }
                Marker::Ring => {
                    ch.draw_series(p.iter().map(|q| Circle::new(*q, 5, c.stroke_width(2))))
                        .map_err(e)?;
                }
                Marker::Cross => {
                    ch.draw_series(p.iter().map(|q| Cross::new(*q, 5, c.stroke_width(2))))
                        .map_err(e)?;
                }
                Marker::None => {}
            }
            coords.push((s.name.clone(), s.color, (0, 0)));
        }
        root.present().map_err(|e| e.to_string())?;
    }
    // The text, with the bitmap font.
    let mut rgba: Vec<[u8; 4]> = rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect();
    let ink = [20, 20, 30, 255];
    font::draw_text(&mut rgba, W, LEFT as i64, 12, 2, &chart.title, ink);
    for (is_x, px, label) in &tick_px {
        if *is_x {
            let w = font::text_width(label, 1) as i64;
            font::draw_text(
                &mut rgba,
                W,
                *px as i64 - w / 2,
                (H - BOTTOM + 6) as i64,
                1,
                label,
                ink,
            );
        } else {
            let w = font::text_width(label, 1) as i64;
            font::draw_text(&mut rgba, W, LEFT as i64 - 6 - w, *px as i64 - 3, 1, label, ink);
        }
    }
    let xw = font::text_width(&chart.x_label, 2) as i64;
    let plot_mid = (LEFT + (W - LEFT - RIGHT) / 2) as i64;
    font::draw_text(
        &mut rgba,
        W,
        plot_mid - xw / 2,
        (H - BOTTOM + 26) as i64,
        2,
        &chart.x_label,
        ink,
    );
    font::draw_text(&mut rgba, W, 8, (TOP - 16) as i64, 1, &chart.y_label, ink);
    // The legend.
    let lx = (W - RIGHT + 16) as i64;
    for (k, (name, color, _)) in coords.iter().enumerate() {
        let y = TOP as i64 + 8 + 16 * k as i64;
        for dy in 0..8 {
            for dx in 0..14 {
                let (px, py) = (lx + dx, y + dy);
                if px < W as i64 && py < H as i64 {
                    rgba[(py * W as i64 + px) as usize] = [color[0], color[1], color[2], 255];
                }
            }
        }
        font::draw_text(&mut rgba, W, lx + 20, y, 1, name, ink);
    }
    let bytes: Vec<u8> = rgba.into_iter().flatten().collect();
    image::save_buffer(path, &bytes, W, H, image::ColorType::Rgba8)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// The points of `pts` (minimising both coordinates) that no other point beats in both.
pub fn pareto(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|q| q.0.is_finite() && q.1.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for q in p {
        if out.last().is_none_or(|l| q.1 < l.1) {
            out.push(q);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pareto_front_keeps_what_nothing_beats() {
        let f = pareto(&[(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.5, 3.0)]);
        assert_eq!(f, vec![(1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]);
    }

    #[test]
    fn log_ticks_are_decades_and_linear_ticks_round() {
        let t = ticks(-3.2, 1.1, true);
        assert_eq!(t.first().unwrap().1, "1E-3");
        assert_eq!(t.last().unwrap().1, "1E1");
        let l = ticks(0.0, 1.0, false);
        // Round steps, printed without rounding noise (0.6, not 0.6000000000000001).
        assert!(
            l.iter().any(|x| x.1 == "0.6") && l.iter().all(|x| x.1.len() <= 3),
            "{l:?}"
        );
    }

    #[test]
    fn a_chart_is_drawn() {
        let dir = std::env::temp_dir().join("vitreous-plot-test");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.png");
        let chart = Chart {
            title: "TEST".into(),
            x_label: "MS".into(),
            y_label: "FLIP".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                name: "A".into(),
                points: vec![(1.0, 0.1), (10.0, 0.01)],
                color: PALETTE[0],
                line: true,
                marker: Marker::Dot,
            }],
        };
        draw(&chart, &path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (W, H));
        // Something of the series' colour was drawn.
        assert!(img.pixels().any(|p| p.0 == PALETTE[0]));
    }
}
