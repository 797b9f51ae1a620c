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
    /// Per obstacle, its leaf.
    leaf: Vec<usize>,
}

fn bounds(a: &Aabb) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(a.mins.x, a.mins.y, a.mins.z), Vector3::new(a.maxs.x, a.maxs.y, a.maxs.z))
}

/// Whether the point `c` is farther than √`reach2` from the node's box.
#[inline(always)]
fn node_beyond(node: &Node, c: &Vector3<f64>, reach2: f64) -> bool {
    let mut d2 = 0.0;
    for k in 0..3 {
        let e = (node.lo[k] - c[k]).max(c[k] - node.hi[k]).max(0.0);
        d2 += e * e;
    }
    d2 > reach2
}

impl ObstacleTree {
    pub fn new(aabbs: &[Aabb]) -> ObstacleTree {
        let mut tree = ObstacleTree { nodes: Vec::with_capacity(2 * aabbs.len()), leaf: vec![0; aabbs.len()] };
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
            self.leaf[items[0]] = index;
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
    /// until it returns `false`; returns whether it ran to the end. The obstacles come in the
    /// tree's order: those of a larger reach from a point nearby, kept where
    /// [`ObstacleTree::leaf_near`] holds, come in the same order.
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
            if node_beyond(node, c, reach2) {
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

    /// Whether [`ObstacleTree::near`] from `c` with `reach` visits `obstacle`: the test of its
    /// leaf, the same operations (a node's box holds those below it, so a leaf that passes has
    /// ancestors that pass).
    pub fn leaf_near(&self, obstacle: usize, c: &Vector3<f64>, reach: f64) -> bool {
        !node_beyond(&self.nodes[self.leaf[obstacle]], c, reach * reach)
    }

    /// Every obstacle whose box may lie within `*bound` of a sphere (centre `c`, radius `r`,
    /// less `margin`): `visit(obstacle, bound)` at each, nearer subtrees first, and `visit` may
    /// lower the bound as it goes. A subtree is skipped when the distance from the sphere to its
    /// box, less the margin, exceeds the bound: computed as a leaf's own (the same operations
    /// in the same order), it never exceeds that of a box inside, so no obstacle within the
    /// bound is skipped.
    pub fn within_bound(&self, c: &Vector3<f64>, r: f64, margin: f64, bound: &mut f64, visit: &mut dyn FnMut(usize, &mut f64)) {
        if self.nodes.is_empty() {
            return;
        }
        let gap = |node: &Node| {
            let mut d2 = 0.0;
            for k in 0..3 {
                let e = if c[k] < node.lo[k] { node.lo[k] - c[k] } else if c[k] > node.hi[k] { c[k] - node.hi[k] } else { 0.0 };
                d2 += e * e;
            }
            (f64::sqrt(d2) - r) - margin
        };
        let mut stack = [(0usize, 0.0f64); 64];
        stack[0] = (0, gap(&self.nodes[0]));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (index, lower) = stack[top];
            if lower > *bound {
                continue;
            }
            let node = &self.nodes[index];
            if node.obstacle != usize::MAX {
                visit(node.obstacle, bound);
                continue;
            }
            let (l, r_) = (gap(&self.nodes[node.left]), gap(&self.nodes[node.right]));
            // The nearer child on top of the stack, taken first.
            let (near, far) = if l <= r_ { ((node.left, l), (node.right, r_)) } else { ((node.right, r_), (node.left, l)) };
            stack[top] = far;
            stack[top + 1] = near;
            top += 2;
        }
    }
}
