//! §3.3 Shape deformation in two stages: Stage 1 moves every vertex with its bone (the needle
//! model), Stage 2 re-solves only the joint areas. `Deformer` holds what depends on the rig and the
//! mesh (decomposition, needles, the factorised Stage 2 system); each pose is then cheap.

pub mod blend;
pub mod depth;
pub mod inbetween;
pub mod posed;
pub mod stage1;
pub mod stage2;
pub mod tune;

pub use inbetween::KeyShape;

use crate::mesh_index::{connected_groups, Rows};
use crate::rig::decompose::decompose;
use crate::rig::{
    BoneFrame, Decomposition, Edits, Pose, Rig, RigError, TriangleClass, VertexClass,
};
use crate::template::Model;
use blend::JointBlend;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use stage1::{stretch, Needles};
use stage2::{JointSolver, Stage2Params, Stage2Result};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

#[derive(Debug, thiserror::Error)]
pub enum DeformError {
    #[error(transparent)]
    Rig(#[from] RigError),
    #[error("{0}")]
    BadParams(String),
    #[error("the joint-area solver failed: {0}")]
    Solver(String),
}

/// The longest joint-area band, in half-widths of the limb; past it the "joint area" is the limb.
pub const MAX_JOINT_AREA: f64 = 20.0;

/// What the user can adjust about the deformation.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct DeformParams {
    /// Needle lengths follow the reciprocal of the bone stretch (area preservation, Fig. 3).
    pub preserve_area: bool,
    pub w_laplacian: f64,
    pub w_edge: f64,
    /// Length of the band each bone gives the joint area at a joint it shares, in half-widths of
    /// the limb across that bone (at most half the bone). Joint triangles always belong to it.
    pub joint_area: f64,
    pub max_iterations: usize,
    /// Stage 2 stops iterating a joint area once an iteration lowers the pose's energy by less
    /// than this fraction of it.
    pub tolerance: f64,
    /// Relax folds that the iterations settle into and solve again.
    pub untangle: bool,
}

impl Default for DeformParams {
    fn default() -> Self {
        let s = Stage2Params::default();
        DeformParams {
            preserve_area: true,
            w_laplacian: s.w_laplacian,
            w_edge: s.w_edge,
            joint_area: 2.0,
            max_iterations: s.max_iterations,
            tolerance: s.tolerance,
            untangle: s.untangle,
        }
    }
}

impl DeformParams {
    fn stage2(&self) -> Result<Stage2Params, DeformError> {
        if !(0.0..=MAX_JOINT_AREA).contains(&self.joint_area) {
            return Err(DeformError::BadParams(format!(
                "the joint area must be between 0 (the paper's joint triangles only) and {MAX_JOINT_AREA} half-widths, got {}",
                self.joint_area
            )));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(DeformError::BadParams(
                "the tolerance must be a non-negative number".into(),
            ));
        }
        Ok(Stage2Params {
            w_laplacian: self.w_laplacian,
            w_edge: self.w_edge,
            max_iterations: self.max_iterations.min(10_000),
            tolerance: self.tolerance,
            untangle: self.untangle,
            keep_area: self.preserve_area,
        })
    }
}

/// Twice the signed area of triangle `t` at `positions`; its sign is the triangle's orientation.
pub(crate) fn doubled_area(t: &[u32; 3], positions: &[DVec2]) -> f64 {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    (b - a).perp_dot(c - a)
}

/// Whether a triangle whose doubled area, signed by its rest orientation, is `upright` stands the
/// right way up: a flat or not-a-number one does not, so every count of folds agrees on it.
pub(crate) fn stands(upright: f64) -> bool {
    upright > 0.0
}

/// The rest area `triangles` hold, by bone: every triangle's area shared evenly among its
/// vertices, each counted in its region.
fn area_by_bone<'a>(
    triangles: impl Iterator<Item = &'a [u32; 3]>,
    rest: &[DVec2],
    region: &[u32],
    bones: usize,
) -> Vec<f64> {
    let mut area = vec![0.0; bones];
    for t in triangles {
        let a = doubled_area(t, rest).abs() / 6.0;
        for &v in t {
            area[region[v as usize] as usize] += a;
        }
    }
    area
}

/// Band lengths come in steps of this many half-widths of the limb.
const BAND_STEP: f64 = 0.25;
/// A joint bent by θ radians gets a band of `BAND_PER_RADIAN · θ` half-widths: the turning start
/// has no folds once the band is longer than θ/2 half-widths (see `blend`), so this leaves a half
/// again as much for the iterations.
const BAND_PER_RADIAN: f64 = 0.6;
/// Setups kept at once; past it the cache starts again (a drag passes through a few).
const SETUP_CACHE: usize = 24;
/// Joint areas kept at once, for the same reason: a few per joint.
const PART_CACHE: usize = 96;

/// The whole-mesh comparisons: the skeleton as handles, or nothing held.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Whole {
    Pinned,
    Free,
}

/// What Stage 2 needs for one choice of joint areas: how its starting guess turns the band
/// vertices, and each joint area (each connected group of unknowns) as a problem of its own.
struct Setup {
    blend: JointBlend,
    parts: Vec<Rc<Part>>,
    /// The piecewise triangles (see `Deformer::piecewise`) no joint area moves: with the joint
    /// areas' own, the only triangles a pose can leave folded.
    unmoved_piecewise: Vec<u32>,
    /// How many vertices its joint areas solve for, and how many of them are off the silhouette.
    unknowns: usize,
    joint_vertices: usize,
}

/// One joint area: its factorised system, its edges at rest and the rest area its triangles hold.
/// Joint areas share no edge or triangle, so each converges, untangles and keeps its area on its
/// own: a straight joint stops after a few iterations while a sharp bend goes on, and area lost
/// at one joint is not made up by bulging another.
struct Part {
    solver: JointSolver,
    /// For each of its edges: its rest vector and the bones of its two ends.
    edge_rest: Vec<EdgeRest>,
    /// The rest area its triangles hold, by bone (as `bone_area`).
    area: Vec<f64>,
}

/// A Stage 2 edge at rest, for its target under a pose.
#[derive(Clone, Copy, Debug)]
struct EdgeRest {
    vector: DVec2,
    bones: [u32; 2],
}

/// The result of deforming to one pose.
#[derive(Clone, Debug)]
pub struct Deformation {
    pub stage1: Vec<DVec2>,
    pub stage2: Stage2Result,
    /// Stage 2 with the pose's fine tuning applied: the final shape.
    pub positions: Vec<DVec2>,
    /// Depth of every bone's region (the pose's, or the automatic order).
    pub depth: Vec<f32>,
}

impl Deformation {
    pub fn vertices(&self) -> &[DVec2] {
        &self.positions
    }
}

pub struct Deformer {
    rest: Vec<DVec2>,
    triangles: Vec<[u32; 3]>,
    loops: Vec<Vec<u32>>,
    rig: Rig,
    /// The rig's bones, each after the one it hangs from (for unwrapping angles per pose).
    bone_tree: Vec<(usize, Option<usize>)>,
    rest_frames: Vec<BoneFrame>,
    decomposition: Decomposition,
    needles: Needles,
    /// Every mesh edge once, and the vertices of §3.2's joint triangles (always unknowns).
    edges: Vec<(usize, usize)>,
    /// The edges Stage 2's edge term holds to length: all but those between parts that only
    /// touch (`rig::touching`).
    stage2_edges: Vec<(usize, usize)>,
    joint_triangle_vertices: Vec<bool>,
    /// The joints that bones share, where bands can form; a band key gives each its level.
    shared: Vec<usize>,
    /// For the whole-mesh comparison: the vertices it solves for instead of the joint areas.
    whole: Option<Vec<bool>>,
    stage2_params: Stage2Params,
    /// The Stage 2 setups made so far, by band key: a pose re-uses the factorisation of any
    /// earlier pose whose joints bend as much, so dragging refactorises only when a band grows.
    setups: RefCell<HashMap<Vec<u8>, Rc<Setup>>>,
    /// The joint areas made so far, by their vertices: when one joint's band grows, the others'
    /// factorisations are re-used.
    parts: RefCell<HashMap<Vec<u32>, Rc<Part>>>,
    params: DeformParams,
    /// The picture's size, which poses must stay within reach of.
    size: [u32; 2],
    /// The rest area each bone's region holds (every triangle's area shared evenly among its
    /// vertices): what the area Stage 1 means to give a pose is made of.
    bone_area: Vec<f64>,
    /// Each triangle's rest orientation (the sign of its area), for counting folds.
    rest_sign: Vec<f64>,
    /// The triangles Stage 1 does not carry by one map: those across regions. Every other
    /// triangle is turned and scaled by positive factors, so stays upright; these alone can fold
    /// where no joint area moves them.
    piecewise: Vec<u32>,
}

impl Deformer {
    /// Decomposes the mesh for the rig and factorises the joint-area system (the precomputation).
    pub fn new(model: &Model, rig: &Rig, params: DeformParams) -> Result<Self, DeformError> {
        Self::build(model, rig, params, None)
    }

    /// The same energy solved over the whole mesh with the skeleton as its handles, as whole-mesh
    /// methods are driven (the paper's comparison with [13], and libigl's ARAP in
    /// `scripts/arap-compare.py`): every vertex is solved for except those within a mesh edge of
    /// a bone's axis outside the widest joint areas, which Stage 1 keeps on their bone. For
    /// benchmarks.
    pub fn whole_mesh(model: &Model, rig: &Rig, params: DeformParams) -> Result<Self, DeformError> {
        Self::build(model, rig, params, Some(Whole::Pinned))
    }

    /// The same energy over every vertex with nothing held (only the weak anchor to Stage 1): no
    /// longer driven by the skeleton, so it relaxes wherever the edges want; for benchmarks.
    pub fn whole_mesh_free(
        model: &Model,
        rig: &Rig,
        params: DeformParams,
    ) -> Result<Self, DeformError> {
        Self::build(model, rig, params, Some(Whole::Free))
    }

    fn build(
        model: &Model,
        rig: &Rig,
        params: DeformParams,
        whole: Option<Whole>,
    ) -> Result<Self, DeformError> {
        rig.validate()?;
        rig.check_fits(model.width, model.height)?;
        let stage2 = params.stage2()?;
        let rest: Vec<DVec2> = model
            .vertices
            .iter()
            .map(|p| DVec2::new(f64::from(p[0]), f64::from(p[1])))
            .collect();
        let silhouette = crate::mesh_index::on_loops(rest.len(), &model.boundary);
        let adjacency = Rows::adjacency(rest.len(), &model.triangles);
        let rest_frames = rig.rest_frames();
        let decomposition = decompose(
            &rest,
            &model.triangles,
            &silhouette,
            &adjacency,
            &rest_frames,
        );
        let needles = Needles::new(&rest, &decomposition.region, &rest_frames);
        let bone_area = area_by_bone(
            model.triangles.iter(),
            &rest,
            &decomposition.region,
            rig.bones.len(),
        );
        let rest_sign: Vec<f64> = model
            .triangles
            .iter()
            .map(|t| doubled_area(t, &rest).signum())
            .collect();
        let piece = |v: u32| decomposition.region[v as usize];
        let piecewise = (0u32..)
            .zip(&model.triangles)
            .filter(|(_, t)| t[1..].iter().any(|&v| piece(v) != piece(t[0])))
            .map(|(k, _)| k)
            .collect();
        // Every vertex of a joint triangle (§3.2) is always solved for; bands are added per pose.
        let mut joint_triangle_vertices = vec![false; rest.len()];
        for (t, c) in model.triangles.iter().zip(&decomposition.triangle_class) {
            if *c == TriangleClass::Joint {
                for &v in t {
                    joint_triangle_vertices[v as usize] = true;
                }
            }
        }
        let edges: Vec<(usize, usize)> = adjacency.edges().collect();
        let touching = crate::rig::touching::touching_edges(&rest, &decomposition, rig, &edges);
        let stage2_edges = edges
            .iter()
            .zip(touching)
            .filter_map(|(&e, touching)| (!touching).then_some(e))
            .collect();
        let mut d = Deformer {
            rest,
            triangles: model.triangles.clone(),
            loops: model.boundary.clone(),
            rig: rig.clone(),
            bone_tree: rig.bone_tree(),
            rest_frames,
            decomposition,
            needles,
            stage2_edges,
            edges,
            joint_triangle_vertices,
            shared: rig.shared_joints(),
            whole: None,
            stage2_params: stage2,
            setups: RefCell::new(HashMap::new()),
            parts: RefCell::new(HashMap::new()),
            params,
            size: [model.width, model.height],
            bone_area,
            rest_sign,
            piecewise,
        };
        d.whole = whole.map(|w| d.whole_mesh_unknowns(w));
        // The rest pose's setup (the paper's joint area), made now so a system that cannot be
        // factorised is an error here rather than a silent Stage 1 later.
        d.setup(&vec![0; d.shared.len()])?;
        Ok(d)
    }

    /// The most band a joint can get, as a level.
    fn max_level(&self) -> u8 {
        (self.params.joint_area / BAND_STEP)
            .ceil()
            .min(f64::from(u8::MAX)) as u8
    }

    /// The band key for a pose: each shared joint's level, from how far its bones have turned
    /// against each other since rest (the most over every pair of its bones).
    fn band_key(&self, frames: &[BoneFrame]) -> Vec<u8> {
        let wrap = |a: f64| DVec2::from_angle(a).to_angle();
        let max = self.max_level();
        self.shared
            .iter()
            .map(|&j| {
                let bones: Vec<usize> = (0..self.rig.bones.len())
                    .filter(|&b| self.rig.bones[b].contains(&j))
                    .collect();
                let mut bend = 0.0f64;
                for (k, &a) in bones.iter().enumerate() {
                    for &b in &bones[k + 1..] {
                        let now = frames[a].angle() - frames[b].angle();
                        let rest = self.rest_frames[a].angle() - self.rest_frames[b].angle();
                        bend = bend.max(wrap(now - rest).abs());
                    }
                }
                let level = (BAND_PER_RADIAN * bend / BAND_STEP).ceil();
                (level.min(f64::from(max))) as u8
            })
            .collect()
    }

    /// What the whole-mesh comparison solves for: everything, or everything but the handles.
    fn whole_mesh_unknowns(&self, whole: Whole) -> Vec<bool> {
        if whole == Whole::Free {
            return vec![true; self.rest.len()];
        }
        let reach = self
            .edges
            .iter()
            .map(|&(i, j)| self.rest[i].distance(self.rest[j]))
            .sum::<f64>()
            / self.edges.len().max(1) as f64;
        let widest = vec![self.max_level(); self.shared.len()];
        let (joints, _) = self.joint_area(&widest);
        self.rest
            .iter()
            .zip(&self.decomposition.region)
            .zip(joints)
            .map(|((&p, &b), joint)| {
                let frame = &self.rest_frames[b as usize];
                let handle = !joint && !frame.beyond_ends(p) && frame.distance(p) <= reach;
                !handle
            })
            .collect()
    }

    /// The vertices Stage 2 solves for under a band key, and the blend that starts them.
    fn joint_area(&self, key: &[u8]) -> (Vec<bool>, JointBlend) {
        let mut radii = vec![0.0; self.rig.joints.len()];
        for (&j, &level) in self.shared.iter().zip(key) {
            radii[j] = (f64::from(level) * BAND_STEP).min(self.params.joint_area);
        }
        let mut area = self
            .whole
            .clone()
            .unwrap_or_else(|| self.joint_triangle_vertices.clone());
        let mut band = vec![false; self.rest.len()];
        let blend = JointBlend::new(
            &self.rest,
            &self.decomposition.region,
            &self.loops,
            &self.rig,
            &self.rest_frames,
            &radii,
            &mut band,
        );
        for (a, b) in area.iter_mut().zip(band) {
            *a |= b;
        }
        (area, blend)
    }

    /// The Stage 2 setup for a band key, made (and factorised) the first time it is needed.
    fn setup(&self, key: &[u8]) -> Result<Rc<Setup>, DeformError> {
        if let Some(s) = self.setups.borrow().get(key) {
            return Ok(s.clone());
        }
        let (area, blend) = self.joint_area(key);
        let mut parts = Vec::new();
        for group in connected_groups(&area, &self.edges) {
            if let Some(p) = self.parts.borrow().get(&group) {
                parts.push(p.clone());
                continue;
            }
            let mut unknown = vec![false; self.rest.len()];
            for &v in &group {
                unknown[v as usize] = true;
            }
            let part = Rc::new(self.part(&unknown)?);
            let mut cache = self.parts.borrow_mut();
            if cache.len() >= PART_CACHE {
                cache.clear();
            }
            cache.insert(group, part.clone());
            parts.push(part);
        }
        let unmoved_piecewise = self
            .piecewise
            .iter()
            .copied()
            .filter(|&k| !self.triangles[k as usize].iter().any(|&v| area[v as usize]))
            .collect();
        let setup = Rc::new(Setup {
            blend,
            unmoved_piecewise,
            unknowns: area.iter().filter(|&&u| u).count(),
            joint_vertices: self.count_joint_vertices(&area),
            parts,
        });
        let mut cache = self.setups.borrow_mut();
        if cache.len() >= SETUP_CACHE {
            cache.clear();
        }
        cache.insert(key.to_vec(), setup.clone());
        Ok(setup)
    }

    /// One joint area's system, edges and rest area, for the vertices `unknown` marks.
    fn part(&self, unknown: &[bool]) -> Result<Part, DeformError> {
        let solver = JointSolver::new(
            &self.rest,
            self.stage2_edges.iter().copied(),
            &self.triangles,
            &self.loops,
            unknown,
            self.stage2_params,
        )?;
        let region = &self.decomposition.region;
        let edge_rest = solver
            .edges()
            .iter()
            .map(|&(i, j)| {
                let (i, j) = (i as usize, j as usize);
                EdgeRest {
                    vector: self.rest[j] - self.rest[i],
                    bones: [region[i], region[j]],
                }
            })
            .collect();
        let area = area_by_bone(
            solver.held_triangles().iter(),
            &self.rest,
            region,
            self.rig.bones.len(),
        );
        Ok(Part {
            solver,
            edge_rest,
            area,
        })
    }

    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// A shape at region depths `depth`, ready to draw (§3.4's back-to-front order).
    pub fn posed(&self, positions: &[DVec2], depth: &[f32]) -> posed::PosedFrame {
        posed::PosedFrame::new(
            positions,
            &self.triangles,
            &self.decomposition.region,
            depth,
        )
    }

    pub fn rest(&self) -> &[DVec2] {
        &self.rest
    }

    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The silhouette loops (vertex indices).
    pub fn loops(&self) -> &[Vec<u32>] {
        &self.loops
    }

    /// The depth of every region for a pose's edits: the given one or the automatic order.
    pub fn depth_for(&self, edits: &Edits) -> Vec<f32> {
        edits
            .depth
            .clone()
            .unwrap_or_else(|| depth::automatic(&self.rig))
    }

    /// The most vertices Stage 2 may solve for (every joint at its widest band), silhouette ones
    /// included. A pose solves for its own share, reported in its `Stage2Result`.
    pub fn unknown_count(&self) -> usize {
        let key = vec![self.max_level(); self.shared.len()];
        self.joint_area(&key).0.iter().filter(|&&u| u).count()
    }

    /// The most unknowns off the silhouette: the paper's "joint vertices" (Table 1 counts
    /// silhouette vertices apart).
    pub fn joint_vertex_count(&self) -> usize {
        let key = vec![self.max_level(); self.shared.len()];
        self.count_joint_vertices(&self.joint_area(&key).0)
    }

    fn count_joint_vertices(&self, area: &[bool]) -> usize {
        area.iter()
            .zip(&self.decomposition.vertex_class)
            .filter(|(&u, &c)| u && c != VertexClass::Silhouette)
            .count()
    }

    /// Checks that posed joints fit the rig and stay within reach of the picture.
    pub fn check_joints(&self, joints: &[[f32; 2]]) -> Result<(), RigError> {
        self.rig
            .check_pose_within(joints, self.size[0], self.size[1])
    }

    /// Checks the pose (joints and edits) and returns its bone frames.
    pub fn pose_frames(&self, pose: &Pose) -> Result<Vec<BoneFrame>, DeformError> {
        self.check_joints(&pose.joints)?;
        pose.edits.validate(&self.rig)?;
        Ok(self.rig.pose_frames(&pose.joints))
    }

    pub fn stage1(&self, frames: &[BoneFrame]) -> Vec<DVec2> {
        self.needles
            .apply(&self.rest_frames, frames, self.params.preserve_area)
    }

    /// Target edges (rest orientation, second vertex minus first): each rest edge squashed and
    /// stretched the way Stage 1 squashes and stretches its bones (caps past a bone's end alike),
    /// so Stage 2 keeps Stage 1's area preservation instead of undoing it.
    fn edge_targets(&self, edge_rest: &[EdgeRest], frames: &[BoneFrame]) -> Vec<DVec2> {
        // Each bone's rest axis and its scales along and across it: the same for every edge,
        // so worked out once per pose.
        let axes: Vec<(DVec2, f64, f64)> = self
            .rest_frames
            .iter()
            .zip(frames)
            .map(|(r, p)| {
                let s = stretch(r, p);
                let across = if self.params.preserve_area {
                    1.0 / s
                } else {
                    1.0
                };
                (r.dir, s, across)
            })
            .collect();
        let scaled = |e: DVec2, b: u32| {
            let (dir, along, across) = axes[b as usize];
            let (a, c) = (e.dot(dir), e.dot(dir.perp()));
            dir * (a * along) + dir.perp() * (c * across)
        };
        edge_rest
            .iter()
            .map(|e| (scaled(e.vector, e.bones[0]) + scaled(e.vector, e.bones[1])) * 0.5)
            .collect()
    }

    /// Makes (and factorises) the Stage 2 setup a pose needs, ahead of solving it: the rest of the
    /// paper's "precomputing time" once the pose's joint areas are known.
    pub fn prepare(&self, frames: &[BoneFrame]) -> Result<(), DeformError> {
        self.setup(&self.band_key(frames)).map(|_| ())
    }

    /// Stage 2 from Stage 1's result, over joint areas sized for this pose: every joint's band
    /// grows with its bend (none when it is straight: the paper's joint triangles only). If that
    /// leaves a fold, the bent joints' bands are tried twice as long, then (if one is still
    /// left) the widest bands, and the best result kept — so a fold a little more room undoes
    /// does not hand the whole limb to Stage 2. The iterations
    /// start from whichever of the joint blend, the rotation-field start and `warm` (a previous
    /// solution, all vertices) has the fewest crossed triangles, then the lowest energy.
    pub fn stage2(
        &self,
        frames: &[BoneFrame],
        stage1: &[DVec2],
        warm: Option<&[DVec2]>,
    ) -> Stage2Result {
        let key = self.band_key(frames);
        let mut best = self.stage2_with(&key, frames, stage1, warm);
        let max = self.max_level();
        let longer: Vec<u8> = key.iter().map(|&l| l.saturating_mul(2).min(max)).collect();
        let widest = vec![max; key.len()];
        // Each result counts its own inverted triangles over the triangles it moved: counting
        // them over the whole mesh was 3% of a slender limb's Stage 2 at 5.7k vertices.
        // Wider bands are kept only for fewer folds: at as many, the narrower joint areas the
        // paper means stand (a wider one's lower energy is over more of the mesh, not better).
        for wider in [longer, widest] {
            if best.inverted == 0 || wider == key {
                continue;
            }
            let wide = self.stage2_with(&wider, frames, stage1, warm);
            if wide.inverted < best.inverted {
                best = wide;
            }
        }
        best
    }

    fn stage2_with(
        &self,
        key: &[u8],
        frames: &[BoneFrame],
        stage1: &[DVec2],
        warm: Option<&[DVec2]>,
    ) -> Stage2Result {
        let Ok(setup) = self.setup(key) else {
            // A system that cannot be factorised: Stage 1 stands (never worse than it).
            return Stage2Result::unsolved(stage1, self.inverted_triangles(stage1));
        };
        let targets: Vec<Vec<DVec2>> = setup
            .parts
            .iter()
            .map(|p| self.edge_targets(&p.edge_rest, frames))
            .collect();
        let mut joints = vec![DVec2::ZERO; self.rig.joints.len()];
        for (f, &[i, j]) in frames.iter().zip(&self.rig.bones) {
            joints[i] = f.origin;
            joints[j] = f.origin + f.dir * f.length;
        }
        // One buffer for the whole pose: Stage 1 with the blend at the band vertices, then each
        // joint area's chosen start at its unknowns. Joint areas share no vertex, and a vertex next
        // to one joint area's unknowns is fixed (else it would be one of them), so every joint
        // area reads Stage 1 around it whatever the others hold.
        let mut x = stage1.to_vec();
        setup.blend.start_into(
            &self.rest,
            stage1,
            &self.rest_frames,
            frames,
            &joints,
            self.params.preserve_area,
            &mut x,
        );
        let warm = warm.filter(|w| w.len() == stage1.len());
        let mut turn: Option<Vec<f64>> = None;
        let mut result = Stage2Result {
            positions: Vec::new(),
            iterations: 0,
            converged: true,
            energy_stage1: 0.0,
            energy: 0.0,
            unknowns: setup.unknowns,
            joint_vertices: setup.joint_vertices,
            inverted: 0,
        };
        // Each joint area's energy where its iterations begin: an iteration of one joint area is
        // followed by another only while it lowers the whole pose's energy by the tolerance, as
        // in a solve of all of them together.
        let mut begin = Vec::with_capacity(setup.parts.len());
        for (part, targets) in setup.parts.iter().zip(&targets) {
            let solver = &part.solver;
            // Each joint area starts from whichever guess leaves it the fewest crossed
            // triangles, then the lowest energy.
            let rank = |x: &[DVec2]| (solver.inverted(x), solver.energy(x, targets));
            let blend = rank(&x);
            // The rotation field costs a solve, and it is worth one only where the blend leaves a
            // fold: over 150 random poses of the slender limb a fold-free blend lost to a
            // fold-free field 6 times in 120, by a little energy the iterations take off anyway.
            let field = (blend.0 > 0).then(|| {
                let turn = turn.get_or_insert_with(|| {
                    let turns = self.bone_turns(frames);
                    let region = &self.decomposition.region;
                    region.iter().map(|&b| turns[b as usize]).collect()
                });
                solver.field_start(stage1, targets, turn)
            });
            let mut start = (blend, None);
            for candidate in [field.as_deref(), warm].into_iter().flatten() {
                let r = rank(candidate);
                if r < start.0 {
                    start = (r, Some(candidate));
                }
            }
            if let Some(other) = start.1 {
                solver.place(other, &mut x);
            }
            begin.push(start.0 .1);
        }
        let mut pose_energy: f64 = begin.iter().sum();
        for ((part, targets), begin) in setup.parts.iter().zip(&targets).zip(&begin) {
            let solver = &part.solver;
            let area = self.intended(&part.area, frames);
            let others = pose_energy - begin;
            let solved = solver.solve(stage1, targets, &mut x, area, others);
            pose_energy = others + solved.energy;
            // The slowest joint area is how long the pose took to converge.
            result.iterations = result.iterations.max(solved.iterations);
            result.converged &= solved.converged;
            result.energy_stage1 += solved.energy_stage1;
            result.energy += solved.energy;
            result.inverted += solved.inverted;
        }
        result.inverted += setup
            .unmoved_piecewise
            .iter()
            .filter(|&&k| self.inverted_at(k as usize, &x))
            .count();
        result.positions = x;
        result
    }

    /// The area Stage 1's needles give the character in a pose, folds aside: along its bones each
    /// region keeps its rest area (its needles shrink as the bone stretches), while a cap past a
    /// bone's end scales evenly by the reciprocal of the stretch, so its area by its square.
    /// Without area preservation every region grows with its bone.
    pub fn intended_area(&self, frames: &[BoneFrame]) -> f64 {
        self.intended(&self.bone_area, frames)
    }

    /// The same for any share of the mesh, given the rest area it holds by bone: what each
    /// joint area holds in Stage 2. Stage 1 maps each bone's needles, caps included, by a map of
    /// determinant 1 (area kept) or the bone's stretch (needles of fixed length).
    fn intended(&self, area: &[f64], frames: &[BoneFrame]) -> f64 {
        let factor = self.rest_frames.iter().zip(frames).map(|(r, p)| {
            if self.params.preserve_area {
                1.0
            } else {
                stretch(r, p)
            }
        });
        area.iter().zip(factor).map(|(a, f)| a * f).sum()
    }

    /// Every bone's rotation from rest (radians), unwrapped along the bone tree so bones that meet
    /// differ by at most half a turn.
    fn bone_turns(&self, frames: &[BoneFrame]) -> Vec<f64> {
        let wrap = |a: f64| DVec2::from_angle(a).to_angle();
        let mut turn = vec![0.0; frames.len()];
        for &(b, parent) in &self.bone_tree {
            let raw = frames[b].angle() - self.rest_frames[b].angle();
            turn[b] = match parent {
                Some(p) => turn[p] + wrap(raw - turn[p]),
                None => wrap(raw),
            };
        }
        turn
    }

    /// Both stages for one pose, then its fine tuning.
    pub fn deform(&self, pose: &Pose) -> Result<Deformation, DeformError> {
        let frames = self.pose_frames(pose)?;
        let stage1 = self.stage1(&frames);
        let stage2 = self.stage2(&frames, &stage1, None);
        let mut positions = stage2.positions.clone();
        self.tune(&frames, &mut positions, &pose.edits.tune);
        Ok(Deformation {
            stage1,
            stage2,
            positions,
            depth: self.depth_for(&pose.edits),
        })
    }

    /// Triangles whose orientation flipped relative to the rest mesh.
    pub fn inverted_triangles(&self, positions: &[DVec2]) -> usize {
        (0..self.triangles.len())
            .filter(|&k| self.inverted_at(k, positions))
            .count()
    }

    /// Turned over, flat or not a number: anything but upright, as the joint-area solvers count
    /// it, so the two counts agree.
    fn inverted_at(&self, k: usize, positions: &[DVec2]) -> bool {
        !stands(self.rest_sign[k] * doubled_area(&self.triangles[k], positions))
    }

    pub fn area(&self, positions: &[DVec2]) -> f64 {
        self.triangles
            .iter()
            .map(|t| 0.5 * doubled_area(t, positions))
            .sum::<f64>()
            .abs()
    }
}
