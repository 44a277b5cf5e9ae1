//! A small, generic figure API for the report: x-y line/marker plots (linear or log axes) and
//! triangle-mesh field plots (single or several panels side by side), written as RGB PNGs.
//!
//! Output is deterministic: the font (DejaVu Sans) is embedded in the binary and rendered by
//! `ab_glyph`, no system fonts or timestamps are involved, tick positions and labels are computed
//! here, so the same input gives byte-identical PNGs run to run. Files are written to a temporary
//! file in the target directory and renamed into place.
//!
//! Readability in greyscale: series get distinct colours (with different luminance), and
//! [`SeriesStyle::Markers`] / [`SeriesStyle::LineMarkers`] series get distinct marker shapes,
//! [`SeriesStyle::Dashed`] series distinct dash patterns (by series index). Plain
//! [`SeriesStyle::Line`] series differ by colour only: use `LineMarkers` or `Dashed` when several
//! curves must be told apart in print.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, FontTransform};

use super::format::{create_parent_dir, format_sig, round_sig, temp_path_for};

/// The embedded font (DejaVu Sans, freely redistributable).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_OK: OnceLock<bool> = OnceLock::new();
const FONT: &str = "sans-serif";

/// Size of an x-y figure in pixels.
const FIG_SIZE: (u32, u32) = (1000, 700);
/// Size of a single mesh plot in pixels.
const MESH_SIZE: (u32, u32) = (1000, 700);
/// Width of a multi-panel mesh figure and its maximal height.
const PANELS_WIDTH: u32 = 1400;
const PANELS_MAX_HEIGHT: u32 = 900;
/// Width of the colour-bar strip of mesh plots.
const COLORBAR_WIDTH: u32 = 175;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Solid line through the points.
    Line,
    /// Dashed line through the points (the dash pattern differs by series index).
    Dashed,
    /// Markers only (the marker shape differs by series index).
    Markers,
    /// Solid line with markers (the marker shape differs by series index).
    LineMarkers,
}

/// One data series of an x-y figure. Points with a NaN/infinite coordinate (or a non-positive one
/// on a log axis) are skipped and break the line.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: SeriesStyle,
}

/// An x-y figure. Axis labels should contain units (e.g. `"h [mm]"`).
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

/// A triangle mesh with one value per triangle, drawn as filled triangles coloured by value
/// (viridis colour map over the range of the nonzero finite values; a value of exactly 0 is drawn
/// light grey, "elastic"; NaN/infinite values are drawn white).
#[derive(Debug, Clone)]
pub struct MeshPlot {
    pub title: String,
    pub nodes: Vec<[f64; 2]>,
    pub triangles: Vec<[usize; 3]>,
    /// One value per triangle.
    pub value: Vec<f64>,
    /// Label of the colour bar, with units.
    pub value_label: String,
    pub x_label: String,
    pub y_label: String,
    /// Colours by the logarithm of the value (for values that span decades, such as plastic
    /// multipliers near a singularity); the values must then be positive or 0.
    pub log_scale: bool,
}

/// Errors of figure drawing; every message names the output file.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("figure {}: nothing to plot: {reason}", .path.display())]
    NoData { path: PathBuf, reason: String },
    #[error("figure {}: invalid input: {reason}", .path.display())]
    InvalidInput { path: PathBuf, reason: String },
    #[error("figure {}: the embedded font could not be registered", .path.display())]
    Font { path: PathBuf },
    #[error("figure {}: drawing failed: {reason}", .path.display())]
    Draw { path: PathBuf, reason: String },
    #[error("figure {}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DResult = Result<(), String>;

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

fn anchored(size: u32, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size).pos(Pos::new(h, v))
}

fn text_width(area: &Area, text: &str, size: u32) -> u32 {
    area.estimate_text_size(text, &font(size))
        .map(|(w, _)| w)
        .unwrap_or(text.chars().count() as u32 * size * 6 / 10)
}

/// Register the embedded font once; false if that failed.
fn ensure_font() -> bool {
    *FONT_OK.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
}

/// Draw into a temporary PNG next to `path`, then rename it into place.
fn render_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), FigureError>
where
    F: FnOnce(&Area) -> DResult,
{
    if !ensure_font() {
        return Err(FigureError::Font {
            path: path.to_path_buf(),
        });
    }
    let io_err = |source| FigureError::Io {
        path: path.to_path_buf(),
        source,
    };
    create_parent_dir(path).map_err(io_err)?;
    let tmp = temp_path_for(path, ".png");
    let drawn = (|| -> DResult {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        draw(&root)?;
        root.present().map_err(de)
    })();
    if let Err(reason) = drawn {
        let _ = std::fs::remove_file(&tmp);
        return Err(FigureError::Draw {
            path: path.to_path_buf(),
            reason,
        });
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(e)
    })
}

// ---------------------------------------------------------------------------------------------
// Axes and ticks
// ---------------------------------------------------------------------------------------------

/// A linear axis in plotting coordinates (log10 of the data for log axes) with precomputed ticks.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    /// Major ticks: position and label.
    ticks: Vec<(f64, String)>,
    /// Minor grid positions (log axes).
    minor: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = ((value - self.lo) / (self.hi - self.lo)).clamp(-4.0, 5.0);
        let t = if t.is_finite() { t } else { 0.0 };
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.iter().map(|t| t.0).collect()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl Axis {
    fn plain(lo: f64, hi: f64) -> Self {
        Axis {
            lo,
            hi,
            ticks: Vec::new(),
            minor: Vec::new(),
        }
    }

    fn label(&self, v: f64) -> String {
        self.ticks
            .iter()
            .find(|t| t.0 == v)
            .map(|t| t.1.clone())
            .unwrap_or_else(|| format_sig(v, 3))
    }

    fn max_label_width(&self, area: &Area, size: u32) -> u32 {
        self.ticks
            .iter()
            .map(|t| text_width(area, &t.1, size))
            .max()
            .unwrap_or(0)
    }
}

/// Data range with a small margin; a zero-width range is widened.
fn padded_range(min: f64, max: f64, margin: f64) -> (f64, f64) {
    let scale = min.abs().max(max.abs());
    let span = max - min;
    if span <= scale * 1e-12 || span.is_nan() {
        let half = if scale > 0.0 { scale * 0.1 } else { 1.0 };
        let mid = 0.5 * (min + max);
        return (mid - half, mid + half);
    }
    (min - margin * span, max + margin * span)
}

/// A "nice" step (1, 2, 2.5 or 5 times a power of ten) for about `target` intervals over `span`.
fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let m = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 2.5 {
        2.5
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Multiples of a nice step inside `[lo, hi]`.
fn linear_tick_values(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    if !(step.is_finite() && step > 0.0) {
        return (vec![lo, hi], hi - lo);
    }
    let k0 = (lo / step).ceil();
    let k1 = (hi / step).floor();
    if !(k0.is_finite() && k1.is_finite()) || k1 - k0 > 1000.0 {
        return (vec![lo, hi], hi - lo);
    }
    let values = (k0 as i64..=k1 as i64)
        .map(|k| {
            let v = round_sig(k as f64 * step, 12);
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (values, step)
}

/// Labels for equally spaced ticks with the given step: same number of decimals for all, or
/// scientific notation with a common mantissa precision for very large/small numbers.
fn linear_labels(values: &[f64], step: f64) -> Vec<String> {
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Decimals needed to write the step exactly.
    let step_exp = step.abs().log10().floor() as i32;
    let mut decimals = (-step_exp).max(0);
    let scaled = step / 10f64.powi(step_exp);
    if (scaled * 10.0 - (scaled * 10.0).round()).abs() < 1e-6
        && (scaled - scaled.round()).abs() > 1e-6
    {
        decimals += 1; // e.g. step 2.5 or 0.25
    }
    let use_sci = max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3);
    values
        .iter()
        .map(|&v| {
            if v == 0.0 && use_sci {
                "0".to_string()
            } else if use_sci {
                let exp = max_abs.log10().floor() as i32;
                let mant_decimals = (exp - step_exp + i32::from(decimals > (-step_exp).max(0)))
                    .clamp(0, 12) as usize;
                format!("{:.*e}", mant_decimals, v)
            } else {
                format!("{:.*}", decimals as usize, v)
            }
        })
        .collect()
}

fn linear_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let (values, step) = linear_tick_values(lo, hi, target);
    let labels = linear_labels(&values, step);
    Axis {
        lo,
        hi,
        ticks: values.into_iter().zip(labels).collect(),
        minor: Vec::new(),
    }
}

fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// A log axis over `[lo, hi]` in log10 units.
fn log_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let target = target.max(2);
    let e0 = lo.ceil() as i32;
    let e1 = hi.floor() as i32;
    let inside = |v: f64| v >= lo - 1e-12 && v <= hi + 1e-12;
    let n_dec = e1 - e0 + 1;
    if n_dec >= 2 {
        let stride = ((n_dec as usize).div_ceil(target)).max(1) as i32;
        let mut ticks = Vec::new();
        let mut minor = Vec::new();
        for e in e0..=e1 {
            if e.rem_euclid(stride) == 0 {
                ticks.push((f64::from(e), format!("10{}", superscript(e))));
            } else {
                minor.push(f64::from(e));
            }
        }
        if stride == 1 {
            for e in (lo.floor() as i32)..=e1 {
                for m in 2..=9 {
                    let v = f64::from(e) + f64::from(m).log10();
                    if inside(v) {
                        minor.push(v);
                    }
                }
            }
        }
        return Axis {
            lo,
            hi,
            ticks,
            minor,
        };
    }
    // Less than two decades: 1-2-5 or 1..9 mantissas, or linear ticks of the values.
    for mantissas in [
        &[1.0, 2.0, 5.0][..],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0][..],
    ] {
        let mut values = Vec::new();
        for e in (lo.floor() as i32)..=(hi.ceil() as i32) {
            for &m in mantissas {
                let v = round_sig(m * 10f64.powi(e), 12);
                if inside(v.log10()) {
                    values.push(v);
                }
            }
        }
        if values.len() >= 3 && values.len() <= target + 1 {
            let mut minor = Vec::new();
            for e in (lo.floor() as i32)..=(hi.ceil() as i32) {
                for m in 1..=9 {
                    let v = round_sig(f64::from(m) * 10f64.powi(e), 12);
                    if inside(v.log10()) && !values.contains(&v) {
                        minor.push(v.log10());
                    }
                }
            }
            return Axis {
                lo,
                hi,
                ticks: values
                    .into_iter()
                    .map(|v| (v.log10(), format_sig(v, 3)))
                    .collect(),
                minor,
            };
        }
    }
    let (vlo, vhi) = (10f64.powf(lo), 10f64.powf(hi));
    let (values, step) = linear_tick_values(vlo, vhi, target.min(6));
    let values: Vec<f64> = values.into_iter().filter(|v| *v > 0.0).collect();
    let labels = linear_labels(&values, step);
    Axis {
        lo,
        hi,
        ticks: values.iter().map(|v| v.log10()).zip(labels).collect(),
        minor: Vec::new(),
    }
}

/// An axis over plotting-coordinate range `[lo, hi]` whose tick labels fit in `length` pixels.
fn fitted_axis(area: &Area, lo: f64, hi: f64, log: bool, length: u32, horizontal: bool) -> Axis {
    let make = |target| {
        if log {
            log_axis(lo, hi, target)
        } else {
            linear_axis(lo, hi, target)
        }
    };
    let max_target = if horizontal {
        (length / 55).clamp(3, 10)
    } else {
        (length / 45).clamp(2, 10)
    } as usize;
    let mut target = max_target;
    loop {
        let axis = make(target);
        let n = axis.ticks.len() as u32;
        let fits = if horizontal {
            let total: u32 = axis
                .ticks
                .iter()
                .map(|t| text_width(area, &t.1, LABEL_SIZE) + 24)
                .sum();
            total <= length * 9 / 10
        } else {
            n * (LABEL_SIZE + 12) <= length
        };
        if fits || target <= 2 {
            return axis;
        }
        target -= 1;
    }
}

const TITLE_SIZE: u32 = 26;
const PANEL_TITLE_SIZE: u32 = 22;
const DESC_SIZE: u32 = 21;
const LABEL_SIZE: u32 = 17;
const LEGEND_SIZE: u32 = 17;

// ---------------------------------------------------------------------------------------------
// Styles: colours, markers, dashes
// ---------------------------------------------------------------------------------------------

/// Okabe-Ito based palette, ordered so that neighbours differ in luminance.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// (dash, gap) in pixels.
const DASHES: [(u32, u32); 4] = [(14, 7), (5, 5), (22, 6), (9, 9)];

#[derive(Debug, Clone, Copy)]
enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    CircleOpen,
    SquareOpen,
    Cross,
}

const MARKERS: [Marker; 8] = [
    Marker::Circle,
    Marker::Square,
    Marker::TriangleUp,
    Marker::Diamond,
    Marker::TriangleDown,
    Marker::CircleOpen,
    Marker::SquareOpen,
    Marker::Cross,
];

fn draw_marker(area: &Area, (x, y): (i32, i32), marker: Marker, color: RGBColor) -> DResult {
    let fill = color.filled();
    let stroke = color.stroke_width(2);
    let r = 5;
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), r, fill)),
        Marker::CircleOpen => area.draw(&Circle::new((x, y), r, stroke)),
        Marker::Square => area.draw(&Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], fill)),
        Marker::SquareOpen => area.draw(&Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], stroke)),
        Marker::TriangleUp => area.draw(&Polygon::new(
            vec![(x, y - 6), (x + 6, y + 4), (x - 6, y + 4)],
            fill,
        )),
        Marker::TriangleDown => area.draw(&Polygon::new(
            vec![(x, y + 6), (x + 6, y - 4), (x - 6, y - 4)],
            fill,
        )),
        Marker::Diamond => area.draw(&Polygon::new(
            vec![(x, y - 6), (x + 6, y), (x, y + 6), (x - 6, y)],
            fill,
        )),
        Marker::Cross => area
            .draw(&PathElement::new(
                vec![(x - 5, y - 5), (x + 5, y + 5)],
                stroke,
            ))
            .and_then(|_| {
                area.draw(&PathElement::new(
                    vec![(x - 5, y + 5), (x + 5, y - 5)],
                    stroke,
                ))
            }),
    }
    .map_err(de)
}

fn draw_polyline(area: &Area, pts: &[(i32, i32)], style: SeriesStyle, idx: usize) -> DResult {
    if pts.len() < 2 {
        return Ok(());
    }
    let color = PALETTE[idx % PALETTE.len()];
    let stroke = color.stroke_width(2);
    match style {
        SeriesStyle::Line | SeriesStyle::LineMarkers => area
            .draw(&PathElement::new(pts.to_vec(), stroke))
            .map_err(de),
        SeriesStyle::Dashed => {
            let (dash, gap) = DASHES[idx % DASHES.len()];
            area.draw(&DashedPathElement::new(
                pts.iter().copied(),
                dash,
                gap,
                stroke,
            ))
            .map_err(de)
        }
        SeriesStyle::Markers => Ok(()),
    }
}

// ---------------------------------------------------------------------------------------------
// x-y figures
// ---------------------------------------------------------------------------------------------

/// Plotting coordinate of a data value, or None when it cannot be shown.
fn to_plot(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        None
    } else if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Split a series into drawable segments of plotting coordinates.
fn segments(points: &[(f64, f64)], log_x: bool, log_y: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in points {
        match (to_plot(x, log_x), to_plot(y, log_y)) {
            (Some(px), Some(py)) => current.push((px, py)),
            _ => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Draw an x-y figure to a PNG file at `path` (parent directories are created).
///
/// Errors when no series has a plottable point (NaN/infinite points, and non-positive ones on
/// log axes, are skipped).
pub fn draw_png(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    let segs: Vec<Vec<Vec<(f64, f64)>>> = fig
        .series
        .iter()
        .map(|s| segments(&s.points, fig.log_x, fig.log_y))
        .collect();
    let all = || segs.iter().flatten().flatten();
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all() {
        xmin = xmin.min(x);
        xmax = xmax.max(x);
        ymin = ymin.min(y);
        ymax = ymax.max(y);
    }
    if all().next().is_none() {
        let reason = if fig.series.is_empty() {
            "the figure has no series".to_string()
        } else if fig.log_x || fig.log_y {
            "no finite point (positive on log axes) in any series".to_string()
        } else {
            "no finite point in any series".to_string()
        };
        return Err(FigureError::NoData {
            path: path.to_path_buf(),
            reason,
        });
    }
    let margin = 0.05;
    let (x0, x1) = padded_range(xmin, xmax, margin);
    let (y0, y1) = padded_range(ymin, ymax, margin);
    let (x0, x1) = if fig.log_x && xmin == xmax {
        (xmin - 0.5, xmax + 0.5)
    } else {
        (x0, x1)
    };
    let (y0, y1) = if fig.log_y && ymin == ymax {
        (ymin - 0.5, ymax + 0.5)
    } else {
        (y0, y1)
    };

    render_png(path, FIG_SIZE, |root| {
        let (title_area, body) = root.split_vertically(50);
        title_area
            .draw_text(
                &fig.title,
                &anchored(TITLE_SIZE, HPos::Center, VPos::Center),
                (FIG_SIZE.0 as i32 / 2, 28),
            )
            .map_err(de)?;

        let build = |xa: Axis, ya: Axis, y_area: u32, below: i32| {
            ChartBuilder::on(&body)
                .margin_top(10)
                .margin_bottom(10 + below.max(0) as u32)
                .margin_left(10)
                .margin_right(35)
                .x_label_area_size(X_LABEL_AREA as u32)
                .y_label_area_size(y_area)
                .build_cartesian_2d(xa, ya)
                .map_err(de)
        };
        // Layout: the width of the y tick labels decides the plot width.
        let mut y_area = 80;
        let mut dims = (0, 0);
        let mut y_axis = Axis::plain(y0, y1);
        for _ in 0..3 {
            let probe = build(Axis::plain(x0, x1), Axis::plain(y0, y1), y_area, 0)?;
            dims = probe.plotting_area().dim_in_pixel();
            y_axis = fitted_axis(&body, y0, y1, fig.log_y, dims.1, false);
            let need = y_axis.max_label_width(&body, LABEL_SIZE) + 50;
            if need <= y_area {
                break;
            }
            y_area = need;
        }
        let x_axis = fitted_axis(&body, x0, x1, fig.log_x, dims.0, true);
        // If the legend covers data in every corner, the y range grows at the top by the
        // legend's height (once), so that a top corner is free. A legend taller than
        // LEGEND_GROW_MAX of the plot would squeeze the data into the rest: it goes below the
        // plot instead, in columns, if that box is at most LEGEND_BELOW_MAX high (else the y
        // range grows, up to a legend of 0.6 of the plot).
        let mut grown = false;
        let mut below = None;
        let (mut chart, y_axis, pixel_segs, place) = loop {
            let below_h = below
                .as_ref()
                .map_or(0, |b: &LegendPlace| b.h + LEGEND_INSET);
            let chart = build(x_axis.clone(), y_axis.clone(), y_area, below_h)?;
            let (px, py) = chart.plotting_area().get_pixel_range();
            // Series in pixel coordinates (root area has no offset).
            let pixel_segs: Vec<Vec<Vec<(i32, i32)>>> = segs
                .iter()
                .map(|s| {
                    s.iter()
                        .map(|seg| seg.iter().map(|p| chart.backend_coord(p)).collect())
                        .collect()
                })
                .collect();
            if let Some(b) = below.take() {
                // Centred under the plot, below the x axis' labels.
                let place = LegendPlace {
                    x: px.start + ((px.end - px.start) - b.w).max(0) / 2,
                    y: py.end + X_LABEL_AREA + LEGEND_INSET / 2,
                    ..b
                };
                break (chart, y_axis, pixel_segs, Some(place));
            }
            let place = legend_place(root, &fig.series, &pixel_segs, (px.clone(), py.clone()));
            let share = place.as_ref().map_or(1.0, |p| {
                f64::from(p.h + 2 * LEGEND_INSET) / f64::from((py.end - py.start).max(1))
            });
            if !grown && place.as_ref().is_some_and(|p| p.covered > 0) {
                if share >= LEGEND_GROW_MAX {
                    below = legend_below(root, &fig.series, px.end - px.start)
                        .filter(|b| b.h <= LEGEND_BELOW_MAX);
                    if let Some(b) = &below {
                        // The ticks for the plot's new height.
                        let h = dims.1.saturating_sub((b.h + LEGEND_INSET) as u32);
                        y_axis = fitted_axis(&body, y0, y1, fig.log_y, h, false);
                        continue;
                    }
                }
                if share < 0.6 {
                    grown = true;
                    let y_top = y1 + (y1 - y0) * share / (1.0 - share);
                    y_axis = fitted_axis(&body, y0, y_top, fig.log_y, dims.1, false);
                    continue;
                }
            }
            break (chart, y_axis, pixel_segs, place);
        };
        let (xa, ya) = (x_axis, y_axis);
        let xfmt = |v: &f64| xa.label(*v);
        let yfmt = |v: &f64| ya.label(*v);
        chart
            .configure_mesh()
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(238, 238, 238))
            .axis_style(BLACK)
            .set_all_tick_mark_size(6)
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style(font(LABEL_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .draw()
            .map_err(de)?;

        let (px, py) = chart.plotting_area().get_pixel_range();
        root.draw(&Rectangle::new(
            [(px.start, py.start), (px.end - 1, py.end - 1)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;

        for (i, (series, psegs)) in fig.series.iter().zip(&pixel_segs).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let marker = MARKERS[i % MARKERS.len()];
            let n_points: usize = psegs.iter().map(Vec::len).sum();
            for seg in psegs {
                draw_polyline(root, seg, series.style, i)?;
            }
            let every = match series.style {
                SeriesStyle::Markers => Some(1),
                SeriesStyle::LineMarkers => Some(n_points.div_ceil(40).max(1)),
                _ => None,
            };
            let mut k = 0;
            for seg in psegs {
                for &p in seg {
                    let show = match every {
                        Some(e) => k % e == 0,
                        // A lone point of a line series would be invisible: mark it.
                        None => seg.len() == 1,
                    };
                    if show {
                        draw_marker(root, p, marker, color)?;
                    }
                    k += 1;
                }
            }
        }
        match &place {
            Some(place) => draw_legend(root, &fig.series, place),
            None => Ok(()),
        }
    })
}

/// Where the legend goes: its box (x, y, width, height, pixels) and how many data samples (line
/// pixels sampled every few pixels) lie under it.
struct LegendPlace {
    x: i32,
    y: i32,
    w: i32,
    h: i32,
    covered: usize,
    /// Entries per column (all of them in one column inside the plot).
    rows: usize,
    /// Width of a column.
    col_w: i32,
}

/// Height of the x axis' tick labels and description under the plot (pixels).
const X_LABEL_AREA: i32 = 65;

/// Largest share of the plot height a legend may take by growing the y range (see
/// [`draw_png`]): a taller one goes below the plot.
const LEGEND_GROW_MAX: f64 = 0.3;

/// Tallest legend box placed below the plot (pixels: six rows, a quarter of the figure).
const LEGEND_BELOW_MAX: i32 = 175;

/// Legend rows, line samples, box padding and the box's inset from the plot frame (pixels).
const LEGEND_ROW: i32 = 26;
const LEGEND_SAMPLE: i32 = 44;
const LEGEND_PAD: i32 = 10;
const LEGEND_INSET: i32 = 12;

/// The legend box in the plot corner with the least data under it; None without labelled
/// series.
fn legend_place(
    root: &Area,
    series: &[Series],
    pixel_segs: &[Vec<Vec<(i32, i32)>>],
    (px, py): (Range<i32>, Range<i32>),
) -> Option<LegendPlace> {
    let labels = legend_labels(series)?;
    let box_w = legend_column_width(root, &labels).min(px.end - px.start - 20);
    let box_h = legend_height(labels.len());
    let inset = LEGEND_INSET;
    let candidates = [
        (px.end - inset - box_w, py.start + inset),
        (px.start + inset, py.start + inset),
        (px.end - inset - box_w, py.end - inset - box_h),
        (px.start + inset, py.end - inset - box_h),
    ];
    // Count data pixels (lines sampled every few pixels) under each candidate box.
    let mut samples = Vec::new();
    for (s, psegs) in series.iter().zip(pixel_segs) {
        for seg in psegs {
            samples.extend(seg.iter().copied());
            if s.style != SeriesStyle::Markers {
                for w in seg.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    let len = f64::from((b.0 - a.0).abs().max((b.1 - a.1).abs()));
                    let n = (len / 4.0).ceil().min(2000.0) as i32;
                    for k in 1..n {
                        let t = f64::from(k) / f64::from(n);
                        samples.push((
                            a.0 + (t * f64::from(b.0 - a.0)).round() as i32,
                            a.1 + (t * f64::from(b.1 - a.1)).round() as i32,
                        ));
                    }
                }
            }
        }
    }
    let covered = |&(cx, cy): &(i32, i32)| {
        samples
            .iter()
            .filter(|p| {
                p.0 >= cx - 6 && p.0 <= cx + box_w + 6 && p.1 >= cy - 6 && p.1 <= cy + box_h + 6
            })
            .count()
    };
    let (x, y) = candidates
        .iter()
        .copied()
        .min_by_key(covered)
        .unwrap_or(candidates[0]);
    Some(LegendPlace {
        x,
        y,
        w: box_w,
        h: box_h,
        covered: covered(&(x, y)),
        rows: labels.len(),
        col_w: box_w,
    })
}

/// The labels of the labelled series, None if there are none (no legend).
fn legend_labels(series: &[Series]) -> Option<Vec<&str>> {
    let labels: Vec<&str> = series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| s.label.as_str())
        .collect();
    (!labels.is_empty()).then_some(labels)
}

/// Width of a legend column: sample, gap and the widest label, padded.
fn legend_column_width(root: &Area, labels: &[&str]) -> i32 {
    let max_w = labels
        .iter()
        .map(|l| text_width(root, l, LEGEND_SIZE))
        .max()
        .unwrap_or(0) as i32;
    LEGEND_PAD + LEGEND_SAMPLE + 10 + max_w + LEGEND_PAD
}

/// Height of a legend box of `rows` entries.
fn legend_height(rows: usize) -> i32 {
    LEGEND_PAD + LEGEND_ROW * rows as i32 + LEGEND_PAD / 2
}

/// The legend as a box under the plot, in as many columns (at most 3) as fit its width
/// `plot_w`; its position is set once the plot is laid out. None without labelled series or
/// when one column is wider than the plot.
fn legend_below(root: &Area, series: &[Series], plot_w: i32) -> Option<LegendPlace> {
    let labels = legend_labels(series)?;
    let col_w = legend_column_width(root, &labels);
    if col_w > plot_w {
        return None;
    }
    let cols = (plot_w / col_w).clamp(1, 3) as usize;
    let rows = labels.len().div_ceil(cols);
    let cols = labels.len().div_ceil(rows);
    Some(LegendPlace {
        x: 0,
        y: 0,
        w: col_w * cols as i32,
        h: legend_height(rows),
        covered: 0,
        rows,
        col_w,
    })
}

/// Draws the legend box at `place`.
fn draw_legend(root: &Area, series: &[Series], place: &LegendPlace) -> DResult {
    let entries: Vec<(usize, &Series)> = series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .collect();
    let (bx, by, box_w, box_h) = (place.x, place.y, place.w, place.h);
    let (row_h, sample_w, pad) = (LEGEND_ROW, LEGEND_SAMPLE, LEGEND_PAD);

    root.draw(&Rectangle::new(
        [(bx, by), (bx + box_w, by + box_h)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(de)?;
    root.draw(&Rectangle::new(
        [(bx, by), (bx + box_w, by + box_h)],
        RGBColor(90, 90, 90).stroke_width(1),
    ))
    .map_err(de)?;
    for (k, (i, s)) in entries.iter().enumerate() {
        let (row, col) = ((k % place.rows) as i32, (k / place.rows) as i32);
        let cy = by + pad + row_h * row + row_h / 2 - 2;
        let x0 = bx + col * place.col_w + pad;
        let x1 = x0 + sample_w;
        draw_polyline(root, &[(x0, cy), (x1, cy)], s.style, *i)?;
        let show_marker = matches!(s.style, SeriesStyle::Markers | SeriesStyle::LineMarkers);
        if show_marker {
            draw_marker(
                root,
                ((x0 + x1) / 2, cy),
                MARKERS[i % MARKERS.len()],
                PALETTE[i % PALETTE.len()],
            )?;
        }
        root.draw_text(
            &s.label,
            &anchored(LEGEND_SIZE, HPos::Left, VPos::Center),
            (x1 + 10, cy),
        )
        .map_err(de)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Mesh plots
// ---------------------------------------------------------------------------------------------

/// Viridis, sampled at t = 0, 0.1, ..., 1.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];
/// Colour of value 0 ("elastic").
const ZERO_COLOR: RGBColor = RGBColor(232, 232, 232);
/// Fraction of viridis used, keeping its brightest yellow apart from the grey of zero.
const CMAP_TOP: f64 = 0.92;

fn colormap(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    } * CMAP_TOP;
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Value range of nonzero finite values, if any, and whether colours follow their logarithm.
#[derive(Debug, Clone, Copy)]
struct ValueRange {
    min: f64,
    max: f64,
    log: bool,
}

impl ValueRange {
    /// Position of v in the colour map, 0 at min and 1 at max (linear or logarithmic).
    fn position(&self, v: f64) -> f64 {
        if self.max <= self.min {
            0.5
        } else if self.log {
            (v / self.min).ln() / (self.max / self.min).ln()
        } else {
            (v - self.min) / (self.max - self.min)
        }
    }

    fn color(&self, v: f64) -> RGBColor {
        if v == 0.0 {
            ZERO_COLOR
        } else if !v.is_finite() {
            WHITE
        } else {
            colormap(self.position(v))
        }
    }
}

/// Checked mesh data: bounding box and range of the values.
struct MeshInfo {
    bbox: [f64; 4],
    range: Option<ValueRange>,
    has_zero: bool,
}

fn check_mesh(plot: &MeshPlot, path: &Path, which: &str) -> Result<MeshInfo, FigureError> {
    let invalid = |reason: String| FigureError::InvalidInput {
        path: path.to_path_buf(),
        reason: format!("{which}{reason}"),
    };
    if plot.value.len() != plot.triangles.len() {
        return Err(invalid(format!(
            "{} values for {} triangles",
            plot.value.len(),
            plot.triangles.len()
        )));
    }
    let n = plot.nodes.len();
    if let Some((k, t)) = plot
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i >= n))
    {
        return Err(invalid(format!(
            "triangle {k} = {t:?} refers to a node beyond the {n} nodes"
        )));
    }
    let mut bbox = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut range: Option<ValueRange> = None;
    let mut has_zero = false;
    let mut any = false;
    for (t, &v) in plot.triangles.iter().zip(&plot.value) {
        let pts = t.map(|i| plot.nodes[i]);
        if pts.iter().flatten().any(|c| !c.is_finite()) {
            continue;
        }
        any = true;
        for p in pts {
            bbox[0] = bbox[0].min(p[0]);
            bbox[1] = bbox[1].max(p[0]);
            bbox[2] = bbox[2].min(p[1]);
            bbox[3] = bbox[3].max(p[1]);
        }
        if v == 0.0 {
            has_zero = true;
        } else if v.is_finite() {
            if plot.log_scale && v < 0.0 {
                return Err(invalid(format!(
                    "value {v} on a logarithmic colour scale (needs values > 0, or 0 for elastic)"
                )));
            }
            range = Some(match range {
                None => ValueRange {
                    min: v,
                    max: v,
                    log: plot.log_scale,
                },
                Some(r) => ValueRange {
                    min: r.min.min(v),
                    max: r.max.max(v),
                    ..r
                },
            });
        }
    }
    if !any {
        return Err(FigureError::NoData {
            path: path.to_path_buf(),
            reason: format!("{which}no triangle with finite node coordinates"),
        });
    }
    Ok(MeshInfo {
        bbox,
        range,
        has_zero,
    })
}

/// Equal-aspect plotting ranges for a bounding box in a plot of `w` x `h` pixels.
fn equal_aspect(bbox: [f64; 4], w: u32, h: u32) -> ([f64; 2], [f64; 2]) {
    let (x0, x1) = padded_range(bbox[0], bbox[1], 0.03);
    let (y0, y1) = padded_range(bbox[2], bbox[3], 0.03);
    let (mut dx, mut dy) = (x1 - x0, y1 - y0);
    // A degenerate direction takes the extent of the other one.
    if bbox[1] == bbox[0] && bbox[3] > bbox[2] {
        dx = dy;
    }
    if bbox[3] == bbox[2] && bbox[1] > bbox[0] {
        dy = dx;
    }
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let scale = (w / dx).min(h / dy);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * w / scale, 0.5 * h / scale);
    ([cx - hx, cx + hx], [cy - hy, cy + hy])
}

/// Draw one mesh plot (title, axes, filled triangles) into `area`.
fn draw_mesh_area(
    area: &Area,
    plot: &MeshPlot,
    info: &MeshInfo,
    range: Option<ValueRange>,
) -> DResult {
    let (aw, _) = area.dim_in_pixel();
    let (title_area, body) = area.split_vertically(44);
    title_area
        .draw_text(
            &plot.title,
            &anchored(PANEL_TITLE_SIZE, HPos::Center, VPos::Center),
            (aw as i32 / 2, 26),
        )
        .map_err(de)?;
    let build = |xa: Axis, ya: Axis, y_area: u32| {
        ChartBuilder::on(&body)
            .margin_top(8)
            .margin_bottom(8)
            .margin_left(8)
            .margin_right(28)
            .x_label_area_size(62)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xa, ya)
            .map_err(de)
    };
    let mut y_area = 70;
    let mut ranges = ([0.0, 1.0], [0.0, 1.0]);
    let mut dims = (1, 1);
    let mut y_axis = Axis::plain(0.0, 1.0);
    for _ in 0..3 {
        let probe = build(Axis::plain(0.0, 1.0), Axis::plain(0.0, 1.0), y_area)?;
        dims = probe.plotting_area().dim_in_pixel();
        ranges = equal_aspect(info.bbox, dims.0, dims.1);
        y_axis = fitted_axis(&body, ranges.1[0], ranges.1[1], false, dims.1, false);
        let need = y_axis.max_label_width(&body, LABEL_SIZE) + 48;
        if need <= y_area {
            break;
        }
        y_area = need;
    }
    let x_axis = fitted_axis(&body, ranges.0[0], ranges.0[1], false, dims.0, true);
    let (xa, ya) = (x_axis.clone(), y_axis.clone());
    let mut chart = build(x_axis, y_axis, y_area)?;
    let xfmt = |v: &f64| xa.label(*v);
    let yfmt = |v: &f64| ya.label(*v);
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(BLACK)
        .set_all_tick_mark_size(6)
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(font(LABEL_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .x_desc(plot.x_label.as_str())
        .y_desc(plot.y_label.as_str())
        .draw()
        .map_err(de)?;

    // Edges only where triangles are big enough on screen.
    let scale = f64::from(dims.0) / (ranges.0[1] - ranges.0[0]);
    let tris: Vec<([(f64, f64); 3], f64)> = plot
        .triangles
        .iter()
        .zip(&plot.value)
        .filter_map(|(t, &v)| {
            let p = t.map(|i| (plot.nodes[i][0], plot.nodes[i][1]));
            p.iter()
                .all(|q| q.0.is_finite() && q.1.is_finite())
                .then_some((p, v))
        })
        .collect();
    let mean_edge: f64 = tris
        .iter()
        .map(|(p, _)| {
            let d = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
            (d(p[0], p[1]) + d(p[1], p[2]) + d(p[2], p[0])) / 3.0
        })
        .sum::<f64>()
        / tris.len().max(1) as f64
        * scale;
    let draw_edges = mean_edge >= 5.0;
    let vr = range.unwrap_or(ValueRange {
        min: 0.0,
        max: 0.0,
        log: false,
    });
    chart
        .draw_series(
            tris.iter()
                .map(|(p, v)| Polygon::new(p.to_vec(), vr.color(*v).filled())),
        )
        .map_err(de)?;
    if draw_edges {
        let edge = RGBColor(40, 40, 40).mix(0.5).stroke_width(1);
        chart
            .draw_series(
                tris.iter()
                    .map(|(p, _)| PathElement::new(vec![p[0], p[1], p[2], p[0]], edge)),
            )
            .map_err(de)?;
    } else {
        // Close hairline gaps between neighbouring fills.
        chart
            .draw_series(tris.iter().map(|(p, v)| {
                PathElement::new(vec![p[0], p[1], p[2], p[0]], vr.color(*v).stroke_width(1))
            }))
            .map_err(de)?;
    }
    // Outline of the domain: edges that belong to one triangle only (sorted, deterministic).
    let mut edges: Vec<(usize, usize)> = plot
        .triangles
        .iter()
        .filter(|t| {
            t.iter()
                .all(|&i| plot.nodes[i][0].is_finite() && plot.nodes[i][1].is_finite())
        })
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let mut boundary = Vec::new();
    let mut k = 0;
    while k < edges.len() {
        let mut m = k + 1;
        while m < edges.len() && edges[m] == edges[k] {
            m += 1;
        }
        if m - k == 1 {
            boundary.push(edges[k]);
        }
        k = m;
    }
    let node = |i: usize| (plot.nodes[i][0], plot.nodes[i][1]);
    chart
        .draw_series(
            boundary
                .iter()
                .map(|&(a, b)| PathElement::new(vec![node(a), node(b)], RGBColor(30, 30, 30))),
        )
        .map_err(de)?;
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    area.draw(&Rectangle::new(
        [
            (px.start - bx, py.start - by),
            (px.end - 1 - bx, py.end - 1 - by),
        ],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;
    Ok(())
}

/// Colour bar with the value range, and the grey "0 (elastic)" swatch.
fn draw_colorbar(area: &Area, range: Option<ValueRange>, has_zero: bool, label: &str) -> DResult {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let x0 = 14;
    let x1 = x0 + 26;
    let top = 44 + 8 + 34;
    let bottom = h - 62 - 8 - 70;
    let small = anchored(LABEL_SIZE, HPos::Left, VPos::Center);
    if let Some(r) = range.filter(|_| bottom - top > 40) {
        let n = bottom - top;
        for k in 0..n {
            let t = if r.max > r.min {
                1.0 - (f64::from(k) + 0.5) / f64::from(n)
            } else {
                0.5
            };
            area.draw(&Rectangle::new(
                [(x0, top + k), (x1, top + k + 1)],
                colormap(t).filled(),
            ))
            .map_err(de)?;
        }
        area.draw(&Rectangle::new(
            [(x0, top), (x1, bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;
        let to_px = |v: f64| bottom - (r.position(v) * f64::from(n)).round() as i32;
        let ticks: Vec<(f64, String)> = if r.max > r.min {
            let target = ((n / 55).clamp(2, 8)) as usize;
            if r.log {
                // log_axis works in log10 units: its tick positions back to values.
                let axis = log_axis(r.min.log10(), r.max.log10(), target);
                axis.ticks
                    .into_iter()
                    .map(|(e, text)| (10f64.powf(e), text))
                    .collect()
            } else {
                linear_axis(r.min, r.max, target).ticks
            }
        } else {
            vec![(r.min, format_sig(r.min, 4))]
        };
        for (v, text) in &ticks {
            let y = to_px(*v);
            area.draw(&PathElement::new(
                vec![(x1, y), (x1 + 6, y)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)?;
            area.draw_text(text, &small, (x1 + 9, y)).map_err(de)?;
        }
        area.draw_text(
            &format!("max {}", format_sig(r.max, 4)),
            &small,
            (x0 - 4, top - 18),
        )
        .map_err(de)?;
        area.draw_text(
            &format!("min {}", format_sig(r.min, 4)),
            &small,
            (x0 - 4, bottom + 18),
        )
        .map_err(de)?;
    } else {
        area.draw_text("no nonzero values", &small, (x0 - 4, top))
            .map_err(de)?;
    }
    if has_zero {
        let y = bottom + 46;
        area.draw(&Rectangle::new(
            [(x0, y - 9), (x1, y + 9)],
            ZERO_COLOR.filled(),
        ))
        .map_err(de)?;
        area.draw(&Rectangle::new(
            [(x0, y - 9), (x1, y + 9)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;
        area.draw_text("0 (elastic)", &small, (x1 + 9, y))
            .map_err(de)?;
    }
    let rotated = font(DESC_SIZE)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text(label, &rotated, (w - 24, (top + bottom) / 2))
        .map_err(de)?;
    Ok(())
}

fn merge_ranges(infos: &[MeshInfo]) -> Option<ValueRange> {
    infos
        .iter()
        .filter_map(|i| i.range)
        .reduce(|a, b| ValueRange {
            min: a.min.min(b.min),
            max: a.max.max(b.max),
            log: a.log || b.log,
        })
}

/// Draw one mesh plot (filled triangles coloured by value, colour bar at the right) to a PNG.
pub fn draw_mesh_png(plot: &MeshPlot, path: &Path) -> Result<(), FigureError> {
    let info = check_mesh(plot, path, "")?;
    let range = info.range;
    render_png(path, MESH_SIZE, |root| {
        let (left, right) = root.split_horizontally(MESH_SIZE.0 - COLORBAR_WIDTH);
        draw_mesh_area(&left, plot, &info, range)?;
        draw_colorbar(&right, range, info.has_zero, &plot.value_label)
    })
}

/// Draw several mesh plots as panels of one PNG with a shared colour scale (one colour bar,
/// labelled with the first plot's `value_label`). Panels are placed side by side, wrapped into
/// rows when that gives larger panels (e.g. for wide domains).
pub fn draw_panels_png(plots: &[MeshPlot], path: &Path) -> Result<(), FigureError> {
    if plots.is_empty() {
        return Err(FigureError::NoData {
            path: path.to_path_buf(),
            reason: "no panels".to_string(),
        });
    }
    let infos = plots
        .iter()
        .enumerate()
        .map(|(k, p)| check_mesh(p, path, &format!("panel {k}: ")))
        .collect::<Result<Vec<_>, _>>()?;
    let range = merge_ranges(&infos);
    let has_zero = infos.iter().any(|i| i.has_zero);

    // Choose the number of columns giving the largest drawing scale.
    let n = plots.len();
    let extent = |i: &MeshInfo| {
        let (x0, x1) = padded_range(i.bbox[0], i.bbox[1], 0.03);
        let (y0, y1) = padded_range(i.bbox[2], i.bbox[3], 0.03);
        (x1 - x0, y1 - y0)
    };
    let (dx, dy) = infos
        .iter()
        .map(extent)
        .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    let (over_w, over_h) = (120.0, 44.0 + 16.0 + 62.0);
    let avail_w = f64::from(PANELS_WIDTH - COLORBAR_WIDTH);
    let max_h = f64::from(PANELS_MAX_HEIGHT);
    let mut best = (1, f64::NEG_INFINITY);
    for cols in 1..=n {
        let rows = n.div_ceil(cols);
        let pw = avail_w / cols as f64 - over_w;
        let ph = max_h / rows as f64 - over_h;
        let scale = (pw / dx).min(ph / dy);
        if scale > best.1 * 1.0001 {
            best = (cols, scale);
        }
    }
    let cols = best.0;
    let rows = n.div_ceil(cols);
    let needed = rows as f64 * (dy * best.1 + over_h) + 8.0;
    let height = (needed.ceil() as u32).clamp(450, PANELS_MAX_HEIGHT);

    render_png(path, (PANELS_WIDTH, height), |root| {
        let (left, right) = root.split_horizontally(PANELS_WIDTH - COLORBAR_WIDTH);
        let cells = left.split_evenly((rows, cols));
        for ((cell, plot), info) in cells.iter().zip(plots).zip(&infos) {
            draw_mesh_area(cell, plot, info, range)?;
        }
        draw_colorbar(&right, range, has_zero, &plots[0].value_label)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("epcontact-figure-test-{}", std::process::id()))
            .join(name);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn assert_png_deterministic(path: &Path, draw: impl Fn(&Path) -> Result<(), FigureError>) {
        draw(path).unwrap();
        let first = std::fs::read(path).unwrap();
        assert!(
            first.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{}",
            path.display()
        );
        assert!(first.len() > 5000, "suspiciously small PNG");
        std::fs::remove_file(path).unwrap();
        draw(path).unwrap();
        let second = std::fs::read(path).unwrap();
        assert!(first == second, "{} differs between draws", path.display());
        // No temporary files left behind.
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }

    pub(crate) fn sample_linear() -> Figure {
        let xs: Vec<f64> = (0..=40).map(|i| f64::from(i) * 0.05).collect();
        Figure {
            title: "Hertz contact: pressure along the contact surface".into(),
            x_label: "x [mm]".into(),
            y_label: "contact pressure p [MPa]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series {
                    label: "analytical (Hertz)".into(),
                    points: xs
                        .iter()
                        .map(|&x| (x, 250.0 * (1.0 - (x / 1.5).powi(2)).max(0.0).sqrt()))
                        .collect(),
                    style: SeriesStyle::Line,
                },
                Series {
                    label: "FE, 8 elements".into(),
                    points: xs
                        .iter()
                        .step_by(4)
                        .map(|&x| (x, 240.0 * (1.0 - (x / 1.45).powi(2)).max(0.0).sqrt()))
                        .collect(),
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: "FE, 32 elements".into(),
                    points: xs
                        .iter()
                        .step_by(2)
                        .map(|&x| (x, 247.0 * (1.0 - (x / 1.49).powi(2)).max(0.0).sqrt()))
                        .collect(),
                    style: SeriesStyle::Markers,
                },
                Series {
                    label: "yield limit".into(),
                    points: vec![(0.0, 180.0), (2.0, 180.0)],
                    style: SeriesStyle::Dashed,
                },
                Series {
                    label: "NaN is skipped".into(),
                    points: vec![(0.2, f64::NAN), (0.5, 60.0), (1.0, 40.0), (f64::NAN, 1.0)],
                    style: SeriesStyle::Dashed,
                },
            ],
        }
    }

    pub(crate) fn sample_loglog() -> Figure {
        let hs = [0.4, 0.2, 0.1, 0.05, 0.025, 0.0125];
        Figure {
            title: "Mesh convergence".into(),
            x_label: "element size h [mm]".into(),
            y_label: "relative error [-]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series {
                    label: "displacement, L2".into(),
                    points: hs.iter().map(|&h| (h, 0.3 * h * h)).collect(),
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: "contact force".into(),
                    points: hs.iter().map(|&h| (h, 0.05 * h)).collect(),
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: "slope 2 reference".into(),
                    points: vec![(0.0125, 2e-5), (0.4, 2e-5 * 1024.0), (0.5, 0.0)],
                    style: SeriesStyle::Dashed,
                },
            ],
        }
    }

    /// A structured triangle mesh of a w x h block with a "plastic zone" under a punch at x=0.
    pub(crate) fn sample_mesh(title: &str, nx: usize, ny: usize, strength: f64) -> MeshPlot {
        let (w, h) = (4.0, 2.0);
        let mut nodes = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push([w * i as f64 / nx as f64, h * j as f64 / ny as f64]);
            }
        }
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let mut triangles = Vec::new();
        let mut value = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                for t in [
                    [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                    [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                ] {
                    let cx = t.iter().map(|&k| nodes[k][0]).sum::<f64>() / 3.0;
                    let cy = t.iter().map(|&k| nodes[k][1]).sum::<f64>() / 3.0;
                    let r = (cx * cx + (h - cy).powi(2)).sqrt();
                    let v = (strength * (1.0 - r / 1.2)).max(0.0) * 1e-3;
                    triangles.push(t);
                    value.push(v);
                }
            }
        }
        MeshPlot {
            title: title.into(),
            nodes,
            triangles,
            value,
            value_label: "equivalent plastic strain [-]".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            log_scale: false,
        }
    }

    #[test]
    fn linear_figure_is_deterministic() {
        let dir = test_dir("linear");
        let fig = sample_linear();
        assert_png_deterministic(&dir.join("linear.png"), |p| draw_png(&fig, p));
    }

    #[test]
    fn loglog_figure_is_deterministic() {
        let dir = test_dir("loglog");
        let fig = sample_loglog();
        assert_png_deterministic(&dir.join("sub/loglog.png"), |p| draw_png(&fig, p));
    }

    #[test]
    fn mesh_plot_is_deterministic() {
        let dir = test_dir("mesh");
        let plot = sample_mesh("Plastic zone, μ = 0.3", 16, 8, 3.0);
        assert_png_deterministic(&dir.join("mesh.png"), |p| draw_mesh_png(&plot, p));
    }

    #[test]
    fn panel_plot_is_deterministic() {
        let dir = test_dir("panels");
        let plots: Vec<MeshPlot> = [0.0, 0.1, 0.3, 0.5]
            .iter()
            .enumerate()
            .map(|(k, mu)| sample_mesh(&format!("μ = {mu}"), 40, 20, 1.0 + k as f64))
            .collect();
        assert_png_deterministic(&dir.join("panels.png"), |p| draw_panels_png(&plots, p));
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let dir = test_dir("degenerate");
        let base = Figure {
            title: "single point".into(),
            x_label: "x [-]".into(),
            y_label: "y [-]".into(),
            log_x: false,
            log_y: false,
            series: vec![Series {
                label: "one".into(),
                points: vec![(1.0, 2.0)],
                style: SeriesStyle::Line,
            }],
        };
        draw_png(&base, &dir.join("single.png")).unwrap();
        let mut log = base.clone();
        log.log_x = true;
        log.log_y = true;
        draw_png(&log, &dir.join("single_log.png")).unwrap();
        let mut constant = base.clone();
        constant.series[0].points = vec![(0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
        draw_png(&constant, &dir.join("constant.png")).unwrap();
        constant.series[0].points = vec![(1.0, 5.0), (2.0, 5.0), (3.0, 5.0)];
        draw_png(&constant, &dir.join("constant_y.png")).unwrap();
        let mut narrow_log = log.clone();
        narrow_log.series[0].points = vec![(2.0, 3.0), (3.0, 3.5), (4.0, 4.0)];
        draw_png(&narrow_log, &dir.join("narrow_log.png")).unwrap();

        // No plottable data: errors naming the file, no file written.
        let mut empty = base.clone();
        empty.series.clear();
        let err = draw_png(&empty, &dir.join("empty.png")).unwrap_err();
        assert!(err.to_string().contains("empty.png"), "{err}");
        let mut nan = base.clone();
        nan.series[0].points = vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)];
        assert!(matches!(
            draw_png(&nan, &dir.join("nan.png")),
            Err(FigureError::NoData { .. })
        ));
        let mut nonpositive = log.clone();
        nonpositive.series[0].points = vec![(0.0, 1.0), (-1.0, 2.0)];
        assert!(draw_png(&nonpositive, &dir.join("nonpositive.png")).is_err());
        assert!(!dir.join("empty.png").exists() && !dir.join("nan.png").exists());

        // Meshes: wrong value count, bad index, all-zero and constant values.
        let mut mesh = sample_mesh("m", 4, 2, 1.0);
        mesh.value.pop();
        let err = draw_mesh_png(&mesh, &dir.join("bad.png")).unwrap_err();
        assert!(matches!(err, FigureError::InvalidInput { .. }), "{err}");
        let mut mesh = sample_mesh("m", 4, 2, 1.0);
        mesh.triangles[0][1] = 999;
        assert!(draw_mesh_png(&mesh, &dir.join("bad.png")).is_err());
        let mut mesh = sample_mesh("all elastic", 4, 2, 1.0);
        mesh.value.iter_mut().for_each(|v| *v = 0.0);
        draw_mesh_png(&mesh, &dir.join("zero.png")).unwrap();
        mesh.value.iter_mut().for_each(|v| *v = 2.0);
        mesh.value[0] = f64::NAN;
        draw_mesh_png(&mesh, &dir.join("const.png")).unwrap();
        assert!(draw_panels_png(&[], &dir.join("none.png")).is_err());
        // A logarithmic colour scale draws positive values and refuses a negative one.
        let mut log = sample_mesh("log", 8, 4, 1.0);
        log.log_scale = true;
        log.value
            .iter_mut()
            .enumerate()
            .for_each(|(k, v)| *v = 10f64.powi(k as i32 % 6 - 4));
        draw_mesh_png(&log, &dir.join("log.png")).unwrap();
        log.value[3] = -1.0;
        assert!(matches!(
            draw_mesh_png(&log, &dir.join("log_negative.png")),
            Err(FigureError::InvalidInput { .. })
        ));
        let empty_mesh = MeshPlot {
            nodes: vec![],
            triangles: vec![],
            value: vec![],
            ..mesh.clone()
        };
        assert!(matches!(
            draw_mesh_png(&empty_mesh, &dir.join("nomesh.png")),
            Err(FigureError::NoData { .. })
        ));
    }

    #[test]
    fn tick_labels() {
        let axis = linear_axis(0.0, 1.0, 5);
        let labels: Vec<&str> = axis.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let axis = linear_axis(-0.1, 2.6, 6);
        let labels: Vec<&str> = axis.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5"]);
        let axis = linear_axis(0.0, 2.0e6, 4);
        let labels: Vec<&str> = axis.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0", "5.0e5", "1.0e6", "1.5e6", "2.0e6"]);
        let axis = log_axis(-3.2, 1.1, 8);
        let labels: Vec<&str> = axis.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["10⁻³", "10⁻²", "10⁻¹", "10⁰", "10¹"]);
        let axis = log_axis(2f64.log10(), 4f64.log10(), 8);
        assert!(axis.ticks.len() >= 2, "{:?}", axis.ticks);
    }

    /// Writes sample figures to /tmp/figcheck for visual inspection:
    /// `cargo test --profile ci --lib report::figure -- --ignored`.
    #[test]
    #[ignore]
    fn write_samples_for_inspection() {
        let dir = Path::new("/tmp/figcheck");
        draw_png(&sample_linear(), &dir.join("linear.png")).unwrap();
        draw_png(&sample_loglog(), &dir.join("loglog.png")).unwrap();
        draw_mesh_png(
            &sample_mesh("Plastic zone under the punch, μ = 0.3", 16, 8, 3.0),
            &dir.join("mesh.png"),
        )
        .unwrap();
        let plots: Vec<MeshPlot> = [0.0, 0.1, 0.3, 0.5]
            .iter()
            .enumerate()
            .map(|(k, mu)| sample_mesh(&format!("μ = {mu}"), 40, 20, 1.0 + k as f64))
            .collect();
        draw_panels_png(&plots, &dir.join("panels.png")).unwrap();
        let tall: Vec<MeshPlot> = plots
            .iter()
            .map(|p| MeshPlot {
                nodes: p.nodes.iter().map(|n| [n[1] * 0.5, n[0]]).collect(),
                ..p.clone()
            })
            .collect();
        draw_panels_png(&tall, &dir.join("panels_tall.png")).unwrap();
        draw_mesh_png(
            &sample_mesh("Fine mesh (no edges drawn)", 200, 100, 2.0),
            &dir.join("mesh_fine.png"),
        )
        .unwrap();
        let single = Figure {
            title: "A single point on log axes".into(),
            x_label: "x [-]".into(),
            y_label: "y [-]".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                label: "one point".into(),
                points: vec![(3.0, 2e-4)],
                style: SeriesStyle::Line,
            }],
        };
        draw_png(&single, &dir.join("single_log.png")).unwrap();
        let narrow = Figure {
            title: "Narrow log range, constant series".into(),
            series: vec![
                Series {
                    label: "narrow".into(),
                    points: vec![(2.0, 3.0), (3.0, 3.5), (4.0, 4.0)],
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: "constant".into(),
                    points: vec![(2.0, 3.2), (4.0, 3.2)],
                    style: SeriesStyle::Dashed,
                },
            ],
            ..single.clone()
        };
        draw_png(&narrow, &dir.join("narrow_log.png")).unwrap();
        let many = Figure {
            title: "Eight series, large and small numbers".into(),
            x_label: "load step [-]".into(),
            y_label: "reaction force [N]".into(),
            log_x: false,
            log_y: false,
            series: (0..8)
                .map(|k| Series {
                    label: format!("series {k}"),
                    points: (0..12)
                        .map(|i| {
                            (
                                f64::from(i),
                                1.2e6 + 1e5 * f64::from(k) * f64::from(i).sqrt(),
                            )
                        })
                        .collect(),
                    style: if k % 2 == 0 {
                        SeriesStyle::LineMarkers
                    } else {
                        SeriesStyle::Markers
                    },
                })
                .collect(),
        };
        draw_png(&many, &dir.join("many.png")).unwrap();
    }
}
