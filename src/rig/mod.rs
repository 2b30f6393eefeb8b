//! §3.2 The animation skeleton the user places on the template (joints and bones), and the
//! decomposition that attaches every mesh vertex to a bone and classifies vertices and triangles.

pub mod autorig;
pub mod body;
pub mod build;
pub mod decompose;
pub mod ease;
pub mod edits;
pub mod posing;
pub mod roles;
pub mod skeleton;
pub mod thickness;
pub mod touching;
pub mod tree;

pub use decompose::{Decomposition, TriangleClass, VertexClass};
pub use ease::Ease;
pub use edits::{Edits, Tune};
pub use skeleton::{BoneFrame, Key, Keys, Pose, Rig, MAX_FRAMES};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RigError {
    #[error("the rig needs at least one bone")]
    NoBones,
    #[error("joint {0} has a coordinate that is not a finite number")]
    NonFiniteJoint(usize),
    #[error("bone {bone} refers to joint {joint}, but there are only {count} joints")]
    BadJointIndex {
        bone: usize,
        joint: usize,
        count: usize,
    },
    #[error("bone {0} joins a joint to itself")]
    SelfBone(usize),
    #[error("bones {0} and {1} join the same two joints")]
    DuplicateBone(usize, usize),
    #[error("bone {0} closes a cycle; the bones must form a tree or a forest")]
    Cycle(usize),
    #[error("bone {0} has zero length in the rest pose (it must be at least a pixel long)")]
    ZeroLengthBone(usize),
    #[error("the rig has {0} joints; at most {max} are allowed", max = skeleton::MAX_JOINTS)]
    TooManyJoints(usize),
    #[error("the pose has {got} joints but the rig has {want}")]
    JointCount { got: usize, want: usize },
    #[error("key {0}: {1}")]
    Key(usize, Box<RigError>),
    #[error("keys must be in increasing frame order (frame {0} after {1})")]
    KeyOrder(i64, i64),
    #[error("there are no keys")]
    NoKeys,
    #[error("key frame {0} is out of range: frames run from 0 to {max}", max = MAX_FRAMES - 1)]
    KeyFrame(i64),
    #[error("{0}")]
    BadEdit(String),
    #[error("{0}")]
    BadRole(String),
    #[error("joint {joint} at ({x}, {y}) is far outside the {width}×{height} picture")]
    OutsidePicture {
        joint: usize,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
    },
    #[error("the animation would have {0} frames; the limit is {1}")]
    TooManyFrames(usize, usize),
}
