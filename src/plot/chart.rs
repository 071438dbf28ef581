//! One chart, drawn the same way to PNG and SVG with plotters: lines on a primary and an optional
//! secondary (right) y-axis, a shaded confidence band, horizontal reference lines, an
//! alias-suspect shading and a small text card under the plot. Text uses the embedded DejaVu
//! Sans (no system fonts needed).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// A line.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// The line's colour.
    pub color: RGBColor,
    /// Drawn against the secondary (right) axis.
    pub secondary: bool,
    /// Drawn dashed (model and reference lines).
    pub dashed: bool,
}

/// A shaded band between two curves (e.g. a χ² interval).
#[derive(Debug, Clone)]
pub struct Band {
    /// x values.
    pub x: Vec<f64>,
    /// Lower edge.
    pub lo: Vec<f64>,
    /// Upper edge.
    pub hi: Vec<f64>,
    /// The marker's colour.
    pub color: RGBColor,
    /// Legend text.
    pub label: String,
}

/// A chart description.
#[derive(Debug, Clone)]
pub struct Chart {
    /// The title above the panel.
    pub title: String,
    /// x-axis description.
    pub x_desc: String,
    /// Left y-axis description.
    pub y_desc: String,
    /// Right y-axis description, if there is a secondary axis.
    pub y2_desc: Option<String>,
    /// x range.
    pub x_range: (f64, f64),
    /// Left y range.
    pub y_range: (f64, f64),
    /// Right y range.
    pub y2_range: (f64, f64),
    /// Tick step of the right axis (90 for phases in degrees: ticks at multiples of it); `None`
    /// lets plotters choose.
    pub y2_step: Option<f64>,
    /// The lines drawn, in order (later ones on top).
    pub lines: Vec<Line>,
    /// Bands (drawn first).
    pub bands: Vec<Band>,
    /// Horizontal reference lines on the primary axis: (y, label).
    pub hlines: Vec<(f64, String)>,
    /// Shade x ≥ this as alias-suspect (0.8 × Nyquist).
    pub alias_from: Option<f64>,
    /// Text lines under the plot (trial, estimator card).
    pub card: Vec<String>,
    /// Put the legend in the lower right corner (a coherence axis ends at 1, where the data
    /// are), not the upper right.
    pub legend_low: bool,
    /// Points drawn as crosses (values left out of an estimate, shown as such).
    pub markers: Vec<Markers>,
    /// A logarithmic primary axis: every primary value is drawn as its log10 and the ticks are
    /// decades (`y_range` then spans positive values).
    pub log_y: bool,
}

/// Points drawn as small crosses on the primary axis.
#[derive(Debug, Clone)]
pub struct Markers {
    /// Legend text.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// The band's colour.
    pub color: RGBColor,
}

/// Colours used across the figures.
pub mod colors {
    use plotters::style::RGBColor;
    /// Measured magnitude / first series.
    pub const BLUE: RGBColor = RGBColor(31, 90, 180);
    /// Phase / second series.
    pub const RED: RGBColor = RGBColor(200, 40, 40);
    /// Model before a fit.
    pub const GREEN: RGBColor = RGBColor(20, 140, 60);
    /// Model after a fit.
    pub const ORANGE: RGBColor = RGBColor(230, 130, 0);
    /// Reference lines.
    pub const GREY: RGBColor = RGBColor(120, 120, 120);
}

/// An error while drawing.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot draw: {detail}", path.display())]
pub struct DrawError {
    /// The output.
    pub path: std::path::PathBuf,
    /// What failed.
    pub detail: String,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Chart) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (_, h) = root.dim_in_pixel();
    let card_h = 18 * c.card.len() as u32 + 10;
    let (plot, card) = root.split_vertically(h.saturating_sub(card_h));
    let (x0, x1) = c.x_range;
    // a log axis draws log10 of every primary value on a linear axis of whole decades
    let ty = |y: f64| if c.log_y { y.max(1e-300).log10() } else { y };
    let (y0, y1) = if c.log_y {
        (
            ty(c.y_range.0).floor(),
            ty(c.y_range.1).ceil().max(ty(c.y_range.0).floor() + 1.0),
        )
    } else {
        c.y_range
    };
    // A stepped secondary axis is drawn in units of its step, so that plotters' integer ticks
    // fall on multiples of it; its labels and series are scaled back.
    let step = c.y2_step.unwrap_or(1.0);
    let (p0, p1) = (c.y2_range.0 / step, c.y2_range.1 / step);
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            &c.title,
            (
                "sans-serif",
                if c.title.chars().count() > 90 { 15 } else { 18 },
            ),
        )
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(82)
        .right_y_label_area_size(if c.y2_desc.is_some() { 72 } else { 12 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?
        .set_secondary_coord(x0..x1, p0..p1);
    chart
        .configure_mesh()
        .x_desc(&c.x_desc)
        .y_desc(&c.y_desc)
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 14))
        .x_labels(12)
        .y_labels(if c.log_y {
            (y1 - y0).round() as usize + 1
        } else {
            8
        })
        .y_label_formatter(&|v| {
            if c.log_y {
                format!("1e{:.0}", v)
            } else {
                fmt_tick(*v)
            }
        })
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    if let Some(d) = &c.y2_desc {
        chart
            .configure_secondary_axes()
            .y_desc(d)
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .y_labels(if c.y2_step.is_some() {
                ((p1 - p0).round() as usize + 1).max(2)
            } else {
                8
            })
            // a stepped axis has its ticks on whole steps; a free one (plotters' ticks, e.g.
            // 0.5 /s) needs the decimals of the primary axis
            .y_label_formatter(&|v| {
                if c.y2_step.is_some() {
                    format!("{:.0}", v * step)
                } else {
                    fmt_tick(*v)
                }
            })
            .draw()
            .map_err(|x| e(&x))?;
    }
    if let Some(a) = c.alias_from {
        if a < x1 {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a.max(x0), y0), (x1, y1)],
                    RGBColor(250, 200, 120).mix(0.35).filled(),
                )))
                .map_err(|x| e(&x))?
                .label("alias-suspect (> 0.8 Nyquist)")
                .legend(|(x, y)| {
                    Rectangle::new(
                        [(x, y - 5), (x + 20, y + 5)],
                        RGBColor(250, 200, 120).filled(),
                    )
                });
        }
    }
    for b in &c.bands {
        let poly: Vec<(f64, f64)> =
            b.x.iter()
                .zip(&b.hi)
                .map(|(x, y)| (*x, ty(*y).clamp(y0, y1)))
                .chain(
                    b.x.iter()
                        .zip(&b.lo)
                        .rev()
                        .map(|(x, y)| (*x, ty(*y).clamp(y0, y1))),
                )
                .collect();
        let color = b.color;
        let s = chart
            .draw_series(std::iter::once(Polygon::new(
                poly,
                color.mix(0.18).filled(),
            )))
            .map_err(|x| e(&x))?;
        if !b.label.is_empty() {
            s.label(&b.label).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.3).filled())
            });
        }
    }
    for (y, label) in &c.hlines {
        let s = chart
            .draw_series(LineSeries::new(
                vec![(x0, ty(*y)), (x1, ty(*y))],
                colors::GREY.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
        if !label.is_empty() {
            s.label(label).legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colors::GREY.stroke_width(1))
            });
        }
    }
    for l in &c.lines {
        let pts: Vec<(f64, f64)> =
            l.x.iter()
                .zip(&l.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect();
        let color = l.color;
        let style = color.stroke_width(2);
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
        };
        if l.secondary {
            let pts: Vec<(f64, f64)> = pts
                .into_iter()
                .map(|(x, y)| (x, (y / step).clamp(p0, p1)))
                .collect();
            let s = if l.dashed {
                chart
                    .draw_secondary_series(DashedLineSeries::new(pts, 6, 4, style))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_secondary_series(LineSeries::new(pts, style))
                    .map_err(|x| e(&x))?
            };
            if !l.label.is_empty() {
                s.label(&l.label).legend(legend);
            }
        } else {
            let pts: Vec<(f64, f64)> = pts
                .into_iter()
                .map(|(x, y)| (x, ty(y).clamp(y0, y1)))
                .collect();
            let s = if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                    .map_err(|x| e(&x))?
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(|x| e(&x))?
            };
            if !l.label.is_empty() {
                s.label(&l.label).legend(legend);
            }
        }
    }
    for m in &c.markers {
        let color = m.color;
        let pts: Vec<(f64, f64)> =
            m.x.iter()
                .zip(&m.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, ty(*y).clamp(y0, y1)))
                .collect();
        let s = chart
            .draw_series(
                pts.into_iter()
                    .map(|p| Cross::new(p, 4, color.stroke_width(2))),
            )
            .map_err(|x| e(&x))?;
        if !m.label.is_empty() {
            s.label(&m.label)
                .legend(move |(x, y)| Cross::new((x + 10, y), 4, color.stroke_width(2)));
        }
    }
    let labelled = c.lines.iter().filter(|l| !l.label.is_empty()).count()
        + c.markers.iter().filter(|m| !m.label.is_empty()).count()
        + c.hlines.iter().filter(|h| !h.1.is_empty()).count()
        + c.bands.iter().filter(|b| !b.label.is_empty()).count();
    if labelled > 0 {
        chart
            .configure_series_labels()
            .position(if c.legend_low {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::UpperRight
            })
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    draw_card(&card, &c.card)?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The text card under a figure: one line each, 13 px DejaVu Sans.
pub(super) fn draw_card<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    for (i, line) in lines.iter().enumerate() {
        area.draw(&Text::new(
            line.clone(),
            (16, 4 + 18 * i as i32),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(|x| x.to_string())?;
    }
    Ok(())
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Something drawn to a PNG or an SVG the same way: a [`Chart`] or a
/// [`super::heatmap::Heatmap`].
pub trait Figure {
    /// Draws the figure on `root`.
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

impl Figure for Chart {
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self)
    }
}

/// Draws `chart` to `path` (PNG or SVG by the extension), 1000 × 640 pixels, atomically.
pub fn render(chart: &impl Figure, path: &Path) -> Result<(), DrawError> {
    super::glyphs::init_fonts();
    let err = |detail: String| DrawError {
        path: path.to_path_buf(),
        detail,
    };
    let size = (1000, 640);
    let is_svg = path.extension().and_then(|e| e.to_str()) == Some("svg");
    if is_svg {
        let mut text = String::new();
        chart
            .draw_on(SVGBackend::with_string(&mut text, size).into_drawing_area())
            .map_err(err)?;
        crate::atomic::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))
            .map_err(|e| DrawError {
                path: path.to_path_buf(),
                detail: e.detail,
            })?;
    } else {
        // plotters encodes by the file name: draw into a temporary .png beside the target.
        let tmp = crate::atomic::temp_beside(path, ".png").map_err(|x| err(x.detail))?;
        chart
            .draw_on(
                super::glyphs::GlyphFix(BitMapBackend::new(tmp.path(), size)).into_drawing_area(),
            )
            .map_err(err)?;
        tmp.persist(path).map_err(|x| err(x.detail))?;
    }
    Ok(())
}
