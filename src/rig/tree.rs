//! §3.2 The bones as a tree over the joints: one breadth-first walk, parents before children,
//! shared by the auto rig's joint order, the tracker's parent-first tracking and retargeting's
//! bone placement; and the check that no bone closes a loop, shared by a rig's and a tracked
//! skeleton's validation.

/// Which joints the bones seen so far join (union–find), to tell a bone that closes a loop.
pub struct Joined(Vec<usize>);

impl Joined {
    pub fn new(n: usize) -> Joined {
        Joined((0..n).collect())
    }

    fn root(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }

    /// Joins joints `a` and `b` (both below `n`); false where they were joined already, so a
    /// bone between them closes a loop.
    pub fn join(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.root(a), self.root(b));
        self.0[ra] = rb;
        ra != rb
    }
}

/// The joints reachable from `starts`, breadth first (each start not yet reached begins a new
/// tree), with each reached joint's parent and the bone to it (`None` for a tree's start).
pub struct JointTree {
    pub order: Vec<usize>,
    pub parent: Vec<Option<(usize, usize)>>,
}

pub fn walk(n: usize, bones: &[[usize; 2]], starts: impl IntoIterator<Item = usize>) -> JointTree {
    let mut parent = vec![None; n];
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for s in starts {
        if s >= n || seen[s] {
            continue;
        }
        seen[s] = true;
        let mut queue = std::collections::VecDeque::from([s]);
        while let Some(j) = queue.pop_front() {
            order.push(j);
            for (k, &[a, b]) in bones.iter().enumerate() {
                let other = if a == j {
                    b
                } else if b == j {
                    a
                } else {
                    continue;
                };
                if other < n && !seen[other] {
                    seen[other] = true;
                    parent[other] = Some((j, k));
                    queue.push_back(other);
                }
            }
        }
    }
    JointTree { order, parent }
}

/// Where to walk a rig from, for a tracker that finds each joint from its parent: its hub, the
/// joint with the most bones if it branches (a figure's neck or hips, ties to the one fewest
/// bones from its farthest joint, then the lowest number), else its first joint (a chain, as
/// an arm marked from the shoulder). A figure walked from its middle does not hang every joint
/// from its head, which is the first to be hidden or leave the picture.
pub fn hub_first(n: usize, bones: &[[usize; 2]]) -> Vec<usize> {
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &[a, b] in bones {
        if a < n && b < n && a != b {
            next[a].push(b);
            next[b].push(a);
        }
    }
    let eccentricity = |s: usize| {
        let mut depth = vec![usize::MAX; n];
        depth[s] = 0;
        let mut queue = std::collections::VecDeque::from([s]);
        let mut most = 0;
        while let Some(j) = queue.pop_front() {
            most = most.max(depth[j]);
            for &k in &next[j] {
                if depth[k] == usize::MAX {
                    depth[k] = depth[j] + 1;
                    queue.push_back(k);
                }
            }
        }
        most
    };
    let hub = (0..n)
        .filter(|&j| next[j].len() >= 3)
        .min_by_key(|&j| (std::cmp::Reverse(next[j].len()), eccentricity(j), j));
    hub.into_iter().chain(0..n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_is_walked_from_its_hub_and_a_chain_from_its_first_joint() {
        // The sample's bones: head 0, neck 1, hips 2, arms from the neck, legs from the hips.
        let bones = [
            [0, 1],
            [1, 2],
            [1, 3],
            [3, 4],
            [4, 5],
            [1, 6],
            [6, 7],
            [7, 8],
            [2, 9],
            [9, 10],
            [10, 11],
            [2, 12],
            [12, 13],
            [13, 14],
        ];
        // The neck has four bones, the hips three: the walk starts at the neck.
        let t = walk(15, &bones, hub_first(15, &bones));
        assert_eq!(t.order[0], 1);
        assert_eq!(t.parent[1], None);
        assert_eq!(t.parent[0], Some((1, 0)));
        // Of two hubs with as many bones, the one fewer bones from its farthest joint: 0 with
        // two short arms, joined through 3 to 4, which has a short arm and a long one (0 is five
        // bones from the long arm's end, 4 is three from everything).
        let two = [
            [0, 1],
            [0, 2],
            [0, 3],
            [3, 4],
            [4, 5],
            [4, 7],
            [7, 8],
            [8, 9],
        ];
        assert_eq!(hub_first(10, &two)[0], 4);
        let t = walk(
            7,
            &[[1, 0], [0, 2], [2, 3]],
            hub_first(4, &[[1, 0], [0, 2], [2, 3]]),
        );
        // A chain (an arm marked from the shoulder) starts at its first joint.
        assert_eq!(t.order, vec![0, 1, 2, 3]);
    }

    #[test]
    fn parents_come_first_and_each_start_begins_its_own_tree() {
        // 0–1–2 and 3–4, the second bone stored backwards.
        let t = walk(5, &[[0, 1], [2, 1], [3, 4]], 0..5);
        assert_eq!(t.order, vec![0, 1, 2, 3, 4]);
        assert_eq!(
            t.parent,
            vec![None, Some((0, 0)), Some((1, 1)), None, Some((3, 2))]
        );
        let from_middle = walk(5, &[[0, 1], [2, 1], [3, 4]], [1]);
        assert_eq!(from_middle.order, vec![1, 0, 2]);
    }
}
