//! `gm states`: the contact states of a scene before planning.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::{list_or_none, number, points_text, span_text};
use crate::contact::Axis;
use crate::math::Real;
use crate::plan::ContactStates;
use crate::scene::Scene;

/// What `gm states` reports: the generated contact-state graph, or the
/// states written by hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum StatesReport {
    /// `[[state]]` tables: no contact-state graph.
    HandWritten {
        /// The scene file as the user named it.
        file: String,
        /// Each state.
        states: Vec<HandState>,
    },
    /// States generated from the geometry.
    Generated {
        /// The scene file as the user named it.
        file: String,
        /// The start pose: x, y, θ (degrees).
        start: [Real; 3],
        /// The goal pose.
        goal: [Real; 3],
        /// The graph, as a plan's `contact_states` holds it (no attempts
        /// yet; the states on the k shortest paths marked elaborated).
        graph: ContactStates,
        /// Files written along the way (`gm states --svg`), printed last.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        wrote: Vec<String>,
    },
}

/// A state written by hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandState {
    /// Its name.
    pub name: String,
    /// Degrees of freedom of the contact state.
    pub dof: usize,
    /// Its contacts in words (`v1 on floor`).
    pub contacts: Vec<String>,
    /// The span of each coordinate that has one (`theta`, `slide`).
    pub coordinates: BTreeMap<String, [Real; 2]>,
    /// Lattice points.
    pub lattice_points: usize,
}

impl StatesReport {
    /// The report of `scene`, named `file` in the text.
    pub fn of(scene: &Scene, file: &str) -> Self {
        let file = file.to_string();
        match ContactStates::of(scene) {
            Some(graph) => StatesReport::Generated {
                file,
                start: scene.start().to_array(),
                goal: scene.goal().to_array(),
                graph,
                wrote: Vec::new(),
            },
            None => StatesReport::HandWritten {
                file,
                states: scene
                    .states()
                    .iter()
                    .map(|st| HandState {
                        name: st.name().to_string(),
                        dof: st.degrees_of_freedom(),
                        contacts: (0..st.contacts().len())
                            .map(|c| st.contact_label(scene.world(), c))
                            .collect(),
                        coordinates: [Axis::Theta, Axis::Slide]
                            .into_iter()
                            .filter_map(|a| {
                                let (lo, hi) = st.coordinate(a).span()?;
                                Some((a.name().to_string(), [lo, hi]))
                            })
                            .collect(),
                        lattice_points: st.lattice_size(),
                    })
                    .collect(),
            },
        }
    }

    /// The contact-state graph, when the states are generated.
    pub fn graph(&self) -> Option<&ContactStates> {
        match self {
            StatesReport::Generated { graph, .. } => Some(graph),
            StatesReport::HandWritten { .. } => None,
        }
    }
}

/// The spans of `coordinates` in θ, slide order.
fn spans(coordinates: &BTreeMap<String, [Real; 2]>) -> String {
    let spans: Vec<String> = [Axis::Theta, Axis::Slide]
        .into_iter()
        .filter_map(|a| Some(span_text(a.name(), *coordinates.get(a.name())?)))
        .collect();
    spans.join(", ")
}

impl fmt::Display for StatesReport {
    /// The text of `gm states`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StatesReport::HandWritten { file, states } => {
                writeln!(
                    f,
                    "{file}: the states are written by hand ({} [[state]] table{}), so there is no contact-state graph: `gm plan` elaborates every state",
                    states.len(),
                    if states.len() == 1 { "" } else { "s" }
                )?;
                for st in states {
                    writeln!(
                        f,
                        "state {}: {} DOF; {}; {}; {}",
                        st.name,
                        st.dof,
                        st.contacts.join(", "),
                        spans(&st.coordinates),
                        points_text(st.lattice_points)
                    )?;
                }
                Ok(())
            }
            StatesReport::Generated {
                file,
                start,
                goal,
                graph,
                wrote,
            } => {
                let count = |d: usize| graph.states.iter().filter(|s| s.dof == d).count();
                let elaborated: Vec<&str> = graph
                    .states
                    .iter()
                    .filter(|s| s.elaborated)
                    .map(|s| s.name.as_str())
                    .collect();
                writeln!(
                    f,
                    "{file}: {} contact states generated ({} with 2 DOF, {} with 1 DOF, {} with 0 DOF), {} edges",
                    graph.states.len(),
                    count(2),
                    count(1),
                    count(0),
                    graph.edges.len()
                )?;
                let pose =
                    |[x, y, t]: [Real; 3]| format!("[{}, {}, {}]", number(x), number(y), number(t));
                writeln!(f, "start {}: {}", pose(*start), list_or_none(&graph.start))?;
                writeln!(f, "goal {}: {}", pose(*goal), list_or_none(&graph.goal))?;
                writeln!(
                    f,
                    "paths: the {} shortest by rough cost (planner.contact_paths = {}; {} found)",
                    graph.k,
                    graph.k,
                    graph.paths.len()
                )?;
                for (i, p) in graph.paths.iter().enumerate() {
                    writeln!(
                        f,
                        "  {}. {}  (cost {})",
                        i + 1,
                        p.states.join(" > "),
                        number(p.cost)
                    )?;
                }
                writeln!(
                    f,
                    "elaborated: {} of {} states: {}",
                    elaborated.len(),
                    graph.states.len(),
                    if elaborated.is_empty() {
                        "none".to_string()
                    } else {
                        elaborated.join(", ")
                    }
                )?;
                writeln!(f, "states (* elaborated):")?;
                for st in &graph.states {
                    writeln!(
                        f,
                        "{} {}: {} DOF; {}; {}; {}",
                        if st.elaborated { "*" } else { " " },
                        st.name,
                        st.dof,
                        st.contacts.join(", "),
                        spans(&st.coordinates),
                        points_text(st.lattice_points)
                    )?;
                }
                writeln!(f, "edges (rough cost, shared lattice points):")?;
                for e in &graph.edges {
                    writeln!(
                        f,
                        "  {} -- {}: cost {}, {} shared",
                        e.a,
                        e.b,
                        number(e.cost),
                        e.shared
                    )?;
                }
                for path in wrote {
                    writeln!(f, "wrote {path}")?;
                }
                Ok(())
            }
        }
    }
}
