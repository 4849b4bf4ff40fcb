//! The scaling plot: closest-hit throughput against triangle count, log-log, per back-end.
//!
//! The first back-end of [`AccelKind::ALL`] is red, the others blue. Drawn with `plotters` into
//! a bitmap and written with the `png` crate. Both axes span whole decades around the data,
//! with ticks labelled by [`tick_label`] (`100k`, `1M`, `10`); the legend stands in a margin
//! right of the data area, so it never covers a curve. Labels use DejaVu Sans when the system
//! has it (`FONT`); without it the plot is drawn unlabelled, and `docs/benchmarks.md` carries
//! the legend.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::coord::combinators::WithKeyPoints;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::measure::SceneRuns;
use super::median;
use crate::accel::AccelKind;

/// Where labels come from, if present.
const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Image size in pixels.
const SIZE: (u32, u32) = (1000, 600);

/// Width of the legend's margin right of the data area, pixels.
const LEGEND_WIDTH: u32 = 190;

/// Registers [`FONT`] with plotters; whether text can be drawn.
fn load_font() -> bool {
    let Ok(bytes) = std::fs::read(FONT) else {
        return false;
    };
    // plotters keeps fonts for the whole process; one plot per run leaks one font file.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
}

/// Draws the medians of primary and diffuse closest-hit throughput of the scenes without
/// media against their triangle counts to the PNG `path`: Embree red, obvhs blue; primary
/// rays solid with circles, diffuse rays with triangles.
///
/// # Errors
/// Nothing to plot, a drawing error, or the file cannot be written.
pub fn scaling_plot(path: &Path, scenes: &[SceneRuns]) -> Result<()> {
    let buf = draw(scenes)?;
    let file = std::fs::File::create(path).with_context(|| path.display().to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), SIZE.0, SIZE.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(&buf)?;
    w.finish()?;
    Ok(())
}

/// The plot of [`scaling_plot`] as [`SIZE`] RGB pixels, row by row: the chart on the left,
/// its legend in a strip of [`LEGEND_WIDTH`] on the right.
fn draw(scenes: &[SceneRuns]) -> Result<Vec<u8>> {
    let mut scenes: Vec<&SceneRuns> = scenes.iter().filter(|s| s.media == 0).collect();
    scenes.sort_by_key(|s| s.triangles);
    anyhow::ensure!(
        !scenes.is_empty(),
        "bench --plot: no scene without media was measured"
    );
    let labels = load_font();
    let medians = scenes.iter().flat_map(|s| {
        s.backends
            .iter()
            .flat_map(|r| [median(&r.primary_closest), median(&r.diffuse_closest)])
    });
    let y = log_axis(decades(medians));
    let x = log_axis(decades(scenes.iter().map(|s| s.triangles as f64)));
    let err = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("{e}");
    let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_WIDTH);
        let mut chart = ChartBuilder::on(&left);
        chart.margin(20).x_label_area_size(50).y_label_area_size(60);
        if labels {
            chart.caption("closest-hit throughput, 2 threads", ("sans-serif", 22));
        }
        let mut chart = chart.build_cartesian_2d(x, y).map_err(err)?;
        let mut mesh = chart.configure_mesh();
        if labels {
            mesh.x_desc("triangles")
                .y_desc("Mrays/s")
                .label_style(("sans-serif", 15))
                .x_label_formatter(&|v| tick_label(*v))
                .y_label_formatter(&|v| tick_label(*v));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(err)?;
        let mut legend = Vec::new();
        for (b, runs) in scenes[0].backends.iter().enumerate() {
            let name = runs.backend.as_str();
            let color = if name == AccelKind::ALL[0].as_str() {
                RED
            } else {
                BLUE
            };
            for (diffuse, what) in [(false, "primary"), (true, "diffuse")] {
                let points: Vec<(f64, f64)> = scenes
                    .iter()
                    .map(|s| {
                        let r = &s.backends[b];
                        let m = if diffuse {
                            &r.diffuse_closest
                        } else {
                            &r.primary_closest
                        };
                        (s.triangles as f64, median(m))
                    })
                    .collect();
                let style = color.stroke_width(if diffuse { 1 } else { 3 });
                chart
                    .draw_series(LineSeries::new(points.clone(), style))
                    .map_err(err)?;
                for p in points {
                    marker(chart.plotting_area(), p, color, diffuse).map_err(err)?;
                }
                legend.push((format!("{name} {what}"), color, style, diffuse));
            }
        }
        if labels {
            let row = |i: usize| 60 + 26 * i as i32;
            right
                .draw(&Rectangle::new(
                    [
                        (0, row(0) - 18),
                        (LEGEND_WIDTH as i32 - 20, row(legend.len()) - 8),
                    ],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
            let font = TextStyle::from(("sans-serif", 15).into_font())
                .pos(Pos::new(HPos::Left, VPos::Center));
            for (i, (label, color, style, diffuse)) in legend.into_iter().enumerate() {
                let y = row(i);
                right
                    .draw(&PathElement::new([(10, y), (40, y)], style))
                    .map_err(err)?;
                marker(&right, (25, y), color, diffuse).map_err(err)?;
                right
                    .draw(&Text::new(label, (50, y), font.clone()))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// A series' marker at `p`: a circle for primary rays, a triangle for diffuse ones.
fn marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    p: CT::From,
    color: RGBColor,
    diffuse: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    if diffuse {
        area.draw(&TriangleMarker::new(p, 6, color.filled()))
    } else {
        area.draw(&Circle::new(p, 5, color.filled()))
    }
}

/// A log axis over the decades `10^lo..10^hi`: a labelled key point on each decade and light
/// grid lines at 2…9 times each (plotters' own key points for a log axis are computed as
/// floating-point powers and can lose the first decade).
fn log_axis((lo, hi): (i32, i32)) -> WithKeyPoints<LogCoord<f64>> {
    let decade = |k: i32| 10f64.powi(k);
    (decade(lo)..decade(hi))
        .log_scale()
        .with_key_points((lo..=hi).map(decade).collect())
        .with_light_points((lo..hi).flat_map(|k| (2..=9).map(move |m| f64::from(m) * decade(k))))
}

/// The whole decades `10^lo..10^hi` strictly around the positive `values`, as `(lo, hi)`
/// (`(0, 1)` when there is none), so that each end of a log axis has a labelled tick.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi == 0.0 {
        return (0, 1);
    }
    // Strictly outside: a value on a decade would put its marker on the border.
    (lo.log10().ceil() as i32 - 1, hi.log10().floor() as i32 + 1)
}

/// A tick label: three significant digits at most, no trailing zeros, and thousands as SI
/// prefixes (`100000` is `100k`, `2500000` is `2.5M`, `10` is `10`, `0.5` is `0.5`); below
/// 0.001 or from 10^15 on, `1e-4` style. The value is rounded first, so that the key points
/// plotters computes as powers (`99999.99999999999`) get the decade's label.
fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let round = |v: f64| {
        let scale = 10f64.powi(v.abs().log10().floor() as i32 - 2);
        (v / scale).round() * scale
    };
    let v = round(v);
    let exp = v.abs().log10().floor() as i32;
    let (mantissa, suffix) = match exp {
        3..=5 => (v / 1e3, "k".to_owned()),
        6..=8 => (v / 1e6, "M".to_owned()),
        9..=11 => (v / 1e9, "G".to_owned()),
        12..=14 => (v / 1e12, "T".to_owned()),
        -3..=2 => (v, String::new()),
        _ => (v / 10f64.powi(exp), format!("e{exp}")),
    };
    // Three significant digits of a mantissa in [1, 1000) (or [0.001, 1)), then the zeros
    // that carry nothing dropped.
    let decimals = (2 - mantissa.abs().log10().floor() as i32).max(0) as usize;
    let digits = format!("{mantissa:.decimals$}");
    let digits = if digits.contains('.') {
        digits.trim_end_matches('0').trim_end_matches('.')
    } else {
        &digits
    };
    format!("{digits}{suffix}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::bench::measure::Runs;

    /// Two back-ends over three scenes, Embree twice as fast, as in `docs/benchmarks.md`.
    fn scenes() -> Vec<SceneRuns> {
        [(66_532, 4.3), (871_416, 2.6), (2_560_002, 1.9)]
            .into_iter()
            .map(|(triangles, mrays)| SceneRuns {
                name: format!("{triangles}"),
                triangles,
                backends: AccelKind::ALL
                    .iter()
                    .enumerate()
                    .map(|(i, b)| Runs {
                        backend: b.as_str().to_owned(),
                        primary_closest: vec![mrays / (1 + i) as f64],
                        diffuse_closest: vec![0.8 * mrays / (1 + i) as f64],
                        ..Runs::default()
                    })
                    .collect(),
                media: 0,
                rays: [0; 2],
                render: [0; 3],
            })
            .collect()
    }

    #[test]
    fn legend_stands_right_of_the_data_area() {
        if let Ok(dir) = std::env::var("METARENDER_PLOT_PREVIEW") {
            scaling_plot(&Path::new(&dir).join("scaling-preview.png"), &scenes()).unwrap();
        }
        if !load_font() {
            // Without a font there is no legend to place (nor text); the tick tests still run.
            eprintln!("{FONT} missing: legend placement not checked");
            return;
        }
        let buf = draw(&scenes()).unwrap();
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        let pixel = |x: usize, y: usize| {
            let i = 3 * (y * w + x);
            [buf[i], buf[i + 1], buf[i + 2]]
        };
        let count = |xs: std::ops::Range<usize>, rgb: [u8; 3]| {
            xs.flat_map(|x| (0..h).map(move |y| (x, y)))
                .filter(|&(x, y)| pixel(x, y) == rgb)
                .count()
        };
        let margin = w - LEGEND_WIDTH as usize..w;
        // The legend's line samples: both colours in the margin, which no curve reaches.
        assert!(
            count(margin.clone(), [255, 0, 0]) > 20,
            "no red legend sample"
        );
        assert!(
            count(margin.clone(), [0, 0, 255]) > 20,
            "no blue legend sample"
        );
        // Its border and text are black, which nothing else is between the axes (below the
        // caption, above the x axis, right of the y axis): a legend over the curves would be.
        let black = (100..w - LEGEND_WIDTH as usize - 5)
            .flat_map(|x| (60..h - 80).map(move |y| (x, y)))
            .filter(|&(x, y)| pixel(x, y) == [0, 0, 0])
            .count();
        assert_eq!(black, 0, "black pixels in the data area");
    }

    #[test]
    fn tick_labels_are_short_and_have_no_spurious_decimals() {
        let cases = [
            (100_000.0, "100k"),
            (99_999.999_999_999_99, "100k"),
            (1e6, "1M"),
            (2.5e6, "2.5M"),
            (66_532.0, "66.5k"),
            (1_500.0, "1.5k"),
            (999.96, "1k"),
            (123_456_789.0, "123M"),
            (4e9, "4G"),
            (1e12, "1T"),
            (1.0, "1"),
            (10.0, "10"),
            (100.0, "100"),
            (0.5, "0.5"),
            (0.3, "0.3"),
            (0.25, "0.25"),
            (0.001, "0.001"),
            (1e-4, "1e-4"),
            (2.5e15, "2.5e15"),
            (-2_000.0, "-2k"),
            (0.0, "0"),
        ];
        for (v, want) in cases {
            assert_eq!(tick_label(v), want, "tick_label({v})");
        }
    }

    #[test]
    fn axes_span_whole_decades_around_the_data() {
        assert_eq!(
            decades([66_532.0, 871_416.0, 2_560_002.0].into_iter()),
            (4, 7)
        );
        assert_eq!(decades([1.93, 4.83, 12.0].into_iter()), (0, 2));
        assert_eq!(decades([0.75, 4.3].into_iter()), (-1, 1));
        // A value on a decade is not left on the border.
        assert_eq!(decades([10.0, 10.0].into_iter()), (0, 2));
        assert_eq!(decades([0.0, f64::NAN].into_iter()), (0, 1));
    }
}
