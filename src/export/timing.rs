//! §3.5 When each exported frame is shown: the timeline's playback (loop, ping-pong, once) and
//! frame durations in a format's own unit that carry their rounding from frame to frame, so an
//! animation's total time is the timeline's to within one unit however the rate divides.

use serde::{Deserialize, Serialize};

/// How the timeline plays, in the page and in every export.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Playback {
    #[default]
    Loop,
    /// Forwards, then backwards, the end frames shown once each way.
    Pingpong,
    Once,
}

impl Playback {
    /// The frames of an `n`-frame timeline in the order one play shows them: a ping-pong goes
    /// there and back without showing either end twice, so that played over and over it keeps
    /// an even pace.
    pub fn sequence(self, n: usize) -> Vec<usize> {
        let mut out: Vec<usize> = (0..n).collect();
        if self == Playback::Pingpong && n > 2 {
            out.extend((1..n - 1).rev());
        }
        out
    }

    /// Whether a player should start again at the end.
    pub fn repeats(self) -> bool {
        self != Playback::Once
    }
}

/// Durations of `count` frames at `fps`, in units of 1/`per_second` s, none under `min`: frame
/// k is due to end at round((k + 1) · per_second / fps), and each gets what is left until then.
/// A frame that would get less than `min` is left out and its time goes to the next one (a GIF
/// cannot show frames under 2 cs, so above 50 fps some are dropped), the last one's to the
/// frame before it. Returns (frame, duration) pairs; their sum is round(count · per_second / fps).
pub fn durations(count: usize, fps: f32, per_second: u32, min: u32) -> Vec<(usize, u32)> {
    let step = f64::from(per_second) / f64::from(fps);
    let mut out: Vec<(usize, u32)> = Vec::with_capacity(count);
    let mut shown: u64 = 0;
    for k in 0..count {
        let end = ((k + 1) as f64 * step).round() as u64;
        let d = end.saturating_sub(shown) as u32;
        if d >= min {
            out.push((k, d));
            shown = end;
        } else if k + 1 == count {
            match out.last_mut() {
                Some(last) => last.1 += d,
                None => out.push((k, min)),
            }
            shown = end;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_add_up_to_the_timeline_at_every_rate() {
        for fps in [
            1.0f32, 7.0, 12.0, 23.976, 24.0, 25.0, 29.97, 30.0, 48.0, 50.0, 55.0, 60.0,
        ] {
            for count in [1usize, 2, 13, 24, 48, 101] {
                let d = durations(count, fps, 100, 2);
                let total: u32 = d.iter().map(|p| p.1).sum();
                let want = (count as f64 * 100.0 / f64::from(fps)).round() as u32;
                assert!(
                    total.abs_diff(want) <= 1 && (count == 1 || total == want),
                    "{fps} fps, {count} frames: {total} cs against {want}"
                );
                assert!(d.iter().all(|p| p.1 >= 2), "{fps} fps: a delay under 2 cs");
                // At 50 fps or slower every frame is shown.
                if fps <= 50.0 {
                    assert_eq!(d.len(), count, "{fps} fps");
                }
                assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
            }
        }
        // 12 fps in centiseconds: 8, 9, 8, 8, 9, 8 … never all 8 (4% fast) as before.
        let d: Vec<u32> = durations(6, 12.0, 100, 2).iter().map(|p| p.1).collect();
        assert_eq!(d, [8, 9, 8, 8, 9, 8]);
    }

    #[test]
    fn a_ping_pong_goes_there_and_back_without_doubling_its_ends() {
        assert_eq!(Playback::Pingpong.sequence(4), [0, 1, 2, 3, 2, 1]);
        assert_eq!(Playback::Pingpong.sequence(2), [0, 1]);
        assert_eq!(Playback::Loop.sequence(3), [0, 1, 2]);
        assert_eq!(Playback::Once.sequence(1), [0]);
        assert!(!Playback::Once.repeats() && Playback::Pingpong.repeats());
    }
}
