//! Plotting helpers shared by the commands: line charts of (x, y) series with labels,
//! written as PNG or SVG with `plotters`.
//!
//! Text (title, axis descriptions, tick labels, legend) needs a system font through
//! plotters' `ttf` feature. When text cannot be rendered (no usable font on the machine),
//! the chart is drawn again without any text instead of failing the run, and
//! [`PlotOutcome::labels_drawn`] is `false` so that the caller can say so.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// One curve: a label for the legend and its points (x, y) in data units.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// A line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Description of the x axis (with its unit).
    pub x_label: String,
    /// Description of the y axis (with its unit).
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

/// What was drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotOutcome {
    /// False when text could not be rendered and the chart was drawn without it.
    pub labels_drawn: bool,
}

/// Plotting failures.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The chart has no point to draw.
    #[error("{file}: nothing to plot: every series of chart `{title}` is empty")]
    Empty {
        /// Output file.
        file: String,
        /// Chart title.
        title: String,
    },
    /// The backend failed even without text (e.g. the folder is not writable).
    #[error(
        "{file}: cannot draw the chart: {message} (check that the output folder exists and is writable)"
    )]
    Draw {
        /// Output file.
        file: String,
        /// Backend message.
        message: String,
    },
}

const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

fn bounds(chart: &Chart) -> Option<(f64, f64, f64, f64)> {
    let mut it = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let first = it.next()?;
    let (mut x0, mut x1, mut y0, mut y1) = (first.0, first.0, first.1, first.1);
    for p in it {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    Some((x0, x1, y0 - pad, y1 + pad))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart,
    b: (f64, f64, f64, f64),
    text: bool,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut builder = ChartBuilder::on(root);
    builder.margin(15);
    if text {
        builder
            .caption(&chart.title, ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(65);
    }
    let mut ctx = builder.build_cartesian_2d(b.0..b.1, b.2..b.3).map_err(e)?;
    let mut mesh = ctx.configure_mesh();
    if text {
        mesh.x_desc(chart.x_label.as_str())
            .y_desc(chart.y_label.as_str());
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(e)?;
    for (i, s) in chart.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let drawn = ctx
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(e)?;
        if text {
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    if text {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

fn write_with<DB: DrawingBackend, F: Fn() -> DrawingArea<DB, Shift>>(
    chart: &Chart,
    path: &Path,
    make: F,
) -> Result<PlotOutcome, PlotError> {
    let file = path.display().to_string();
    let b = bounds(chart).ok_or_else(|| PlotError::Empty {
        file: file.clone(),
        title: chart.title.clone(),
    })?;
    if draw(&make(), chart, b, true).is_ok() {
        return Ok(PlotOutcome { labels_drawn: true });
    }
    draw(&make(), chart, b, false).map_err(|message| PlotError::Draw { file, message })?;
    Ok(PlotOutcome {
        labels_drawn: false,
    })
}

/// Writes `chart` as a PNG of `size` pixels (width, height).
pub fn write_png(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<PlotOutcome, PlotError> {
    write_with(chart, path, || {
        BitMapBackend::new(path, size).into_drawing_area()
    })
}

/// Writes `chart` as an SVG of `size` pixels (width, height).
pub fn write_svg(chart: &Chart, path: &Path, size: (u32, u32)) -> Result<PlotOutcome, PlotError> {
    write_with(chart, path, || {
        SVGBackend::new(path, size).into_drawing_area()
    })
}
