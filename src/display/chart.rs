//! One line chart drawn twice, as PNG and as SVG, with `plotters` (text in the bundled
//! DejaVu Sans through ab_glyph, so no system font library is needed; the PNG is encoded by
//! `image`, the crate's one PNG encoder).

use crate::error::{Error, Result};
use crate::output::write_atomic;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// The font every chart's text uses, registered once under this family name.
const FAMILY: &str = "sans-serif";
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Pixels of the PNG (and user units of the SVG).
pub const SIZE: (u32, u32) = (1200, 640);

/// The strip right of the plot that holds the legend, so it never covers a curve.
const LEGEND_WIDTH: u32 = 300;

/// The colour index of the Monte Carlo reference curves (black).
pub const MONTE_CARLO: usize = usize::MAX;

/// Fifteen colours, one per basis pair: Tableau's ten (distinct, legible on white; its grey
/// last) and five darker ones.
const PALETTE: [RGBColor; 15] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 63, 92),
    RGBColor(122, 81, 149),
    RGBColor(0, 110, 60),
    RGBColor(160, 81, 0),
    RGBColor(90, 90, 30),
    RGBColor(127, 127, 127),
];

/// The palette index of a basis pair's curves, the same in every chart (a solver's curves
/// share their pair's colour and differ by stroke).
pub fn pair_color(pair: crate::basis::BasisPair) -> usize {
    crate::basis::BasisPair::ALL
        .iter()
        .position(|&p| p == pair)
        .unwrap_or(0)
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stroke {
    /// A solid line with a marker at each point.
    Solid,
    /// A dashed line with markers (references, extrapolations).
    Dashed,
    /// A dotted line with markers (a second variant of the same curve).
    Dotted,
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend's text.
    pub name: String,
    /// (x, y) in data units, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// An index into the palette (the same pair keeps its colour across charts).
    pub color: usize,
    /// Line style.
    pub stroke: Stroke,
}

/// An axis: its label and whether it is logarithmic.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The label.
    pub label: String,
    /// Base-10 logarithmic scale (non-positive values are left out).
    pub log: bool,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.into(),
            log: false,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: &str) -> Axis {
        Axis {
            label: label.into(),
            log: true,
        }
    }

    /// Whether `v` can be drawn on this axis.
    fn shows(&self, v: f64) -> bool {
        v.is_finite() && (!self.log || v > 0.0)
    }
}

/// A line chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// The title (one line).
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The curves.
    pub series: Vec<Series>,
}

/// A tick label: three significant digits, scientific outside [0.01, 10⁵).
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(0.01..1e5).contains(&a) {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    } else {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').into()
        } else {
            s
        }
    }
}

impl Chart {
    /// The drawable points of each series.
    fn plotted(&self) -> Vec<Vec<(f64, f64)>> {
        self.series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| self.x.shows(x) && self.y.shows(y))
                    .collect()
            })
            .collect()
    }

    /// Writes `STEM.png` and `STEM.svg`; returns both paths.
    pub fn write(&self, stem: &Path) -> Result<[PathBuf; 2]> {
        REGISTER.call_once(|| {
            // The bundled font is a valid TrueType file (checked by the first chart test); if
            // it were not, text would fail to draw and `write` would report that error.
            let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
        });
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let mut rgb = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            self.draw(root).map_err(|e| draw_error(&png, &e))?;
        }
        let image = image::RgbImage::from_raw(SIZE.0, SIZE.1, rgb).ok_or_else(|| {
            Error::Option(format!("{}: chart buffer of the wrong size", png.display()))
        })?;
        write_atomic(&png, |w| {
            let mut bytes = Vec::new();
            image
                .write_to(
                    &mut std::io::Cursor::new(&mut bytes),
                    image::ImageFormat::Png,
                )
                .map_err(|e| Error::Option(format!("{}: {e}", png.display())))?;
            w.write_all(&bytes).map_err(|e| Error::write(&png, e))
        })?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
            self.draw(root).map_err(|e| draw_error(&svg, &e))?;
        }
        write_atomic(&svg, |w| {
            w.write_all(text.as_bytes())
                .map_err(|e| Error::write(&svg, e))
        })?;
        Ok([png, svg])
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let plotted = self.plotted();
        let (x0, x1) = span(&self.x, plotted.iter().flatten().map(|p| p.0));
        let (y0, y1) = span(&self.y, plotted.iter().flatten().map(|p| p.1));
        // Each combination of scales is its own coordinate type; a log axis gets its ticks
        // at 1, 2, 5 × 10^k (plotters' own start at the first power of ten in the range).
        let log = |a: f64, b: f64| (a..b).log_scale().with_key_points(log_ticks(a, b));
        match (self.x.log, self.y.log) {
            (true, true) => self.draw_in(root, log(x0, x1), log(y0, y1)),
            (true, false) => self.draw_in(root, log(x0, x1), y0..y1),
            (false, true) => self.draw_in(root, x0..x1, log(y0, y1)),
            (false, false) => self.draw_in(root, x0..x1, y0..y1),
        }
    }

    fn draw_in<DB, X, Y>(
        &self,
        root: DrawingArea<DB, Shift>,
        x: X,
        y: Y,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FAMILY, 22))
            .margin(16)
            .margin_right(16 + LEGEND_WIDTH)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .x_desc(&self.x.label)
            .y_desc(&self.y.label)
            .x_labels(12)
            .y_labels(12)
            .x_label_formatter(&|v| number(*v))
            .y_label_formatter(&|v| number(*v))
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(245, 245, 245))
            .draw()?;
        for (s, points) in self.series.iter().zip(self.plotted()) {
            let color = color(s.color);
            let style = ShapeStyle::from(color).stroke_width(2);
            match s.stroke {
                Stroke::Solid => {
                    chart.draw_series(LineSeries::new(points.iter().copied(), style))?;
                }
                Stroke::Dashed | Stroke::Dotted => {
                    let (dash, gap) = if s.stroke == Stroke::Dashed {
                        (8, 5)
                    } else {
                        (2, 4)
                    };
                    chart.draw_series(DashedLineSeries::new(
                        points.iter().copied(),
                        dash,
                        gap,
                        style,
                    ))?;
                }
            }
            chart.draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, ShapeStyle::from(color).filled())),
            )?;
        }
        // The legend, by hand in the strip on the right: a sample of each line, its name.
        let (plot_x, plot_y) = chart.plotting_area().get_pixel_range();
        let x = plot_x.end + 24;
        for (k, s) in self.series.iter().enumerate() {
            let y = plot_y.start + 8 + 22 * k as i32;
            let color = color(s.color);
            let style = ShapeStyle::from(color).stroke_width(2);
            match s.stroke {
                Stroke::Solid => root.draw(&PathElement::new(vec![(x, y), (x + 28, y)], style))?,
                Stroke::Dashed => {
                    root.draw(&PathElement::new(vec![(x, y), (x + 7, y)], style))?;
                    root.draw(&PathElement::new(vec![(x + 21, y), (x + 28, y)], style))?;
                }
                Stroke::Dotted => {
                    for k in 0..5 {
                        let a = x + 6 * k;
                        root.draw(&PathElement::new(vec![(a, y), (a + 2, y)], style))?;
                    }
                }
            }
            root.draw(&Circle::new(
                (x + 14, y),
                3,
                ShapeStyle::from(color).filled(),
            ))?;
            root.draw(&Text::new(
                s.name.clone(),
                (x + 36, y - 8),
                (FAMILY, 14).into_font().color(&BLACK),
            ))?;
        }
        root.present()?;
        Ok(())
    }
}

/// The drawn range of an axis: the values' extent (positive ones on a log axis), padded.
fn span(axis: &Axis, values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for v in values {
        (lo, hi) = (lo.min(v), hi.max(v));
    }
    if lo > hi {
        return if axis.log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if axis.log {
        let (a, b) = if hi > lo {
            (lo, hi)
        } else {
            (lo / 2.0, hi * 2.0)
        };
        let pad = (b / a).powf(0.05);
        (a / pad, b * pad)
    } else {
        let d = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
        (lo - d, hi + d)
    }
}

/// Ticks of a log axis over [lo, hi]: 1, 2, 5 × 10^k, or 1 … 9 × 10^k when that gives
/// fewer than four.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let pick = |mantissas: &[f64]| -> Vec<f64> {
        let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| (lo..=hi).contains(v))
            .collect()
    };
    let ticks = pick(&[1.0, 2.0, 5.0]);
    if ticks.len() >= 4 {
        ticks
    } else {
        pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// A palette colour; [`MONTE_CARLO`] is black.
fn color(index: usize) -> RGBColor {
    if index == MONTE_CARLO {
        BLACK
    } else {
        PALETTE[index % PALETTE.len()]
    }
}

fn draw_error<E: std::error::Error + Send + Sync>(
    path: &Path,
    e: &DrawingAreaErrorKind<E>,
) -> Error {
    Error::Option(format!("{}: drawing the chart failed: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_numbers_are_short() {
        assert_eq!(number(0.001), "1e-3");
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(12.5), "12.5");
        assert_eq!(number(3162.0), "3162");
        assert_eq!(number(1e6), "1e6");
    }

    #[test]
    fn log_ticks_cover_the_range() {
        assert_eq!(log_ticks(1.1, 40.0), vec![2.0, 5.0, 10.0, 20.0]);
        assert_eq!(log_ticks(0.02, 30.0).len(), 10);
        assert_eq!(log_ticks(1.5, 4.5), vec![2.0, 3.0, 4.0]);
    }

    #[test]
    fn a_chart_is_written_as_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let chart = Chart {
            title: "error against time".into(),
            x: Axis::log("time (s)"),
            y: Axis::log("error (%)"),
            series: vec![Series {
                name: "constant/linear".into(),
                points: vec![(0.1, 30.0), (1.0, 10.0), (10.0, 3.0), (-1.0, 1.0)],
                color: 0,
                stroke: Stroke::Solid,
            }],
        };
        let [png, svg] = chart.write(&dir.path().join("c")).unwrap();
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), SIZE);
        // Something other than the white background was drawn: the curve's colour appears.
        assert!(img.pixels().any(|p| p.0 == [31, 119, 180]));
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("constant/linear"));
    }
}
