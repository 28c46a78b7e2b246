//! Pictures for rotordynamics engineers (plotters, PNG and SVG, with the embedded DejaVu Sans
//! font: no system font or fontconfig needed): orbits, harmonic spectra, time histories.

use crate::atomic::write_atomic_with;
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
    });
}

/// Colours of up to four series (ψ = 0°, 90°, 180°, 270°).
pub const COLOURS: [RGBColor; 4] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

/// A drawing or encoding error of plotters or the PNG encoder (not of the physics).
fn err<E: std::fmt::Display>(e: E) -> Error {
    Error::Numerical(format!("drawing a picture: {e}"))
}

/// Draw with `f` into `base.png` and with `g` into `base.svg`: both drawn in memory first (a
/// drawing error writes nothing), then each written atomically ([`write_atomic_with`]: never
/// through a link planted at its temporary, never a half-written picture).
fn both(
    base: &Path,
    size: (u32, u32),
    f: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<()> + Copy,
    g: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
) -> Result<()> {
    font();
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    let mut pixels = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        f(&root)?;
        root.present().map_err(err)?;
    }
    let mut encoded = Vec::new();
    image::ImageEncoder::write_image(image::codecs::png::PngEncoder::new(&mut encoded), &pixels, size.0, size.1, image::ColorType::Rgb8)
        .map_err(err)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        g(&root)?;
        root.present().map_err(err)?;
    }
    write_atomic_with(&png, |w| w.write_all(&encoded), |_| Ok(()))?;
    write_atomic_with(&svg, |w| w.write_all(text.as_bytes()), |_| Ok(()))
}

/// A labelled (x, y) polyline set.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

fn bounds(series: &[Series], equal: bool) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64| {
        let d = (b - a).abs().max(1e-30) * 0.08;
        (a - d, b + d)
    };
    let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    if equal {
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        let half = ((xr.1 - xr.0).max(yr.1 - yr.0)) / 2.0;
        xr = (cx - half, cx + half);
        yr = (cy - half, cy + half);
    }
    (xr, yr)
}

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
    equal: bool,
    marker_first: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = bounds(series, equal);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart.configure_mesh().x_desc(xl).y_desc(yl).label_style(("sans-serif", 13)).draw().map_err(err)?;
    for (i, s) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            .map_err(err)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        if marker_first {
            if let Some(&p) = s.points.first() {
                // Once-per-revolution (Keyphasor) mark: the sample at shaft angle 0.
                chart.draw_series(std::iter::once(Circle::new(p, 5, c.filled()))).map_err(err)?;
            }
        }
    }
    if series.len() > 1 || !series.first().map(|s| s.label.is_empty()).unwrap_or(true) {
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Line plot (time histories), PNG + SVG at `base`.
pub fn lines(base: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    both(base, (900, 520), |a| draw_lines(a, title, xl, yl, series, false, false), |a| draw_lines(a, title, xl, yl, series, false, false))
}

/// Orbit (equal axes, once-per-revolution mark), PNG + SVG at `base`.
pub fn orbit(base: &Path, title: &str, xl: &str, yl: &str, series: &[Series]) -> Result<()> {
    both(base, (640, 640), |a| draw_lines(a, title, xl, yl, series, true, true), |a| draw_lines(a, title, xl, yl, series, true, true))
}

/// Harmonic stems: one panel per series, amplitude of orders 0..=max (0X omitted), PNG + SVG.
pub fn harmonic_panels(base: &Path, title: &str, yl: &str, panels: &[(String, Vec<f64>)]) -> Result<()> {
    fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, yl: &str, panels: &[(String, Vec<f64>)]) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let area = area.titled(title, ("sans-serif", 20)).map_err(err)?;
        let cells = area.split_evenly((panels.len().div_ceil(2), 2.min(panels.len())));
        for (i, ((label, amps), cell)) in panels.iter().zip(cells.iter()).enumerate() {
            let top = amps.iter().skip(1).fold(0.0f64, |m, &v| m.max(v)).max(1e-30) * 1.15;
            let n = amps.len();
            let mut chart = ChartBuilder::on(cell)
                .caption(label, ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(64)
                .build_cartesian_2d(0.5f64..(n as f64 - 0.5), 0.0..top)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("harmonic order (multiple of the running speed)")
                .y_desc(yl)
                .x_labels(n)
                .x_label_formatter(&|v| format!("{:.0}X", v))
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(err)?;
            let c = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(
                    amps.iter()
                        .enumerate()
                        .skip(1)
                        .map(|(k, &a)| Rectangle::new([(k as f64 - 0.18, 0.0), (k as f64 + 0.18, a)], c.filled())),
                )
                .map_err(err)?;
        }
        Ok(())
    }
    both(base, (1000, 700), |a| draw(a, title, yl, panels), |a| draw(a, title, yl, panels))
}

/// One panel of [`harmonic_fit`]: label, measured and fitted amplitudes of 1X…, and the noise σ
/// of each order (units of the channel).
pub struct FitPanel {
    /// Panel title.
    pub label: String,
    /// Measured amplitudes, order 1 first.
    pub measured: Vec<f64>,
    /// Fitted amplitudes.
    pub fitted: Vec<f64>,
    /// Noise σ per order.
    pub sigma: Vec<f64>,
}

/// Measured (bars) against fitted (crosses) harmonic amplitudes per channel, on a log scale with
/// the noise σ as a dashed line, PNG + SVG at `base`.
pub fn harmonic_fit(base: &Path, title: &str, panels: &[FitPanel]) -> Result<()> {
    fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, panels: &[FitPanel]) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let area = area.titled(title, ("sans-serif", 20)).map_err(err)?;
        let cells = area.split_evenly((panels.len().div_ceil(2), 2.min(panels.len()).max(1)));
        for (p, cell) in panels.iter().zip(cells.iter()) {
            let all = p.measured.iter().chain(&p.fitted).chain(&p.sigma).copied().filter(|v| *v > 0.0 && v.is_finite());
            let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            let (lo, hi) = if hi > 0.0 { (lo / 3.0, hi * 3.0) } else { (1e-12, 1.0) };
            let n = p.measured.len();
            let mut chart = ChartBuilder::on(cell)
                .caption(&p.label, ("sans-serif", 14))
                .margin(6)
                .x_label_area_size(28)
                .y_label_area_size(64)
                .build_cartesian_2d(0.5f64..(n as f64 + 0.5), (lo..hi).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(n)
                .x_label_formatter(&|v| format!("{:.0}X", v))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 10))
                .draw()
                .map_err(err)?;
            let c = COLOURS[0];
            chart
                .draw_series(
                    p.measured.iter().enumerate().map(|(k, &a)| {
                        Rectangle::new([(k as f64 + 1.0 - 0.2, lo), (k as f64 + 1.0 + 0.2, a.max(lo))], c.mix(0.6).filled())
                    }),
                )
                .map_err(err)?
                .label("measured")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
            let f = COLOURS[1];
            chart
                .draw_series(p.fitted.iter().enumerate().map(|(k, &a)| Cross::new((k as f64 + 1.0, a.max(lo)), 6, f.stroke_width(2))))
                .map_err(err)?
                .label("fitted")
                .legend(move |(x, y)| Cross::new((x + 5, y), 5, f.stroke_width(2)));
            chart
                .draw_series(DashedLineSeries::new(
                    p.sigma.iter().enumerate().map(|(k, &s)| (k as f64 + 1.0, s.max(lo))),
                    5,
                    4,
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(err)?
                .label("noise σ")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 12, y)], BLACK.mix(0.6)));
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .label_font(("sans-serif", 10))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }
    let rows = panels.len().div_ceil(2) as u32;
    both(base, (1100, 60 + 260 * rows.max(1)), |a| draw(a, title, panels), |a| draw(a, title, panels))
}
