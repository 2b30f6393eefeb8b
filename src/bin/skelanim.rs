//! The command-line tool over the same core as the page (§3.1–3.2 today): batch jobs, tests and
//! benchmarks. Bad input exits with status 2 and one line on stderr.

use clap::{Parser, Subcommand};
use skelanim::render::offscreen::{native_renderer, render_model};
use skelanim::render::{RenderError, ViewOptions};
use skelanim::template::mask::decode_image;
use skelanim::template::{build_model, ModelParams, TemplateError};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "skelanim",
    version,
    about = "Sketch-based skeleton-driven 2D animation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the template model: silhouette, triangle mesh and curve skeleton.
    Model {
        /// PNG, JPEG, BMP or GIF (first frame).
        image: PathBuf,
        /// Pixels between boundary samples (2–200).
        #[arg(long, default_value_t = ModelParams::default().density)]
        density: f32,
        /// Background colour tolerance for pictures without transparency (0–442).
        #[arg(long, default_value_t = ModelParams::default().tolerance)]
        tolerance: f32,
        /// Write the model as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Draw the mesh and skeleton over the picture into this PNG.
        #[arg(long)]
        png: Option<PathBuf>,
    },
}

#[derive(Debug, thiserror::Error)]
enum CliError {
    /// The user's input is at fault: exit status 2.
    #[error("{0}")]
    Input(String),
    /// Something else failed (writing output, no graphics adapter): exit status 1.
    #[error("{0}")]
    Other(String),
}

impl From<TemplateError> for CliError {
    fn from(e: TemplateError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<RenderError> for CliError {
    fn from(e: RenderError) -> Self {
        CliError::Other(e.to_string())
    }
}

fn read_input(path: &Path) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))
}

fn write_output(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes)
        .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display())))
}

/// Largest side of a `--png` picture.
const PNG_MAX_SIDE: u32 = 2048;

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Model {
            image,
            density,
            tolerance,
            json,
            png,
        } => {
            let picture = decode_image(&read_input(&image)?)?;
            let start = Instant::now();
            let mut model = build_model(&picture, &ModelParams { density, tolerance })?;
            model.stats.build_ms = start.elapsed().as_secs_f64() * 1e3;
            if let Some(path) = &json {
                let text =
                    serde_json::to_vec(&model).map_err(|e| CliError::Other(e.to_string()))?;
                write_output(path, &text)?;
            }
            if let Some(path) = &png {
                let scale = (PNG_MAX_SIDE as f32 / model.width.max(model.height) as f32).min(1.0);
                let size = [
                    ((model.width as f32 * scale).round() as u32).max(1),
                    ((model.height as f32 * scale).round() as u32).max(1),
                ];
                let mut renderer = native_renderer()?;
                let view = ViewOptions {
                    backdrop: true,
                    ..ViewOptions::default()
                };
                let out = render_model(&mut renderer, &model, &picture, &view, size)?;
                let mut bytes = Vec::new();
                out.write_to(
                    &mut std::io::Cursor::new(&mut bytes),
                    image::ImageFormat::Png,
                )
                .map_err(|e| CliError::Other(e.to_string()))?;
                write_output(path, &bytes)?;
            }
            let s = &model.stats;
            println!(
                "{} vertices, {} triangles, {} boundary loop(s), {} endpoints, {} branch points, {:.1} ms",
                s.vertices,
                s.triangles,
                s.boundary_loops,
                model.skeleton.endpoints.len(),
                model.skeleton.branches.len(),
                s.build_ms
            );
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skelanim: error: {e}");
            ExitCode::from(match e {
                CliError::Input(_) => 2,
                CliError::Other(_) => 1,
            })
        }
    }
}
