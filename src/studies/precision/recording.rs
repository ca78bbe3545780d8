//! The work-precision chart as a Rerun recording: per method, the curve of
//! log10 error against log10 wall time (a 2D line strip, the same points as
//! the SVG/PNG chart) and its runs as labelled points, all static. Entity
//! paths: `precision/<method>/curve` and `precision/<method>/runs`.

use std::path::Path;

use rerun::blueprint::{Blueprint, Spatial2DView};

use crate::error::Result;
use crate::record::rerun::{rerun_err, APP_ID};
use crate::studies::precision::Row;

/// Writes the curves of `rows` to `path` (`.rrd`).
pub fn write(path: &Path, title: &str, rows: &[Row]) -> Result<()> {
    let view: rerun::blueprint::ContainerLike =
        Spatial2DView::new("−log10 error against log10 wall time [s]")
            .with_origin("/precision")
            .into();
    let blueprint = Blueprint::new(view).with_auto_views(false);
    let rec = rerun::RecordingStreamBuilder::new(APP_ID)
        .recording_name(title)
        .with_blueprint(blueprint)
        .save(path)
        .map_err(|e| rerun_err(path, e))?;
    rec.set_log_time_enabled(false);
    let err = |e: rerun::RecordingStreamError| rerun_err(path, e);
    rec.log_static(
        "precision/about",
        &rerun::TextDocument::new(format!(
            "# {title}\n\nx = log10(wall time, seconds), y = −log10(error) (the 2D view's y axis points down, so smaller errors sit lower); \
             one curve per method; runs that failed are left out."
        ))
        .with_media_type(rerun::MediaType::markdown()),
    )
    .map_err(err)?;
    for group in super::groups(rows) {
        let (name, c, peer, mut runs) = (group.name, group.color, group.peer, group.runs);
        if runs.is_empty() {
            continue;
        }
        runs.sort_by(|a, b| a.wall_secs.total_cmp(&b.wall_secs));
        // y = −log10 error: the 2D view's y axis points down, so smaller
        // errors sit lower, as in the SVG/PNG chart.
        let pts: Vec<[f32; 2]> = runs
            .iter()
            .map(|r| [r.wall_secs.log10() as f32, -(r.error.log10() as f32)])
            .collect();
        // Another code's curve is drawn paler (a 2D line strip has no dashes).
        let color = if peer {
            let pale = |v: u8| ((v as u16 + 2 * 255) / 3) as u8;
            rerun::Color::from_rgb(pale(c.0), pale(c.1), pale(c.2))
        } else {
            rerun::Color::from_rgb(c.0, c.1, c.2)
        };
        rec.log_static(
            format!("precision/{}/curve", name.as_str()),
            &rerun::LineStrips2D::new([pts.clone()])
                .with_colors([color])
                .with_labels([name.as_str()]),
        )
        .map_err(err)?;
        let labels: Vec<String> = runs
            .iter()
            .map(|r| {
                format!(
                    "{} {}={} err {:.2e}",
                    name.as_str(),
                    r.param_name,
                    r.param,
                    r.error
                )
            })
            .collect();
        rec.log_static(
            format!("precision/{}/runs", name.as_str()),
            &rerun::Points2D::new(pts)
                .with_colors([color])
                .with_radii([0.03])
                .with_labels(labels),
        )
        .map_err(err)?;
    }
    rec.flush_blocking().map_err(|e| rerun_err(path, e))?;
    Ok(())
}
