//! `satrender diff`: how far a test image is from a reference.

use anyhow::Context;
use clap::Args;
use satrender::metrics::compare::CompareOptions;
use satrender::metrics::heatmap::{write_heatmap, HeatmapKind};
use satrender::metrics::{compare, read_beauty, ImageMetrics};
use std::path::PathBuf;

/// Arguments of `satrender diff`.
#[derive(Args, Debug)]
pub struct DiffArgs {
    /// The reference image (OpenEXR; its R, G, B[, A] channels are compared).
    pub reference: PathBuf,
    /// The test image, compared against the reference.
    pub test: PathBuf,
    /// Write a heat map of the per-pixel error to this PNG.
    #[arg(long, value_name = "PNG")]
    pub heatmap: Option<PathBuf>,
    /// Which error the heat map shows.
    #[arg(long, value_enum, default_value_t = HeatmapKind::Flip)]
    pub heatmap_metric: HeatmapKind,
    /// Print the metrics as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also report the errors over edge and interior pixels, with edges found in this
    /// geometry render (any EXR with a `Z` channel, and `N` if present: render it with
    /// `--aov Z,N`).
    #[arg(long, value_name = "EXR")]
    pub edges_from: Option<PathBuf>,
    /// Exposure in stops applied before tone mapping for FLIP.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
}

/// Runs `satrender diff`.
pub fn run(args: DiffArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.exposure.is_finite(), "--exposure must be finite");
    let reference = read_beauty(&args.reference)?;
    let test = read_beauty(&args.test)?;
    for image in [&reference, &test] {
        let total = image.width * image.height;
        if image.stored_pixels < total {
            eprintln!(
                "satrender: warning: {} stores {} of its {}x{} pixels (a crop); the others \
                 are compared as transparent black (OpenEXR's rule for pixels outside the \
                 data window), so they count as error wherever the other image has content",
                image.name, image.stored_pixels, image.width, image.height
            );
        }
    }
    let options = CompareOptions { exposure: args.exposure, ..CompareOptions::default() };
    let mut comparison = compare(&reference, &test, &options)?;
    if let Some(path) = &args.edges_from {
        let mask = satrender::metrics::EdgeMask::read(path)?;
        comparison.metrics.regions = Some(comparison.split(&mask)?);
    }
    if let Some(path) = &args.heatmap {
        write_heatmap(&comparison, args.heatmap_metric, path)?;
    }
    let m = &comparison.metrics;
    if args.json {
        // serde_json writes the infinite PSNR of identical images as `null`.
        println!("{}", serde_json::to_string_pretty(m).context("serialising the metrics")?);
    } else {
        print_table(m);
    }
    if m.nonfinite_samples > 0 {
        eprintln!(
            "satrender: warning: {} NaN/infinite samples were read as 0",
            m.nonfinite_samples
        );
    }
    Ok(())
}

fn print_table(m: &ImageMetrics) {
    println!("reference  {}", m.reference);
    println!("test       {}", m.test);
    println!("size       {}x{}", m.width, m.height);
    println!("RMSE       {:.6}", m.rmse);
    println!("PSNR       {:.3} dB", m.psnr_db);
    println!("relMSE     {:.6}", m.rel_mse);
    println!("tmRMSE     {:.6}", m.tonemapped_rmse);
    println!("FLIP       {:.6}", m.flip_mean);
    println!("max |err|  {:.6}", m.max_abs_error);
    if let Some(a) = m.alpha_rmse {
        println!("alpha RMSE {a:.6}");
    }
    if let Some(r) = &m.regions {
        for (name, g) in [("edge", &r.edge), ("interior", &r.interior)] {
            println!(
                "{name:<9}  {} px  RMSE {:.6}  tmRMSE {:.6}  FLIP {:.6}",
                g.pixels, g.rmse, g.tonemapped_rmse, g.flip_mean
            );
        }
    }
}
