//! One figure: axes, series and markers, drawn with plotters to PNG and SVG alike.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (900, 600);

/// How a series is drawn.
#[derive(Clone, Debug)]
pub enum Style {
    /// A solid line.
    Line,
    /// A dashed line (predictions, references).
    Dashed,
    /// Points.
    Points,
    /// A filled band between `points` (upper edge) and this lower edge, sampled at the same abscissas.
    Band(Vec<f64>),
}

/// A named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: Style,
}

/// A figure.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    /// Caption.
    pub title: String,
    /// Abscissa label (with unit).
    pub x_label: String,
    /// Ordinate label (with unit).
    pub y_label: String,
    /// Decimal logarithmic abscissa.
    pub log_x: bool,
    /// Decimal logarithmic ordinate.
    pub log_y: bool,
    /// Series.
    pub series: Vec<Series>,
    /// Vertical marker lines at these abscissas (e.g. the experimental sieves), with their legend.
    pub markers: Option<(String, Vec<f64>)>,
    /// Corner of the legend.
    pub legend: Legend,
}

/// Corner of a figure's legend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    /// Upper right (the default).
    #[default]
    UpperRight,
    /// Lower right, for curves rising to the upper right.
    LowerRight,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(0, 0, 0),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

/// A tick of a logarithmic axis: two significant digits (3.2, 16, 0.0032, 1.2e5).
fn two_significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..4).contains(&e) {
        format!("{x:.*}", (1 - e).max(0) as usize)
    } else {
        format!("{x:.1e}")
    }
}

/// A tick of a linear axis (the mesh picks round values): trailing zeros dropped, exponent form for
/// very small or large magnitudes.
fn plain(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A tick of a linear axis spanning `span`: [`plain`], with a tick that is zero but for the round-off
/// of the mesh's steps (a 1.4e-17 seen on a strain axis from -0.1) written 0.
fn linear_tick(v: f64, span: f64) -> String {
    plain(if v.abs() <= 1e-9 * span.abs() { 0.0 } else { v })
}

static FONT: std::sync::Once = std::sync::Once::new();

fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans ships with the program (assets/fonts, Bitstream Vera licence): PNG text needs a
        // font and a fresh machine may have none.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/fonts/DejaVuSans.ttf"),
        );
    });
}

impl Figure {
    fn map(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        let x = if self.log_x { x.log10() } else { x };
        let y = if self.log_y { y.log10() } else { y };
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if !lo.is_finite() {
            return 0.0..1.0;
        }
        let pad = if hi > lo {
            0.04 * (hi - lo)
        } else {
            0.5 * lo.abs().max(1.0)
        };
        (lo - pad)..(hi + pad)
    }

    /// Writes `stem.png` and `stem.svg`; returns their paths.
    pub fn save(&self, stem: &Path) -> Result<Vec<PathBuf>, String> {
        register_font();
        // Appended, not `with_extension`: stems like `grading_0.14MPa` hold a dot.
        let with = |ext: &str| {
            let mut name = stem.file_name().unwrap_or_default().to_os_string();
            name.push(ext);
            stem.with_file_name(name)
        };
        let (png, svg) = (with(".png"), with(".svg"));
        let fail =
            |p: &Path, e: Box<dyn std::error::Error>| format!("cannot draw {}: {e}", p.display());
        // Bitmap lines are 1 px: plotters' raster fills wider lines as polygons, and a near-vertical
        // segment (the force drop at a breakage) then leaves a stroke across the whole image.
        self.draw(BitMapBackend::new(&png, SIZE).into_drawing_area(), 1)
            .map_err(|e| fail(&png, e))?;
        self.draw(SVGBackend::new(&svg, SIZE).into_drawing_area(), 2)
            .map_err(|e| fail(&svg, e))?;
        Ok(vec![png, svg])
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
        width: u32,
    ) -> Result<(), Box<dyn std::error::Error>>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let mapped: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| s.points.iter().filter_map(|&p| self.map(p)).collect())
            .collect();
        let lower: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| match &s.style {
                Style::Band(lo) => s
                    .points
                    .iter()
                    .zip(lo)
                    .filter_map(|(&(x, _), &y)| self.map((x, y)))
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        let all = || mapped.iter().chain(&lower).flatten();
        let xr = Self::range(all().map(|p| p.0));
        let yr = Self::range(all().map(|p| p.1));
        let (log_x, log_y) = (self.log_x, self.log_y);
        let tick = |v: f64, log: bool, span: f64| {
            if log {
                two_significant(10f64.powf(v))
            } else {
                linear_tick(v, span)
            }
        };
        let (x_span, y_span) = (xr.end - xr.start, yr.end - yr.start);
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(18)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(xr.clone(), yr.clone())?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&|v| tick(*v, log_x, x_span))
            .y_label_formatter(&|v| tick(*v, log_y, y_span))
            .label_style(("sans-serif", 14))
            .draw()?;
        if let Some((label, xs)) = &self.markers {
            let style = RGBColor(150, 150, 150).stroke_width(1);
            let lines: Vec<Vec<(f64, f64)>> = xs
                .iter()
                .filter_map(|&x| {
                    self.map((x, 1.0))
                        .map(|(mx, _)| vec![(mx, yr.start), (mx, yr.end)])
                })
                .collect();
            let mut first = true;
            for l in lines {
                let s = chart.draw_series(LineSeries::new(l, style))?;
                if first {
                    s.label(label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                    first = false;
                }
            }
        }
        for (k, s) in self.series.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let pts = mapped[k].clone();
            let drawn = match &s.style {
                Style::Line => chart.draw_series(LineSeries::new(pts, c.stroke_width(width)))?,
                Style::Dashed => {
                    chart.draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(width)))?
                }
                Style::Points => {
                    chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))?
                }
                Style::Band(_) => {
                    let mut poly = pts.clone();
                    poly.extend(lower[k].iter().rev());
                    chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.35).filled())))?
                }
            };
            drawn.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
            });
        }
        chart
            .configure_series_labels()
            .position(match self.legend {
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 14))
            .draw()?;
        root.present()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_well() {
        assert_eq!(two_significant(3.162), "3.2");
        assert_eq!(two_significant(15.849), "16");
        assert_eq!(two_significant(0.0031623), "0.0032");
        assert_eq!(two_significant(125_000.0), "1.2e5");
        assert_eq!(plain(0.25), "0.25");
        assert_eq!(plain(-0.0), "0");
        assert_eq!(plain(2.0e-5), "2.0e-5");
        assert_eq!(linear_tick(1.4e-17, 0.18), "0");
        assert_eq!(linear_tick(2.0e-5, 0.18), "2.0e-5");
    }
}
