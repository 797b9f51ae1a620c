//! A bounding-volume hierarchy over the obstacles' boxes, so that a robot shape meets only the
//! obstacles near it instead of all of them.

use nalgebra::Vector3;
use parry3d_f64::bounding_volume::Aabb;

#[derive(Clone)]
struct Node {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    /// Leaf: the obstacle; inner: `usize::MAX`.
    obstacle: usize,
    /// Inner: the children.
    left: usize,
    right: usize,
}

#[derive(Clone)]
pub struct ObstacleTree {
    nodes: Vec<Node>,
}

fn bounds(a: &Aabb) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(a.mins.x, a.mins.y, a.mins.z), Vector3::new(a.maxs.x, a.maxs.y, a.maxs.z))
}

impl ObstacleTree {
    pub fn new(aabbs: &[Aabb]) -> ObstacleTree {
        let mut tree = ObstacleTree { nodes: Vec::with_capacity(2 * aabbs.len()) };
        let mut items: Vec<usize> = (0..aabbs.len()).collect();
        if !items.is_empty() {
            tree.build(aabbs, &mut items);
        }
        tree
    }

    fn build(&mut self, aabbs: &[Aabb], items: &mut [usize]) -> usize {
        let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
        for &i in items.iter() {
            let (a, b) = bounds(&aabbs[i]);
            lo = lo.inf(&a);
            hi = hi.sup(&b);
        }
        let index = self.nodes.len();
        self.nodes.push(Node { lo, hi, obstacle: usize::MAX, left: 0, right: 0 });
        if items.len() == 1 {
            self.nodes[index].obstacle = items[0];
            return index;
        }
        let axis = (hi - lo).imax();
        let centre = |i: usize| {
            let (a, b) = bounds(&aabbs[i]);
            a[axis] + b[axis]
        };
        items.sort_by(|&x, &y| centre(x).total_cmp(&centre(y)));
        let (left, right) = items.split_at_mut(items.len() / 2);
        let l = self.build(aabbs, left);
        let r = self.build(aabbs, right);
        self.nodes[index].left = l;
        self.nodes[index].right = r;
        index
    }

    /// Calls `visit(obstacle)` for every obstacle whose box is within `reach` of the point `c`,
    /// until it returns `false`; returns whether it ran to the end.
    pub fn near(&self, c: &Vector3<f64>, reach: f64, visit: &mut dyn FnMut(usize) -> bool) -> bool {
        if self.nodes.is_empty() {
            return true;
        }
        let reach2 = reach * reach;
        let mut stack = [0usize; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top]];
            let mut d2 = 0.0;
            for k in 0..3 {
                let e = (node.lo[k] - c[k]).max(c[k] - node.hi[k]).max(0.0);
                d2 += e * e;
            }
            if d2 > reach2 {
                continue;
            }
            if node.obstacle != usize::MAX {
                if !visit(node.obstacle) {
                    return false;
                }
            } else {
                stack[top] = node.left;
                stack[top + 1] = node.right;
                top += 2;
            }
        }
        true
    }
}
