//! CPU side of drawing: fitting the image into the view, and the overlay geometry (lines as quads,
//! points as small discs) built in image pixels so the GPU only applies one transform.

use crate::rig::build::nearest_on_segment;
use crate::rig::Rig;
use crate::template::Model;
use bytemuck::{Pod, Zeroable};
use serde::{Deserialize, Serialize};

/// What the user chose to see.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct ViewOptions {
    pub texture: bool,
    pub wireframe: bool,
    pub silhouette: bool,
    pub skeleton: bool,
    /// The whole picture, faded, behind the mesh.
    pub backdrop: bool,
    /// The decomposition: every bone's region in its own colour (paper Fig. 1d).
    pub regions: bool,
    /// The variable-length needles from each vertex to its bone (paper Fig. 1e).
    pub needles: bool,
    /// The rig's bones and joints.
    pub rig: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            texture: true,
            wireframe: true,
            silhouette: true,
            skeleton: true,
            backdrop: false,
            regions: false,
            needles: false,
            rig: true,
        }
    }
}

/// Image pixels to target pixels: `target = image * scale + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    pub scale: f32,
    pub offset: [f32; 2],
    pub target: [u32; 2],
}

impl Fit {
    /// The whole image, centred, as large as fits inside the target with `margin` pixels around it.
    pub fn contain(image: [u32; 2], target: [u32; 2], margin: f32) -> Fit {
        let (tw, th) = (target[0].max(1) as f32, target[1].max(1) as f32);
        let (iw, ih) = (image[0].max(1) as f32, image[1].max(1) as f32);
        let avail_w = (tw - 2.0 * margin).max(1.0);
        let avail_h = (th - 2.0 * margin).max(1.0);
        let scale = (avail_w / iw).min(avail_h / ih);
        let offset = [(tw - iw * scale) * 0.5, (th - ih * scale) * 0.5];
        Fit {
            scale,
            offset,
            target: [target[0].max(1), target[1].max(1)],
        }
    }

    /// The clip-space transform as the shaders take it: (sx, sy, tx, ty).
    pub fn clip_xform(&self) -> [f32; 4] {
        let (w, h) = (self.target[0] as f32, self.target[1] as f32);
        [
            2.0 * self.scale / w,
            -2.0 * self.scale / h,
            2.0 * self.offset[0] / w - 1.0,
            1.0 - 2.0 * self.offset[1] / h,
        ]
    }

    /// Target pixels back to image pixels (for pointer input).
    pub fn to_image(&self, p: [f32; 2]) -> [f32; 2] {
        [
            (p[0] - self.offset[0]) / self.scale,
            (p[1] - self.offset[1]) / self.scale,
        ]
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct TexVertex {
    pub pos: [f32; 2],
    pub uv: [f32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct ColorVertex {
    pub pos: [f32; 2],
    /// Premultiplied, in the target's encoding.
    pub colour: [f32; 4],
}

/// Straight sRGB bytes plus alpha → premultiplied floats.
pub fn premultiplied(rgb: [u8; 3], alpha: f32) -> [f32; 4] {
    let c = |v: u8| f32::from(v) / 255.0 * alpha;
    [c(rgb[0]), c(rgb[1]), c(rgb[2]), alpha]
}

pub const WIRE: ([u8; 3], f32) = ([30, 40, 60], 0.45);
pub const SILHOUETTE: ([u8; 3], f32) = ([230, 60, 40], 1.0);
pub const SKELETON: ([u8; 3], f32) = ([20, 170, 90], 1.0);
pub const ENDPOINT: ([u8; 3], f32) = ([220, 30, 30], 1.0);
pub const BRANCH: ([u8; 3], f32) = ([30, 90, 230], 1.0);
pub const FILL: ([u8; 3], f32) = ([205, 210, 220], 1.0);
pub const BONE: ([u8; 3], f32) = ([250, 200, 40], 1.0);
pub const BONE_EDGE: ([u8; 3], f32) = ([40, 30, 10], 0.9);
pub const JOINT: ([u8; 3], f32) = ([255, 255, 255], 1.0);
pub const SELECTED: ([u8; 3], f32) = ([255, 80, 200], 1.0);
/// The rest skeleton under a pose, faint (paper Fig. 4b).
pub const REST: ([u8; 3], f32) = ([60, 90, 200], 0.45);
pub const NEEDLE: ([u8; 3], f32) = ([120, 40, 160], 0.55);
pub const OVERLAP: ([u8; 3], f32) = ([240, 30, 30], 0.18);
pub const OVERLAP_EDGE: ([u8; 3], f32) = ([220, 20, 20], 0.8);
/// Onion skins of the frames before and after the current one (faded further by distance).
pub const ONION_BEFORE: ([u8; 3], f32) = ([190, 50, 200], 0.7);
pub const ONION_AFTER: ([u8; 3], f32) = ([30, 160, 80], 0.7);
/// An onion skin's fill, as a share of its outline's opacity.
const ONION_FILL: f32 = 0.35;

/// A colour per bone region: hues spread by the golden angle, so neighbours differ.
pub fn region_colour(bone: u32, alpha: f32) -> [f32; 4] {
    let h = (bone as f32 * 0.618_034).fract() * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    let mix = |c: f32| (0.25 + 0.7 * c) * alpha;
    [mix(r), mix(g), mix(b), alpha]
}

/// Accumulates overlay triangles; widths and radii are in target pixels.
pub struct Overlay {
    pub vertices: Vec<ColorVertex>,
    /// Image pixels per target pixel, so widths stay constant on screen.
    px: f32,
}

impl Overlay {
    pub fn new(fit: &Fit) -> Self {
        Overlay {
            vertices: Vec::new(),
            px: 1.0 / fit.scale.max(1e-6),
        }
    }

    pub fn triangle(&mut self, a: [f32; 2], b: [f32; 2], c: [f32; 2], colour: [f32; 4]) {
        for pos in [a, b, c] {
            self.vertices.push(ColorVertex { pos, colour });
        }
    }

    pub fn line(&mut self, a: [f32; 2], b: [f32; 2], width: f32, colour: [f32; 4]) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len.is_nan() || len <= 0.0 {
            return;
        }
        let h = 0.5 * width * self.px;
        let (nx, ny) = (-dy / len * h, dx / len * h);
        let p = |q: [f32; 2], s: f32| [q[0] + nx * s, q[1] + ny * s];
        self.triangle(p(a, 1.0), p(b, 1.0), p(b, -1.0), colour);
        self.triangle(p(a, 1.0), p(b, -1.0), p(a, -1.0), colour);
    }

    pub fn polyline(&mut self, pts: &[[f32; 2]], closed: bool, width: f32, colour: [f32; 4]) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], width, colour);
        }
        if closed && pts.len() > 2 {
            self.line(pts[pts.len() - 1], pts[0], width, colour);
        }
    }

    pub fn disc(&mut self, c: [f32; 2], radius: f32, colour: [f32; 4]) {
        let r = radius * self.px;
        const N: usize = 12;
        for k in 0..N {
            let a0 = k as f32 / N as f32 * std::f32::consts::TAU;
            let a1 = (k + 1) as f32 / N as f32 * std::f32::consts::TAU;
            self.triangle(
                c,
                [c[0] + r * a0.cos(), c[1] + r * a0.sin()],
                [c[0] + r * a1.cos(), c[1] + r * a1.sin()],
                colour,
            );
        }
    }
}

/// Textured vertices of the mesh: texture coordinates are the rest positions over the image size.
pub fn textured_mesh(model: &Model) -> Vec<TexVertex> {
    textured(
        &model.vertices,
        &model.vertices,
        [model.width, model.height],
    )
}

/// Textured vertices at `positions`, sampling the picture where the rest mesh had them.
pub fn textured(positions: &[[f32; 2]], rest: &[[f32; 2]], size: [u32; 2]) -> Vec<TexVertex> {
    let (w, h) = (size[0].max(1) as f32, size[1].max(1) as f32);
    positions
        .iter()
        .zip(rest)
        .map(|(&pos, &r)| TexVertex {
            pos,
            uv: [r[0] / w, r[1] / h],
        })
        .collect()
}

/// The overlay for a model under the given view. `dpr` scales line widths for hi-DPI screens.
pub fn model_overlay(model: &Model, view: &ViewOptions, fit: &Fit, dpr: f32) -> Vec<ColorVertex> {
    let scene = Scene {
        model,
        positions: &model.vertices,
        rig: None,
        joints: None,
        region: None,
        overlapping: &[],
        selected: None,
        posed: false,
        onion: &[],
    };
    overlay(&scene, view, fit, dpr)
}

/// What the editor shows over the textured mesh, in image pixels.
pub struct Scene<'a> {
    pub model: &'a Model,
    /// The mesh as it is now (posed or at rest), in the model's vertex order.
    pub positions: &'a [[f32; 2]],
    /// The rig at rest.
    pub rig: Option<&'a Rig>,
    /// The joints as posed (the preview while a gesture goes on).
    pub joints: Option<&'a [[f32; 2]]>,
    /// The bone each vertex belongs to.
    pub region: Option<&'a [u32]>,
    /// Triangles that overlap another part.
    pub overlapping: &'a [u32],
    pub selected: Option<usize>,
    /// The figure is posed: the rest skeleton is drawn faint under it.
    pub posed: bool,
    /// Neighbouring frames, drawn faintly behind the character (§3.5's in-betweens side by side).
    pub onion: &'a [OnionSkin],
}

/// One onion skin: a frame's mesh, whether it comes before the current frame, and how strongly
/// it is drawn (1 next to the current frame, fading further away).
#[derive(Clone, Debug)]
pub struct OnionSkin {
    pub positions: Vec<[f32; 2]>,
    pub before: bool,
    pub strength: f32,
}

/// What is drawn behind the character: the onion skins, each frame's shape filled faintly with
/// its outline a little stronger, before (purple) and after (green) as animation tools have them.
pub fn underlay(scene: &Scene, fit: &Fit, dpr: f32) -> Vec<ColorVertex> {
    let mut o = Overlay::new(fit);
    for skin in scene.onion {
        if skin.positions.len() != scene.model.vertices.len() {
            continue;
        }
        let (rgb, alpha) = if skin.before {
            ONION_BEFORE
        } else {
            ONION_AFTER
        };
        let strength = skin.strength.clamp(0.0, 1.0);
        let v = |i: u32| skin.positions[i as usize];
        let fill = premultiplied(rgb, ONION_FILL * alpha * strength);
        for t in &scene.model.triangles {
            o.triangle(v(t[0]), v(t[1]), v(t[2]), fill);
        }
        let edge = premultiplied(rgb, alpha * strength);
        for l in &scene.model.boundary {
            let pts: Vec<[f32; 2]> = l.iter().map(|&i| v(i)).collect();
            o.polyline(&pts, true, 1.5 * dpr, edge);
        }
    }
    o.vertices
}

/// The overlay for the editor: regions, wireframe, overlaps, silhouette, curve skeleton and
/// suggested joints, needles, the rest skeleton under a pose, and the rig's bones and joints.
pub fn overlay(scene: &Scene, view: &ViewOptions, fit: &Fit, dpr: f32) -> Vec<ColorVertex> {
    let model = scene.model;
    let mut o = Overlay::new(fit);
    let col = |c: ([u8; 3], f32)| premultiplied(c.0, c.1);
    let v = |i: u32| scene.positions[i as usize];
    if !view.texture {
        for t in &model.triangles {
            o.triangle(v(t[0]), v(t[1]), v(t[2]), col(FILL));
        }
    }
    if let (true, Some(region)) = (view.regions, scene.region) {
        for t in &model.triangles {
            let [a, b, c] = t.map(|i| region[i as usize]);
            // A joint triangle takes the colour two of its vertices share (or the first's).
            let r = if b == c { b } else { a };
            o.triangle(v(t[0]), v(t[1]), v(t[2]), region_colour(r, 0.45));
        }
    }
    if view.wireframe {
        // Interior edges belong to two triangles: draw each once.
        let mut seen = std::collections::HashSet::with_capacity(model.triangles.len() * 2);
        for t in &model.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if seen.insert((a.min(b), a.max(b))) {
                    o.line(v(a), v(b), dpr, col(WIRE));
                }
            }
        }
    }
    // Overlapping parts: a light tint that leaves the texture readable, and red edges.
    for &t in scene.overlapping {
        if let Some(t) = model.triangles.get(t as usize) {
            o.triangle(v(t[0]), v(t[1]), v(t[2]), col(OVERLAP));
            let pts = [v(t[0]), v(t[1]), v(t[2])];
            o.polyline(&pts, true, dpr, col(OVERLAP_EDGE));
        }
    }
    if view.silhouette {
        for l in &model.boundary {
            let pts: Vec<[f32; 2]> = l.iter().map(|&i| v(i)).collect();
            o.polyline(&pts, true, 2.0 * dpr, col(SILHOUETTE));
        }
    }
    if view.skeleton && !scene.posed {
        for p in &model.skeleton.polylines {
            o.polyline(p, false, 2.5 * dpr, col(SKELETON));
        }
        for &p in &model.skeleton.branches {
            o.disc(p, 5.0 * dpr, col(BRANCH));
        }
        for &p in &model.skeleton.endpoints {
            o.disc(p, 5.0 * dpr, col(ENDPOINT));
        }
    }
    let Some(rig) = scene.rig else {
        return o.vertices;
    };
    let joints = scene.joints.unwrap_or(&rig.joints);
    if let (true, Some(region)) = (view.needles, scene.region) {
        // Each vertex joined to the nearest point of its posed bone.
        for (i, p) in scene.positions.iter().enumerate() {
            let Some(&[a, b]) = region.get(i).and_then(|&r| rig.bones.get(r as usize)) else {
                continue;
            };
            let foot = nearest_on_segment(*p, joints[a], joints[b]);
            o.line(*p, foot, dpr, col(NEEDLE));
        }
    }
    if view.rig {
        if scene.posed {
            for &[a, b] in &rig.bones {
                o.line(rig.joints[a], rig.joints[b], 3.0 * dpr, col(REST));
            }
        }
        for &[a, b] in &rig.bones {
            o.line(joints[a], joints[b], 7.0 * dpr, col(BONE_EDGE));
            o.line(joints[a], joints[b], 4.0 * dpr, col(BONE));
        }
        for (j, &p) in joints.iter().enumerate() {
            let selected = scene.selected == Some(j);
            o.disc(p, 7.0 * dpr, col(BONE_EDGE));
            o.disc(p, 5.0 * dpr, col(if selected { SELECTED } else { JOINT }));
        }
    }
    o.vertices
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_centres_and_contains() {
        let f = Fit::contain([200, 100], [400, 400], 0.0);
        assert_eq!(f.scale, 2.0);
        assert_eq!(f.offset, [0.0, 100.0]);
        let x = f.clip_xform();
        // Image corners land on the clip-space edges of the fitted area.
        assert!((0.0 * x[0] + x[2] + 1.0).abs() < 1e-6);
        assert!((200.0 * x[0] + x[2] - 1.0).abs() < 1e-6);
        assert!((0.0 * x[1] + x[3] - 0.5).abs() < 1e-6);
        assert!((100.0 * x[1] + x[3] + 0.5).abs() < 1e-6);
        assert_eq!(f.to_image([200.0, 200.0]), [100.0, 50.0]);
    }

    #[test]
    fn lines_keep_screen_width() {
        let f = Fit::contain([100, 100], [200, 200], 0.0);
        let mut o = Overlay::new(&f);
        o.line([0.0, 0.0], [10.0, 0.0], 4.0, [1.0; 4]);
        assert_eq!(o.vertices.len(), 6);
        let ys: Vec<f32> = o.vertices.iter().map(|v| v.pos[1]).collect();
        let span = ys.iter().cloned().fold(f32::MIN, f32::max)
            - ys.iter().cloned().fold(f32::MAX, f32::min);
        assert!(
            (span - 2.0).abs() < 1e-6,
            "4 target px at scale 2 is 2 image px"
        );
    }
}
