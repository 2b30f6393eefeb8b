//! §3.2 The bones as a tree over the joints: one breadth-first walk, parents before children,
//! shared by the auto rig's joint order, the tracker's parent-first tracking and retargeting's
//! bone placement.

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

#[cfg(test)]
mod tests {
    use super::*;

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
