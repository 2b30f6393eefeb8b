//! §4.2 Reading a BVH file: `HIERARCHY` (a tree of `ROOT`/`JOINT`s, each with its `OFFSET` from
//! its parent, its `CHANNELS` in any order, and `End Site`s that mark where a limb ends), then
//! `MOTION` (`Frames:`, `Frame Time:` and one line of channel values per frame). Every problem is
//! one message naming the line; nothing is guessed.

use super::{BvhError, MAX_FRAMES, MAX_JOINTS};
use glam::DVec3;

/// One degree of freedom of a joint, in the order the file lists them (the order a joint's
/// rotations are applied in).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    fn parse(name: &str) -> Option<Channel> {
        Some(match name {
            "Xposition" => Channel::Xposition,
            "Yposition" => Channel::Yposition,
            "Zposition" => Channel::Zposition,
            "Xrotation" => Channel::Xrotation,
            "Yrotation" => Channel::Yrotation,
            "Zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }
}

/// A joint of the hierarchy; an `End Site` is a joint with no name of its own and no channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The file's name for it (an end site: its parent's name and "_end").
    pub name: String,
    pub parent: Option<usize>,
    /// Where it sits from its parent at rest.
    pub offset: DVec3,
    pub channels: Vec<Channel>,
    /// Where its values start in a frame's row.
    pub first: usize,
    pub end_site: bool,
}

/// A whole BVH file: its joints (parents before children) and motion table.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    pub joints: Vec<Joint>,
    /// Seconds between frames.
    pub frame_time: f64,
    /// One row of channel values per frame (angles in degrees).
    pub frames: Vec<Vec<f64>>,
}

impl Bvh {
    /// Values in a frame's row.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }
}

/// The file's words, each with its line.
struct Words<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(i, l)| l.split_whitespace().map(move |w| (i + 1, w)))
            .collect();
        Words { words, at: 0 }
    }

    fn line(&self) -> usize {
        self.words
            .get(self.at.min(self.words.len().saturating_sub(1)))
            .map_or(1, |w| w.0)
    }

    fn err(&self, what: impl Into<String>) -> BvhError {
        BvhError::Syntax {
            line: self.line(),
            what: what.into(),
        }
    }

    fn next(&mut self) -> Result<&'a str, BvhError> {
        let w = self
            .words
            .get(self.at)
            .map(|w| w.1)
            .ok_or_else(|| self.err("the file ends too soon"))?;
        self.at += 1;
        Ok(w)
    }

    fn peek(&self) -> Option<&'a str> {
        self.words.get(self.at).map(|w| w.1)
    }

    fn want(&mut self, word: &str) -> Result<(), BvhError> {
        if self.peek().is_none() {
            return Err(self.err(format!("expected {word}, but the file ends")));
        }
        let w = self.next()?;
        if w == word {
            Ok(())
        } else {
            self.at -= 1;
            Err(self.err(format!("expected {word}, found {w:?}")))
        }
    }

    fn number(&mut self) -> Result<f64, BvhError> {
        let w = self.next()?;
        match w.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => {
                self.at -= 1;
                Err(self.err(format!("expected a number, found {w:?}")))
            }
        }
    }
}

/// The longest time between frames a take may have, in seconds (takes run at 24 to 240 fps).
const MAX_FRAME_TIME: f64 = 10.0;

/// Reads a BVH file.
pub fn parse(text: &str) -> Result<Bvh, BvhError> {
    let mut w = Words::new(text.strip_prefix('\u{feff}').unwrap_or(text));
    w.want("HIERARCHY")?;
    let mut joints = Vec::new();
    let mut channels = 0usize;
    if w.peek() != Some("ROOT") {
        return Err(w.err("expected ROOT"));
    }
    // Several roots are allowed (a file of two performers); every one is read.
    while w.peek() == Some("ROOT") {
        w.next()?;
        joint(&mut w, &mut joints, &mut channels, None)?;
    }
    w.want("MOTION")?;
    w.want("Frames:")?;
    let count = w.number()?;
    if count < 0.0 || count.fract() != 0.0 {
        return Err(w.err(format!(
            "the frame count must be a whole number, got {count}"
        )));
    }
    if count > MAX_FRAMES as f64 {
        return Err(BvhError::Limit(format!(
            "a motion may have at most {MAX_FRAMES} frames, this one says {count}"
        )));
    }
    w.want("Frame")?;
    w.want("Time:")?;
    let frame_time = w.number()?;
    if frame_time <= 0.0 || frame_time > MAX_FRAME_TIME {
        return Err(w.err(format!(
            "the frame time must be above 0 and at most {MAX_FRAME_TIME} s, got {frame_time}"
        )));
    }
    let count = count as usize;
    let mut frames = Vec::with_capacity(count.min(1 << 16));
    for k in 0..count {
        let mut row = Vec::with_capacity(channels);
        for _ in 0..channels {
            if w.peek().is_none() {
                return Err(BvhError::Motion(format!(
                    "the file says {count} frames of {channels} values, and ends in frame {}",
                    k + 1
                )));
            }
            row.push(w.number()?);
        }
        frames.push(row);
    }
    if w.peek().is_some() {
        return Err(BvhError::Motion(format!(
            "there are more values than {count} frames of {channels} (the joints' channels)"
        )));
    }
    Ok(Bvh {
        joints,
        frame_time,
        frames,
    })
}

/// Reads a joint's body — `{ OFFSET … CHANNELS … (JOINT … | End Site …)* }` — after its keyword.
fn joint(
    w: &mut Words,
    joints: &mut Vec<Joint>,
    channels: &mut usize,
    parent: Option<usize>,
) -> Result<(), BvhError> {
    let name = w.next()?.to_string();
    if name == "{" {
        w.at -= 1;
        return Err(w.err("a joint needs a name"));
    }
    if joints.len() >= MAX_JOINTS {
        return Err(BvhError::Limit(format!(
            "a hierarchy may have at most {MAX_JOINTS} joints"
        )));
    }
    w.want("{")?;
    let offset = read_offset(w)?;
    w.want("CHANNELS")?;
    let n = w.number()?;
    if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
        return Err(w.err(format!("a joint has 0 to 6 channels, got {n}")));
    }
    let mut list = Vec::new();
    for _ in 0..n as usize {
        let c = w.next()?;
        let ch = Channel::parse(c).ok_or_else(|| {
            w.at -= 1;
            w.err(format!("unknown channel {c:?}"))
        })?;
        if list.contains(&ch) {
            return Err(w.err(format!("channel {c} is listed twice")));
        }
        list.push(ch);
    }
    let me = joints.len();
    joints.push(Joint {
        name: name.clone(),
        parent,
        offset,
        channels: list,
        first: *channels,
        end_site: false,
    });
    *channels += n as usize;
    loop {
        match w.next()? {
            "JOINT" => joint(w, joints, channels, Some(me))?,
            "End" => {
                w.want("Site")?;
                w.want("{")?;
                let offset = read_offset(w)?;
                w.want("}")?;
                joints.push(Joint {
                    name: format!("{name}_end"),
                    parent: Some(me),
                    offset,
                    channels: Vec::new(),
                    first: *channels,
                    end_site: true,
                });
            }
            "}" => return Ok(()),
            other => {
                w.at -= 1;
                return Err(w.err(format!("expected JOINT, End Site or }}, found {other:?}")));
            }
        }
    }
}

fn read_offset(w: &mut Words) -> Result<DVec3, BvhError> {
    w.want("OFFSET")?;
    Ok(DVec3::new(w.number()?, w.number()?, w.number()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0
1 90 0 0 0 0 45 0 0
";

    #[test]
    fn a_small_file_reads_whole() {
        let b = parse(SMALL).unwrap();
        assert_eq!(b.joints.len(), 3);
        assert_eq!(b.joints[1].name, "Spine");
        assert_eq!(b.joints[1].parent, Some(0));
        assert_eq!(b.joints[1].first, 6);
        assert!(b.joints[2].end_site);
        assert_eq!(b.channel_count(), 9);
        assert_eq!(b.frames.len(), 2);
        assert_eq!(b.frames[1][6], 45.0);
        assert!((b.frame_time - 1.0 / 30.0).abs() < 1e-6);
    }

    #[test]
    fn broken_files_say_what_and_where() {
        let err = |text: &str| parse(text).unwrap_err().to_string();
        assert!(err("").contains("expected HIERARCHY"));
        assert!(err(&SMALL.replace(
            "Zrotation Xrotation Yrotation\n    End",
            "Zrotation Xrotation Wrotation\n    End"
        ))
        .contains("unknown channel \"Wrotation\""));
        assert!(err(&SMALL[..SMALL.len() - 10]).contains("ends in frame 2"));
        assert!(err(&format!("{SMALL} 7")).contains("more values"));
        assert!(err(&SMALL.replace("Frames: 2", "Frames: 10000000")).contains("at most"));
        assert!(err(&SMALL.replace("0 0 45", "0 0 NaN")).contains("expected a number"));
        assert!(err(&SMALL.replace("OFFSET 0 10 0", "OFFSET 0 ten 0")).contains("line 8"));
        assert!(err(&SMALL.replace("Frame Time: 0.0333333", "Frame Time: 0")).contains("above 0"));
        assert!(
            err(&SMALL.replace("Frame Time: 0.0333333", "Frame Time: 3e130"))
                .contains("at most 10 s")
        );
        assert!(err(&SMALL.replace("CHANNELS 3", "CHANNELS 9")).contains("0 to 6"));
    }
}
