//! PNG pictures: ΔW maps in the paper's style (time or axle position on x,
//! frequency in Hz on y, a colour bar, the damaged element's entry and exit
//! as white lines), sensitivity heatmaps and Monte-Carlo histograms.
//! Text uses DejaVu Sans embedded in the binary (no system fonts); every
//! picture is drawn into a temporary file and renamed into place.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::cwt::KernelSpec;
use crate::error::{Error, Result};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn fonts() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Backend("embedded font could not be loaded".into()))
    }
}

fn perr(e: impl std::fmt::Display) -> Error {
    Error::Backend(format!("plot: {e}"))
}

/// Draws into a temporary `.png` beside `path`, then renames it over `path`.
fn atomic_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    fonts()?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".driveby-")
        .suffix(".png")
        .tempfile_in(dir)
        .map_err(|e| Error::io(dir, e))?;
    {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        draw(root.clone())?;
        root.present().map_err(perr)?;
    }
    crate::io::make_readable(tmp.as_file(), path)?;
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// The "jet" colour map of MATLAB figures, `t` in [0, 1].
pub fn jet(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = |x: f64| ((1.5 - x.abs()).clamp(0.0, 1.0) * 255.0) as u8;
    RGBColor(c(4.0 * t - 3.0), c(4.0 * t - 2.0), c(4.0 * t - 1.0))
}

/// A map to draw.
pub struct MapPicture<'a> {
    /// `[scales × n]` values; |value| is drawn.
    pub data: &'a [f32],
    /// Scales (samples) of the rows.
    pub scales: &'a [f64],
    /// The wavelet and precision (for the rows' frequencies).
    pub kernel: KernelSpec,
    /// Samples per row.
    pub n: usize,
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Channel axle's distance behind the front axle (m).
    pub axle_offset: f64,
    /// x axis: the channel axle's position (m) instead of time (s).
    pub by_position: bool,
    /// Title.
    pub title: &'a str,
    /// Second line (scenario label).
    pub subtitle: &'a str,
    /// Damaged element [start, end] (m).
    pub element: Option<(f64, f64)>,
    /// Location estimate and band peak, as the channel axle's position (m).
    pub marker: Option<(f64, f64)>,
    /// What the marker is, in the legend: the table column it is read from
    /// (e.g. `location_m (summary.csv)`).
    pub marker_label: &'a str,
}

/// Draws a |map| picture.
pub fn map_png(path: &Path, p: &MapPicture) -> Result<()> {
    map_png_labelled(path, p, "|ΔW|")
}

/// [`map_png`] with the colour bar labelled `bar_label` (e.g. `|z|`).
pub fn map_png_labelled(path: &Path, p: &MapPicture, bar_label: &str) -> Result<()> {
    let ns = p.scales.len();
    let n = p.n;
    let freqs: Vec<f64> = p
        .scales
        .iter()
        .map(|&a| p.kernel.scale_to_frequency(a, p.fs))
        .collect();
    // Row bounds: geometric midpoints between neighbouring frequencies.
    let mut order: Vec<usize> = (0..ns).collect();
    order.sort_by(|&a, &b| freqs[a].total_cmp(&freqs[b]));
    let mut bounds = vec![(0.0, 0.0); ns];
    for (k, &i) in order.iter().enumerate() {
        let lo = if k == 0 {
            freqs[i] * (freqs[i] / freqs[order[(k + 1).min(ns - 1)]]).sqrt()
        } else {
            (freqs[i] * freqs[order[k - 1]]).sqrt()
        };
        let hi = if k + 1 == ns {
            freqs[i] * (freqs[i] / freqs[order[k.saturating_sub(1)]]).sqrt()
        } else {
            (freqs[i] * freqs[order[k + 1]]).sqrt()
        };
        bounds[i] = (lo.min(hi), hi.max(lo));
    }
    if ns == 1 {
        bounds[0] = (freqs[0] * 0.95, freqs[0] * 1.05);
    }
    let fmin = bounds.iter().map(|b| b.0).fold(f64::INFINITY, f64::min);
    let fmax = bounds.iter().map(|b| b.1).fold(0.0, f64::max);
    let vmax = p.data.iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64;
    let vmax = if vmax > 0.0 { vmax } else { 1.0 };
    let merge = n.div_ceil(700).max(1);
    let xs = |k: f64| -> f64 {
        let t = k / p.fs;
        if p.by_position {
            p.speed * t - p.axle_offset
        } else {
            t
        }
    };
    let x0 = xs(0.0);
    let x1 = xs((n.max(2) - 1) as f64);
    let to_x = |pos: f64| -> f64 {
        if p.by_position {
            pos
        } else {
            (pos + p.axle_offset) / p.speed
        }
    };
    atomic_png(path, (1000, 580), |root| {
        let root = root.titled(p.title, ("sans-serif", 18)).map_err(perr)?;
        let root = root.titled(p.subtitle, ("sans-serif", 14)).map_err(perr)?;
        let (main, bar) = root.split_horizontally(880);
        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, fmin..fmax)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(if p.by_position {
                "axle position (m)"
            } else {
                "time (s)"
            })
            .y_desc("frequency (Hz)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        let mut rects = Vec::with_capacity(ns * n / merge + ns);
        for (s, bound) in bounds.iter().enumerate() {
            let row = &p.data[s * n..(s + 1) * n];
            let mut k = 0;
            while k < n {
                let e = (k + merge).min(n);
                let v = row[k..e].iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64;
                let xa = xs(k as f64 - 0.5).max(x0);
                let xb = xs(e as f64 - 0.5).min(x1);
                rects.push(Rectangle::new(
                    [(xa, bound.0), (xb, bound.1)],
                    jet(v / vmax).filled(),
                ));
                k = e;
            }
        }
        chart.draw_series(rects).map_err(perr)?;
        // The lines, each named once in a legend (issue 28: they had none).
        let mut legend = false;
        if let Some((a, b)) = p.element {
            for (k, x) in [to_x(a), to_x(b)].into_iter().enumerate() {
                let s = chart
                    .draw_series(LineSeries::new(
                        vec![(x, fmin), (x, fmax)],
                        WHITE.stroke_width(2),
                    ))
                    .map_err(perr)?;
                if k == 0 {
                    s.label("damaged element").legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], WHITE.stroke_width(2))
                    });
                    legend = true;
                }
            }
        }
        if let Some((loc, _)) = p.marker {
            let x = to_x(loc);
            if x.is_finite() && x >= x0 && x <= x1 {
                chart
                    .draw_series(LineSeries::new(
                        vec![(x, fmin), (x, fmax)],
                        MAGENTA.stroke_width(1),
                    ))
                    .map_err(perr)?
                    .label(p.marker_label)
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], MAGENTA.stroke_width(2))
                    });
                legend = true;
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(BLACK.mix(0.55))
                .border_style(WHITE)
                .label_font(("sans-serif", 13).into_font().color(&WHITE))
                .draw()
                .map_err(perr)?;
        }
        colour_bar(&bar, 0.0, vmax, bar_label)?;
        Ok(())
    })
}

fn colour_bar(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    lo: f64,
    hi: f64,
    label: &str,
) -> Result<()> {
    let mut cb = ChartBuilder::on(area)
        .margin_top(30)
        .margin_bottom(54)
        .margin_right(8)
        .y_label_area_size(62)
        .caption(label, ("sans-serif", 14))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(perr)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 12))
        .y_label_formatter(&|v| format!("{v:.3}"))
        .draw()
        .map_err(perr)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|i| {
        let a = lo + (hi - lo) * i as f64 / steps as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            jet((i as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(perr)?;
    Ok(())
}

/// Heatmap of `grid[y][x]` with categorical axes.
pub fn heatmap_png(
    path: &Path,
    xs: &[String],
    ys: &[String],
    grid: &[Vec<f64>],
    xname: &str,
    yname: &str,
    title: &str,
) -> Result<()> {
    // Room for the longest y label (≈ 8 px a character at 14 px).
    let y_labels =
        (ys.iter().map(|y| y.chars().count()).max().unwrap_or(0) as u32 * 8 + 16).max(60);
    let finite: Vec<f64> = grid
        .iter()
        .flatten()
        .cloned()
        .filter(|v| v.is_finite())
        .collect();
    let lo = finite.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    let nx = xs.len().max(1) as f64;
    let ny = ys.len().max(1) as f64;
    atomic_png(path, (900, 600), |root| {
        let (main, bar) = root.split_horizontally(780);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(y_labels)
            .build_cartesian_2d(0.0..nx, 0.0..ny)
            .map_err(perr)?;
        let xl = |v: &f64| {
            let i = (*v - 0.5).round();
            if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < xs.len() {
                xs[i as usize].clone()
            } else {
                String::new()
            }
        };
        let yl = |v: &f64| {
            let i = (*v - 0.5).round();
            if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < ys.len() {
                ys[i as usize].clone()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(xname)
            .y_desc(yname)
            .x_labels(xs.len() * 2 + 1)
            .y_labels(ys.len() * 2 + 1)
            .x_label_formatter(&xl)
            .y_label_formatter(&yl)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        for (yi, rowv) in grid.iter().enumerate() {
            for (xi, &v) in rowv.iter().enumerate() {
                let c = if v.is_finite() {
                    jet((v - lo) / (hi - lo))
                } else {
                    RGBColor(200, 200, 200)
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(xi as f64, yi as f64), (xi as f64 + 1.0, yi as f64 + 1.0)],
                        c.filled(),
                    )))
                    .map_err(perr)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        if v.is_finite() {
                            format!("{v:.3}")
                        } else {
                            "-".into()
                        },
                        (xi as f64 + 0.35, yi as f64 + 0.55),
                        ("sans-serif", 14).into_font().color(&BLACK),
                    )))
                    .map_err(perr)?;
            }
        }
        colour_bar(&bar, lo, hi, "")?;
        Ok(())
    })
}

/// Overlaid histograms of the reference (`h0`, blue) and damaged (`h1`, red)
/// indicator values with the detection threshold (black line).
pub fn histogram_png(
    path: &Path,
    h0: &[f64],
    h1: &[f64],
    threshold: f64,
    title: &str,
    subtitle: &str,
) -> Result<()> {
    let all: Vec<f64> = h0
        .iter()
        .chain(h1)
        .cloned()
        .filter(|v| v.is_finite())
        .collect();
    let lo = all.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let bins = 40usize;
    let w = (hi - lo) / bins as f64;
    let count = |x: &[f64]| {
        let mut c = vec![0usize; bins];
        for &v in x {
            if v.is_finite() {
                c[(((v - lo) / w) as usize).min(bins - 1)] += 1;
            }
        }
        c
    };
    let (c0, c1) = (count(h0), count(h1));
    let top = c0.iter().chain(&c1).cloned().max().unwrap_or(1).max(1) as f64 * 1.1;
    atomic_png(path, (900, 540), |root| {
        let root = root.titled(title, ("sans-serif", 17)).map_err(perr)?;
        let root = root.titled(subtitle, ("sans-serif", 14)).map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(56)
            .build_cartesian_2d(lo..hi + w, 0.0..top)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("indicator (max |ΔW| in band)")
            .y_desc("runs")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        for (c, col, name) in [
            (&c0, BLUE, "reference: healthy vs healthy"),
            (&c1, RED, "damaged vs healthy"),
        ] {
            chart
                .draw_series(c.iter().enumerate().map(|(i, &k)| {
                    let a = lo + i as f64 * w;
                    Rectangle::new([(a, 0.0), (a + w, k as f64)], col.mix(0.45).filled())
                }))
                .map_err(perr)?
                .label(name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.mix(0.45).filled())
                });
        }
        chart
            .draw_series(LineSeries::new(
                vec![(threshold, 0.0), (threshold, top)],
                BLACK.stroke_width(2),
            ))
            .map_err(perr)?
            .label("threshold")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(perr)?;
        Ok(())
    })
}

/// One POD curve of [`pod_png`]: a name, POD(a) and its lower 95 % bound as
/// functions of a, and a90/95.
pub struct PodLine<'a> {
    /// Legend text.
    pub name: String,
    /// POD(a).
    pub pod: &'a dyn Fn(f64) -> f64,
    /// The lower confidence bound of POD(a).
    pub lower: &'a dyn Fn(f64) -> f64,
    /// a90/95, where it exists.
    pub a90_95: Option<f64>,
}

/// `pod-….png`: POD(a) of each model with its lower 95 % bound (dashed)
/// and a90/95 (a vertical line) over a log axis of severity; hits drawn at
/// POD 1 and misses at 0; the scenarios' empirical PD (hit rate at the
/// group's threshold) with its bootstrap interval as a check on the models.
pub fn pod_png(
    path: &Path,
    title: &str,
    hits: &[(f64, bool)],
    empirical: &[(f64, f64, f64, f64)],
    lines: &[PodLine],
) -> Result<()> {
    let a_lo = hits.iter().map(|h| h.0).fold(f64::INFINITY, f64::min);
    let a_hi = hits.iter().map(|h| h.0).fold(0.0, f64::max);
    let (a_lo, a_hi) = if a_lo.is_finite() && a_hi > a_lo {
        (a_lo / 1.5, a_hi * 1.5)
    } else {
        (0.01, 1.0)
    };
    atomic_png(path, (900, 600), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d((a_lo..a_hi).log_scale(), -0.06..1.06)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("severity a: stiffness loss (log axis)")
            .y_desc("probability of detection")
            .x_label_formatter(&|v| format!("{:.3} %", v * 100.0).replace(".000 ", " "))
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(perr)?;
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(hits.iter().map(|&(a, h)| {
                let y = if h { 1.0 } else { 0.0 };
                Circle::new((a, y), 3, grey.mix(0.25).filled())
            }))
            .map_err(perr)?
            .label("runs: hit (1) / miss (0)")
            .legend(move |(x, y)| Circle::new((x + 7, y), 3, grey.mix(0.5).filled()));
        let colours = [RED, BLUE, RGBColor(0, 140, 0)];
        let n = 200;
        let grid: Vec<f64> = (0..=n)
            .map(|i| (a_lo.ln() + (a_hi / a_lo).ln() * i as f64 / n as f64).exp())
            .collect();
        for (l, &col) in lines.iter().zip(colours.iter().cycle()) {
            chart
                .draw_series(LineSeries::new(
                    grid.iter().map(|&a| (a, (l.pod)(a))),
                    col.stroke_width(2),
                ))
                .map_err(perr)?
                .label(l.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], col.stroke_width(2))
                });
            chart
                .draw_series(DashedLineSeries::new(
                    grid.iter().map(|&a| (a, (l.lower)(a))),
                    6,
                    4,
                    col.stroke_width(1),
                ))
                .map_err(perr)?;
            if let Some(a) = l.a90_95.filter(|a| (a_lo..a_hi).contains(a)) {
                chart
                    .draw_series(LineSeries::new(
                        vec![(a, 0.0), (a, 0.9)],
                        col.stroke_width(1),
                    ))
                    .map_err(perr)?;
            }
        }
        chart
            .draw_series(empirical.iter().map(|&(a, _, lo, hi)| {
                PathElement::new(vec![(a, lo), (a, hi)], BLACK.stroke_width(2))
            }))
            .map_err(perr)?;
        chart
            .draw_series(
                empirical
                    .iter()
                    .map(|&(a, pd, _, _)| Cross::new((a, pd), 5, BLACK.stroke_width(2))),
            )
            .map_err(perr)?
            .label("empirical PD per severity, 95 % interval")
            .legend(|(x, y)| Cross::new((x + 7, y), 5, BLACK.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                vec![(a_lo, 0.9), (a_hi, 0.9)],
                BLACK.mix(0.3).stroke_width(1),
            ))
            .map_err(perr)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(perr)?;
        Ok(())
    })
}
