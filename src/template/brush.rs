//! §3.1 The mask fixed by hand: strokes of a round brush that add to the character or erase
//! from it, painted over the automatic (or given) mask before its largest piece is kept — so a
//! stroke that joins a detached arm to the body brings the arm in, and one that cuts a piece of
//! table away leaves it out.

use super::mask::Mask;
use crate::geom::segment_distance_f32;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Widest brush, in picture pixels (a radius).
pub const MAX_RADIUS: f32 = 2000.0;
/// Most points one stroke keeps.
pub const MAX_POINTS: usize = 20_000;
/// Most strokes one picture's mask may have: each is replayed whenever the mask is built.
pub const MAX_STROKES: usize = 2_000;

/// Refuses a list of strokes longer than [`MAX_STROKES`].
pub fn check_count(count: usize) -> Result<(), String> {
    if count > MAX_STROKES {
        return Err(format!(
            "the mask has {count} brush strokes; at most {MAX_STROKES} are kept (paint with a bigger brush)"
        ));
    }
    Ok(())
}

/// One stroke of the brush, in picture pixels.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MaskStroke {
    /// Adds to the character (`true`) or erases from it.
    pub add: bool,
    pub radius: f32,
    /// The brush's path; one point is a dab.
    pub points: Vec<[f32; 2]>,
}

impl MaskStroke {
    /// A stroke the mask can take: a finite path of at least one point and a usable radius.
    pub fn check(&self) -> Result<(), String> {
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= MAX_RADIUS) {
            return Err(format!(
                "the brush radius must be between 0 and {MAX_RADIUS} pixels, got {}",
                self.radius
            ));
        }
        if self.points.is_empty() || self.points.len() > MAX_POINTS {
            return Err(format!(
                "a brush stroke needs 1 to {MAX_POINTS} points, got {}",
                self.points.len()
            ));
        }
        if self.points.iter().flatten().any(|v| !v.is_finite()) {
            return Err("a brush stroke has a point that is not a number".into());
        }
        Ok(())
    }
}

/// Paints `strokes` in order onto `mask`, whose pixels are `scale` times the picture's (the
/// working size): every pixel whose centre lies within a stroke's radius of its path is set (or
/// cleared). A stroke that fails [`MaskStroke::check`] paints nothing.
pub fn paint(mask: &mut Mask, strokes: &[MaskStroke], scale: f64) {
    let (w, h) = (mask.width, mask.height);
    if w == 0 || h == 0 {
        return;
    }
    let s = scale as f32;
    for stroke in strokes.iter().filter(|st| st.check().is_ok()) {
        // Never thinner than one working pixel, so a small brush on a big photo still paints.
        let r = (stroke.radius * s).max(0.5);
        let pts: Vec<Vec2> = stroke
            .points
            .iter()
            .map(|p| Vec2::new(p[0], p[1]) * s)
            .collect();
        let value = u8::from(stroke.add);
        let segments = pts.windows(2).map(|ab| (ab[0], ab[1]));
        let dab = (pts.len() == 1).then(|| (pts[0], pts[0]));
        for (a, b) in segments.chain(dab) {
            let lo = a.min(b) - Vec2::splat(r);
            let hi = a.max(b) + Vec2::splat(r);
            let (x0, y0) = (
                lo.x.floor().max(0.0) as usize,
                lo.y.floor().max(0.0) as usize,
            );
            let x1 = (hi.x.ceil().max(0.0) as usize).min(w - 1);
            let y1 = (hi.y.ceil().max(0.0) as usize).min(h - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    if segment_distance_f32(c, a, b) <= r {
                        mask.data[y * w + x] = value;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stroke(add: bool, radius: f32, points: &[[f32; 2]]) -> MaskStroke {
        MaskStroke {
            add,
            radius,
            points: points.to_vec(),
        }
    }

    #[test]
    fn strokes_add_and_erase_in_order_at_the_working_scale() {
        let mut m = Mask::new(100, 100);
        // Picture pixels are twice the working pixels here.
        paint(
            &mut m,
            &[
                stroke(true, 10.0, &[[20.0, 100.0], [180.0, 100.0]]),
                stroke(false, 10.0, &[[100.0, 60.0], [100.0, 140.0]]),
            ],
            0.5,
        );
        // A band 10 working pixels high from x = 5 to 95, cut at x = 45..55.
        assert!(m.at(20, 50) && m.at(80, 50));
        assert!(!m.at(50, 50));
        assert!(!m.at(20, 60));
        let band = m.count();
        assert!((600..=900).contains(&band), "{band}");
    }

    #[test]
    fn a_dab_paints_and_broken_strokes_paint_nothing() {
        let mut m = Mask::new(50, 50);
        paint(&mut m, &[stroke(true, 3.0, &[[25.0, 25.0]])], 1.0);
        assert!(m.at(25, 25) && m.count() > 20);
        let before = m.count();
        paint(
            &mut m,
            &[
                stroke(true, f32::NAN, &[[10.0, 10.0]]),
                stroke(true, 3.0, &[]),
                stroke(true, 3.0, &[[f32::INFINITY, 1.0]]),
                stroke(true, -1.0, &[[10.0, 10.0]]),
            ],
            1.0,
        );
        assert_eq!(m.count(), before);
        // Off the picture: nothing, and no panic.
        paint(
            &mut m,
            &[stroke(true, 5.0, &[[-500.0, -500.0], [-400.0, -900.0]])],
            1.0,
        );
        assert_eq!(m.count(), before);
    }
}
