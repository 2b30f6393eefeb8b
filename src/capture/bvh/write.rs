//! §4.2 A BVH file written back from its joints and motion table, as `parse` reads it: for
//! tests, benchmarks and files made by hand.

use super::parse::{Bvh, Channel};
use std::fmt::Write;

fn channel_name(c: Channel) -> &'static str {
    match c {
        Channel::Xposition => "Xposition",
        Channel::Yposition => "Yposition",
        Channel::Zposition => "Zposition",
        Channel::Xrotation => "Xrotation",
        Channel::Yrotation => "Yrotation",
        Channel::Zrotation => "Zrotation",
    }
}

/// The text of `bvh`.
pub fn write(bvh: &Bvh) -> String {
    let mut out = String::from("HIERARCHY\n");
    for (j, joint) in bvh.joints.iter().enumerate() {
        if joint.parent.is_none() {
            node(bvh, j, 0, &mut out);
        }
    }
    let _ = writeln!(out, "MOTION\nFrames: {}", bvh.frames.len());
    let _ = writeln!(out, "Frame Time: {}", bvh.frame_time);
    for row in &bvh.frames {
        let line: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        out += &line.join(" ");
        out.push('\n');
    }
    out
}

fn node(bvh: &Bvh, j: usize, depth: usize, out: &mut String) {
    let pad = "  ".repeat(depth);
    let joint = &bvh.joints[j];
    let o = joint.offset;
    if joint.end_site {
        let _ = writeln!(
            out,
            "{pad}End Site\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}}}",
            o.x, o.y, o.z
        );
        return;
    }
    let kind = if joint.parent.is_none() {
        "ROOT"
    } else {
        "JOINT"
    };
    let _ = writeln!(out, "{pad}{kind} {}\n{pad}{{", joint.name);
    let _ = writeln!(out, "{pad}  OFFSET {} {} {}", o.x, o.y, o.z);
    let names: Vec<&str> = joint.channels.iter().map(|&c| channel_name(c)).collect();
    let _ = writeln!(out, "{pad}  CHANNELS {} {}", names.len(), names.join(" "));
    for (k, child) in bvh.joints.iter().enumerate() {
        if child.parent == Some(j) {
            node(bvh, k, depth + 1, out);
        }
    }
    let _ = writeln!(out, "{pad}}}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::bvh::parse;

    #[test]
    fn a_written_file_reads_back_the_same() {
        let text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT LeftUpLeg\n{\nOFFSET 5 -2 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nEnd Site\n{\nOFFSET 0 -40 0\n}\n}\nJOINT RightUpLeg\n{\nOFFSET -5 -2 0\nCHANNELS 3 Yrotation Xrotation Zrotation\nEnd Site\n{\nOFFSET 0 -40 0\n}\n}\n}\nMOTION\nFrames: 2\nFrame Time: 0.008333\n1 2 3 4 5 6 7 8 9 10 11 12\n0.5 -1.25 3 4 5 6 7 8 9 10 11 12.75\n";
        let b = parse(text).unwrap();
        assert_eq!(parse(&write(&b)).unwrap(), b);
    }
}
