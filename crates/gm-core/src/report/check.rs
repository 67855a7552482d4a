//! `gm check`: a scene validated, its lattice sized per state and against
//! the budgets, near misses between states, and whether the start and goal
//! touch anything.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::number;
use crate::contact::{Axis, Coordinate, Coords};
use crate::error::{Error, Result};
use crate::lattice::{LatticeSize, bytes};
use crate::math::Real;
use crate::render::{Extra, RenderSettings};
use crate::scene::Scene;

/// What `gm check` reports about a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct CheckReport {
    /// The scene file as the user named it (or `scene` without one).
    pub file: String,
    /// The object.
    pub object: ObjectSummary,
    /// The fingers and the boundary cells they are placed on.
    pub fingers: FingerSummary,
    /// Finger placements per lattice point: C^N.
    pub placements: u64,
    /// Every contact state of the scene, in its order.
    pub states: Vec<CheckState>,
    /// Candidates of every state (saturating at 2^64 − 1).
    pub candidates: u64,
    /// With generated states: the ones planning elaborates first.
    pub contact_states: Option<Elaboration>,
    /// The candidates the budget applies to: those of the elaborated states
    /// when states are generated, else `candidates`.
    pub planned_candidates: u64,
    /// `planner.max_candidates`.
    pub max_candidates: u64,
    /// Pairs of states that nearly meet but share no configuration.
    pub near_misses: Vec<NearMissReport>,
    /// The memory bound of the planned lattice; `None` when the lattice is
    /// over `planner.max_candidates` (or the bound refused it).
    pub memory: Option<CheckMemory>,
    /// With generated states: the start or goal pose that touches nothing
    /// (`gm check` then exits 3 or 4, as `gm plan` does).
    pub invalid: Option<InvalidEndpoint>,
    /// Files written along the way (`gm check --svg`), printed before the
    /// memory line.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wrote: Vec<String>,
}

/// The object's size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSummary {
    /// Vertices of its outline.
    pub vertices: usize,
    /// Perimeter (scene length units).
    pub perimeter: Real,
    /// Weight W.
    pub weight: Real,
}

/// The fingers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FingerSummary {
    /// N.
    pub count: usize,
    /// Disk radius.
    pub radius: Real,
    /// Boundary cells C a finger can be placed at.
    pub cells: u64,
}

/// One state's lattice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckState {
    /// The state's name.
    pub name: String,
    /// Degrees of freedom of the contact state.
    pub dof: usize,
    /// Coordinates sampled on the lattice.
    pub sampled: usize,
    /// θ (degrees).
    pub theta: AxisReport,
    /// The slide coordinate.
    pub slide: AxisReport,
    /// Lattice points.
    pub lattice_points: usize,
    /// Lattice points × finger placements.
    pub candidates: u64,
}

/// How one coordinate of a state is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AxisReport {
    /// Sampled on a range written in the scene.
    Range {
        /// Values.
        count: usize,
        /// First value.
        from: Real,
        /// Last value.
        to: Real,
    },
    /// Generated: the multiples of `step` from `from` to `to`, with the
    /// states' meeting points.
    Sampled {
        /// Values on the lattice.
        values: usize,
        /// Least value.
        from: Real,
        /// Greatest value.
        to: Real,
        /// Grid step.
        step: Real,
    },
    /// Held at one value.
    Fixed {
        /// The value.
        value: Real,
    },
    /// Fixed by the contacts.
    Determined {
        /// The value.
        value: Real,
    },
    /// Determined by the contacts through the other coordinate.
    Unused,
}

/// The states planning elaborates first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Elaboration {
    /// States generated from the geometry.
    pub generated: usize,
    /// `planner.contact_paths`.
    pub k: usize,
    /// The states on the k shortest paths of the contact-state graph.
    pub elaborated: Vec<String>,
    /// Their candidates.
    pub candidates: u64,
}

/// Two states that nearly meet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearMissReport {
    /// One state.
    pub a: String,
    /// The other.
    pub b: String,
    /// The closest pose of `a`: x, y, θ (degrees).
    pub pose_a: [Real; 3],
    /// That pose of `b`.
    pub pose_b: [Real; 3],
    /// Their distance (position plus size × angle).
    pub distance: Real,
    /// The matching tolerance they are over.
    pub tolerance: Real,
}

/// The memory bound of the planned lattice (bytes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckMemory {
    /// At most this while the nodes are sampled.
    pub sampling_bytes: u64,
    /// At most this per valid node for the graph and the search.
    pub graph_bytes_per_node: u64,
    /// Both, if every candidate were valid; `None` past 2^64.
    pub worst_case_bytes: Option<u64>,
    /// `planner.max_memory`.
    pub max_memory: u64,
}

/// A start or goal pose in no generated state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InvalidEndpoint {
    /// `start` or `goal`.
    pub endpoint: String,
    /// Why (what it penetrates or how far it is from touching).
    pub reason: String,
}

impl CheckReport {
    /// Checks `scene`, named `file` in the text. Over the memory budget this
    /// is the budget's error (`gm check` prints [`CheckReport::partial`]'s
    /// report first).
    pub fn of(scene: &Scene, file: &str) -> Result<Self> {
        match Self::partial(scene, file) {
            (report, None) => Ok(report),
            (_, Some(e)) => Err(e),
        }
    }

    /// [`CheckReport::of`] with what was found before the memory budget
    /// refused the lattice: the report, without its `memory` and `invalid`,
    /// and the error.
    pub fn partial(scene: &Scene, file: &str) -> (Self, Option<Error>) {
        let world = scene.world();
        let (object, fingers) = (world.object(), world.fingers());
        let size = LatticeSize::of(world, scene.states());
        let placements = size.cells.saturating_pow(fingers.count() as u32);
        let mut candidates = 0u64;
        let states = scene
            .states()
            .iter()
            .map(|st| {
                let axis = |axis: Axis| match st.coordinate(axis) {
                    Coordinate::Range(r) => AxisReport::Range {
                        count: r.count,
                        from: r.from,
                        to: r.value(r.count - 1),
                    },
                    Coordinate::Sampled { from, to, step } => AxisReport::Sampled {
                        values: st.lattice_values(axis),
                        from: *from,
                        to: *to,
                        step: *step,
                    },
                    Coordinate::Fixed(v) => AxisReport::Fixed { value: *v },
                    Coordinate::Determined(v) => AxisReport::Determined { value: *v },
                    Coordinate::Unused => AxisReport::Unused,
                };
                let c = (st.lattice_size() as u64).saturating_mul(placements);
                candidates = candidates.saturating_add(c);
                CheckState {
                    name: st.name().to_string(),
                    dof: st.degrees_of_freedom(),
                    sampled: st.axes().len(),
                    theta: axis(Axis::Theta),
                    slide: axis(Axis::Slide),
                    lattice_points: st.lattice_size(),
                    candidates: c,
                }
            })
            .collect();
        // Generated states: planning elaborates the states on the k shortest
        // paths of the contact-state graph first, so the budget applies to them.
        let first = scene.contact_graph().map(|graph| {
            let k = scene.planner().generation.contact_paths;
            let (keep, _, _) = graph.elaborated(k);
            let sub = scene.with_states(&keep);
            let candidates = LatticeSize::of(sub.world(), sub.states())
                .candidates
                .unwrap_or(u64::MAX);
            let elaboration = Elaboration {
                generated: scene.states().len(),
                k,
                elaborated: sub.states().iter().map(|s| s.name().to_string()).collect(),
                candidates,
            };
            (sub, elaboration)
        });
        let (budget_scene, planned_candidates) = match &first {
            Some((sub, e)) => (sub, e.candidates),
            None => (scene, candidates),
        };
        let all = scene.states();
        let near_misses = crate::mfg::pose_index::near_misses(world, all)
            .into_iter()
            .map(|m| NearMissReport {
                a: all[m.a].name().to_string(),
                b: all[m.b].name().to_string(),
                pose_a: m.pose_a.to_array(),
                pose_b: m.pose_b.to_array(),
                distance: m.distance,
                tolerance: crate::mfg::POSE_TOLERANCE * scene.length_scale(),
            })
            .collect();
        let max_candidates = scene.planner().max_candidates;
        let mut report = CheckReport {
            file: file.to_string(),
            object: ObjectSummary {
                vertices: object.vertices().len(),
                perimeter: object.perimeter(),
                weight: object.weight(),
            },
            fingers: FingerSummary {
                count: fingers.count(),
                radius: fingers.radius(),
                cells: size.cells,
            },
            placements,
            states,
            candidates,
            contact_states: first.as_ref().map(|(_, e)| e.clone()),
            planned_candidates,
            max_candidates,
            near_misses,
            memory: None,
            invalid: None,
            wrote: Vec::new(),
        };
        // A lattice over max_candidates is warned of; over the memory
        // budget, the error follows what was found.
        if planned_candidates <= max_candidates {
            match crate::planner::budget(budget_scene) {
                Ok(budget) => {
                    report.memory = Some(CheckMemory {
                        sampling_bytes: budget.sampling_bytes,
                        graph_bytes_per_node: budget.graph_bytes_per_node,
                        worst_case_bytes: budget.worst_case_bytes(),
                        max_memory: scene.planner().max_memory,
                    })
                }
                Err(e) => return (report, Some(e)),
            }
        }
        // As `gm plan` does: a start or goal in no generated state.
        if let Some(graph) = scene.contact_graph() {
            report.invalid = [
                (&graph.start, scene.start(), "start"),
                (&graph.goal, scene.goal(), "goal"),
            ]
            .into_iter()
            .find(|(list, _, _)| list.is_empty())
            .map(|(_, pose, which)| InvalidEndpoint {
                endpoint: which.to_string(),
                reason: crate::planner::untouched_reason(scene, pose, which),
            });
        }
        (report, None)
    }

    /// Whether the planned lattice is over `planner.max_candidates`, so that
    /// the eager graph will refuse it (the lazy one measures what it
    /// evaluates against the budget).
    pub fn over_candidates(&self) -> bool {
        self.planned_candidates > self.max_candidates
    }
}

impl CheckReport {
    /// The scene drawn as `gm check --svg` draws it: the environment, the
    /// start and goal poses (dashed), each state's object outline at the ends
    /// of its coordinate ranges, and the lattice's size in the legend.
    pub fn scene_svg(&self, scene: &Scene, settings: &RenderSettings) -> String {
        let mut notes = vec![format!(
            "{} states · {} candidates · start and goal dashed, each state's outline at the ends of its coordinate ranges",
            scene.states().len(),
            self.planned_candidates
        )];
        if self.over_candidates() {
            notes.push(format!(
                "over the budget planner.max_candidates = {}: `gm plan --graph eager` will refuse it",
                self.max_candidates
            ));
        }
        crate::render::scene_svg(scene.spec(), &range_ends(scene), notes, settings)
    }
}

/// Each state's object pose at the ends of its coordinate ranges (every
/// combination of first and last lattice value), labelled with the values.
fn range_ends(scene: &Scene) -> Vec<Extra> {
    let mut out = Vec::new();
    for st in scene.states() {
        let ends = |c: &Coordinate| -> Vec<Option<Real>> {
            match c.span() {
                Some((lo, hi)) if c.is_sampled() => vec![Some(lo), Some(hi)],
                Some((v, _)) => vec![Some(v)],
                None => vec![None],
            }
        };
        for theta in ends(st.coordinate(Axis::Theta)) {
            for slide in ends(st.coordinate(Axis::Slide)) {
                let Some(theta) = theta else { continue };
                let coords = Coords { theta, slide };
                let Some(pose) = st.pose(scene.world().object(), &coords) else {
                    continue;
                };
                let mut label = vec![st.name().to_string()];
                for axis in st.axes() {
                    label.push(format!("{} {}", axis.name(), coords.get(axis)));
                }
                out.push(Extra {
                    name: label.join(" "),
                    state: st.name().to_string(),
                    pose: pose.to_array(),
                    emphasis: false,
                });
            }
        }
    }
    out
}

impl AxisReport {
    /// The coordinate in words, as `gm check` prints it.
    fn text(&self, name: &str) -> String {
        match self {
            AxisReport::Range { count, from, to } => {
                format!(
                    "{name} {count} values from {} to {}",
                    number(*from),
                    number(*to)
                )
            }
            AxisReport::Sampled {
                values,
                from,
                to,
                step,
            } => format!(
                "{name} {values} values from {} to {} (grid step {}, with the states' meeting points)",
                number(*from),
                number(*to),
                number(*step)
            ),
            AxisReport::Fixed { value } => format!("{name} fixed at {}", number(*value)),
            AxisReport::Determined { value } => {
                format!("{name} = {} (fixed by the contacts)", number(*value))
            }
            AxisReport::Unused => format!("{name} determined by the contacts"),
        }
    }
}

impl fmt::Display for CheckReport {
    /// The text of `gm check`, one line per item, each ending in a newline.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}: ok", self.file)?;
        writeln!(
            f,
            "object: {} vertices, perimeter {}, weight {}; {} finger(s) of radius {}, {} boundary cells",
            self.object.vertices,
            number(self.object.perimeter),
            number(self.object.weight),
            self.fingers.count,
            number(self.fingers.radius),
            self.fingers.cells
        )?;
        for st in &self.states {
            writeln!(
                f,
                "state {}: {} DOF of the contact state, {} sampled on the lattice ({}; {}), {} lattice points x {} finger placements = {} candidates",
                st.name,
                st.dof,
                st.sampled,
                st.theta.text(Axis::Theta.name()),
                st.slide.text(Axis::Slide.name()),
                st.lattice_points,
                self.placements,
                st.candidates
            )?;
        }
        writeln!(f, "total: {} candidates", self.candidates)?;
        if let Some(e) = &self.contact_states {
            writeln!(
                f,
                "contact states: {} generated from the geometry; planning elaborates first the {} on the {} shortest paths of the contact-state graph ({} candidates): {}",
                e.generated,
                e.elaborated.len(),
                e.k,
                e.candidates,
                e.elaborated.join(", ")
            )?;
        }
        if self.over_candidates() {
            writeln!(
                f,
                "warning: the lattice has {} candidates, more than planner.max_candidates = {}: `gm plan --graph eager` will refuse it; the lazy search (the default) stops once it has evaluated {} finger sets in an attempt",
                self.planned_candidates, self.max_candidates, self.max_candidates
            )?;
        }
        for m in &self.near_misses {
            let [ax, ay, at] = m.pose_a;
            let [bx, by, bt] = m.pose_b;
            writeln!(
                f,
                "warning: states `{}` and `{}` nearly meet but share no configuration: [{ax}, {ay}, {at}] and [{bx}, {by}, {bt}] are {:.3e} apart, over the matching tolerance {:.3e}; align their lattices (more decimals) for a transition there",
                m.a, m.b, m.distance, m.tolerance
            )?;
        }
        for path in &self.wrote {
            writeln!(f, "wrote {path}")?;
        }
        if let Some(m) = &self.memory {
            writeln!(
                f,
                "memory: at most {} to sample the nodes; the graph adds at most {} bytes per valid node ({} if every candidate were valid); budget {}",
                bytes(m.sampling_bytes),
                m.graph_bytes_per_node,
                crate::lattice::bytes_or_more(m.worst_case_bytes),
                bytes(m.max_memory)
            )?;
        }
        if let Some(i) = &self.invalid {
            writeln!(f, "invalid {}: {}", i.endpoint, i.reason)?;
        }
        Ok(())
    }
}
