//! The extrinsic graph: named frames joined by rigid transforms (a tf tree, or any graph).

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use nalgebra::{Isometry3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::CalibError;

/// One rigid transform of the graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// Parent frame.
    pub parent: String,
    /// Child frame.
    pub child: String,
    /// Pose of the child in the parent: x_parent = child_in_parent * x_child.
    pub child_in_parent: Isometry3<f64>,
}

/// Named frames joined by rigid transforms; answers "pose of frame A in frame B" through any
/// path.
///
/// At most one edge joins two frames: inserting a second one between the same two frames
/// (in either direction) replaces the first, in its place in the insertion order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExtrinsicGraph {
    edges: Vec<Edge>,
}

/// One step of a path: the edge index and whether it is walked parent -> child.
type Step = (usize, bool);

impl ExtrinsicGraph {
    /// An empty graph.
    pub fn new() -> Self {
        ExtrinsicGraph::default()
    }

    /// Adds "pose of child in parent". A second edge between the same two frames (either
    /// direction) replaces the first, keeping its place in [`ExtrinsicGraph::edges`]. A
    /// transform from a frame to itself or with a non-finite component is ignored; use
    /// [`ExtrinsicGraph::try_insert`] to be told.
    pub fn insert(&mut self, parent: &str, child: &str, child_in_parent: Isometry3<f64>) {
        // Ignoring is the documented behaviour of this infallible form.
        let _ = self.try_insert(parent, child, child_in_parent);
    }

    /// As [`ExtrinsicGraph::insert`], but refuses self transforms and non-finite poses. The
    /// rotation is renormalised to unit length.
    pub fn try_insert(
        &mut self,
        parent: &str,
        child: &str,
        child_in_parent: Isometry3<f64>,
    ) -> Result<(), CalibError> {
        if parent == child {
            return Err(CalibError::SelfEdge {
                frame: parent.to_owned(),
            });
        }
        // Quaternions built unchecked (or from float32 messages) drift off the unit sphere,
        // and every inverse below assumes unit length.
        let mut child_in_parent = child_in_parent;
        child_in_parent.rotation =
            UnitQuaternion::new_normalize(child_in_parent.rotation.into_inner());
        let t = &child_in_parent.translation.vector;
        let q = &child_in_parent.rotation.coords;
        if !t.iter().chain(q.iter()).all(|v| v.is_finite()) {
            return Err(CalibError::NonFinitePose {
                parent: parent.to_owned(),
                child: child.to_owned(),
            });
        }
        let edge = Edge {
            parent: parent.to_owned(),
            child: child.to_owned(),
            child_in_parent,
        };
        let same_pair = |e: &Edge| {
            (e.parent == parent && e.child == child) || (e.parent == child && e.child == parent)
        };
        match self.edges.iter().position(same_pair) {
            Some(i) => self.edges[i] = edge,
            None => self.edges.push(edge),
        }
        Ok(())
    }

    /// Every frame that is in some edge, sorted.
    pub fn frames(&self) -> Vec<String> {
        self.frame_set().into_iter().map(str::to_owned).collect()
    }

    /// Whether `frame` is in some edge.
    pub fn contains(&self, frame: &str) -> bool {
        self.edges
            .iter()
            .any(|e| e.parent == frame || e.child == frame)
    }

    /// Edges in insertion order.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Pose of `frame` expressed in `reference` (x_reference = T * x_frame), composing edges
    /// either way along the shortest path. Ties between equally short paths are broken by a
    /// breadth-first search from `reference` that visits neighbours in name order: the path
    /// found first wins, whatever order the edges were inserted in.
    pub fn pose(&self, frame: &str, reference: &str) -> Result<Isometry3<f64>, CalibError> {
        for f in [frame, reference] {
            if !self.contains(f) {
                return Err(CalibError::UnknownFrame {
                    frame: f.to_owned(),
                    known: self.frames(),
                });
            }
        }
        let steps = self
            .path(reference, frame)
            .ok_or_else(|| CalibError::NoLink {
                from: frame.to_owned(),
                to: reference.to_owned(),
                from_group: self.component(frame),
                to_group: self.component(reference),
            })?;
        Ok(steps
            .iter()
            .fold(Isometry3::identity(), |acc, &(i, forward)| {
                let t = self.edges[i].child_in_parent;
                acc * if forward { t } else { t.inverse() }
            }))
    }

    /// Every frame connected to `frame` (itself included), sorted.
    pub fn component(&self, frame: &str) -> Vec<String> {
        let adjacency = self.adjacency();
        let mut seen = BTreeSet::from([frame]);
        let mut queue = VecDeque::from([frame]);
        while let Some(f) = queue.pop_front() {
            for &(next, _) in adjacency.get(f).into_iter().flatten() {
                if seen.insert(next) {
                    queue.push_back(next);
                }
            }
        }
        seen.into_iter().map(str::to_owned).collect()
    }

    fn frame_set(&self) -> BTreeSet<&str> {
        self.edges
            .iter()
            .flat_map(|e| [e.parent.as_str(), e.child.as_str()])
            .collect()
    }

    /// Neighbours of each frame, sorted by name, with the step that reaches them.
    fn adjacency(&self) -> BTreeMap<&str, Vec<(&str, Step)>> {
        let mut adjacency: BTreeMap<&str, Vec<(&str, Step)>> = BTreeMap::new();
        for (i, e) in self.edges.iter().enumerate() {
            adjacency
                .entry(e.parent.as_str())
                .or_default()
                .push((e.child.as_str(), (i, true)));
            adjacency
                .entry(e.child.as_str())
                .or_default()
                .push((e.parent.as_str(), (i, false)));
        }
        for neighbours in adjacency.values_mut() {
            neighbours.sort_by(|a, b| a.0.cmp(b.0));
        }
        adjacency
    }

    /// Steps from `start` to `goal` along a shortest path; None if there is none.
    fn path(&self, start: &str, goal: &str) -> Option<Vec<Step>> {
        let adjacency = self.adjacency();
        let mut came_from: BTreeMap<&str, (&str, Step)> = BTreeMap::new();
        let mut seen = BTreeSet::from([start]);
        let mut queue = VecDeque::from([start]);
        while let Some(f) = queue.pop_front() {
            if f == goal {
                break;
            }
            for &(next, step) in adjacency.get(f).into_iter().flatten() {
                if seen.insert(next) {
                    came_from.insert(next, (f, step));
                    queue.push_back(next);
                }
            }
        }
        if !seen.contains(goal) {
            return None;
        }
        let mut steps = Vec::new();
        let mut at = goal;
        while at != start {
            let (previous, step) = came_from.get(at)?;
            steps.push(*step);
            at = previous;
        }
        steps.reverse();
        Some(steps)
    }
}
