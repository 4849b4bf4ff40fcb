//! The scaling plot: closest-hit throughput against triangle count, log-log, per back-end.
//!
//! The first back-end of [`AccelKind::ALL`] is red, the others blue. Drawn with `plotters` into a bitmap and written with the `png` crate. Labels use DejaVu
//! Sans when the system has it (`FONT`); without it the plot is drawn unlabelled, and
//! `docs/benchmarks.md` carries the legend.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;

use super::measure::SceneRuns;
use super::median;
use crate::accel::AccelKind;

/// Where labels come from, if present.
const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Image size in pixels.
const SIZE: (u32, u32) = (900, 600);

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
    let mut scenes: Vec<&SceneRuns> = scenes.iter().filter(|s| s.media == 0).collect();
    scenes.sort_by_key(|s| s.triangles);
    anyhow::ensure!(
        !scenes.is_empty(),
        "bench --plot: no scene without media was measured"
    );
    let labels = load_font();
    let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        let x_max = scenes.last().map_or(1.0, |s| s.triangles as f64) * 2.0;
        let x_min = scenes[0].triangles as f64 / 2.0;
        let mut chart = ChartBuilder::on(&root);
        chart.margin(20).x_label_area_size(50).y_label_area_size(60);
        if labels {
            chart.caption("closest-hit throughput, 2 threads", ("sans-serif", 22));
        }
        let mut chart = chart
            .build_cartesian_2d((x_min..x_max).log_scale(), (0.5f64..100.0).log_scale())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut mesh = chart.configure_mesh();
        if labels {
            mesh.x_desc("triangles").y_desc("Mrays/s");
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| anyhow::anyhow!("{e}"))?;
        let backends: Vec<&str> = scenes[0]
            .backends
            .iter()
            .map(|r| r.backend.as_str())
            .collect();
        for (b, name) in backends.iter().enumerate() {
            let color = if *name == AccelKind::ALL[0].as_str() {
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
                let series = chart
                    .draw_series(LineSeries::new(points.clone(), style))
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                if labels {
                    series
                        .label(format!("{name} {what}"))
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style));
                }
                if diffuse {
                    chart.draw_series(
                        points
                            .iter()
                            .map(|&p| TriangleMarker::new(p, 6, color.filled())),
                    )
                } else {
                    chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, color.filled())))
                }
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            }
        }
        if labels {
            chart
                .configure_series_labels()
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let file = std::fs::File::create(path).with_context(|| path.display().to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), SIZE.0, SIZE.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(&buf)?;
    w.finish()?;
    Ok(())
}
