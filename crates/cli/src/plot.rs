//! Plots of experiment tables (PNG), with plotters. The font is embedded (DejaVu Sans, licence beside it in
//! `assets/`) so that plots render the same on machines without fonts installed.

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use hri_report::Row;
use plotters::coord::Shift;
use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// One panel: several series over the same x axis.
pub struct Panel<'a> {
    /// Panel caption.
    pub title: String,
    /// Y axis label.
    pub y_label: String,
    /// (legend label, rows in x order).
    pub series: Vec<(String, Vec<&'a Row>)>,
    /// Logarithmic y axis.
    pub log_y: bool,
}

fn register_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok =
        *ONCE.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(anyhow!("the embedded plot font did not load")) }
}

const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(227, 119, 194),
];

/// Draws a `size` picture with `draw` into memory and writes it to `path` as a PNG. The PNG is written with
/// `image` rather than plotters' own encoder, which would build a second, older `image` into the binary.
fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    register_font()?;
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        draw(&root)?;
        root.present().map_err(|e| anyhow!("drawing {}: {e}", path.display()))?;
    }
    image::save_buffer_with_format(
        path,
        &rgb,
        size.0,
        size.1,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .with_context(|| format!("writing {}", path.display()))
}

/// Draws the panels side by side into a PNG: each series as a line with its 95% intervals as error bars.
pub fn write_plot(path: &Path, title: &str, x_label: &str, panels: &[Panel<'_>]) -> Result<()> {
    let width = 640 * panels.len().max(1) as u32;
    write_png(path, (width, 520), |root| draw_plot(root, path, title, x_label, panels))
}

fn draw_plot(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel<'_>],
) -> Result<()> {
    let root = root.titled(title, ("sans-serif", 24)).map_err(|e| anyhow!("{e}"))?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let points: Vec<&Row> = panel.series.iter().flat_map(|(_, rows)| rows.iter().copied()).collect();
        let finite = |v: f64| v.is_finite();
        let xs: Vec<f64> = points.iter().map(|r| r.x).filter(|v| finite(*v)).collect();
        let ys: Vec<f64> =
            points.iter().flat_map(|r| [r.ci_low, r.ci_high, r.mean]).filter(|v| finite(*v)).collect();
        if xs.is_empty() || ys.is_empty() {
            continue;
        }
        let (x0, x1) = (
            xs.iter().cloned().fold(f64::INFINITY, f64::min),
            xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        let pad_x = ((x1 - x0) * 0.05).max(1e-3);
        let (mut y0, mut y1) = (
            ys.iter().cloned().fold(f64::INFINITY, f64::min),
            ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
        let mut builder = ChartBuilder::on(area);
        builder
            .caption(&panel.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64);
        let draw_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(&panel.y_label)
                    .label_style(("sans-serif", 13))
                    .draw()
                    .map_err(|e| draw_err(&e))?;
                for (k, (label, rows)) in panel.series.iter().enumerate() {
                    let colour = COLOURS[k % COLOURS.len()];
                    let line: Vec<(f64, f64)> =
                        rows.iter().filter(|r| r.mean.is_finite()).map(|r| (r.x, r.mean)).collect();
                    chart
                        .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                        .map_err(|e| draw_err(&e))?
                        .label(label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                        });
                    chart
                        .draw_series(line.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                        .map_err(|e| draw_err(&e))?;
                    chart
                        .draw_series(
                            rows.iter().filter(|r| r.ci_low.is_finite() && r.ci_high.is_finite()).map(|r| {
                                ErrorBar::new_vertical(
                                    r.x,
                                    r.ci_low,
                                    r.mean,
                                    r.ci_high,
                                    colour.stroke_width(1),
                                    8,
                                )
                            }),
                        )
                        .map_err(|e| draw_err(&e))?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 13))
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| draw_err(&e))?;
            }};
        }
        if panel.log_y {
            y0 = ys.iter().cloned().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min).max(1e-9);
            y1 = y1.max(y0 * 10.0);
            draw!(
                builder
                    .build_cartesian_2d((x0 - pad_x)..(x1 + pad_x), (y0 / 2.0..y1 * 2.0).log_scale())
                    .map_err(|e| draw_err(&e))?
            );
        } else {
            let pad_y = ((y1 - y0) * 0.08).max(1e-6);
            y0 -= pad_y;
            y1 += pad_y;
            draw!(builder.build_cartesian_2d((x0 - pad_x)..(x1 + pad_x), y0..y1).map_err(|e| draw_err(&e))?);
        }
    }
    Ok(())
}

/// Grouped bars: for each category on the x axis, one bar per series (e.g. each component's and the merged
/// probability of each class, as in a recognition's evidence chart).
pub fn write_bars(
    path: &Path,
    title: &str,
    categories: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    write_png(path, (1100, 520), |root| draw_bars(root, path, title, categories, series))
}

fn draw_bars(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    path: &Path,
    title: &str,
    categories: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    let draw_err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let n = categories.len().max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(60)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..n as f64, 0.0..1.05)
        .map_err(|e| draw_err(&e))?;
    let cats = categories.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n * 2 + 1)
        .x_label_formatter(&move |x| {
            let i = (x - 0.5).round();
            if (x - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
                cats.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("probability")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| draw_err(&e))?;
    let width = 0.8 / series.len().max(1) as f64;
    for (k, (label, values)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(values.iter().enumerate().map(|(i, v)| {
                let x0 = i as f64 + 0.1 + k as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width * 0.9, *v)], colour.filled())
            }))
            .map_err(|e| draw_err(&e))?
            .label(label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| draw_err(&e))?;
    Ok(())
}
