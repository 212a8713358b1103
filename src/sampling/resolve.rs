//! Checking a [`Distribution`] against its scenario and building its [`BallSampler`].

use std::f64::consts::TAU;
use std::sync::Arc;

use super::sampler::{BallSampler, Node, Ring, Shape};
use super::{Anchor, Distribution, Region};
use crate::error::{ErrorKind, Problem};
use crate::geometry::{Point, Rect};
use crate::partition::Partition;
use crate::rng;

/// Trial draws that check, at load time, that a rejection sampler can produce a point.
const SUPPORT_TRIALS: usize = 20_000;

/// Least share of a gaussian's probability that must lie inside the field.
const MIN_GAUSSIAN_MASS: f64 = 1e-5;

/// Most points a `Frozen` dataset may hold (it is drawn and kept in memory at load time).
pub const MAX_FROZEN_POINTS: usize = 1_000_000;

/// What a distribution is resolved against.
#[derive(Clone, Debug)]
pub struct SamplingContext<'a> {
    /// The field's ball-sampling bounds.
    pub field: Rect,
    /// The robot's start position.
    pub robot: Point,
    /// The robot's start heading, radians.
    pub robot_yaw_rad: f64,
    /// The goal centre.
    pub goal: Point,
    /// The direction the goal mouth opens to (into the field), radians.
    pub goal_facing_rad: f64,
    /// The scenario's partitions.
    pub partitions: &'a [Arc<Partition>],
}

impl Distribution {
    /// Checks the distribution and builds its sampler. `Chosen` is refused: a curriculum
    /// replaces it with the diagnosed cells before it resolves the distribution.
    pub fn resolve(&self, ctx: &SamplingContext<'_>) -> Result<BallSampler, Problem> {
        Ok(BallSampler {
            root: node(self, ctx)?,
            field: ctx.field,
        })
    }
}

fn node(d: &Distribution, ctx: &SamplingContext<'_>) -> Result<Node, Problem> {
    match d {
        Distribution::Uniform(region) => Ok(Node::Uniform(shape(region, ctx, true)?)),
        Distribution::Points { points, order } => {
            if points.is_empty() {
                return Err(Problem::new(ErrorKind::Invalid(
                    "`Points` lists no points".into(),
                )));
            }
            let mut out = Vec::with_capacity(points.len());
            let mut names = std::collections::HashSet::new();
            for (i, p) in points.iter().enumerate() {
                if let Some(name) = &p.name {
                    crate::partition::check_label(name, "point name")?;
                    if !names.insert(name.as_str()) {
                        return Err(Problem::at_nth(
                            name,
                            1,
                            ErrorKind::Duplicate {
                                what: "point name".into(),
                                name: name.clone(),
                            },
                        ));
                    }
                }
                let pt = Point::new(p.x_m.get(), p.y_m.get());
                if !ctx.field.contains_closed(pt) {
                    let label = p.name.clone().unwrap_or_else(|| format!("#{}", i + 1));
                    let kind = ErrorKind::Invalid(format!(
                        "point {label} ({}, {}) lies outside the field's ball bounds x ∈ [{}, {}], y ∈ [{}, {}]",
                        pt.x, pt.y, ctx.field.x.lo, ctx.field.x.hi, ctx.field.y.lo, ctx.field.y.hi
                    ));
                    return Err(match &p.name {
                        Some(name) => Problem::at(name, kind),
                        None => Problem::new(kind),
                    });
                }
                out.push(pt);
            }
            Ok(Node::Points {
                points: out,
                random: *order == super::PointOrder::Random,
                next: 0,
            })
        }
        Distribution::Gaussian { mean_m, std_m } => {
            let (m, s) = (mean_m.point(), (std_m.0.get(), std_m.1.get()));
            let mass_on = |lo: f64, hi: f64, mu: f64, sigma: f64| {
                super::normal_cdf((hi - mu) / sigma) - super::normal_cdf((lo - mu) / sigma)
            };
            let mass = mass_on(ctx.field.x.lo, ctx.field.x.hi, m.x, s.0)
                * mass_on(ctx.field.y.lo, ctx.field.y.hi, m.y, s.1);
            if mass < MIN_GAUSSIAN_MASS {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "only {mass:.3e} of the gaussian around ({}, {}) lies inside the field (at least {MIN_GAUSSIAN_MASS:e} is needed)",
                    m.x, m.y
                ))));
            }
            Ok(Node::Gaussian { mean: m, std: s })
        }
        Distribution::Mixture(parts) => {
            if parts.is_empty() {
                return Err(Problem::new(ErrorKind::Invalid(
                    "`Mixture` has no components".into(),
                )));
            }
            let mut total = 0.0;
            let mut cumulative = Vec::with_capacity(parts.len());
            let mut nodes = Vec::with_capacity(parts.len());
            for part in parts {
                total += part.weight.get();
                cumulative.push(total);
                nodes.push(node(&part.of, ctx)?);
            }
            if !total.is_finite() {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "the `Mixture` weights sum to {total}: expected weights whose sum is a finite \
                     number (they are relative, so 1, 2, 3 will do)"
                )))
                .or_near("Mixture"));
            }
            Ok(Node::Mixture {
                cumulative,
                parts: nodes,
            })
        }
        Distribution::Difference { from, minus } => {
            let from = node(from, ctx)?;
            let minus = shape(minus, ctx, false)?;
            let mut trial = from.clone();
            let mut r = rng::stream(0, rng::SUPPORT_CHECK_STREAM);
            let mut kept = 0;
            for _ in 0..SUPPORT_TRIALS {
                let p = trial
                    .sample(&mut r, &ctx.field)
                    .map_err(|e| Problem::new(ErrorKind::Invalid(e.to_string())))?;
                if !minus.contains(p) {
                    kept += 1;
                }
            }
            if kept == 0 {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "`Difference` removes everything: none of {SUPPORT_TRIALS} trial draws of `from` lies outside `minus`"
                ))));
            }
            Ok(Node::Difference {
                from: Box::new(from),
                minus,
            })
        }
        Distribution::Frozen { n, seed, from } => {
            if n.get() > MAX_FROZEN_POINTS {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "`Frozen` holds at most {MAX_FROZEN_POINTS} points, found n: {n}"
                ))));
            }
            let mut sampler = BallSampler {
                root: node(from, ctx)?,
                field: ctx.field,
            };
            let mut r = rng::stream(*seed, rng::FROZEN_STREAM);
            let points = sampler
                .draw(n.get(), &mut r)
                .map_err(|e| Problem::new(ErrorKind::Invalid(e.to_string())))?;
            Ok(Node::Points {
                points,
                random: false,
                next: 0,
            })
        }
        Distribution::Chosen { diagnosis, .. } => Err(Problem::at(
            diagnosis,
            ErrorKind::Invalid(format!(
                "`Chosen(diagnosis: \"{diagnosis}\")` takes the cell a curriculum's Diagnose stage chose, so it is only valid in a curriculum Train stage's `ball`"
            )),
        )),
    }
}

fn shape(region: &Region, ctx: &SamplingContext<'_>, sampled: bool) -> Result<Shape, Problem> {
    let f = &ctx.field;
    match region {
        Region::Field => Ok(Shape::Rect(*f)),
        Region::Rect { x_m, y_m } => {
            let rect = Rect::new(x_m.interval(), y_m.interval());
            match rect.intersect(f) {
                Some(clipped) => Ok(Shape::Rect(clipped)),
                None => Err(Problem::new(ErrorKind::Invalid(format!(
                    "rectangle x ∈ [{}, {}], y ∈ [{}, {}] has no area inside the field's ball bounds x ∈ [{}, {}], y ∈ [{}, {}]",
                    rect.x.lo, rect.x.hi, rect.y.lo, rect.y.hi, f.x.lo, f.x.hi, f.y.lo, f.y.hi
                )))),
            }
        }
        Region::Ring {
            around,
            radius_m,
            bearing_deg,
        } => {
            let (centre, forward) = match around {
                Anchor::Robot => (ctx.robot, ctx.robot_yaw_rad),
                Anchor::Goal => (ctx.goal, ctx.goal_facing_rad),
                Anchor::At { x_m, y_m } => (Point::new(x_m.get(), y_m.get()), 0.0),
            };
            if radius_m.lo() < 0.0 {
                return Err(Problem::new(ErrorKind::Invalid(format!(
                    "ring radius_m must start at 0 or more, found {}",
                    radius_m.lo()
                ))));
            }
            let (start, width) = match bearing_deg {
                None => (0.0, TAU),
                Some(b) if b.hi() - b.lo() > 360.0 => {
                    return Err(Problem::new(ErrorKind::Invalid(format!(
                        "ring bearing_deg ({}, {}) spans more than 360°",
                        b.lo(),
                        b.hi()
                    ))));
                }
                Some(b) => (
                    forward + b.lo().to_radians(),
                    (b.hi() - b.lo()).to_radians(),
                ),
            };
            let ring = Ring {
                centre,
                r0: radius_m.lo(),
                r1: radius_m.hi(),
                start,
                width,
            };
            if sampled {
                let mut r = rng::stream(0, rng::SUPPORT_CHECK_STREAM);
                if !(0..SUPPORT_TRIALS).any(|_| f.contains_closed(ring.sample(&mut r))) {
                    return Err(Problem::new(ErrorKind::Invalid(format!(
                        "ring of radius ({}, {}) m around ({:.2}, {:.2}) has no area inside the field's ball bounds",
                        ring.r0, ring.r1, centre.x, centre.y
                    ))));
                }
            }
            Ok(Shape::Ring(ring))
        }
        Region::Cells { partition, cells } => {
            let Some(part) = ctx.partitions.iter().find(|p| p.name() == partition) else {
                return Err(Problem::at(
                    partition,
                    ErrorKind::UnknownName {
                        what: "partition".into(),
                        found: partition.clone(),
                        known: ctx.partitions.iter().map(|p| p.name().to_owned()).collect(),
                    },
                ));
            };
            if cells.is_empty() {
                return Err(Problem::at(
                    partition,
                    ErrorKind::Invalid("`Cells` lists no cells".into()),
                ));
            }
            let mut indices = Vec::with_capacity(cells.len());
            let mut cumulative_area = Vec::with_capacity(cells.len());
            let mut total = 0.0;
            for cell in cells {
                let Some(i) = part.cell_index(cell) else {
                    return Err(Problem::at(
                        cell,
                        ErrorKind::UnknownName {
                            what: format!("cell of partition `{partition}`"),
                            found: cell.clone(),
                            known: part.cell_names(),
                        },
                    ));
                };
                if indices.contains(&i) {
                    return Err(Problem::at_nth(
                        cell,
                        1,
                        ErrorKind::Duplicate {
                            what: "cell in `cells`".into(),
                            name: cell.clone(),
                        },
                    ));
                }
                let area = part.cell_area_in(i, f);
                if sampled && area <= 0.0 {
                    return Err(Problem::at(
                        cell,
                        ErrorKind::Invalid(format!(
                            "cell `{cell}` of partition `{partition}` has no area inside the field"
                        )),
                    ));
                }
                total += area;
                indices.push(i);
                cumulative_area.push(total);
            }
            Ok(Shape::Cells {
                partition: Arc::clone(part),
                cells: indices,
                cumulative_area,
            })
        }
    }
}
