//! Line charts for steer-by-switch, rendered to SVG text and PNG bytes.
//!
//! A thin layer over `plotters`: a [`Chart`] is data (title, axis labels with units,
//! series), rendering is a pure function of it, so the same chart gives the same bytes.
//! The PNG text uses the bundled DejaVu Sans font (registered with plotters'
//! `ab_glyph` backend) so it renders on a headless machine without fontconfig.
//! Files are not written here: callers write the returned bytes atomically.
#![warn(missing_docs)]

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, see `assets/fonts/DejaVu-LICENSE.txt`).
static FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Line colours: distinct on white and for the common colour-vision deficiencies
/// (Okabe–Ito palette, without its yellow).
const PALETTE: [RGBColor; 7] = [
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
];

/// Image size in pixels (PNG) and user units (SVG).
pub const SIZE: (u32, u32) = (960, 600);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// A solid line.
    Solid,
    /// A dashed line (reference values, such as the paper's constant level).
    Dashed,
    /// Steps: the value holds until the next point (switch and coil states).
    Step,
}

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points, in x order.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub stroke: Stroke,
}

impl Series {
    /// A solid series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            stroke: Stroke::Solid,
        }
    }

    /// A dashed series.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            stroke: Stroke::Dashed,
        }
    }

    /// A stepped series.
    pub fn step(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            stroke: Stroke::Step,
        }
    }
}

/// A line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title at the top.
    pub title: String,
    /// X-axis label with unit, e.g. `time [s]`.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Logarithmic y axis (only positive values are drawn).
    pub log_y: bool,
    /// The lines.
    pub series: Vec<Series>,
}

impl Chart {
    /// A chart with no series yet.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_y: false,
            series: vec![],
        }
    }

    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Use a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Render as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        // text layout measures glyphs even for SVG output
        register_bundled_font();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        Ok(svg)
    }

    /// Render as PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        register_bundled_font();
        render_png(SIZE, |root| self.draw(root))
    }

    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let pts = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
        };
        let pts_y = || pts().filter(|(_, y)| !self.log_y || *y > 0.0);
        let (mut x0, mut x1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (x, _)| {
            (a.min(*x), b.max(*x))
        });
        let (mut y0, mut y1) = pts_y().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, y)| {
            (a.min(*y), b.max(*y))
        });
        if !x0.is_finite() {
            (x0, x1) = (0.0, 1.0);
        }
        if !y0.is_finite() {
            (y0, y1) = if self.log_y { (0.1, 1.0) } else { (0.0, 1.0) };
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let y = if self.log_y {
            (y0 / 2.0, y1 * 2.0)
        } else {
            let pad = if y1 > y0 {
                0.05 * (y1 - y0)
            } else {
                0.5 * y0.abs().max(1.0)
            };
            (y0 - pad, y1 + pad)
        };
        ((x0, x1), y)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(err)?;
        let ((x0, x1), (y0, y1)) = self.bounds();
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80);
        if self.log_y {
            let mut chart = builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .label_style(("sans-serif", 14))
                .y_label_formatter(&|v| format!("{v:.3e}"))
                .draw()
                .map_err(err)?;
            for (i, s) in self.series.iter().enumerate() {
                let pts: Vec<_> = s.points.iter().copied().filter(|(_, y)| *y > 0.0).collect();
                draw_series(&mut chart, s, pts, i)?;
            }
            finish_legend(&mut chart)
        } else {
            let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            for (i, s) in self.series.iter().enumerate() {
                draw_series(&mut chart, s, s.points.clone(), i)?;
            }
            finish_legend(&mut chart)
        }
    }
}

/// Charts stacked vertically in one image, sharing its width (e.g. wheel angle above
/// lever travel above coil currents, all against the same time axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Stack {
    /// The panels, top to bottom.
    pub charts: Vec<Chart>,
}

/// Height of one stacked panel, pixels.
pub const PANEL_HEIGHT: u32 = 300;

impl Stack {
    /// A stack of `charts`.
    pub fn new(charts: Vec<Chart>) -> Self {
        Self { charts }
    }

    fn size(&self) -> (u32, u32) {
        (SIZE.0, PANEL_HEIGHT * self.charts.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((self.charts.len().max(1), 1));
        for (chart, area) in self.charts.iter().zip(panels.iter()) {
            chart.draw(area)?;
        }
        Ok(())
    }

    /// Render as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        register_bundled_font();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size()).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(err)?;
        }
        Ok(svg)
    }

    /// Render as PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        register_bundled_font();
        render_png(self.size(), |root| self.draw(root))
    }
}

/// Draw into an RGB buffer of `size` with `draw`, then encode it as PNG.
fn render_png(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    let (w, h) = size;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(&rgb).map_err(err)?;
    }
    Ok(out)
}

fn draw_series<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    s: &Series,
    points: Vec<(f64, f64)>,
    index: usize,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let color = PALETTE[index % PALETTE.len()];
    let style = ShapeStyle::from(color).stroke_width(2);
    let points = if s.stroke == Stroke::Step {
        steps(&points)
    } else {
        points
    };
    let anno = match s.stroke {
        Stroke::Dashed => chart
            .draw_series(DashedLineSeries::new(points, 8, 5, style))
            .map_err(err)?,
        Stroke::Solid | Stroke::Step => chart.draw_series(LineSeries::new(points, style)).map_err(err)?,
    };
    anno.label(s.label.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    Ok(())
}

fn finish_legend<'a, DB, X, Y>(chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}

/// Turn points into a staircase: each value holds until the next x.
fn steps(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * 2);
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            out.push((p.0, points[i - 1].1));
        }
        out.push(*p);
    }
    out
}

fn register_bundled_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF compiled into the binary; registration only fails on an invalid font.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT_TTF);
    });
}

/// A chart could not be drawn or encoded.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the chart: {0}")]
pub struct PlotError(String);

fn err(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Chart {
        Chart::new("Test", "time [s]", "power [W]")
            .with(Series::line(
                "a",
                (0..50)
                    .map(|i| (i as f64 * 0.02, (i as f64).sin() + 2.0))
                    .collect(),
            ))
            .with(Series::dashed("b", vec![(0.0, 1.5), (1.0, 1.5)]))
            .with(Series::step("c", vec![(0.0, 0.0), (0.5, 1.0), (1.0, 1.0)]))
    }

    #[test]
    fn svg_is_well_formed_xml_with_title_and_labels() {
        let svg = sample().to_svg().unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("valid SVG");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let texts: Vec<_> = doc.descendants().filter_map(|n| n.text()).collect();
        assert!(texts.iter().any(|t| t.contains("Test")));
        assert!(texts.iter().any(|t| t.contains("power [W]")));
    }

    #[test]
    fn png_decodes_to_the_chart_size_and_has_text_pixels() {
        let png_bytes = sample().to_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(&png_bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), SIZE);
        // dark pixels in the title strip (text drawn with the bundled font)
        let row_bytes = info.line_size;
        let dark = (0..40)
            .flat_map(|y| (0..info.width as usize).map(move |x| (x, y)))
            .filter(|(x, y)| buf[y * row_bytes + x * 3] < 100)
            .count();
        assert!(dark > 50, "title text should render, found {dark} dark pixels");
    }

    #[test]
    fn log_chart_skips_non_positive_values_and_renders() {
        let c = Chart::new("log", "x", "y")
            .log_y()
            .with(Series::line("s", vec![(0.0, 0.0), (1.0, 0.1), (2.0, 100.0)]));
        assert!(c.to_png().is_ok());
        assert!(c.to_svg().is_ok());
    }

    #[test]
    fn rendering_is_deterministic() {
        assert_eq!(sample().to_png().unwrap(), sample().to_png().unwrap());
        assert_eq!(sample().to_svg().unwrap(), sample().to_svg().unwrap());
    }

    #[test]
    fn stack_renders_one_panel_per_chart() {
        let st = Stack::new(vec![sample(), sample(), sample()]);
        let png_bytes = st.to_png().unwrap();
        let info = png::Decoder::new(std::io::Cursor::new(&png_bytes))
            .read_info()
            .unwrap()
            .info()
            .clone();
        assert_eq!((info.width, info.height), (SIZE.0, 3 * PANEL_HEIGHT));
        let svg = st.to_svg().unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let titles = doc
            .descendants()
            .filter(|n| n.is_element() && n.text().is_some_and(|t| t.trim() == "Test"))
            .count();
        assert_eq!(titles, 3);
    }

    #[test]
    fn steps_hold_each_value_until_the_next_point() {
        assert_eq!(
            steps(&[(0.0, 1.0), (1.0, 2.0)]),
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 2.0)]
        );
    }
}
