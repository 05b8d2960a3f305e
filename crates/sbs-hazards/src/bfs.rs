//! A bounded breadth-first search over action sequences with state hashing.
//!
//! Generic over a [`Model`] so that the search itself can be checked on toys whose
//! shortest paths are known in closed form (tests below). Breadth first, level by
//! level: every sequence of `k` actions is tried before any of `k + 1`, so the first
//! sequence found to violate a property is a shortest one. Within a level, children
//! are generated in the order of their parents and of [`Model::actions`]; a child
//! whose cell ([`Model::cell`]) was seen before at this or an earlier level is not
//! expanded further (its violations are still recorded). One thread: the system's
//! controller is a trait object without `Send`, and on the 2-core machine shared
//! with other jobs a second thread bought little; the result is a pure function of
//! the model.

use std::collections::HashSet;
use std::hash::Hash;

/// A transition system with properties checked along its transitions.
pub trait Model {
    /// A state (what a child is computed from).
    type State;
    /// One action (a driver's or the environment's move, with its dwell).
    type Action: Copy;
    /// The discrete cell a state is hashed to: two states of one cell are taken as one.
    type Cell: Hash + Eq;

    /// Number of properties; a violation names one by its index.
    fn properties(&self) -> usize;
    /// The actions possible in `s`, in a fixed order.
    fn actions(&self, s: &Self::State) -> Vec<Self::Action>;
    /// The state after `a` from `s`, and the bit set (bit `i` = property `i`) of the
    /// properties violated on the way; `None` for a transition the model cannot take
    /// (counted, not expanded).
    fn apply(&self, s: &Self::State, a: Self::Action) -> Option<(Self::State, u64)>;
    /// The cell of a state.
    fn cell(&self, s: &Self::State) -> Self::Cell;
}

/// The shortest violating sequence found for a property.
#[derive(Debug, Clone, PartialEq)]
pub struct Counterexample<A> {
    /// The property's index.
    pub property: usize,
    /// The actions, first to last.
    pub sequence: Vec<A>,
}

/// What a search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<A> {
    /// Per property (by index), its shortest counterexample, or `None` if it held on
    /// every sequence searched.
    pub counterexamples: Vec<Option<Counterexample<A>>>,
    /// Transitions computed (children generated), all levels.
    pub transitions: usize,
    /// Distinct cells reached, the initial one included: the states explored.
    pub states: usize,
    /// Distinct new cells per level (level 0: the initial state).
    pub new_per_level: Vec<usize>,
    /// Transitions the model refused ([`Model::apply`] gave `None`).
    pub refused: usize,
    /// The depth searched to (the last level had no new cell if less than asked).
    pub depth: usize,
}

/// Search every sequence of at most `depth` actions from `init`.
pub fn search<M: Model>(model: &M, init: M::State, depth: usize) -> Outcome<M::Action> {
    let mut seen = HashSet::new();
    seen.insert(model.cell(&init));
    let mut frontier: Vec<(M::State, Vec<M::Action>)> = vec![(init, Vec::new())];
    let mut found: Vec<Option<Counterexample<M::Action>>> = vec![None; model.properties()];
    let (mut transitions, mut refused) = (0, 0);
    let mut new_per_level = vec![1];
    let mut reached = 0;
    for _level in 1..=depth {
        if frontier.is_empty() {
            break;
        }
        reached += 1;
        let mut next = Vec::new();
        // children are made and deduplicated one at a time: only the new frontier is held
        for (s, seq) in &frontier {
            for a in model.actions(s) {
                transitions += 1;
                let Some((state, violated)) = model.apply(s, a) else {
                    refused += 1;
                    continue;
                };
                for (p, slot) in found.iter_mut().enumerate() {
                    if slot.is_none() && violated & (1 << p) != 0 {
                        let mut sequence = seq.clone();
                        sequence.push(a);
                        *slot = Some(Counterexample {
                            property: p,
                            sequence,
                        });
                    }
                }
                if seen.insert(model.cell(&state)) {
                    let mut sequence = seq.clone();
                    sequence.push(a);
                    next.push((state, sequence));
                }
            }
        }
        new_per_level.push(next.len());
        frontier = next;
    }
    Outcome {
        counterexamples: found,
        transitions,
        states: seen.len(),
        new_per_level,
        refused,
        depth: reached,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk on the integer grid, one unit step per action (N, E, S, W). Property 0 is
    /// violated on entering `target`; property 1 never.
    struct Grid {
        target: (i32, i32),
    }

    impl Model for Grid {
        type State = (i32, i32);
        type Action = (i32, i32);
        type Cell = (i32, i32);
        fn properties(&self) -> usize {
            2
        }
        fn actions(&self, _: &(i32, i32)) -> Vec<(i32, i32)> {
            vec![(0, 1), (1, 0), (0, -1), (-1, 0)]
        }
        fn apply(&self, s: &(i32, i32), a: (i32, i32)) -> Option<((i32, i32), u64)> {
            let n = (s.0 + a.0, s.1 + a.1);
            Some((n, u64::from(n == self.target)))
        }
        fn cell(&self, s: &(i32, i32)) -> (i32, i32) {
            *s
        }
    }

    #[test]
    fn the_counterexample_is_a_shortest_path_of_manhattan_length() {
        let g = Grid { target: (3, -2) };
        let o = search(&g, (0, 0), 8);
        let c = o.counterexamples[0].as_ref().expect("reachable in 5");
        assert_eq!(c.sequence.len(), 5, "|3| + |−2|");
        let end = c.sequence.iter().fold((0, 0), |p, a| (p.0 + a.0, p.1 + a.1));
        assert_eq!(end, (3, -2));
        assert_eq!(o.counterexamples[1], None, "a property never violated holds");
        // the cells within Manhattan distance d of the origin: 2d² + 2d + 1
        assert_eq!(o.states, 2 * 8 * 8 + 2 * 8 + 1);
        // the ring at distance k has 4k cells
        assert_eq!(
            o.new_per_level,
            (0..=8)
                .map(|k| if k == 0 { 1 } else { 4 * k })
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_target_beyond_the_depth_is_not_found_and_the_first_shortest_is_kept() {
        let g = Grid { target: (3, -2) };
        assert_eq!(search(&g, (0, 0), 4).counterexamples[0], None);
        let c = search(&g, (0, 0), 5).counterexamples[0].clone().unwrap();
        assert_eq!(c.sequence.len(), 5);
        // a path that visits no cell twice (a shortest path never does)
        let mut p = (0, 0);
        let mut cells = vec![p];
        for a in &c.sequence {
            p = (p.0 + a.0, p.1 + a.1);
            assert!(!cells.contains(&p));
            cells.push(p);
        }
    }
}
