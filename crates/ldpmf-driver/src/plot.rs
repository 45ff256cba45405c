//! Plotting helpers shared by the commands and the benches: line charts of (x, y) series with
//! labels (PNG or SVG), scatter charts of point groups with optional straight lines (PNG) and
//! plan views with equal scales (dots, circle outlines, labelled segments; PNG), drawn with
//! `plotters` in one shared frame (title, axes, legend).
//!
//! Text (title, axis descriptions, tick labels, legend) needs a system font through
//! plotters' `ttf` feature. When text cannot be rendered (no usable font on the machine),
//! the chart is drawn again without any text instead of failing the run, and
//! [`PlotOutcome::labels_drawn`] is `false` so that the caller can say so.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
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

/// A straight line y = slope·x + intercept across the whole width of a scatter chart (e.g. a
/// least-squares fit of its group).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightLine {
    /// dy/dx in data units.
    pub slope: f64,
    /// y at x = 0 in data units.
    pub intercept: f64,
}

/// One group of a scatter chart: filled circles in one colour, with an optional line in the
/// same colour.
#[derive(Debug, Clone, PartialEq)]
pub struct PointGroup {
    /// Legend text.
    pub label: String,
    /// Points (x, y) in data units; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
    /// Line drawn with the group (`None`: points only).
    pub line: Option<StraightLine>,
}

/// A scatter chart: point groups, one colour each; the axes always include x in [0, 1] and
/// y = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterChart {
    /// Title above the plot.
    pub title: String,
    /// Description of the x axis (with its unit).
    pub x_label: String,
    /// Description of the y axis (with its unit).
    pub y_label: String,
    /// The point groups.
    pub groups: Vec<PointGroup>,
}

/// Room for the legend right of a plan view's square, as a fraction of the square's side.
pub const PLAN_LEGEND_ROOM: f64 = 0.6;

/// A plan view (drawing with equal scales on both axes, e.g. the bottom face of a round panel):
/// dot groups, outlines and labelled segments over a fixed square extent.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanChart {
    /// Title above the plot.
    pub title: String,
    /// Description of the x axis (with its unit).
    pub x_label: String,
    /// Description of the y axis (with its unit).
    pub y_label: String,
    /// Centre (x, y) of the drawn square, data units.
    pub centre: (f64, f64),
    /// Half the side of the drawn square, data units (> 0).
    pub half_width: f64,
    /// Dot groups, one colour each, drawn first.
    pub groups: Vec<DotGroup>,
    /// Circles drawn as outlines, in black.
    pub outlines: Vec<Outline>,
    /// Segments drawn over the dots, one colour each after the groups' colours.
    pub segments: Vec<LabelledSegment>,
}

/// Dots of one colour in a [`PlanChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct DotGroup {
    /// Legend text.
    pub label: String,
    /// Points (x, y) in data units; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
    /// Dot radius, pixels.
    pub radius_px: u32,
    /// Colour (red, green, blue).
    pub rgb: (u8, u8, u8),
}

/// A circle outline in a [`PlanChart`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outline {
    /// Centre (x, y), data units.
    pub centre: (f64, f64),
    /// Radius, data units.
    pub radius: f64,
    /// Line width, pixels.
    pub width_px: u32,
}

/// A straight segment with a legend entry in a [`PlanChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledSegment {
    /// Legend text.
    pub label: String,
    /// Start (x, y), data units.
    pub from: (f64, f64),
    /// End (x, y), data units.
    pub to: (f64, f64),
    /// Colour (red, green, blue).
    pub rgb: (u8, u8, u8),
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

/// The chart context every figure paints into: f64 data coordinates on both axes.
type Ctx<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What the shared frame (background, title, axes, legend, text fallback) needs of a figure;
/// the line chart and the scatter chart each paint their own marks.
trait Figure {
    /// Title and axis descriptions.
    fn texts(&self) -> Texts<'_>;
    /// Drawing range (x0, x1, y0, y1) in data units; `None` when there is no finite point.
    fn bounds(&self) -> Option<(f64, f64, f64, f64)>;
    /// The drawing range for a plotting area of `px` pixels (width, height): `b` itself for
    /// every figure but the plan view, which widens one axis so that both have the same scale.
    fn fit(&self, b: (f64, f64, f64, f64), _px: (u32, u32)) -> (f64, f64, f64, f64) {
        b
    }
    /// Where the legend goes in the plotting area.
    fn legend_position(&self) -> SeriesLabelPosition {
        SeriesLabelPosition::MiddleRight
    }
    /// Draws the marks (and, with `text`, their legend entries) into `ctx` spanning `b`.
    fn paint<DB: DrawingBackend>(
        &self,
        ctx: &mut Ctx<'_, DB>,
        b: (f64, f64, f64, f64),
        text: bool,
    ) -> Result<(), String>;
}

/// The text of a figure's frame.
struct Texts<'a> {
    /// Title above the plot.
    title: &'a str,
    /// Description of the x axis.
    x_label: &'a str,
    /// Description of the y axis.
    y_label: &'a str,
}

impl<'a> Texts<'a> {
    /// The texts of a frame: title, x and y axis descriptions.
    fn of(title: &'a str, x_label: &'a str, y_label: &'a str) -> Self {
        Self {
            title,
            x_label,
            y_label,
        }
    }
}

/// The smallest box (x0, x1, y0, y1) holding every finite point of `points`; `None` without
/// one.
fn extent<'a>(points: impl Iterator<Item = &'a (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    points.filter(|p| finite(p)).fold(None, |b, p| {
        let (x0, x1, y0, y1) = b.unwrap_or((p.0, p.0, p.1, p.1));
        Some((x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1)))
    })
}

/// Whether both coordinates of `p` are finite.
fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

impl Figure for Chart {
    fn texts(&self) -> Texts<'_> {
        Texts::of(&self.title, &self.x_label, &self.y_label)
    }

    /// The finite points' range, at least 1 wide in x and y, padded by 5 % in y.
    fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let (x0, mut x1, y0, mut y1) = extent(self.series.iter().flat_map(|s| s.points.iter()))?;
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        Some((x0, x1, y0 - pad, y1 + pad))
    }

    fn paint<DB: DrawingBackend>(
        &self,
        ctx: &mut Ctx<'_, DB>,
        _b: (f64, f64, f64, f64),
        text: bool,
    ) -> Result<(), String> {
        for (i, s) in self.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let pts = s.points.iter().copied().filter(finite);
            draw_line(ctx, pts, 2, color, text.then_some(s.label.as_str()))?;
        }
        Ok(())
    }
}

impl Figure for ScatterChart {
    fn texts(&self) -> Texts<'_> {
        Texts::of(&self.title, &self.x_label, &self.y_label)
    }

    /// The finite points' range extended to x in [0, 1] and y = 0, padded by 5 % of the x
    /// range (at least 1) and 10 % of the y range (at least 1e-3).
    fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let (x0, x1, y0, y1) = extent(self.groups.iter().flat_map(|g| g.points.iter()))?;
        let (x0, x1, y0, y1) = (x0.min(0.0), x1.max(1.0), y0.min(0.0), y1.max(0.0));
        let (px, py) = (0.05 * (x1 - x0).max(1.0), 0.1 * (y1 - y0).max(1e-3));
        Some((x0 - px, x1 + px, y0 - py, y1 + py))
    }

    fn paint<DB: DrawingBackend>(
        &self,
        ctx: &mut Ctx<'_, DB>,
        b: (f64, f64, f64, f64),
        text: bool,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        for (i, g) in self.groups.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            draw_dots(ctx, &g.points, 5, c, text.then_some(g.label.as_str()))?;
            if let Some(l) = &g.line {
                let ends = [
                    (b.0, l.slope * b.0 + l.intercept),
                    (b.1, l.slope * b.1 + l.intercept),
                ];
                ctx.draw_series(LineSeries::new(ends, c.stroke_width(1)))
                    .map_err(e)?;
            }
        }
        Ok(())
    }
}

impl Figure for PlanChart {
    fn texts(&self) -> Texts<'_> {
        Texts::of(&self.title, &self.x_label, &self.y_label)
    }

    /// The square, with [`PLAN_LEGEND_ROOM`] × its side added on the right for the legend;
    /// `None` when it is degenerate or nothing is to be drawn.
    fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let (cx, cy, h) = (self.centre.0, self.centre.1, self.half_width);
        let something = self.groups.iter().any(|g| g.points.iter().any(finite))
            || !self.outlines.is_empty()
            || !self.segments.is_empty();
        (cx.is_finite() && cy.is_finite() && h.is_finite() && h > 0.0 && something).then_some((
            cx - h,
            cx + h + 2.0 * h * PLAN_LEGEND_ROOM,
            cy - h,
            cy + h,
        ))
    }

    /// Equal scales: the axis with more pixels per unit is widened (x to the right, y
    /// about the centre).
    fn fit(&self, b: (f64, f64, f64, f64), px: (u32, u32)) -> (f64, f64, f64, f64) {
        let (w, h) = (f64::from(px.0.max(1)), f64::from(px.1.max(1)));
        let (sx, sy) = ((b.1 - b.0) / w, (b.3 - b.2) / h); // units per pixel
        if sx < sy {
            (b.0, b.0 + sy * w, b.2, b.3)
        } else {
            let mid = 0.5 * (b.2 + b.3);
            (b.0, b.1, mid - 0.5 * sx * h, mid + 0.5 * sx * h)
        }
    }

    fn legend_position(&self) -> SeriesLabelPosition {
        SeriesLabelPosition::UpperRight
    }

    fn paint<DB: DrawingBackend>(
        &self,
        ctx: &mut Ctx<'_, DB>,
        _b: (f64, f64, f64, f64),
        text: bool,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        for g in &self.groups {
            let c = RGBColor(g.rgb.0, g.rgb.1, g.rgb.2);
            draw_dots(
                ctx,
                &g.points,
                g.radius_px,
                c,
                text.then_some(g.label.as_str()),
            )?;
        }
        for o in &self.outlines {
            const SIDES: usize = 180;
            let ring = (0..=SIDES).map(|k| {
                let t = std::f64::consts::TAU * k as f64 / SIDES as f64;
                (
                    o.centre.0 + o.radius * t.cos(),
                    o.centre.1 + o.radius * t.sin(),
                )
            });
            ctx.draw_series(LineSeries::new(ring, BLACK.stroke_width(o.width_px)))
                .map_err(e)?;
        }
        for s in &self.segments {
            let c = RGBColor(s.rgb.0, s.rgb.1, s.rgb.2);
            draw_line(ctx, [s.from, s.to], 3, c, text.then_some(s.label.as_str()))?;
        }
        Ok(())
    }
}

/// A polyline through `points` of `width_px`, with a legend entry when `label` is given (the
/// line chart's curves and the plan view's segments).
fn draw_line<DB: DrawingBackend>(
    ctx: &mut Ctx<'_, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    width_px: u32,
    c: RGBColor,
    label: Option<&str>,
) -> Result<(), String> {
    let drawn = ctx
        .draw_series(LineSeries::new(points, c.stroke_width(width_px)))
        .map_err(|e| e.to_string())?;
    if let Some(l) = label {
        drawn.label(l).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width_px))
        });
    }
    Ok(())
}

/// Filled circles of `radius_px` at the finite `points`, with a legend entry when `label` is
/// given (the scatter chart's and the plan view's dots).
fn draw_dots<DB: DrawingBackend>(
    ctx: &mut Ctx<'_, DB>,
    points: &[(f64, f64)],
    radius_px: u32,
    c: RGBColor,
    label: Option<&str>,
) -> Result<(), String> {
    let drawn = ctx
        .draw_series(
            points
                .iter()
                .filter(|p| finite(p))
                .map(|p| Circle::new(*p, radius_px, c.filled())),
        )
        .map_err(|e| e.to_string())?;
    if let Some(l) = label {
        let r = radius_px.clamp(3, 5);
        drawn
            .label(l)
            .legend(move |(x, y)| Circle::new((x + 10, y), r, c.filled()));
    }
    Ok(())
}

/// The frame shared by every figure: white background, title and axis descriptions (with
/// `text`; tick labels left out without it), the figure's marks, the legend.
fn draw<DB: DrawingBackend, F: Figure>(
    root: &DrawingArea<DB, Shift>,
    figure: &F,
    b: (f64, f64, f64, f64),
    text: bool,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let build = |b: (f64, f64, f64, f64)| {
        let mut builder = ChartBuilder::on(root);
        builder.margin(15);
        if text {
            builder
                .caption(figure.texts().title, ("sans-serif", 22))
                .x_label_area_size(45)
                .y_label_area_size(65);
        }
        builder.build_cartesian_2d(b.0..b.1, b.2..b.3)
    };
    root.fill(&WHITE).map_err(e)?;
    let mut ctx = build(b).map_err(e)?;
    let fitted = figure.fit(b, ctx.plotting_area().dim_in_pixel());
    let b = if fitted == b {
        b
    } else {
        root.fill(&WHITE).map_err(e)?;
        ctx = build(fitted).map_err(e)?;
        fitted
    };
    let mut mesh = ctx.configure_mesh();
    if text {
        let t = figure.texts();
        mesh.x_desc(t.x_label).y_desc(t.y_label);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(e)?;
    figure.paint(&mut ctx, b, text)?;
    if text {
        ctx.configure_series_labels()
            .position(figure.legend_position())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

fn write_with<DB: DrawingBackend, F: Figure, M: Fn() -> DrawingArea<DB, Shift>>(
    figure: &F,
    path: &Path,
    make: M,
) -> Result<PlotOutcome, PlotError> {
    let file = path.display().to_string();
    let b = figure.bounds().ok_or_else(|| PlotError::Empty {
        file: file.clone(),
        title: figure.texts().title.to_string(),
    })?;
    if draw(&make(), figure, b, true).is_ok() {
        return Ok(PlotOutcome { labels_drawn: true });
    }
    draw(&make(), figure, b, false).map_err(|message| PlotError::Draw { file, message })?;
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

/// Writes the scatter chart `chart` as a PNG of `size` pixels (width, height).
pub fn write_scatter_png(
    chart: &ScatterChart,
    path: &Path,
    size: (u32, u32),
) -> Result<PlotOutcome, PlotError> {
    write_with(chart, path, || {
        BitMapBackend::new(path, size).into_drawing_area()
    })
}

/// Writes the plan view `chart` as a PNG `height_px` pixels high and wide enough for the
/// square and the legend room ([`PLAN_LEGEND_ROOM`]); the scales are equal.
pub fn write_plan_png(
    chart: &PlanChart,
    path: &Path,
    height_px: u32,
) -> Result<PlotOutcome, PlotError> {
    let width = (f64::from(height_px) * (1.0 + PLAN_LEGEND_ROOM)).round() as u32;
    write_with(chart, path, || {
        BitMapBackend::new(path, (width, height_px)).into_drawing_area()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_chart_writes_png_and_rejects_a_degenerate_square() {
        let dir = std::env::temp_dir().join(format!("ldpmf_plot_plan_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut chart = PlanChart {
            title: "plan".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            centre: (0.0, 0.0),
            half_width: 10.0,
            groups: vec![DotGroup {
                label: "dots".into(),
                points: vec![(1.0, 2.0), (f64::NAN, 0.0)],
                radius_px: 2,
                rgb: (200, 0, 0),
            }],
            outlines: vec![Outline {
                centre: (0.0, 0.0),
                radius: 9.0,
                width_px: 1,
            }],
            segments: vec![LabelledSegment {
                label: "ray".into(),
                from: (0.0, 0.0),
                to: (9.0, 0.0),
                rgb: (0, 0, 0),
            }],
        };
        assert_eq!(chart.bounds(), Some((-10.0, 22.0, -10.0, 10.0)));
        // Equal scales: the axis with more pixels per unit is widened to the other's scale
        // (0.2 units per pixel: x to the right; 0.32: y about its middle).
        assert_eq!(
            chart.fit((-10.0, 22.0, -10.0, 10.0), (640, 100)),
            (-10.0, 118.0, -10.0, 10.0)
        );
        assert_eq!(
            chart.fit((-10.0, 22.0, -10.0, 10.0), (100, 200)),
            (-10.0, 22.0, -32.0, 32.0)
        );
        let p = dir.join("plan.png");
        write_plan_png(&chart, &p, 200).unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 0);
        chart.half_width = 0.0;
        assert!(matches!(
            write_plan_png(&chart, &p, 200),
            Err(PlotError::Empty { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn scatter_chart_writes_png_and_rejects_empty_groups() {
        let dir = std::env::temp_dir().join(format!("ldpmf_plot_scatter_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut chart = ScatterChart {
            title: "scatter".into(),
            x_label: "x [mm]".into(),
            y_label: "y [kN]".into(),
            groups: vec![PointGroup {
                label: "a".into(),
                points: vec![(1.0, 2.0), (3.0, 5.0), (f64::NAN, 1.0)],
                line: Some(StraightLine {
                    slope: 1.5,
                    intercept: 0.5,
                }),
            }],
        };
        // x from 0 to 3 padded by 5 % of 3, y from 0 to 5 padded by 10 % of 5 (NaN left out).
        let b = chart.bounds().unwrap();
        for (got, want) in [(b.0, -0.15), (b.1, 3.15), (b.2, -0.5), (b.3, 5.5)] {
            assert!((got - want).abs() < 1e-12, "{b:?}");
        }
        let p = dir.join("scatter.png");
        write_scatter_png(&chart, &p, (300, 200)).unwrap();
        assert!(std::fs::metadata(&p).unwrap().len() > 0);
        chart.groups[0].points = vec![(f64::NAN, 0.0)];
        assert!(matches!(
            write_scatter_png(&chart, &p, (300, 200)),
            Err(PlotError::Empty { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
