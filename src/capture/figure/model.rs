//! §4.1 The figure as layers, cut from the reference frame: each bone's strip of pixels (its
//! template, laid along the bone and across it, so it turns and stretches with the bone), its
//! half-width read from where the colour breaks across it, the limb chains it belongs to and
//! which chain is in front where two overlap.

use super::{canvas, Params};
use crate::capture::pixels;
use crate::rig::tree::{hub_first, walk};
use crate::template::mask::Mask;
use glam::Vec2;
use image::RgbaImage;

/// One template pixel of a layer, in the layer's own coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sample {
    /// The share of the bone's length along it (0 at its parent joint, 1 at its child joint).
    pub along: f32,
    /// Pixels past the child joint (the end cap), or before the parent joint where negative.
    pub past: f32,
    /// Pixels across, to the bone's left.
    pub across: f32,
    pub colour: [f32; 3],
    /// How much the sample counts: 0 where another layer covered it in the reference frame
    /// and its colour is the chain's own, guessed.
    pub weight: f32,
    /// The most it costs (squared RGB levels): the cap, or less in the whole-clip pass for a
    /// sample whose colour was guessed, so that a limb cut where it hid is still drawn to the
    /// figure's pixels.
    pub ceiling: f32,
}

/// A bone's strip (or a joint's patch, for a joint with no bone), as seen in the reference.
#[derive(Clone, Debug)]
pub(super) struct Layer {
    pub from: usize,
    pub to: usize,
    pub half_width: f32,
    /// The samples on a grid, `rows` along (the first and last `cap` of them round caps before
    /// the parent joint and past the child joint) by
    /// `cols` across, row by row.
    pub samples: Vec<Sample>,
    pub rows: usize,
    pub cols: usize,
    pub cap: usize,
    /// Grid spacing past the end and across, pixels.
    pub step: f32,
    pub chain: usize,
    /// A patch is laid without turning, centred on its joint.
    pub patch: bool,
    /// What each sample costs wherever it lies, for a layer whose colours are not known (its
    /// chain was hidden in the reference): only its shape is.
    pub blind: Option<f32>,
}

/// Where a layer lies: its parent joint, unit direction, length.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placed {
    pub a: Vec2,
    pub dir: Vec2,
    pub len: f32,
}

impl Placed {
    pub fn of(layer: &Layer, joints: &[Vec2]) -> Placed {
        let (a, b) = (joints[layer.from], joints[layer.to]);
        let len = a.distance(b);
        let dir = if layer.patch || len < 1e-3 {
            Vec2::Y
        } else {
            (b - a) / len
        };
        Placed { a, dir, len }
    }

    pub fn at(&self, s: &Sample) -> Vec2 {
        let n = self.dir.perp();
        self.a + self.dir * (s.along * self.len + s.past) + n * s.across
    }
}

impl Layer {
    /// What sample `s` costs on the pixel at `i` of `img`.
    #[inline]
    pub fn cost(&self, img: &[u8], i: usize, s: &Sample, cap: f32) -> f32 {
        match self.blind {
            Some(c) => c,
            None => canvas::cost(img, i, &s.colour, cap.min(s.ceiling)),
        }
    }

    /// The sample under world point `p` (nearest on the grid), if `p` is on the strip.
    pub fn sample_at(&self, placed: &Placed, p: Vec2) -> Option<&Sample> {
        let rel = p - placed.a;
        let u = rel.dot(placed.dir);
        let v = rel.dot(placed.dir.perp());
        if v.abs() > self.half_width {
            return None;
        }
        // Rounded and floored by casts: every value cast here is not negative (a library call
        // each on targets without a rounding instruction, and this runs for every pixel drawn).
        let cap = self.cap as f32;
        let inner = self.rows - 2 * self.cap;
        let round = |x: f32| (x + 0.5) as i32 as f32;
        let row = if self.patch {
            if u + self.half_width < 0.0 {
                return None;
            }
            ((u + self.half_width) / self.step) as i32 as f32
        } else if u < 0.0 {
            cap - round(-u / self.step)
        } else if u <= placed.len {
            if inner < 2 || placed.len < 1e-3 {
                cap
            } else {
                cap + round(u / placed.len * (inner - 1) as f32)
            }
        } else {
            cap + (inner - 1) as f32 + round((u - placed.len) / self.step)
        };
        if row < 0.0 || row >= self.rows as f32 {
            return None;
        }
        let col = (((v + self.half_width) / (2.0 * self.half_width) * self.cols as f32) as usize)
            .min(self.cols - 1);
        self.samples.get(row as usize * self.cols + col)
    }
}

/// The skeleton walked from its hub, and the layers of the figure.
#[derive(Clone, Debug)]
pub(super) struct Figure {
    pub order: Vec<usize>,
    pub parent: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    /// The layer of the bone ending at each joint (its patch for a joint on no bone).
    pub layer_of: Vec<Option<usize>>,
    pub layers: Vec<Layer>,
    /// Each chain's depth: the body's is 0, a chain in front of it positive.
    pub depth: Vec<f32>,
    pub body: usize,
    /// Each chain's own colour (its samples' median where no other chain covers them).
    pub own: Vec<[f32; 3]>,
    /// Each chain hidden in the reference.
    pub unseen: Vec<bool>,
    /// Each bone's length in the reference frame, by child joint.
    pub rest: Vec<f32>,
    /// A bone that shows nothing and hangs from the body (a collar, a hip), by child joint:
    /// its angle from the body's and its length, kept as in the reference, so it turns with
    /// the body rather than taking up what the limbs beyond it are off by.
    pub fixed: Vec<Option<(f32, f32)>>,
}

fn distance2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

fn median(mut v: Vec<f32>) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    Some(v[v.len() / 2])
}

fn median_colour(colours: &[[f32; 3]]) -> [f32; 3] {
    [0, 1, 2].map(|c| median(colours.iter().map(|v| v[c]).collect()).unwrap_or(0.0))
}

/// The half-width of the figure across the bone from `a` to `b`: at points along its middle,
/// the distance on each side to the first sharp break in colour (an outline, the backdrop, a
/// limb of another colour), the median of them. Shading across a tube changes the colour
/// gradually and is not taken for a break.
pub(super) fn half_width(
    img: &RgbaImage,
    a: Vec2,
    b: Vec2,
    params: &Params,
    mask: Option<&Mask>,
) -> Option<f32> {
    let len = a.distance(b);
    if len < 2.0 {
        return None;
    }
    let dir = (b - a) / len;
    let n = dir.perp();
    let reach = (len * 0.75).max(6.0).min(params.widest.max(6.0));
    let mut found = Vec::new();
    for k in 0..9 {
        let centre = a + (b - a) * (0.2 + 0.6 * k as f32 / 8.0);
        let axis = pixels::between(img, centre - Vec2::splat(0.5));
        // Each side's break, and whether the backdrop lies past it.
        let mut sides = [None, None];
        for (side, out) in [-1.0f32, 1.0].into_iter().zip(sides.iter_mut()) {
            let mut last = axis;
            let mut s = 1.0;
            while s <= reach {
                let c = pixels::between(img, centre + n * side * s - Vec2::splat(0.5));
                if distance2(c, last) > params.edge.powi(2)
                    || distance2(c, axis) > (2.5 * params.edge).powi(2)
                {
                    // An outline's soft edge reads as the figure for a pixel or two.
                    let open = mask.is_some_and(|m| {
                        (1..=OUTLINE_SOFT)
                            .any(|d| value(m, centre + n * side * (s + d as f32)) != 1)
                    });
                    *out = Some((s - 0.5, open));
                    break;
                }
                last = c;
                s += 1.0;
            }
        }
        let width = match sides {
            // With the backdrop known, a side that opens onto it is the limb's own edge: the
            // other side may stop short at a limb of another colour in front, or run on through
            // one of the same colour beside it (an arm along the body, legs together). Where
            // both or neither open onto it (a pixel of unknown backdrop opens), the nearer edge
            // is the limb's.
            [Some((l, lo)), Some((r, ro))] if mask.is_some() => Some(match (lo, ro) {
                (true, false) => l,
                (false, true) => r,
                _ => l.min(r),
            }),
            // Not knowing the backdrop, the wider side: a limb of another colour crossing the
            // bone cuts one side short, and a strip narrower than the figure fits anywhere
            // across it.
            [Some((l, _)), Some((r, _))] => Some(l.max(r)),
            [Some((w, _)), None] | [None, Some((w, _))] => Some(w),
            [None, None] => None,
        };
        found.extend(width);
    }
    // Most points must meet an edge, or the bone lies inside something of its colour.
    if found.len() < 5 {
        return None;
    }
    median(found).map(|w| w.max(1.5))
}

/// How many pixels past a colour break the outline may lie and the break still be the outline.
const OUTLINE_SOFT: usize = 2;

/// The figure mask's value at `p`: 0 the backdrop (off the picture too), 1 the figure,
/// [`canvas::UNKNOWN`] not known.
fn value(m: &Mask, p: Vec2) -> u8 {
    let (x, y) = (p.x.floor() as i64, p.y.floor() as i64);
    if m.at(x, y) {
        m.data[y as usize * m.width + x as usize]
    } else {
        0
    }
}

/// The chain each bone (by child joint) belongs to: a bone carries on its parent bone's chain
/// where the joint between them has no other bone hanging from it.
fn chains(
    parent: &[Option<usize>],
    children: &[Vec<usize>],
    order: &[usize],
) -> (Vec<usize>, usize) {
    let mut chain = vec![usize::MAX; parent.len()];
    let mut count = 0;
    for &j in order {
        chain[j] = match parent[j] {
            Some(p) if parent[p].is_some() && children[p].len() == 1 => chain[p],
            _ => {
                count += 1;
                count - 1
            }
        };
    }
    (chain, count)
}

impl Figure {
    /// Cuts the figure's layers from `img`, where the joints are at `joints`.
    pub fn cut(
        img: &RgbaImage,
        joints: &[Vec2],
        bones: &[[usize; 2]],
        patch: &[f32],
        params: &Params,
        mask: Option<&Mask>,
    ) -> Figure {
        let n = joints.len();
        let tree = walk(n, bones, hub_first(n, bones));
        let parent: Vec<Option<usize>> = tree.parent.iter().map(|p| p.map(|(j, _)| j)).collect();
        let mut children = vec![Vec::new(); n];
        for &j in &tree.order {
            if let Some(p) = parent[j] {
                children[p].push(j);
            }
        }
        let (chain, chain_count) = chains(&parent, &children, &tree.order);
        let mut rest = vec![0.0; n];
        let mut widths = vec![None; n];
        for &j in &tree.order {
            if let Some(p) = parent[j] {
                rest[j] = joints[p].distance(joints[j]);
                widths[j] = half_width(img, joints[p], joints[j], params, mask);
            }
        }
        // The first bone of a chain (a collar, a hip inside the body) is as wide as the next.
        let mut width = vec![params.narrowest; n];
        for &j in &tree.order {
            let next = children[j].first().and_then(|&c| widths[c]);
            let own = widths[j];
            let first = parent[j].is_some_and(|p| parent[p].is_none() || children[p].len() > 1);
            width[j] = match (own, next) {
                (Some(w), Some(c)) if first && children[j].len() == 1 => w.min(c),
                (None, Some(c)) if children[j].len() == 1 => c,
                (Some(w), _) => w,
                _ => params.narrowest.max(rest[j] * 0.15),
            }
            .min(params.widest)
            .max(params.narrowest);
        }
        let mut layers = Vec::new();
        let mut layer_of = vec![None; n];
        for &j in &tree.order {
            let layer = match parent[j] {
                Some(p) => strip(img, joints, p, j, width[j], chain[j], params, mask),
                None if children[j].is_empty() => {
                    patch_layer(img, joints[j], j, patch[j], chain[j], params)
                }
                None => continue,
            };
            layer_of[j] = Some(layers.len());
            layers.push(layer);
        }
        let mut figure = Figure {
            order: tree.order,
            parent,
            children,
            layer_of,
            layers,
            depth: vec![0.0; chain_count],
            body: 0,
            own: vec![[0.0; 3]; chain_count],
            unseen: vec![false; chain_count],
            rest,
            fixed: Vec::new(),
        };
        figure.hollow_inner(joints);
        figure.settle_depth(joints, params);
        figure.reshape_unseen(img, joints, params);
        figure.fix_to_body(joints);
        figure
    }

    /// The direction of the body's biggest layer as laid by `joints`.
    fn body_angle(&self, joints: &[Vec2]) -> Option<f32> {
        let l = self
            .layers
            .iter()
            .filter(|l| l.chain == self.body && !l.patch)
            .max_by(|a, b| area(a, joints).total_cmp(&area(b, joints)))?;
        Some((joints[l.to] - joints[l.from]).to_angle())
    }

    fn fix_to_body(&mut self, joints: &[Vec2]) {
        self.fixed = vec![None; joints.len()];
        let Some(body) = self.body_angle(joints) else {
            return;
        };
        for l in &self.layers {
            let p = l.from;
            let on_body = self.parent[p].is_none()
                || self.layer_of[p].is_some_and(|k| self.layers[k].chain == self.body);
            if l.samples.is_empty() && !l.patch && on_body && l.chain != self.body {
                let v = joints[l.to] - joints[p];
                self.fixed[l.to] = Some((v.to_angle() - body, v.length()));
            }
        }
    }

    /// Lays every fixed bone by the body as `pose` has it, carrying the joints beyond it.
    pub fn carry_fixed(&self, pose: &mut [Vec2], subtree: &[Vec<usize>]) {
        let Some(body) = self.body_angle(pose) else {
            return;
        };
        for &j in &self.order {
            if let (Some((turn, len)), Some(p)) = (self.fixed[j], self.parent[j]) {
                let t = pose[p] + Vec2::from_angle(body + turn) * len - pose[j];
                for &q in &subtree[j] {
                    pose[q] += t;
                }
            }
        }
    }

    /// Whether world point `p` lies on any layer of chain `c`.
    fn on_chain(&self, joints: &[Vec2], c: usize, p: Vec2) -> bool {
        self.layers
            .iter()
            .filter(|l| l.chain == c && !l.samples.is_empty())
            .any(|l| {
                let placed = Placed::of(l, joints);
                l.sample_at(&placed, p).is_some()
            })
    }

    /// A short bone lying inside another chain's layers in the reference (a hip inside the
    /// body, a collar) shows nothing of its own: it keeps no samples and only carries its
    /// chain, placed by the layers beyond it.
    fn hollow_inner(&mut self, joints: &[Vec2]) {
        let mut inner = Vec::new();
        for (k, l) in self.layers.iter().enumerate() {
            // Only a chain's first bone, short against the next.
            let j = l.to;
            let first = self.parent[l.from].is_none() || self.children[l.from].len() > 1;
            let short =
                self.children[j].len() == 1 && self.rest[j] < 0.6 * self.rest[self.children[j][0]];
            if l.patch || l.samples.is_empty() || !first || !short {
                continue;
            }
            let placed = Placed::of(l, joints);
            let chains: Vec<usize> = (0..self.depth.len()).filter(|&c| c != l.chain).collect();
            let covered = l
                .samples
                .iter()
                .filter(|s| {
                    chains
                        .iter()
                        .any(|&c| self.on_chain(joints, c, placed.at(s)))
                })
                .count();
            if covered * 10 >= l.samples.len() * 6 {
                inner.push(k);
            }
        }
        for k in inner {
            self.layers[k].samples.clear();
        }
    }

    /// Decides which chain is in front where two overlap in the reference: the covered samples
    /// look like the chain in front. The body (the chain with the most samples) stays at depth
    /// 0; a chain in front of it goes to +1, behind it to −1, and a chain crossing another
    /// goes a quarter in front of the other where it looks like itself there, which can take a
    /// chain behind the body in front of it (ordering only chains on one side did worse on the
    /// tuning clips, BENCHMARKS.md, sixth round). A covered
    /// sample of the chain behind keeps no weight, and takes its chain's own colour.
    fn settle_depth(&mut self, joints: &[Vec2], params: &Params) {
        let chains = self.depth.len();
        // The body is the chain of the biggest layer on the hub (the torso, not a leg, which
        // may be bigger but swings), or of the biggest of all where none on the hub shows.
        let hub = self.order.first().copied();
        let biggest = |on_hub: bool| {
            self.layers
                .iter()
                .filter(|l| !on_hub || Some(l.from) == hub || Some(l.to) == hub)
                .filter(|l| !l.samples.is_empty())
                .max_by(|a, b| area(a, joints).total_cmp(&area(b, joints)))
                .map(|l| l.chain)
        };
        self.body = biggest(true).or_else(|| biggest(false)).unwrap_or(0);
        // Where each sample lies under another chain.
        let mut under: Vec<Vec<Option<usize>>> = Vec::with_capacity(self.layers.len());
        for l in &self.layers {
            let placed = Placed::of(l, joints);
            under.push(
                l.samples
                    .iter()
                    .map(|s| {
                        let p = placed.at(s);
                        (0..chains).find(|&c| c != l.chain && self.on_chain(joints, c, p))
                    })
                    .collect(),
            );
        }
        for c in 0..chains {
            let mut free = Vec::new();
            let mut all = Vec::new();
            for (k, l) in self.layers.iter().enumerate() {
                if l.chain != c {
                    continue;
                }
                for (i, s) in l.samples.iter().enumerate().filter(|(_, s)| s.weight > 0.0) {
                    all.push(s.colour);
                    if under[k][i].is_none() {
                        free.push(s.colour);
                    }
                }
            }
            self.own[c] = median_colour(if free.len() >= 4 { &free } else { &all });
            // A chain hidden in the reference (a far leg behind the near one) took its colours
            // from whatever covered it: it is behind what hid it, and only its shape is known.
            self.unseen[c] = free.len() * 5 < all.len() && c != self.body;
        }
        // votes[a][b] > 0: a is in front of b.
        let mut votes = vec![vec![0i32; chains]; chains];
        for (k, l) in self.layers.iter().enumerate() {
            let a = l.chain;
            if self.unseen[a] {
                continue;
            }
            for (i, s) in l.samples.iter().enumerate() {
                let Some(b) = under[k][i] else { continue };
                if distance2(self.own[a], self.own[b]) < params.alike.powi(2) {
                    continue;
                }
                let vote = if distance2(s.colour, self.own[a]) < distance2(s.colour, self.own[b]) {
                    1
                } else {
                    -1
                };
                votes[a][b] += vote;
                votes[b][a] -= vote;
            }
        }
        let body = self.body;
        for (c, against) in votes.iter().enumerate() {
            if self.unseen[c] {
                self.depth[c] = -1.0;
            } else if c != body {
                self.depth[c] = match against[body] {
                    v if v > 2 => 1.0,
                    v if v < -2 => -1.0,
                    _ => 0.5,
                };
            }
        }
        for (a, against) in votes.iter().enumerate() {
            for (b, &v) in against.iter().enumerate() {
                if a != b && a != body && b != body && v > 2 && self.depth[a] <= self.depth[b] {
                    self.depth[a] = self.depth[b] + 0.25;
                }
            }
        }
        for (k, l) in self.layers.iter_mut().enumerate() {
            let own = self.own[l.chain];
            for (i, s) in l.samples.iter_mut().enumerate() {
                if let Some(b) = under[k][i] {
                    let front = if l.chain == body {
                        self.depth[b] > 0.0
                    } else if b == body {
                        self.depth[l.chain] < 0.0
                    } else {
                        self.depth[b] > self.depth[l.chain]
                    };
                    if front && distance2(self.own[l.chain], self.own[b]) >= params.alike.powi(2) {
                        s.weight = 0.0;
                        s.colour = own;
                    }
                }
            }
        }
    }

    /// Recuts each chain hidden in the reference by its twin: a chain seen that hangs from the
    /// same joint with as many bones (the near leg for the far one) gives its widths and, with
    /// `borrow`, its colours, row for row, at a small weight. With no twin (or not `borrow`)
    /// its samples each cost a set share of the cap wherever they lie: it is drawn to pixels no
    /// layer explains and that differ from the backdrop, and held by its prior where nothing
    /// tells.
    fn reshape_unseen(&mut self, img: &RgbaImage, joints: &[Vec2], params: &Params) {
        let chains = self.depth.len();
        let bones: Vec<Vec<usize>> = (0..chains)
            .map(|c| {
                (0..self.layers.len())
                    .filter(|&k| self.layers[k].chain == c && !self.layers[k].patch)
                    .collect()
            })
            .collect();
        let length =
            |ks: &[usize]| -> f32 { ks.iter().map(|&k| self.rest[self.layers[k].to]).sum() };
        let mut widths = Vec::new();
        for c in (0..chains).filter(|&c| self.unseen[c]) {
            let own = &bones[c];
            let Some(&first) = own.first() else { continue };
            let start = self.layers[first].from;
            let sibling = (0..chains)
                .filter(|&d| d != c && !self.unseen[d])
                .map(|d| &bones[d])
                .filter(|ks| ks.len() == own.len() && self.layers[ks[0]].from == start)
                .min_by(|a, b| {
                    let l = length(own);
                    (length(a) - l).abs().total_cmp(&(length(b) - l).abs())
                });
            for (n, &k) in own.iter().enumerate() {
                let width = sibling.map_or(self.layers[k].half_width, |ks| {
                    self.layers[ks[n]].half_width
                });
                widths.push((k, width, sibling.map(|ks| ks[n])));
            }
        }
        for (k, width, twin) in widths {
            let l = &self.layers[k];
            if l.samples.is_empty() {
                continue;
            }
            let mut layer = strip(img, joints, l.from, l.to, width, l.chain, params, None);
            for s in layer.samples.iter_mut().filter(|s| s.weight > 0.0) {
                s.weight = params.unseen;
            }
            // Left and right limbs mostly look alike: a limb hidden in the reference takes
            // the colours of its twin on the other side, row for row, where asked.
            match twin.map(|t| &self.layers[t]).filter(|_| params.borrow) {
                Some(t) if !t.samples.is_empty() && layer.cols > 0 => {
                    let (rows, cols) = (layer.rows.max(2) - 1, layer.cols);
                    for (i, s) in layer.samples.iter_mut().enumerate() {
                        let r = ((i / cols) * (t.rows.max(1) - 1) + rows / 2) / rows;
                        let c = (i % cols).min(t.cols - 1);
                        if let Some(from) = t.samples.get(r * t.cols + c) {
                            s.colour = from.colour;
                        }
                    }
                }
                _ => layer.blind = Some(params.cap * params.blind),
            }
            self.layers[k] = layer;
        }
    }

    /// The depth layer `k` is drawn at.
    pub fn depth_of(&self, k: usize) -> f32 {
        self.depth[self.layers[k].chain]
    }
}

/// A layer's area in the reference, pixels (none for a layer with no samples).
fn area(l: &Layer, joints: &[Vec2]) -> f32 {
    if l.samples.is_empty() {
        return 0.0;
    }
    let placed = Placed::of(l, joints);
    (placed.len + 2.0 * l.cap as f32 * l.step) * 2.0 * l.half_width
}

#[allow(clippy::too_many_arguments)]
fn strip(
    img: &RgbaImage,
    joints: &[Vec2],
    from: usize,
    to: usize,
    half_width: f32,
    chain: usize,
    params: &Params,
    mask: Option<&Mask>,
) -> Layer {
    let len = joints[from].distance(joints[to]);
    // One spacing for every layer, so each sample stands for as much of the figure.
    let step = params.spacing;
    let cols = ((half_width * 2.0 / step).round() as usize).max(2);
    let inner = ((len / step).round() as usize + 1).max(2);
    let cap = (half_width / step).round() as usize;
    let mut layer = Layer {
        from,
        to,
        half_width,
        samples: Vec::with_capacity((inner + 2 * cap) * cols),
        rows: inner + 2 * cap,
        cols,
        cap,
        step,
        chain,
        patch: false,
        blind: None,
    };
    let placed = Placed::of(&layer, joints);
    for row in 0..inner + 2 * cap {
        let (along, past) = if row < cap {
            (0.0, -((cap - row) as f32) * step)
        } else if row < cap + inner {
            ((row - cap) as f32 / (inner - 1) as f32, 0.0)
        } else {
            (1.0, (row - cap - inner + 1) as f32 * step)
        };
        for col in 0..cols {
            let across = -half_width + (col as f32 + 0.5) * 2.0 * half_width / cols as f32;
            // A cap is round: its corners are not the limb's.
            if past != 0.0 && past * past + across * across > half_width * half_width {
                push_sample(&mut layer, along, past, across, None);
                continue;
            }
            let mut s = Sample {
                along,
                past,
                across,
                colour: [0.0; 3],
                weight: 1.0,
                ceiling: f32::INFINITY,
            };
            let p = placed.at(&s);
            // Where the backdrop is known, what shows it is not the limb's.
            if mask.is_some_and(|m| value(m, p) == 0) {
                push_sample(&mut layer, along, past, across, None);
                continue;
            }
            s.colour = pixels::between(img, p - Vec2::splat(0.5));
            push_sample(&mut layer, along, past, across, Some(s.colour));
        }
    }
    layer
}

/// Pushes a sample; one with no colour (outside a round cap, on the backdrop) is marked off the
/// layer (weight −1).
fn push_sample(layer: &mut Layer, along: f32, past: f32, across: f32, colour: Option<[f32; 3]>) {
    layer.samples.push(Sample {
        along,
        past,
        across,
        colour: colour.unwrap_or([0.0; 3]),
        weight: if colour.is_some() { 1.0 } else { -1.0 },
        ceiling: f32::INFINITY,
    });
}

/// A joint on no bone: its rectangle's pixels, laid round it.
fn patch_layer(
    img: &RgbaImage,
    at: Vec2,
    joint: usize,
    side: f32,
    chain: usize,
    params: &Params,
) -> Layer {
    let half = (side * 0.5).max(1.5);
    let step = params.spacing;
    let cols = ((side / step).round() as usize).max(1);
    let mut layer = Layer {
        from: joint,
        to: joint,
        half_width: half,
        samples: Vec::with_capacity(cols * cols),
        rows: cols,
        cols,
        cap: 0,
        step,
        chain,
        patch: true,
        blind: None,
    };
    for row in 0..cols {
        for col in 0..cols {
            let past = -half + (row as f32 + 0.5) * step;
            let across = -half + (col as f32 + 0.5) * 2.0 * half / cols as f32;
            let p = at + Vec2::Y * past + Vec2::Y.perp() * across;
            push_sample(
                &mut layer,
                0.0,
                past,
                across,
                Some(pixels::between(img, p - Vec2::splat(0.5))),
            );
        }
    }
    layer
}
