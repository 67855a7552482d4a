//! Whole turns counted: a plan ends at the goal orientation as written.
//!
//! The graphs know orientations modulo 360°: a state holds θ in its lattice
//! (generated states within [-180°, 180°]), and two states join where their
//! poses agree up to whole turns. A plan carries θ continuously
//! ([`crate::math::carry_turn`]): from the start as written, each arc turns
//! the object by the shorter turn between its ends' lattice orientations. A
//! goal written as θ = 270 from a start at 0 therefore asks for three
//! quarter turns counter-clockwise, not one clockwise, although both end in
//! the same orientation.
//!
//! [`Turns`] lifts a graph so that a node is also the number of whole turns
//! by which the carried θ differs from its lattice θ. Displacement arcs keep
//! the count (a state's lattice never wraps); a transition between states
//! that write one orientation 360° apart (180 and -180) changes it. The start
//! nodes take the turns of the start as written, and a goal node counts only
//! at the turns of the goal as written. Arc costs and the A* bound are the
//! graph's own: a bound that ignores turns is still a lower bound, and
//! consistent, because every copy of a node has the same arcs and costs.
//!
//! **The window.** The lifted graph would be infinite where the object can
//! turn round and round, so only copies whose carried θ lies within one
//! whole turn beyond the start and the goal as written are kept:
//! [min(start, goal) - 360°, max(start, goal) + 360°]. The search is exact
//! over the plans that stay in that window; a plan that leaves it turns the
//! object a whole turn more than the task spans and back.
//!
//! **A budget.** The window holds a copy of the graph per whole turn it
//! spans, so at most [`MAX_EXTRA_TURNS`] turns beyond the least plan's are
//! searched; a goal that asks for more gets `no_path` naming the limit and
//! the θ at which the least plan reaches the goal orientation.
//!
//! **When it runs.** The planner searches the graph itself first: the least
//! plan up to whole turns costs no more than the least with the turns
//! prescribed, so when it already ends at the goal as written it is the
//! answer. Only otherwise is the lifted graph searched
//! ([`crate::planner`]), on the same graph: what it evaluated stays (nodes,
//! holds, travel), but the lazy graph drops a node's arc tests once it has
//! handed out the arcs, so a node that the first search expanded is tested
//! again once in the second. Its copies at other turns reuse that list.

use std::collections::HashMap;

use crate::error::Result;
use crate::math::{Real, carry_turn, whole_turns};
use crate::mfg::{Expand, Id, Successor};

/// The most whole turns beyond those of the least plan up to whole turns
/// that the lifted search looks for (see the [module docs](self)).
pub const MAX_EXTRA_TURNS: i64 = 4;

/// The lattice orientation (degrees) of a node or hub of the inner graph.
pub type LatticeTheta<'a> = &'a dyn Fn(&Id) -> Real;

/// The lifted nodes: each a copy of an inner node at some whole turns.
#[derive(Default)]
struct Copies {
    /// Lifted handle → (inner handle, turns).
    handles: Vec<(u32, i16)>,
    index: HashMap<(u32, i16), u32>,
    /// Lattice θ of the inner handles seen so far (NaN where not yet seen).
    thetas: Vec<Real>,
}

impl Copies {
    /// The handle of inner node `inner` (lattice θ `theta`) at `turns`.
    fn handle(&mut self, inner: u32, turns: i16, theta: Real) -> u32 {
        let i = inner as usize;
        if self.thetas.len() <= i {
            self.thetas.resize(i + 1, Real::NAN);
        }
        self.thetas[i] = theta;
        *self.index.entry((inner, turns)).or_insert_with(|| {
            self.handles.push((inner, turns));
            (self.handles.len() - 1) as u32
        })
    }

    /// Whether every copy of inner node `v` within `window` is `settled`.
    fn all_settled(&self, v: u32, window: (Real, Real), settled: &dyn Fn(u32) -> bool) -> bool {
        let Some(&t) = self.thetas.get(v as usize) else {
            return false;
        };
        if t.is_nan() {
            return false;
        }
        turns_in(window, t).all(|k| {
            i16::try_from(k)
                .ok()
                .and_then(|k| self.index.get(&(v, k)))
                .is_some_and(|&h| settled(h))
        })
    }
}

/// A graph lifted by whole turns (see the [module docs](self)).
pub struct Turns<'g, 'a> {
    inner: &'g mut dyn Expand,
    theta: LatticeTheta<'a>,
    goal: Real,
    window: (Real, Real),
    /// The lifted nodes handed out so far.
    copies: Copies,
    /// Each inner node's arcs as its first copy's expansion gave them, for
    /// its other copies: the lazy graph drops a node's tests once used.
    lists: HashMap<u32, Vec<Successor>>,
}

impl<'g, 'a> Turns<'g, 'a> {
    /// `inner` lifted, with θ carried from `start` (degrees, as written) to
    /// `goal`; also the lifted handles of the inner start nodes `starts`.
    pub fn new(
        inner: &'g mut dyn Expand,
        theta: LatticeTheta<'a>,
        starts: &[u32],
        start: Real,
        goal: Real,
    ) -> (Self, Vec<u32>) {
        let mut lifted = Self {
            inner,
            theta,
            goal,
            window: (start.min(goal) - 360.0, start.max(goal) + 360.0),
            copies: Copies::default(),
            lists: HashMap::new(),
        };
        let starts = starts
            .iter()
            .filter_map(|&s| {
                let t = (lifted.theta)(&lifted.inner.id(s));
                let turns = i16::try_from(whole_turns(start, t)).ok()?;
                Some(lifted.copies.handle(s, turns, t))
            })
            .collect();
        (lifted, starts)
    }

    /// The inner handle of lifted handle `n`.
    pub fn inner_handle(&self, n: u32) -> u32 {
        self.copies.handles[n as usize].0
    }

    /// The inner nodes of `batch`, each once, first appearance first.
    fn inner_batch(&self, batch: &[u32]) -> Vec<u32> {
        let mut inner: Vec<u32> = Vec::with_capacity(batch.len());
        let mut seen = std::collections::HashSet::new();
        for &n in batch {
            let i = self.copies.handles[n as usize].0;
            if seen.insert(i) {
                inner.push(i);
            }
        }
        inner
    }
}

/// Slack on the window's ends (degrees), for lattice θ computed from
/// geometry.
const SLACK: Real = 1e-9;

/// The whole turns at which a node of lattice orientation `theta` lies in
/// `window`: the one test of the window, for the arcs kept and for what
/// counts as settled.
fn turns_in(window: (Real, Real), theta: Real) -> std::ops::RangeInclusive<i64> {
    let lo = ((window.0 - SLACK - theta) / 360.0).ceil() as i64;
    let hi = ((window.1 + SLACK - theta) / 360.0).floor() as i64;
    lo..=hi
}

impl Expand for Turns<'_, '_> {
    fn len(&self) -> usize {
        self.copies.handles.len()
    }

    fn id(&self, n: u32) -> Id {
        let (i, turns) = self.copies.handles[n as usize];
        Id {
            turns,
            ..self.inner.id(i)
        }
    }

    fn is_goal(&self, n: u32) -> bool {
        let (i, turns) = self.copies.handles[n as usize];
        self.inner.is_goal(i)
            && whole_turns(self.goal, self.copies.thetas[i as usize]) == i64::from(turns)
    }

    fn prefetch(&mut self, upcoming: &[u32], settled: &dyn Fn(u32) -> bool) -> Result<()> {
        let mut inner = self.inner_batch(upcoming);
        inner.retain(|i| !self.lists.contains_key(i));
        let (copies, window) = (&self.copies, self.window);
        self.inner
            .prefetch(&inner, &|v| copies.all_settled(v, window, settled))
    }

    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>> {
        // An inner node is expanded once; its other copies reuse its arcs.
        // An arc it hid led to a node whose every copy was settled, which
        // stays so.
        let fresh: Vec<u32> = self
            .inner_batch(batch)
            .into_iter()
            .filter(|i| !self.lists.contains_key(i))
            .collect();
        if !fresh.is_empty() {
            let lists = {
                let (copies, window) = (&self.copies, self.window);
                self.inner
                    .expand(&fresh, &|v| copies.all_settled(v, window, settled))?
            };
            self.lists.extend(fresh.into_iter().zip(lists));
        }
        let mut out = Vec::with_capacity(batch.len());
        for &n in batch {
            let (u, turns) = self.copies.handles[n as usize];
            let from = self.copies.thetas[u as usize];
            let carried = from + 360.0 * Real::from(turns);
            let list = &self.lists[&u];
            let mut succ = Vec::with_capacity(list.len());
            for s in list {
                let to = (self.theta)(&self.inner.id(s.to));
                let k = whole_turns(carry_turn(carried, from, to), to);
                if !turns_in(self.window, to).contains(&k) {
                    continue;
                }
                let Ok(k) = i16::try_from(k) else {
                    continue;
                };
                succ.push(Successor {
                    to: self.copies.handle(s.to, k, to),
                    ..*s
                });
            }
            out.push(succ);
        }
        Ok(out)
    }
}

/// The carried θ (degrees) at the end of `path`, from `start` as written:
/// the rule of [`crate::plan::carry_theta`] over the path's nodes.
pub fn end_theta(path: &[Id], theta: LatticeTheta, start: Real) -> Option<Real> {
    let first = theta(path.first()?);
    let mut carried = first + 360.0 * whole_turns(start, first) as Real;
    let mut lattice = first;
    for id in &path[1..] {
        let here = theta(id);
        carried = carry_turn(carried, lattice, here);
        lattice = here;
    }
    Some(carried)
}
