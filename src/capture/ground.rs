//! §4.2 Feet kept on the ground: where a motion says its performer's foot stands (a BVH take, in
//! 3D, `bvh::motion`), the retargeted character's foot is put on the drawing's ground line — the
//! lower of its feet at rest — and, for a motion that travels, kept where it was put down for as
//! long as it stands, so it does not slide. Formula 7 carries the source's angles, not its
//! contacts: a character whose legs are shorter or longer than the performer's would otherwise
//! float, sink or skate.

use crate::rig::roles::Role;
use crate::rig::{Keys, Rig};

/// Which of the performer's feet stand, frame by frame (left, right), and whether the motion's
/// travel is kept (else it is taken off, and the feet slide back as on a treadmill).
#[derive(Clone, Debug, PartialEq)]
pub struct Ground {
    pub standing: Vec<[bool; 2]>,
    pub travel: bool,
}

/// The joint at the end of `role`'s chain on `rig`, or of the role an animal has for it.
fn foot(rig: &Rig, role: Role) -> Option<usize> {
    let roles = rig.roles();
    roles
        .get(&role)
        .or_else(|| role.stand_in().and_then(|r| roles.get(&r)))
        .and_then(|c| c.last().copied())
}

impl Ground {
    /// Moves every key of `keys` (`target`'s poses, one a frame of the motion) so that its
    /// standing feet are on the ground and, travelling, stay where they were put down. Frames
    /// where no foot stands (a jump, a run's flight) move as the frames on either side of them
    /// do, blended; a motion with no standing foot at all is left as it is.
    pub fn plant(&self, keys: &mut Keys, target: &Rig) {
        let feet = [foot(target, Role::LegLeft), foot(target, Role::LegRight)];
        let ground = feet
            .iter()
            .flatten()
            .map(|&f| target.joints[f][1])
            .fold(f32::NEG_INFINITY, f32::max);
        if !ground.is_finite() {
            return;
        }
        let n = keys.keys.len().min(self.standing.len());
        let standing = |t: usize| -> Vec<usize> {
            (0..2)
                .filter_map(|s| feet[s].filter(|_| self.standing[t][s]))
                .collect()
        };
        // Up and down: the lowest standing foot onto the ground line.
        let mut lift: Vec<Option<f32>> = (0..n)
            .map(|t| {
                let on = standing(t);
                let low = on
                    .iter()
                    .map(|&f| keys.keys[t].joints[f][1])
                    .fold(f32::NEG_INFINITY, f32::max);
                (!on.is_empty()).then_some(ground - low)
            })
            .collect();
        fill(&mut lift);
        // Along: a standing foot that stood in the frame before stays where it was.
        let mut shift = vec![0.0f32; n];
        if self.travel {
            for t in 1..n {
                let both: Vec<usize> = standing(t)
                    .into_iter()
                    .filter(|f| standing(t - 1).contains(f))
                    .collect();
                let slid = if both.is_empty() {
                    0.0
                } else {
                    both.iter()
                        .map(|&f| keys.keys[t - 1].joints[f][0] - keys.keys[t].joints[f][0])
                        .sum::<f32>()
                        / both.len() as f32
                };
                shift[t] = shift[t - 1] + slid;
            }
        }
        for (t, key) in keys.keys.iter_mut().take(n).enumerate() {
            let dy = lift[t].unwrap_or(0.0);
            for j in &mut key.joints {
                j[0] += shift[t];
                j[1] += dy;
            }
        }
    }
}

/// Fills the gaps of `v` linearly between the known values on either side, holding the first
/// and last known values past the ends (nothing known: nothing changes).
fn fill(v: &mut [Option<f32>]) {
    let known: Vec<usize> = (0..v.len()).filter(|&t| v[t].is_some()).collect();
    let (Some(&first), Some(&last)) = (known.first(), known.last()) else {
        return;
    };
    let (a, b) = (v[first], v[last]);
    for x in &mut v[..first] {
        *x = a;
    }
    for x in &mut v[last + 1..] {
        *x = b;
    }
    for w in known.windows(2) {
        let (i, k) = (w[0], w[1]);
        let (p, q) = (v[i].unwrap_or(0.0), v[k].unwrap_or(0.0));
        for (t, x) in v.iter_mut().enumerate().take(k).skip(i + 1) {
            let u = (t - i) as f32 / (k - i) as f32;
            *x = Some(p + (q - p) * u);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_filled_between_their_neighbours_and_held_past_the_ends() {
        let mut v = vec![None, Some(1.0), None, None, Some(4.0), None];
        fill(&mut v);
        assert_eq!(
            v,
            vec![
                Some(1.0),
                Some(1.0),
                Some(2.0),
                Some(3.0),
                Some(4.0),
                Some(4.0)
            ]
        );
        let mut none: Vec<Option<f32>> = vec![None; 3];
        fill(&mut none);
        assert_eq!(none, vec![None; 3]);
    }
}
