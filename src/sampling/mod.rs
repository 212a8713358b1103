//! Ball distributions as data: a small algebra that scenario files compose without code.
//!
//! [`Distribution`] is the RON vocabulary; [`Distribution::resolve`] checks it against the field,
//! the robot, the goal and the scenario's partitions and builds a [`BallSampler`]. Every draw
//! comes from a seeded ChaCha stream, every point lies inside the field's ball-sampling bounds,
//! and a distribution that cannot produce a point (an empty region, a region outside the field,
//! a difference that removes everything) is refused at load time rather than looping.

pub mod adaptive;
mod resolve;
mod sampler;

use std::num::NonZeroUsize;

use serde::{Deserialize, Serialize};

use crate::config::num::{Bounds, Finite, Positive, Share, XY};

pub use resolve::{MAX_FROZEN_POINTS, SamplingContext};
pub use sampler::{BallSampler, SampleError, normal_cdf};

/// How ball positions are drawn, in the field frame (metres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Distribution {
    /// Uniform over a region (clipped to the field's ball-sampling bounds).
    /// `Uniform(Rect(x_m: (-5.5, 5.5), y_m: (-4.0, 4.0)))`.
    Uniform(Region),
    /// A fixed list of points (the paper's P1..P8). `order: InOrder` (the default) gives them in
    /// the listed order, cycling; `Random` picks one uniformly at each draw.
    Points {
        /// The points; every one must lie inside the field.
        points: Vec<NamedPoint>,
        /// Order of the draws; default `InOrder`.
        #[serde(default)]
        order: PointOrder,
    },
    /// An axis-aligned gaussian truncated to the field: draws outside are redrawn. At least
    /// 1e-5 of its probability must lie inside the field.
    Gaussian {
        /// Mean `(x, y)`, metres.
        mean_m: XY,
        /// Standard deviations `(σx, σy)`, metres.
        std_m: (Positive, Positive),
    },
    /// A weighted mixture: each draw picks a component with probability weight / total.
    Mixture(Vec<Component>),
    /// Draws of `from` that fall inside `minus` are rejected and redrawn.
    Difference {
        /// The distribution to draw from.
        from: Box<Distribution>,
        /// The region to remove.
        minus: Region,
    },
    /// `n` points drawn once from `from` with their own `seed`, then given in the same order,
    /// cycling, on every use: every policy sees the same positions (the paper's seed-202608 set).
    Frozen {
        /// Number of points.
        n: NonZeroUsize,
        /// Seed of the one draw.
        seed: u64,
        /// The distribution the points are drawn from.
        from: Box<Distribution>,
    },
    /// Only in training, and only as the whole distribution: the cells of a partition drawn with
    /// weights that follow the training rollouts' outcomes ([`adaptive`]), then a point uniform
    /// in the cell drawn.
    Adaptive(adaptive::AdaptiveSpec),
    /// Only in a curriculum `Train` stage's `ball`: the cell a `Diagnose` stage chose, uniform,
    /// with `other_cells_share` of the draws taken uniformly from the partition's other cells (to
    /// limit forgetting; 0 restricts training to the chosen cell as the paper did).
    Chosen {
        /// Name of the `Diagnose` stage.
        diagnosis: String,
        /// Share of draws from the other cells, in [0, 1].
        other_cells_share: Share,
    },
}

/// A region of the field, to sample uniformly or to remove.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Region {
    /// The whole ball-sampling bounds of the field.
    Field,
    /// The rectangle `x_m × y_m`, metres.
    Rect {
        /// Extent on x.
        x_m: Bounds,
        /// Extent on y.
        y_m: Bounds,
    },
    /// A ring (or a disc, with an inner radius of 0), optionally cut to a sector, around an
    /// anchor. Bearings are degrees counter-clockwise from the anchor's forward direction.
    Ring {
        /// The centre.
        around: Anchor,
        /// Inner and outer radius, metres; the inner may be 0.
        radius_m: Bounds,
        /// Sector `(from, to)` in degrees, width at most 360; the whole ring when omitted.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        bearing_deg: Option<Bounds>,
    },
    /// The union of cells of a partition named in the scenario.
    Cells {
        /// Name of the partition.
        partition: String,
        /// Names of its cells.
        cells: Vec<String>,
    },
}

/// The centre of a ring and the direction its bearings count from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Anchor {
    /// The robot's start position; bearing 0 is the robot's start heading.
    Robot,
    /// The goal centre; bearing 0 points out of the goal mouth, into the field.
    Goal,
    /// A fixed point; bearing 0 is the field's +x axis.
    At {
        /// Metres on x.
        x_m: Finite,
        /// Metres on y.
        y_m: Finite,
    },
}

/// One component of a mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    /// Relative weight, greater than 0 (weights need not sum to 1).
    pub weight: Positive,
    /// The component's distribution.
    pub of: Distribution,
}

/// A fixed ball position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedPoint {
    /// Optional label (e.g. "P1"), used in evaluation tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Metres on x.
    pub x_m: Finite,
    /// Metres on y.
    pub y_m: Finite,
}

/// The order in which a `Points` distribution gives its points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PointOrder {
    /// In the listed order, cycling (round after round).
    #[default]
    InOrder,
    /// Uniformly at random at each draw.
    Random,
}

impl Distribution {
    /// The number of distinct positions when the distribution is a finite ordered set (`Points`
    /// in order or `Frozen`), which is what `Rounds` of an evaluation repeat.
    pub fn finite_set_len(&self) -> Option<usize> {
        match self {
            Distribution::Points {
                points,
                order: PointOrder::InOrder,
            } => Some(points.len()),
            Distribution::Frozen { n, .. } => Some(n.get()),
            _ => None,
        }
    }

    /// The `Chosen` references anywhere in this distribution.
    pub fn chosen_refs(&self) -> Vec<&str> {
        match self {
            Distribution::Chosen { diagnosis, .. } => vec![diagnosis.as_str()],
            Distribution::Mixture(parts) => parts.iter().flat_map(|c| c.of.chosen_refs()).collect(),
            Distribution::Difference { from, .. } | Distribution::Frozen { from, .. } => {
                from.chosen_refs()
            }
            _ => Vec::new(),
        }
    }

    /// This distribution with the seed of a top-level `Frozen` dataset replaced by `seed`
    /// (`engine sample --seed`); other distributions are unchanged.
    pub fn with_frozen_seed(&self, seed: u64) -> Distribution {
        match self {
            Distribution::Frozen { n, from, .. } => Distribution::Frozen {
                n: *n,
                seed,
                from: from.clone(),
            },
            other => other.clone(),
        }
    }
}

#[cfg(test)]
mod tests;
