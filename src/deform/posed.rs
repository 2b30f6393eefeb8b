//! §3.3–3.5 One frame of an animation as every renderer draws it: the posed vertex positions
//! and the triangles back to front by the §3.4 depths. The page's view, its exports and the
//! CLI all take frames in this form from a [`FrameSource`], so they draw the same thing.

use super::depth::draw_order;
use glam::DVec2;

/// A frame ready to draw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PosedFrame {
    pub positions: Vec<[f32; 2]>,
    /// Every triangle of the mesh once, the backmost first.
    pub order: Vec<[u32; 3]>,
}

impl PosedFrame {
    /// The frame of a shape `positions` whose regions (`region`, one per vertex) lie at `depth`
    /// (one per region; empty keeps the mesh's order).
    pub fn new(positions: &[DVec2], triangles: &[[u32; 3]], region: &[u32], depth: &[f32]) -> Self {
        PosedFrame {
            positions: positions.iter().map(|p| [p.x as f32, p.y as f32]).collect(),
            order: if depth.is_empty() || region.is_empty() {
                triangles.to_vec()
            } else {
                draw_order(triangles, region, depth)
            },
        }
    }
}

/// Where an export takes its frames from: a document's timeline, or frames solved beforehand.
pub trait FrameSource {
    fn frame_count(&self) -> usize;
    /// Frame `k` (below `frame_count`).
    fn posed_frame(&self, k: usize) -> PosedFrame;
}

impl FrameSource for Vec<PosedFrame> {
    fn frame_count(&self) -> usize {
        self.len()
    }

    fn posed_frame(&self, k: usize) -> PosedFrame {
        self.get(k).cloned().unwrap_or_default()
    }
}
