//! §4.2 Motion from motion-capture files: a BVH file (Biovision hierarchy, as the CMU library,
//! Mixamo and Rokoko write it) read into its joint tree and motion table (`parse`), posed in 3D
//! frame by frame by forward kinematics (`pose`), and seen flat from the front or the side the
//! way a viewer would see the performer (`view`), ready to be retargeted like a tracked motion.

pub mod motion;
pub mod parse;
pub mod parts;
pub mod pose;
pub mod synthetic;
pub mod view;
pub mod write;

pub use motion::{open, Choices, Imported, MotionFile};
pub use parse::{parse, Bvh, Channel, Joint};
pub use view::View;

/// Most frames a motion table may have (an hour at 60 fps; CMU's longest takes are ~10,000).
pub const MAX_FRAMES: usize = 216_000;
/// Most joints a hierarchy may have.
pub const MAX_JOINTS: usize = 1_000;

#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    /// The file is not a BVH file or breaks its grammar; the line is 1-based.
    #[error("the BVH file is broken at line {line}: {what}")]
    Syntax { line: usize, what: String },
    #[error("the BVH file's motion is broken: {0}")]
    Motion(String),
    #[error("{0}")]
    Limit(String),
    /// The skeleton's parts cannot be told, or a mapping names a joint it has not.
    #[error("{0}")]
    Parts(String),
}
