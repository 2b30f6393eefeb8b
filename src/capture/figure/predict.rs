//! §4.1 Formula 7 for the whole figure: the root by its position, each bone by its angle and
//! length, laid out from the root.

use super::FigureTracker;
use glam::Vec2;

/// An angle brought within π of `near`.
pub(super) fn unwrap(a: f32, near: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    near + (a - near + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI
}

/// Formula 7 with T = 1 on a sequence of values: the last plus its velocity plus half its
/// acceleration, each times its share (`keep`: velocity, acceleration).
fn ahead(v: &[f32], keep: (f32, f32)) -> f32 {
    match v {
        [.., a, b, c] => {
            let (v1, v0) = (c - b, b - a);
            c + v1 * keep.0 + (v1 - v0) * 0.5 * keep.1
        }
        [.., b, c] => c + (c - b) * keep.0,
        [.., c] => *c,
        [] => 0.0,
    }
}

impl FigureTracker {
    /// Where formula 7 puts the figure: the root by its position, every bone by its angle and
    /// length, laid out from the root.
    pub(super) fn predict(&self) -> Vec<Vec2> {
        self.predict_by(self.params.velocity)
    }

    /// [`Self::predict`] with `velocity` the share of the velocity carried on.
    pub(super) fn predict_by(&self, velocity: f32) -> Vec<Vec2> {
        let last = &self.history[self.history.len() - 1];
        let mut out = last.clone();
        for &j in &self.figure.order {
            match self.figure.parent[j] {
                None => {
                    let xs: Vec<f32> = self.history.iter().map(|h| h[j].x).collect();
                    let ys: Vec<f32> = self.history.iter().map(|h| h[j].y).collect();
                    let keep = (velocity, self.params.acceleration);
                    out[j] = Vec2::new(ahead(&xs, keep), ahead(&ys, keep));
                }
                Some(p) => {
                    let (angle, len) = self.bone_ahead(p, j, velocity);
                    out[j] = out[p] + Vec2::from_angle(angle) * len;
                }
            }
        }
        out
    }

    /// A bone's next angle (unwrapped, by constant angular acceleration) and length (the last,
    /// drawn back towards its first).
    fn bone_ahead(&self, p: usize, j: usize, velocity: f32) -> (f32, f32) {
        let mut angles: Vec<f32> = Vec::with_capacity(self.history.len());
        for h in &self.history {
            let a = (h[j] - h[p]).to_angle();
            angles.push(match angles.last() {
                Some(&prev) => unwrap(a, prev),
                None => a,
            });
        }
        let last = &self.history[self.history.len() - 1];
        let len = last[p].distance(last[j]);
        let rest = self.figure.rest[j];
        let keep = (velocity, self.params.acceleration);
        (
            ahead(&angles, keep),
            len + (rest - len) * self.params.length_return,
        )
    }
}
