//! Deep graphs without deep recursion: the compiler compiles a node's inputs by recursing into
//! them, one stack frame chain per link, so a chain of 30,000 linked nodes overflowed the
//! stack. For a graph deeper than [`RECURSION_DEPTH`], the nodes the output needs are compiled
//! first in dependency order (an explicit-stack post-order walk), so every later recursion
//! finds its inputs compiled and returns at once. Shallower graphs — every real one — compile
//! exactly as before, op for op.

use super::lower::Compiler;

/// Link depth up to which the compiler's recursion is left alone (a few hundred bytes of
/// stack per level: far below any thread's stack, the editor's 2 MB workers included).
pub(super) const RECURSION_DEPTH: usize = 256;

/// The nodes `out` depends on (not `out` itself), dependencies before their users, and the
/// longest link chain below `out`.
pub(super) fn post_order(c: &Compiler<'_, '_>, out: usize) -> (Vec<usize>, usize) {
    let n = c.an.doc.nodes.len();
    let inputs = |i: usize| -> Vec<usize> {
        // Declared input order, so the walk is deterministic.
        let ty = c.ty(i);
        ty.inputs
            .iter()
            .filter_map(|d| c.an.links[i].get(d.name).map(|l| l.node))
            .collect()
    };
    let mut done = vec![false; n];
    let mut order = Vec::new();
    let mut depth = 0;
    // (node, its inputs, next input index)
    let mut stack: Vec<(usize, Vec<usize>, usize)> = vec![(out, inputs(out), 0)];
    done[out] = true;
    while let Some((v, deps, k)) = stack.last_mut() {
        if let Some(&w) = deps.get(*k) {
            *k += 1;
            if !done[w] {
                done[w] = true;
                stack.push((w, inputs(w), 0));
                depth = depth.max(stack.len() - 1);
            }
        } else {
            let v = *v;
            stack.pop();
            if v != out {
                order.push(v);
            }
        }
    }
    (order, depth)
}

impl Compiler<'_, '_> {
    /// Compiles, bottom up, the inputs of `out` when the graph is deeper than
    /// [`RECURSION_DEPTH`] (see the module documentation).
    pub(super) fn precompile_deep(&mut self, out: usize) {
        let (order, depth) = post_order(self, out);
        if depth > RECURSION_DEPTH {
            for i in order {
                self.compile_node(i);
            }
        }
    }
}
