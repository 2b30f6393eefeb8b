//! The command-line tool over the same core as the page (§3.1–3.3): batch jobs, tests and
//! benchmarks. Bad input exits with status 2 and one line on stderr.
// The CLI runs natively and times its own work: the clock the core may not call is its to read.
#![allow(clippy::disallowed_methods)]

use clap::{Parser, Subcommand};
use serde::Serialize;
use skelanim::capture::bvh::{self, View};
use skelanim::capture::library::Motion;
use skelanim::capture::retarget::Follow;
use skelanim::deform::inbetween::Frame;
use skelanim::deform::posed::{FrameSource, PosedFrame};
use skelanim::deform::{depth, DeformError, DeformParams, Deformer};
use skelanim::doc::{Document, Project};
use skelanim::doc::{Playback, FPS_RANGE};
use skelanim::export::encode::{encode, Kind, Plan};
use skelanim::export::frames_zip::frame_name;
use skelanim::export::job::{ExportJob, Failure};
use skelanim::export::settings::{parse_colour, with_options, ExportSettings};
use skelanim::render::offscreen::{native_device, native_renderer, render_model};
use skelanim::render::{RenderError, ViewOptions};
use skelanim::rig::body::exits_of;
use skelanim::rig::{Keys, Pose, Rig, RigError};
use skelanim::template::mask::decode_image;
use skelanim::template::{build_model_with, Extras, Model, ModelParams, TemplateError};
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

/// How the picture is meshed: the density, and a mask picture that says where the character is.
#[derive(clap::Args)]
struct Meshing {
    /// Pixels between boundary samples (2–200); by default 12, or coarser for a big character,
    /// so the mesh has a few thousand vertices.
    #[arg(long)]
    density: Option<f32>,
    /// A mask picture of the same size (white = character) instead of the automatic background.
    #[arg(long)]
    mask: Option<PathBuf>,
}

impl Meshing {
    /// The model of `picture`, meshed as asked (`tolerance` for an automatic colour key).
    fn model(&self, picture: &image::RgbaImage, tolerance: f32) -> Result<Model, CliError> {
        let given = match &self.mask {
            Some(path) => Some(
                decode_image(&read_input(path)?)
                    .map_err(|e| CliError::Input(format!("the mask {}: {e}", path.display())))?,
            ),
            None => None,
        };
        let params = ModelParams {
            tolerance,
            density: self.density.unwrap_or(ModelParams::default().density),
            ..ModelParams::default()
        };
        let extras = Extras {
            given: given.as_ref(),
            auto_density: self.density.is_none(),
            ..Extras::default()
        };
        Ok(build_model_with(picture, &params, extras)?)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Build the template model: silhouette, triangle mesh and curve skeleton.
    Model(ModelArgs),
    /// Deform the character to a pose: Stage 1 (needle model) then Stage 2 (joint areas).
    Deform(DeformArgs),
    /// Write the built-in sample character (the rig in assets/ fits it at 512 px).
    Sample(SampleArgs),
    /// Animate through key poses (with in-betweens) into a looping GIF, a sprite sheet with its
    /// atlas, or PNG frames. INPUT is a picture (with --rig and --keys) or a project file saved
    /// by the page (its picture, rig, keys and timeline inside).
    Animate(AnimateArgs),
    /// Track the joints marked in init.json through an animated GIF or a folder of images.
    Track(TrackArgs),
    /// A drawing, walking: picture → mask → mesh → automatic rig → a built-in motion → GIF.
    Drawing(DrawingCommand),
    /// Put a tracked motion onto another character's rig.
    Retarget(RetargetArgs),
}

#[derive(clap::Args)]
struct ModelArgs {
    /// PNG, JPEG, BMP or GIF (first frame).
    image: PathBuf,
    #[command(flatten)]
    meshing: Meshing,
    /// Background colour tolerance for pictures without transparency (0–442).
    #[arg(long, default_value_t = ModelParams::default().tolerance)]
    tolerance: f32,
    /// Write the model as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the mesh and skeleton over the picture into this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
}

#[derive(clap::Args)]
struct DeformArgs {
    image: PathBuf,
    /// rig.json: {"joints": [[x,y],...], "bones": [[a,b],...]} on the template image.
    #[arg(long)]
    rig: PathBuf,
    /// pose.json: {"joints": [[x,y],...]}, same joints, new positions.
    #[arg(long)]
    pose: PathBuf,
    /// Skip Stage 2 (the joint-area solve).
    #[arg(long)]
    stage1_only: bool,
    /// Needles keep their length when a bone stretches, so the area changes (paper Fig. 3, right).
    #[arg(long)]
    no_area_preservation: bool,
    /// Weights of the silhouette-shape and edge-length terms of Stage 2 (normalised to sum to 1).
    #[arg(long, value_parser = parse_weights)]
    weights: Option<(f64, f64)>,
    #[command(flatten)]
    meshing: Meshing,
    /// Write the deformed mesh as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the deformed, textured character into this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SampleArgs {
    out: PathBuf,
    #[arg(long, default_value_t = 512)]
    size: u32,
}

/// What to write and how: the page's Export panel, as flags.
#[derive(clap::Args)]
struct ExportFlags {
    /// Background: "transparent" or a colour as RRGGBB (default: the project's, else
    /// transparent).
    #[arg(long)]
    background: Option<String>,
    /// Frame size as WIDTHxHEIGHT (default: the project's, else the picture's, at most 800
    /// pixels a side).
    #[arg(long)]
    size: Option<String>,
    /// How the animation plays: loop, pingpong or once (default: the project's, else loop).
    #[arg(long)]
    playback: Option<String>,
    /// An export setting as the page's Export panel names it, KEY=VALUE (repeatable), e.g.
    /// `--option sheet.padding=4 --option sheet.pow2=true --option gif.changed=false`.
    #[arg(long = "option")]
    options: Vec<String>,
    /// Write a GIF (one palette for the whole animation).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Write an animated PNG (full alpha, exact delays).
    #[arg(long)]
    apng: Option<PathBuf>,
    /// Write a sprite sheet PNG and its atlas (the same name with .json).
    #[arg(long)]
    sheet: Option<PathBuf>,
    /// Write every frame as frame_0000.png, … into this directory.
    #[arg(long)]
    frames: Option<PathBuf>,
}

#[derive(clap::Args)]
struct AnimateArgs {
    input: PathBuf,
    #[arg(long)]
    rig: Option<PathBuf>,
    /// keys.json: {"keys": [{"frame": 0, "joints": [[x,y],...]}, ...]}
    #[arg(long, conflicts_with = "motion")]
    keys: Option<PathBuf>,
    /// Instead of keys, a motion put on the rig (§4.2): a BVH file or a built-in motion's name.
    #[arg(long)]
    motion: Option<String>,
    #[command(flatten)]
    bvh: BvhFlags,
    /// What each bone takes from --motion: "turns" or "directions" (as `drawing`).
    #[arg(long, value_parser = parse_follow)]
    follow: Option<Follow>,
    /// Frames between consecutive keys (default: one frame per frame number).
    #[arg(long)]
    inbetweens: Option<usize>,
    /// Frames per second (default: the project's, else 12).
    #[arg(long)]
    fps: Option<f32>,
    #[command(flatten)]
    meshing: Meshing,
    #[command(flatten)]
    export: ExportFlags,
    /// Write the skeleton's pose in every frame as keys.json, one key per frame (the
    /// animation baked; with a picture, not a project).
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(clap::Args)]
struct TrackArgs {
    frames: PathBuf,
    /// init.json: {"rects": [{"x":cx,"y":cy,"w":w,"h":h}, ...], "bones": [[a,b],...]}
    #[arg(long)]
    init: PathBuf,
    /// Search radius in pixels.
    #[arg(long, default_value_t = skelanim::capture::tracker::DEFAULT_RADIUS)]
    radius: u32,
    /// "robust" (default), "paper" (the paper's method exactly) or "figure" (the whole figure
    /// at once, as layers).
    #[arg(long, default_value = "robust")]
    mode: String,
    /// Where to write track.json.
    #[arg(long)]
    json: PathBuf,
    /// A correction (§4.1): {"frame": F, "joints": [[x,y],...]} moves frame F's joints of
    /// --track; the frames before it stay and tracking resumes from it.
    #[arg(long, requires = "track")]
    correct: Option<PathBuf>,
    /// The track.json a correction applies to.
    #[arg(long, requires = "correct")]
    track: Option<PathBuf>,
    /// A setting of the robust or the figure mode, NAME=VALUE (repeatable), e.g. `--set pull=0.2`
    /// (the names are the fields of `capture::tracker::Params` and `capture::figure::Params`).
    #[arg(long = "set")]
    settings: Vec<String>,
}

/// How a BVH motion-capture file becomes a motion.
#[derive(clap::Args)]
struct BvhFlags {
    /// The plane a BVH motion is seen on: front, side, or auto (where it spreads most).
    #[arg(long, default_value = "auto", value_parser = parse_view)]
    view: View,
    /// Keep the performer's travel across the picture (by default the motion stays on the spot).
    #[arg(long)]
    travel: bool,
    /// Where in the take to start, in seconds.
    #[arg(long, default_value_t = 0.0)]
    start: f64,
    /// Where in the take to end, in seconds (default: its end).
    #[arg(long)]
    end: Option<f64>,
    /// The file's joint for an end it cannot tell, END=JOINT (END: head, left_hand, right_hand,
    /// left_foot, right_foot); repeatable.
    #[arg(long = "map")]
    map: Vec<String>,
}

impl BvhFlags {
    /// The motion `spec` names: a .bvh file, else a built-in motion; BVH resampled to `fps`;
    /// and what its bones follow unless `follow` says (a BVH its directions, a built-in motion
    /// its turns).
    fn motion(
        &self,
        spec: &str,
        fps: u32,
        follow: Option<Follow>,
    ) -> Result<(Motion, String, Follow), CliError> {
        let path = Path::new(spec);
        let is_file = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("bvh"));
        if !is_file {
            let m = skelanim::capture::library::stored(spec)
                .map_err(|e| CliError::Input(e.to_string()))?;
            return Ok((m, spec.to_string(), follow.unwrap_or(Follow::Turns)));
        }
        let mut options = bvh::Choices {
            view: self.view,
            start: self.start,
            end: self.end,
            travel: self.travel,
            ..bvh::Choices::default()
        };
        let bad = |e: skelanim::capture::bvh::BvhError| CliError::Input(format!("{spec}: {e}"));
        options.map(&self.map).map_err(bad)?;
        let name = path
            .file_stem()
            .map_or_else(|| spec.to_string(), |s| s.to_string_lossy().into_owned());
        let imported = bvh::open(&read_input(path)?, &name, &options, fps).map_err(bad)?;
        let summary = format!("{spec} ({})", imported.summary());
        Ok((imported.motion, summary, follow.unwrap_or(options.follow)))
    }
}

fn parse_view(name: &str) -> Result<View, String> {
    View::from_name(name).ok_or_else(|| format!("must be front, side or auto, got {name:?}"))
}

#[derive(clap::Args)]
struct DrawingCommand {
    /// A photo or scan of a drawing (PNG, JPEG, BMP or GIF), or any character picture.
    image: PathBuf,
    /// The motion: a BVH motion-capture file (FILE.bvh), or a built-in motion: walk, run, jump,
    /// wave, dance, jacks, zombie, hop or animal_walk.
    #[arg(long)]
    motion: String,
    #[command(flatten)]
    bvh: BvhFlags,
    /// Frames a second a BVH motion is resampled to (and every motion plays at).
    #[arg(long)]
    fps: Option<u32>,
    /// Use this rig.json instead of the automatic rig.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// What each bone takes from the motion: "turns" (formula 7, the default for a built-in
    /// motion: the motion's angle increments from the drawing's own rest pose) or "directions"
    /// (the default for a BVH file: the motion's bone directions, whatever the rest pose).
    #[arg(long, value_parser = parse_follow)]
    follow: Option<Follow>,
    #[command(flatten)]
    meshing: Meshing,
    #[command(flatten)]
    export: ExportFlags,
    /// Write the poses as keys.json (one key per frame), and the rig used beside it.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RetargetArgs {
    #[arg(long)]
    track: PathBuf,
    #[arg(long)]
    init: PathBuf,
    /// The target character's picture.
    #[arg(long)]
    target: PathBuf,
    /// The target's rig.json (same joints and bones as init.json).
    #[arg(long)]
    rig: PathBuf,
    /// What each bone takes from the motion: "turns" (formula 7, the default: the motion's
    /// angle increments from the drawing's own rest pose) or "directions" (the motion's
    /// bone directions, whatever the rest pose).
    #[arg(long, default_value = "turns", value_parser = parse_follow)]
    follow: Follow,
    #[arg(long, default_value_t = 12.0)]
    fps: f32,
    #[command(flatten)]
    meshing: Meshing,
    /// Write the animation as a GIF.
    #[arg(long)]
    gif: PathBuf,
    /// Write the target's poses as keys.json (one key per frame).
    #[arg(long)]
    json: Option<PathBuf>,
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

impl From<DeformError> for CliError {
    fn from(e: DeformError) -> Self {
        match e {
            DeformError::Solver(_) => CliError::Other(e.to_string()),
            _ => CliError::Input(e.to_string()),
        }
    }
}

impl From<RenderError> for CliError {
    fn from(e: RenderError) -> Self {
        CliError::Other(e.to_string())
    }
}

fn parse_weights(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected two numbers W1,W2, got {s:?}"));
    };
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("{t:?} is not a number"))
    };
    Ok((num(a)?, num(b)?))
}

/// Largest file read, as in the page: a picture past it would pass the pixel limit anyway, and
/// a project or JSON file that big is not one this tool wrote.
const MAX_INPUT_BYTES: u64 = 64 << 20;

fn read_input(path: &Path) -> Result<Vec<u8>, CliError> {
    let cannot =
        |e: std::io::Error| CliError::Input(format!("cannot read {}: {e}", path.display()));
    let size = std::fs::metadata(path).map_err(cannot)?.len();
    if size > MAX_INPUT_BYTES {
        return Err(CliError::Input(format!(
            "{} is {} MB; files over {} MB are refused",
            path.display(),
            size >> 20,
            MAX_INPUT_BYTES >> 20
        )));
    }
    std::fs::read(path).map_err(cannot)
}

fn write_output(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes)
        .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display())))
}

/// Largest side of a `--png` picture.
const PNG_MAX_SIDE: u32 = 2048;

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CliError> {
    serde_json::from_slice(&read_input(path)?)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
}

/// The picture, its rig (validated, then `check`ed against the pose or keys) and its model.
fn load_rigged(
    image: &Path,
    rig: &Path,
    meshing: &Meshing,
    check: impl FnOnce(&Rig, [u32; 2]) -> Result<(), RigError>,
) -> Result<(image::RgbaImage, Rig, Model), CliError> {
    let picture = decode_image(&read_input(image)?)?;
    let rig: Rig = read_json(rig)?;
    rig.validate()
        .and_then(|()| rig.check_fits(picture.width(), picture.height()))
        .and_then(|()| check(&rig, [picture.width(), picture.height()]))
        .map_err(DeformError::from)?;
    let model = meshing.model(&picture, ModelParams::default().tolerance)?;
    Ok((picture, rig, model))
}

fn png_size(model: &Model) -> [u32; 2] {
    let scale = (PNG_MAX_SIDE as f32 / model.width.max(model.height) as f32).min(1.0);
    [
        ((model.width as f32 * scale).round() as u32).max(1),
        ((model.height as f32 * scale).round() as u32).max(1),
    ]
}

fn write_png(
    path: &Path,
    model: &Model,
    rest: &[[f32; 2]],
    picture: &image::RgbaImage,
    view: &ViewOptions,
) -> Result<(), CliError> {
    let mut renderer = native_renderer()?;
    let out = render_model(&mut renderer, model, rest, picture, view, png_size(model))?;
    let mut bytes = Vec::new();
    out.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| CliError::Other(e.to_string()))?;
    write_output(path, &bytes)
}

/// Largest side of an animation frame.
const GIF_MAX_SIDE: u32 = 800;

impl ExportFlags {
    /// Whether any picture output is asked for.
    fn any(&self) -> bool {
        self.gif.is_some() || self.apng.is_some() || self.sheet.is_some() || self.frames.is_some()
    }

    /// The export settings and playback: `base` (a project's, or the defaults) with the flags
    /// laid over it. Without a project or `--size`, frames are the picture's size, at most
    /// `GIF_MAX_SIDE` a side.
    fn settings(
        &self,
        base: Option<(ExportSettings, Playback)>,
        model: &Model,
    ) -> Result<(ExportSettings, Playback), CliError> {
        let from_project = base.is_some();
        let (mut s, mut playback) = base.unwrap_or_default();
        if !from_project {
            let scale = (GIF_MAX_SIDE as f32 / model.width.max(model.height) as f32).min(1.0);
            s.width = ((model.width as f32 * scale).round() as u32).max(1);
            s.height = ((model.height as f32 * scale).round() as u32).max(1);
        }
        if let Some(b) = &self.background {
            s.transparent = b == "transparent";
            if !s.transparent {
                let hex = b.trim_start_matches('#');
                parse_colour(hex).map_err(|_| {
                    CliError::Input(format!(
                        "--background must be \"transparent\" or RRGGBB, got {b:?}"
                    ))
                })?;
                s.colour = format!("#{hex}");
            }
        }
        if let Some(size) = &self.size {
            let bad = || CliError::Input(format!("--size is WIDTHxHEIGHT, got {size:?}"));
            let (w, h) = size.split_once(['x', 'X', '×']).ok_or_else(bad)?;
            s.width = w.trim().parse().map_err(|_| bad())?;
            s.height = h.trim().parse().map_err(|_| bad())?;
        }
        if let Some(p) = &self.playback {
            playback =
                serde_json::from_value(serde_json::Value::String(p.clone())).map_err(|_| {
                    CliError::Input(format!("--playback is loop, pingpong or once, got {p:?}"))
                })?;
        }
        let s = with_options(&s, &self.options)
            .map_err(|e| CliError::Input(format!("--option: {e}")))?;
        Ok((s, playback))
    }
}

/// A frame rate from `--fps`, within the timeline's range.
fn check_fps(fps: f32) -> Result<f32, CliError> {
    let (lo, hi) = FPS_RANGE;
    if fps.is_finite() && (lo..=hi).contains(&fps) {
        Ok(fps)
    } else {
        Err(CliError::Input(format!(
            "--fps must be between {lo} and {hi} frames a second, got {fps}"
        )))
    }
}

fn export_error(e: Failure) -> CliError {
    match e {
        Failure::Export(e) => CliError::Input(e.to_string()),
        Failure::Render(e) => CliError::from(e),
    }
}

/// Renders `source`'s frames once, as the page's export does, and writes each output asked for.
fn write_animation(
    flags: &ExportFlags,
    model: &Model,
    picture: &image::RgbaImage,
    source: &dyn FrameSource,
    fps: f32,
    (settings, playback): (ExportSettings, Playback),
) -> Result<(), CliError> {
    let mut plan = Plan {
        count: source.frame_count(),
        fps,
        playback,
        settings,
        sheet_name: "sheet.png".into(),
    };
    // Refused before a device is opened (its driver may have things to say on stderr).
    skelanim::export::job::check(&plan).map_err(|e| export_error(Failure::Export(e)))?;
    let (device, queue) = native_device()?;
    let job = ExportJob::new(
        device,
        queue,
        model,
        std::sync::Arc::new(picture.clone()),
        Kind::Pixels,
        &plan,
    )
    .map_err(export_error)?;
    let (_, images) = job.run(source).map_err(export_error)?;
    let make = |kind: Kind, plan: &Plan| {
        encode(kind, plan, &images).map_err(|e| export_error(Failure::Export(e)))
    };
    if let Some(path) = &flags.gif {
        write_output(path, &make(Kind::Gif, &plan)?.file)?;
    }
    if let Some(path) = &flags.apng {
        write_output(path, &make(Kind::Apng, &plan)?.file)?;
    }
    if let Some(path) = &flags.sheet {
        if let Some(name) = path.file_name() {
            plan.sheet_name = name.to_string_lossy().into_owned();
        }
        let out = make(Kind::Sheet, &plan)?;
        write_output(path, &out.file)?;
        write_output(
            &path.with_extension("json"),
            out.atlas.unwrap_or_default().as_bytes(),
        )?;
    }
    if let Some(dir) = &flags.frames {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Other(format!("cannot make {}: {e}", dir.display())))?;
        for (k, img) in images.iter().enumerate() {
            save_png(&dir.join(frame_name(k as u32)), img)?;
        }
    }
    Ok(())
}

fn save_png(path: &Path, img: &image::RgbaImage) -> Result<(), CliError> {
    img.save(path)
        .map_err(|e| CliError::Other(format!("cannot write {}: {e}", path.display())))
}

/// Solved frames ready to draw.
fn posed_frames(deformer: &Deformer, animation: &[Frame]) -> Vec<PosedFrame> {
    animation
        .iter()
        .map(|f| deformer.posed(&f.positions, &f.depth))
        .collect()
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A correction for `track --correct`: the joints of one frame where they really are.
#[derive(serde::Deserialize)]
struct Correction {
    frame: usize,
    joints: Vec<[f32; 2]>,
}

#[derive(Serialize)]
struct DeformStats {
    rest_area: f64,
    area: f64,
    inverted_triangles: usize,
    stage1_inverted_triangles: usize,
    stage2_iterations: usize,
    stage2_converged: bool,
    /// Stage 2's unknowns for this pose that are not on the silhouette (the paper's joint
    /// vertices).
    joint_vertices: usize,
    /// Every vertex Stage 2 solved for in this pose, and their share of the mesh.
    unknowns: usize,
    unknown_share: f64,
    energy_stage1: f64,
    energy: f64,
    /// Pairs of bones whose regions overlap after the deformation (§3.4).
    overlapping_regions: Vec<[u32; 2]>,
    precompute_ms: f64,
    stage1_ms: f64,
    stage2_ms: f64,
    tune_ms: f64,
}

#[derive(Serialize)]
struct DeformOutput<'a> {
    width: u32,
    height: u32,
    vertices: Vec<[f32; 2]>,
    rest_vertices: &'a [[f32; 2]],
    triangles: &'a [[u32; 3]],
    region: &'a [u32],
    class: &'a [skelanim::rig::VertexClass],
    /// Depth of every bone's region, larger in front.
    depth: &'a [f32],
    stats: DeformStats,
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Model(a) => model(a),
        Command::Deform(a) => deform(a),
        Command::Sample(a) => sample(a),
        Command::Track(a) => track(a),
        Command::Drawing(a) => drawing(a),
        Command::Retarget(a) => retarget(a),
        Command::Animate(a) => animate(a),
    }
}

fn model(
    ModelArgs {
        image,
        meshing,
        tolerance,
        json,
        png,
    }: ModelArgs,
) -> Result<(), CliError> {
    let picture = decode_image(&read_input(&image)?)?;
    let start = Instant::now();
    let mut model = meshing.model(&picture, tolerance)?;
    model.stats.build_ms = start.elapsed().as_secs_f64() * 1e3;
    if let Some(path) = &json {
        let text = serde_json::to_vec(&model).map_err(|e| CliError::Other(e.to_string()))?;
        write_output(path, &text)?;
    }
    if let Some(path) = &png {
        let view = ViewOptions {
            backdrop: true,
            ..ViewOptions::default()
        };
        write_png(path, &model, &model.vertices, &picture, &view)?;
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

fn deform(
    DeformArgs {
        image,
        rig,
        pose,
        stage1_only,
        no_area_preservation,
        weights,
        meshing,
        json,
        png,
    }: DeformArgs,
) -> Result<(), CliError> {
    let pose: Pose = read_json(&pose)?;
    let (picture, rig, model) = load_rigged(&image, &rig, &meshing, |r, [w, h]| {
        r.check_pose_within(&pose.joints, w, h)
            .and_then(|()| pose.edits.validate(r))
    })?;
    let defaults = DeformParams::default();
    let (w_laplacian, w_edge) = weights.unwrap_or((defaults.w_laplacian, defaults.w_edge));
    let params = DeformParams {
        preserve_area: !no_area_preservation,
        w_laplacian,
        w_edge,
        ..defaults
    };
    let t = Instant::now();
    let deformer = Deformer::new(&model, &rig, params)?;
    let frames = deformer.pose_frames(&pose)?;
    if !stage1_only {
        // This pose's joint areas and their factorisation: precompute, as in Table 1.
        deformer.prepare(&frames)?;
    }
    let precompute_ms = ms(t);
    let t = Instant::now();
    let stage1 = deformer.stage1(&frames);
    let stage1_ms = ms(t);
    let t = Instant::now();
    let result = (!stage1_only).then(|| deformer.stage2(&frames, &stage1, None));
    let stage2_ms = if stage1_only { 0.0 } else { ms(t) };
    let mut positions = result
        .as_ref()
        .map(|r| r.positions.clone())
        .unwrap_or_else(|| stage1.clone());
    let t = Instant::now();
    deformer.tune(&frames, &mut positions, &pose.edits.tune);
    let tune_ms = ms(t);
    let depth = deformer.depth_for(&pose.edits);
    let region = &deformer.decomposition().region;
    let overlaps = depth::overlaps(&positions, deformer.triangles(), region);
    let positions = positions.as_slice();
    let energy_stage1 = result.as_ref().map(|r| r.energy_stage1).unwrap_or(f64::NAN);
    let stats = DeformStats {
        rest_area: deformer.area(deformer.rest()),
        area: deformer.area(positions),
        inverted_triangles: deformer.inverted_triangles(positions),
        stage1_inverted_triangles: deformer.inverted_triangles(&stage1),
        stage2_iterations: result.as_ref().map(|r| r.iterations).unwrap_or(0),
        stage2_converged: result.as_ref().is_none_or(|r| r.converged),
        joint_vertices: result.as_ref().map_or(0, |r| r.joint_vertices),
        unknowns: result.as_ref().map_or(0, |r| r.unknowns),
        unknown_share: result.as_ref().map_or(0.0, |r| r.unknowns as f64)
            / model.vertices.len().max(1) as f64,
        energy_stage1,
        energy: result.as_ref().map(|r| r.energy).unwrap_or(energy_stage1),
        overlapping_regions: overlaps.iter().map(|(pair, _)| [pair.0, pair.1]).collect(),
        precompute_ms,
        stage1_ms,
        stage2_ms,
        tune_ms,
    };
    let vertices: Vec<[f32; 2]> = positions.iter().map(|p| [p.x as f32, p.y as f32]).collect();
    println!(
        "area {:.1} of {:.1} ({:+.2}%), {} inverted triangles (Stage 1: {}), {} Stage 2 iterations, {:.2} ms + {:.2} ms",
        stats.area,
        stats.rest_area,
        100.0 * (stats.area / stats.rest_area - 1.0),
        stats.inverted_triangles,
        stats.stage1_inverted_triangles,
        stats.stage2_iterations,
        stats.stage1_ms,
        stats.stage2_ms
    );
    if let Some(path) = &png {
        let mut posed = model.clone();
        posed.vertices.clone_from(&vertices);
        // The sketched skeleton in place of the curve skeleton.
        posed.skeleton.polylines = rig
            .bones
            .iter()
            .map(|&[a, b]| vec![pose.joints[a], pose.joints[b]])
            .collect();
        posed.skeleton.endpoints.clone_from(&pose.joints);
        posed.skeleton.branches.clear();
        posed.triangles = depth::draw_order(&model.triangles, region, &depth);
        let view = ViewOptions {
            wireframe: false,
            ..ViewOptions::default()
        };
        write_png(path, &posed, &model.vertices, &picture, &view)?;
    }
    if let Some(path) = &json {
        let d = deformer.decomposition();
        let out = DeformOutput {
            width: model.width,
            height: model.height,
            vertices,
            rest_vertices: &model.vertices,
            triangles: &model.triangles,
            region: &d.region,
            class: &d.vertex_class,
            depth: &depth,
            stats,
        };
        let text = serde_json::to_vec(&out).map_err(|e| CliError::Other(e.to_string()))?;
        write_output(path, &text)?;
    }
    Ok(())
}

fn sample(SampleArgs { out, size }: SampleArgs) -> Result<(), CliError> {
    if !(16..=4096).contains(&size) {
        return Err(CliError::Input(format!(
            "--size must be between 16 and 4096, got {size}"
        )));
    }
    skelanim::sample::character(size)
        .save(&out)
        .map_err(|e| CliError::Other(format!("cannot write {}: {e}", out.display())))
}

fn track(
    TrackArgs {
        frames,
        init,
        radius,
        mode,
        json,
        correct,
        track: previous,
        settings,
    }: TrackArgs,
) -> Result<(), CliError> {
    use skelanim::capture::tracker::{track, track_from, Mode, TrackParams};
    let mode = match mode.as_str() {
        "robust" => Mode::Robust,
        "paper" => Mode::Paper,
        "figure" => Mode::Figure,
        other => {
            return Err(CliError::Input(format!(
                "--mode must be robust, paper or figure, got {other:?}"
            )))
        }
    };
    let init: skelanim::capture::Init = read_json(&init)?;
    let seq = read_frames(&frames)?;
    let t = Instant::now();
    let mut params = TrackParams {
        radius,
        mode,
        ..TrackParams::default()
    };
    for s in &settings {
        match mode {
            Mode::Robust => params.robust.set(s),
            Mode::Figure => params.figure.set(s),
            Mode::Paper => {
                return Err(CliError::Input(
                    "--mode paper is the paper's tracker as written: it takes no --set".into(),
                ))
            }
        }
        .map_err(|e| CliError::Input(e.to_string()))?;
    }
    let result = match (correct, previous) {
        (Some(correct), Some(previous)) => {
            let c: Correction = read_json(&correct)?;
            let before: skelanim::capture::Track = read_json(&previous)?;
            track_from(&seq.images, &init, &before, c.frame, &c.joints, params)
        }
        _ => track(&seq.images, &init, params),
    }
    .map_err(|e| CliError::Input(e.to_string()))?;
    let elapsed = ms(t);
    let text = serde_json::to_vec_pretty(&result).map_err(|e| CliError::Other(e.to_string()))?;
    write_output(&json, &text)?;
    let low = result
        .frames
        .iter()
        .filter(|f| f.confidence.iter().any(|c| *c < 0.2))
        .count();
    println!(
        "{} joints through {} frames in {:.1} ms ({:.0} frames a second); {} frames with a joint of low confidence{}",
        init.rects.len(),
        result.frames.len(),
        elapsed,
        result.frames.len() as f64 / (elapsed / 1e3).max(1e-9),
        low,
        result
            .backdrop
            .map_or(String::new(), |b| format!("; {}", b.describe()))
    );
    Ok(())
}

fn retarget(
    RetargetArgs {
        track,
        init,
        target,
        rig,
        follow,
        fps,
        meshing,
        gif,
        json,
    }: RetargetArgs,
) -> Result<(), CliError> {
    let fps = check_fps(fps)?;
    let tracked: skelanim::capture::Track = read_json(&track)?;
    let init: skelanim::capture::Init = read_json(&init)?;
    let (picture, rig, model) = load_rigged(&target, &rig, &meshing, |_, _| Ok(()))?;
    let exits = exits_of(&model, &rig);
    let keys = skelanim::capture::retarget::retarget(&tracked, &init.bones, &rig, &exits, follow)
        .map_err(|e| CliError::Input(e.to_string()))?;
    let deformer = Deformer::new(&model, &rig, DeformParams::default())?;
    let animation = deformer.animate(&keys, None)?;
    if let Some(path) = &json {
        let text = serde_json::to_vec_pretty(&keys).map_err(|e| CliError::Other(e.to_string()))?;
        write_output(path, &text)?;
    }
    let list = posed_frames(&deformer, &animation);
    let flags = ExportFlags {
        background: None,
        size: None,
        playback: None,
        options: Vec::new(),
        gif: Some(gif),
        apng: None,
        sheet: None,
        frames: None,
    };
    let settings = flags.settings(None, &model)?;
    write_animation(&flags, &model, &picture, &list, fps, settings)?;
    println!(
        "{} frames retargeted onto {} joints",
        animation.len(),
        rig.joints.len()
    );
    Ok(())
}

fn animate(
    AnimateArgs {
        input,
        rig,
        keys,
        motion,
        bvh,
        follow,
        inbetweens,
        fps,
        meshing,
        export,
        json,
    }: AnimateArgs,
) -> Result<(), CliError> {
    let fps = fps.map(check_fps).transpose()?;
    if let Some(n) = inbetweens.filter(|&n| n >= skelanim::rig::MAX_FRAMES) {
        return Err(CliError::Input(format!(
            "--inbetweens must be below {}, got {n}",
            skelanim::rig::MAX_FRAMES
        )));
    }
    if !export.any() && json.is_none() {
        return Err(CliError::Input(
            "say what to write: --gif OUT.gif, --apng OUT.png, --sheet OUT.png, --frames DIR or --json OUT.json"
                .into(),
        ));
    }
    let bytes = read_input(&input)?;
    let t = Instant::now();
    if bytes.first() == Some(&b'{') {
        // A project: its own picture, rig, keys, timeline and export settings, every timeline
        // frame drawn as the page's export draws it.
        if rig.is_some()
            || keys.is_some()
            || motion.is_some()
            || inbetweens.is_some()
            || json.is_some()
        {
            return Err(CliError::Input(
                "a project has its own rig and keys: leave out --rig, --keys, --motion, --inbetweens and --json".into(),
            ));
        }
        let project = Project::parse(&bytes).map_err(|e| CliError::Input(e.to_string()))?;
        if let Some(note) = project.note() {
            eprintln!("{note}");
        }
        let doc = Document::restore(project, None).map_err(|e| CliError::Input(e.to_string()))?;
        doc.deformer().map_err(|e| CliError::Input(e.to_string()))?;
        if doc.key_count() == 0 {
            return Err(CliError::Input("the project has no keys to animate".into()));
        }
        let timeline = doc.timeline();
        let settings = export.settings(
            Some((doc.export_settings().clone(), timeline.playback)),
            doc.model(),
        )?;
        let fps = fps.unwrap_or(timeline.fps);
        write_animation(&export, doc.model(), doc.picture(), &doc, fps, settings)?;
        println!(
            "{} frames from {} keys, {:.1} ms to deform and draw",
            timeline.length,
            doc.key_count(),
            ms(t)
        );
        return Ok(());
    }
    let Some(rig) = rig.filter(|_| keys.is_some() || motion.is_some()) else {
        return Err(CliError::Input(
            "a picture needs --rig RIG and --keys KEYS or --motion MOTION (or give a project file)"
                .into(),
        ));
    };
    let (picture, rig, model, keys, fps) = match (keys, motion) {
        (Some(keys), _) => {
            let keys: Keys = read_json(&keys)?;
            let (picture, rig, model) =
                load_rigged(&input, &rig, &meshing, |r, _| keys.validate(r))?;
            (picture, rig, model, keys, fps)
        }
        (None, motion) => {
            let spec = motion.unwrap_or_default();
            let (motion, _, follow) =
                bvh.motion(&spec, fps.map_or(24, |f| f.round() as u32), follow)?;
            let (picture, rig, model) = load_rigged(&input, &rig, &meshing, |_, _| Ok(()))?;
            let moved = motion
                .onto_any(&rig, &exits_of(&model, &rig), follow)
                .map_err(|e| CliError::Input(e.to_string()))?;
            (
                picture,
                rig,
                model,
                moved.keys,
                Some(fps.unwrap_or(motion.fps as f32)),
            )
        }
    };
    let deformer = Deformer::new(&model, &rig, DeformParams::default())?;
    let animation = deformer.animate(&keys, inbetweens)?;
    let solve_ms = ms(t);
    if let Some(path) = &json {
        let baked = Keys {
            keys: animation
                .iter()
                .enumerate()
                .map(|(k, f)| skelanim::rig::Key {
                    frame: k as i64,
                    joints: f.joints.clone(),
                    ..Default::default()
                })
                .collect(),
        };
        let text = serde_json::to_vec_pretty(&baked).map_err(|e| CliError::Other(e.to_string()))?;
        write_output(path, &text)?;
    }
    let inverted = animation
        .iter()
        .map(|f| deformer.inverted_triangles(&f.positions))
        .max()
        .unwrap_or(0);
    if export.any() {
        let settings = export.settings(None, &model)?;
        let list = posed_frames(&deformer, &animation);
        write_animation(
            &export,
            &model,
            &picture,
            &list,
            fps.unwrap_or(12.0),
            settings,
        )?;
    }
    println!(
        "{} frames from {} keys, {:.1} ms to deform, at most {} inverted triangles in a frame",
        animation.len(),
        keys.keys.len(),
        solve_ms,
        inverted
    );
    Ok(())
}

fn parse_follow(name: &str) -> Result<Follow, String> {
    Follow::from_name(name).ok_or_else(|| format!("must be turns or directions, got {name:?}"))
}

/// `skelanim drawing`: the page's flow from Open… to an exported GIF, in one command.
fn drawing(a: DrawingCommand) -> Result<(), CliError> {
    if !a.export.any() && a.json.is_none() {
        return Err(CliError::Input(
            "say what to write: --gif OUT.gif, --sheet OUT.png or --json KEYS.json".into(),
        ));
    }
    let fps = a.fps.map(|f| check_fps(f as f32)).transpose()?;
    let (motion, what, follow) = a
        .bvh
        .motion(&a.motion, fps.map_or(24, |f| f as u32), a.follow)?;
    let t = Instant::now();
    let picture = decode_image(&read_input(&a.image)?)?;
    let model = a
        .meshing
        .model(&picture, ModelParams::default().tolerance)?;
    let (rig, how) = match &a.rig {
        Some(path) => {
            let rig: Rig = read_json(path)?;
            rig.validate()
                .and_then(|()| rig.check_fits(picture.width(), picture.height()))
                .map_err(DeformError::from)?;
            (rig, "given")
        }
        None => (
            skelanim::rig::autorig::auto_rig_of(&model).ok_or_else(|| {
                CliError::Input(
                    "no rig could be built from the picture's curve skeleton: give one with --rig"
                        .into(),
                )
            })?,
            "automatic",
        ),
    };
    let exits = exits_of(&model, &rig);
    let moved = motion
        .onto_any(&rig, &exits, follow)
        .map_err(|e| CliError::Input(e.to_string()))?;
    let deformer = Deformer::new(&model, &rig, DeformParams::default())?;
    let animation = deformer.animate(&moved.keys, None)?;
    if let Some(path) = &a.json {
        let text =
            serde_json::to_vec_pretty(&moved.keys).map_err(|e| CliError::Other(e.to_string()))?;
        write_output(path, &text)?;
        let rig_path = path.with_extension("rig.json");
        let text = serde_json::to_vec_pretty(&Rig {
            roles: Some(rig.roles()),
            ..rig.clone()
        })
        .map_err(|e| CliError::Other(e.to_string()))?;
        write_output(&rig_path, &text)?;
    }
    let inverted = animation
        .iter()
        .map(|f| deformer.inverted_triangles(&f.positions))
        .max()
        .unwrap_or(0);
    if a.export.any() {
        let settings = a.export.settings(None, &model)?;
        let list = posed_frames(&deformer, &animation);
        write_animation(
            &a.export,
            &model,
            &picture,
            &list,
            fps.unwrap_or(motion.fps as f32),
            settings,
        )?;
    }
    let missing: Vec<&str> = moved.unmatched.iter().map(|r| r.name()).collect();
    // The turn check is formula 7's; following directions makes no claim on the turns.
    let turns = (follow == Follow::Turns)
        .then(|| motion.turn_error(&rig, &exits, &moved.keys))
        .flatten()
        .map(|e| format!(", bones turning within {e:.1}° of the motion's"))
        .unwrap_or_default();
    println!(
        "{} frames of {} on the {how} rig ({} joints, {} bones; {} vertices, background {}), {:.0} ms, at most {inverted} folded triangles in a frame{turns}{}",
        animation.len(),
        what,
        rig.joints.len(),
        rig.bones.len(),
        model.stats.vertices,
        model.stats.mask_source,
        ms(t),
        if missing.is_empty() {
            String::new()
        } else {
            format!("; at rest, with nothing in the motion for them: {}", missing.join(", "))
        }
    );
    Ok(())
}

/// The frames of a GIF, or of the images in a folder in name order.
fn read_frames(path: &Path) -> Result<skelanim::capture::frames::Frames, CliError> {
    use skelanim::capture::frames;
    let bad =
        |e: skelanim::capture::CaptureError| CliError::Input(format!("{}: {e}", path.display()));
    if path.is_dir() {
        let mut names: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().and_then(|x| x.to_str()).is_some_and(|x| {
                    ["png", "jpg", "jpeg", "bmp", "gif"].contains(&x.to_ascii_lowercase().as_str())
                })
            })
            .collect();
        names.sort();
        if names.len() > frames::MAX_FRAMES {
            return Err(CliError::Input(format!(
                "{}: the sequence is too long: at most {} frames",
                path.display(),
                frames::MAX_FRAMES
            )));
        }
        let files = names
            .iter()
            .map(|p| read_input(p))
            .collect::<Result<Vec<_>, _>>()?;
        frames::from_images(&files).map_err(bad)
    } else {
        frames::decode(&read_input(path)?).map_err(bad)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // One line, like every other refusal: clap's first line without its usage block.
            let text = e.to_string();
            let line = text.lines().next().unwrap_or("bad arguments");
            eprintln!("skelanim: {line} (see skelanim --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli) {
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
