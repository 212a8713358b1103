//! Checking a [`Distribution`] against its scenario and building its [`BallSampler`].

use std::f64::consts::TAU;
use std::num::NonZeroUsize;
use std::sync::Arc;

use super::sampler::{BallSampler, Node, Ring, Shape};
use super::{Anchor, Component, Distribution, NamedPoint, PointOrder, Region};
use crate::config::num::{Bounds, Positive, XY};
use crate::error::{ErrorKind, Problem};
use crate::geometry::{Point, Rect};
use crate::partition::{CellRegion, Partition};
use crate::rng;

/// Trial draws that measure, at load time, the share of its draws a rejection sampler keeps.
const SUPPORT_TRIALS: usize = 20_000;

/// Most underlying draws one `Difference`'s trial draws may cost: where its `from` is costly it
/// takes fewer trials (at least 4,000; a share near the bound is still measured on thousands of
/// kept draws).
const MAX_TRIAL_COST: f64 = 4e6;

/// Most draws of the underlying shapes one ball position may cost, on average. Every rejection
/// step (a `Difference`, a ring or a gaussian cut to the field, the rest-of-field cell of a
/// partition) has its acceptance measured at load (exactly where the areas or the gaussian's mass
/// give it, else on [`SUPPORT_TRIALS`] trial draws); the costs multiply through nested steps and
/// average over a mixture's weights, and a distribution above this bound is refused with the
/// measured share in the message. So a draw costs at most about a thousand uniform draws, and
/// `validate` of any file finishes in seconds.
pub const MAX_DRAWS_PER_POINT: f64 = 1_000.0;

/// Most points a `Frozen` dataset may hold (it is drawn and kept in memory at load time).
pub const MAX_FROZEN_POINTS: usize = 1_000_000;

/// Most underlying draws a `Frozen` dataset may cost at load (its points times the cost of one).
pub const MAX_FROZEN_DRAWS: f64 = 2e7;

/// Most underlying draws the load-time checks of one distribution may make in all (trial draws of
/// every rejection step, the points of every `Frozen` set): a distribution with many costly parts
/// is refused before its checks could take more than a few seconds.
pub const MAX_CHECK_DRAWS: f64 = 5e7;

/// Counts the underlying draws the load-time checks spend, against [`MAX_CHECK_DRAWS`].
struct Spent(std::cell::Cell<f64>);

impl Spent {
    /// Books `draws` more, or refuses the distribution when the total would pass the bound.
    fn book(&self, draws: f64, near: &str) -> Result<(), Problem> {
        let total = self.0.get() + draws;
        if total > MAX_CHECK_DRAWS {
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "checking this distribution would take more than {MAX_CHECK_DRAWS:e} draws (its \
                 rejection steps and frozen sets together): use fewer or cheaper parts"
            )))
            .or_near(near));
        }
        self.0.set(total);
        Ok(())
    }
}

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
        let root = match self {
            Distribution::Adaptive(spec) => adaptive_node(spec, ctx)?.node,
            other => node(other, ctx, &Spent(Default::default()))?.node,
        };
        Ok(BallSampler {
            root,
            field: ctx.field,
        })
    }

    /// The expected number of underlying uniform draws one ball position costs (1 for a
    /// rectangle or a point list; more where draws are rejected), as checked at load.
    pub fn draws_per_point(&self, ctx: &SamplingContext<'_>) -> Result<f64, Problem> {
        Ok(match self {
            Distribution::Adaptive(spec) => adaptive_node(spec, ctx)?.cost,
            other => node(other, ctx, &Spent(Default::default()))?.cost,
        })
    }
}

/// A resolved node and its expected cost in underlying draws per point.
struct Built {
    node: Node,
    cost: f64,
}

impl Built {
    fn exact(node: Node) -> Built {
        Built { node, cost: 1.0 }
    }
}

/// Refuses a rejection step that keeps only `share` of its draws when the cost of one point,
/// `cost` draws on average, passes [`MAX_DRAWS_PER_POINT`]. `what` names the step and `measured`
/// says how the share was found.
fn check_cost(what: &str, share: f64, cost: f64, measured: &str) -> Result<(), Problem> {
    if cost <= MAX_DRAWS_PER_POINT {
        return Ok(());
    }
    let keeps = if share > 0.0 {
        format!(
            "keeps only {} of its draws ({measured}), so one ball position would cost about {} \
             draws",
            percent(share),
            draws(cost)
        )
    } else {
        format!("keeps none of its draws ({measured})")
    };
    Err(Problem::new(ErrorKind::Invalid(format!(
        "{what} {keeps}: at most {MAX_DRAWS_PER_POINT} draws per position are allowed; draw from \
         a smaller region that holds what is kept (sampling must have a bounded cost)"
    ))))
}

/// A share as a percentage with enough digits to be told from zero.
fn percent(share: f64) -> String {
    if share >= 0.01 {
        format!("{:.1} %", share * 100.0)
    } else {
        format!("{:.2e} %", share * 100.0)
    }
}

/// A draw count, rounded, or in e-notation where it is large.
fn draws(cost: f64) -> String {
    if cost.is_finite() && cost < 1e7 {
        format!("{cost:.0}")
    } else {
        format!("{cost:.1e}")
    }
}

fn node(d: &Distribution, ctx: &SamplingContext<'_>, spent: &Spent) -> Result<Built, Problem> {
    match d {
        Distribution::Uniform(region) => {
            let (shape, cost) = shape(region, ctx, true, spent)?;
            Ok(Built {
                node: Node::Uniform(shape),
                cost,
            })
        }
        Distribution::Points { points, order } => points_node(points, *order, ctx),
        Distribution::Gaussian { mean_m, std_m } => gaussian_node(mean_m, std_m, ctx),
        Distribution::Mixture(parts) => mixture_node(parts, ctx, spent),
        Distribution::Difference { from, minus } => difference_node(from, minus, ctx, spent),
        Distribution::Frozen { n, seed, from } => frozen_node(*n, *seed, from, ctx, spent),
        Distribution::Adaptive(spec) => Err(Problem::at(
            &spec.partition,
            ErrorKind::Invalid(
                "`Adaptive` weights the cells of a whole ball distribution, so it cannot be a \
                 part of another (a mixture, a difference, a frozen set)"
                    .into(),
            ),
        )),
        Distribution::Chosen { diagnosis, .. } => Err(Problem::at(
            diagnosis,
            ErrorKind::Invalid(format!(
                "`Chosen(diagnosis: \"{diagnosis}\")` takes the cell a curriculum's Diagnose stage chose, so it is only valid in a curriculum Train stage's `ball`"
            )),
        )),
    }
}

/// An `Adaptive` distribution: one uniform shape per cell of its partition (each checked as a
/// `Cells` region of one cell), drawn by area until the learner sets the weights.
fn adaptive_node(
    spec: &super::adaptive::AdaptiveSpec,
    ctx: &SamplingContext<'_>,
) -> Result<Built, Problem> {
    let name = &spec.partition;
    let part = ctx.partitions.iter().find(|p| p.name() == name);
    let Some(part) = part else {
        // The same error as a `Cells` region naming an unknown partition.
        return Err(cells_shape(name, &[], ctx, true)
            .err()
            .expect("an unknown partition is refused"));
    };
    let mut cells = Vec::new();
    let (mut areas, mut cost) = (Vec::new(), 0.0);
    for cell in part.cell_names() {
        let (shape, c) = cells_shape(name, std::slice::from_ref(&cell), ctx, true)?;
        let i = part.cell_index(&cell).expect("a cell of the partition");
        let area = part.cell_area_in(i, &ctx.field);
        cost += area * c;
        areas.push(area);
        cells.push(shape);
    }
    let total: f64 = areas.iter().sum();
    Ok(Built {
        node: Node::Adaptive {
            cells,
            cumulative: cumulative(&areas),
            areas,
            partition: Arc::clone(part),
        },
        cost: cost / total,
    })
}

/// Running sums of `weights`.
pub(super) fn cumulative(weights: &[f64]) -> Vec<f64> {
    weights
        .iter()
        .scan(0.0, |acc, w| {
            *acc += w;
            Some(*acc)
        })
        .collect()
}

/// A `Points` list: names unique, every point inside the field.
fn points_node(
    points: &[NamedPoint],
    order: PointOrder,
    ctx: &SamplingContext<'_>,
) -> Result<Built, Problem> {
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
    Ok(Built::exact(Node::Points {
        points: out,
        random: order == PointOrder::Random,
        next: 0,
    }))
}

/// A `Gaussian`, cut to the field: it costs one over its probability inside the field.
fn gaussian_node(
    mean_m: &XY,
    std_m: &(Positive, Positive),
    ctx: &SamplingContext<'_>,
) -> Result<Built, Problem> {
    let (m, s) = (mean_m.point(), (std_m.0.get(), std_m.1.get()));
    let mass_on = |lo: f64, hi: f64, mu: f64, sigma: f64| {
        super::normal_cdf((hi - mu) / sigma) - super::normal_cdf((lo - mu) / sigma)
    };
    let mass = mass_on(ctx.field.x.lo, ctx.field.x.hi, m.x, s.0)
        * mass_on(ctx.field.y.lo, ctx.field.y.hi, m.y, s.1);
    let cost = 1.0 / mass;
    check_cost(
        &format!("the gaussian around ({}, {}), cut to the field,", m.x, m.y),
        mass,
        cost,
        "its probability that lies inside the field",
    )
    .map_err(|p| p.or_near("Gaussian"))?;
    Ok(Built {
        node: Node::Gaussian { mean: m, std: s },
        cost,
    })
}

/// A `Mixture`: its components resolved, their weights summing to a finite number, its cost
/// their costs averaged over the weights.
fn mixture_node(
    parts: &[Component],
    ctx: &SamplingContext<'_>,
    spent: &Spent,
) -> Result<Built, Problem> {
    if parts.is_empty() {
        return Err(Problem::new(ErrorKind::Invalid(
            "`Mixture` has no components".into(),
        )));
    }
    let mut total = 0.0;
    let mut weighted_cost = 0.0;
    let mut cumulative = Vec::with_capacity(parts.len());
    let mut nodes = Vec::with_capacity(parts.len());
    for part in parts {
        let built = node(&part.of, ctx, spent)?;
        total += part.weight.get();
        weighted_cost += part.weight.get() * built.cost;
        cumulative.push(total);
        nodes.push(built.node);
    }
    if !total.is_finite() {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "the `Mixture` weights sum to {total}: expected weights whose sum is a finite \
             number (they are relative, so 1, 2, 3 will do)"
        )))
        .or_near("Mixture"));
    }
    Ok(Built {
        node: Node::Mixture {
            cumulative,
            parts: nodes,
        },
        cost: weighted_cost / total,
    })
}

/// A `Difference`: the share of `from`'s draws that lie outside `minus`, measured on trial draws.
fn difference_node(
    from: &Distribution,
    minus: &Region,
    ctx: &SamplingContext<'_>,
    spent: &Spent,
) -> Result<Built, Problem> {
    let Built { node: from, cost } = node(from, ctx, spent)?;
    let (minus, _) = shape(minus, ctx, false, spent)?;
    let trials = ((MAX_TRIAL_COST / cost) as usize).clamp(4_000, SUPPORT_TRIALS);
    spent.book(cost * trials as f64, "Difference")?;
    let mut trial = from.clone();
    let mut r = rng::stream(0, rng::SUPPORT_CHECK_STREAM);
    let mut kept = 0;
    for _ in 0..trials {
        let p = trial
            .sample(&mut r, &ctx.field)
            .map_err(|e| Problem::new(ErrorKind::Invalid(e.to_string())))?;
        if !minus.contains(p) {
            kept += 1;
        }
    }
    if kept == 0 {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "`Difference` removes everything: none of {trials} trial draws of `from` lies outside `minus`"
        )))
        .or_near("Difference"));
    }
    let share = kept as f64 / trials as f64;
    let cost = cost / share;
    check_cost(
        "`Difference`",
        share,
        cost,
        &format!("{kept} of {trials} trial draws of `from` lie outside `minus`"),
    )
    .map_err(|p| p.or_near("Difference"))?;
    Ok(Built {
        node: Node::Difference {
            from: Box::new(from),
            minus,
        },
        cost,
    })
}

/// A `Frozen` set: `n` points of `from` drawn at load from the stream of `seed`.
fn frozen_node(
    n: NonZeroUsize,
    seed: u64,
    from: &Distribution,
    ctx: &SamplingContext<'_>,
    spent: &Spent,
) -> Result<Built, Problem> {
    if n.get() > MAX_FROZEN_POINTS {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "`Frozen` holds at most {MAX_FROZEN_POINTS} points, found n: {n}"
        ))));
    }
    let Built { node: root, cost } = node(from, ctx, spent)?;
    let total = cost * n.get() as f64;
    if total > MAX_FROZEN_DRAWS {
        return Err(Problem::new(ErrorKind::Invalid(format!(
            "`Frozen` of n: {n} points would cost about {} draws at load ({} per point): \
             at most {MAX_FROZEN_DRAWS:e} are allowed; use fewer points or a `from` that \
             rejects fewer draws",
            draws(total),
            draws(cost),
        )))
        .or_near("Frozen"));
    }
    spent.book(total, "Frozen")?;
    let mut sampler = BallSampler {
        root,
        field: ctx.field,
    };
    let mut r = rng::stream(seed, rng::FROZEN_STREAM);
    let points = sampler
        .draw(n.get(), &mut r)
        .map_err(|e| Problem::new(ErrorKind::Invalid(e.to_string())))?;
    Ok(Built::exact(Node::Points {
        points,
        random: false,
        next: 0,
    }))
}

/// The shape of `region` and, where it is `sampled` (not only removed), its expected cost in
/// underlying draws per point.
fn shape(
    region: &Region,
    ctx: &SamplingContext<'_>,
    sampled: bool,
    spent: &Spent,
) -> Result<(Shape, f64), Problem> {
    let f = &ctx.field;
    match region {
        Region::Field => Ok((Shape::Rect(*f), 1.0)),
        Region::Rect { x_m, y_m } => {
            let rect = Rect::new(x_m.interval(), y_m.interval());
            match rect.intersect(f) {
                Some(clipped) => Ok((Shape::Rect(clipped), 1.0)),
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
        } => ring_shape(around, radius_m, bearing_deg.as_ref(), ctx, sampled, spent),
        Region::Cells { partition, cells } => cells_shape(partition, cells, ctx, sampled),
    }
}

/// A `Ring` around `around`; where it is `sampled`, the share of its draws inside the field
/// measured on trial draws.
fn ring_shape(
    around: &Anchor,
    radius_m: &Bounds,
    bearing_deg: Option<&Bounds>,
    ctx: &SamplingContext<'_>,
    sampled: bool,
    spent: &Spent,
) -> Result<(Shape, f64), Problem> {
    let f = &ctx.field;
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
    let mut cost = 1.0;
    if sampled {
        spent.book(SUPPORT_TRIALS as f64, "Ring")?;
        let mut r = rng::stream(0, rng::SUPPORT_CHECK_STREAM);
        let kept = (0..SUPPORT_TRIALS)
            .filter(|_| f.contains_closed(ring.sample(&mut r)))
            .count();
        if kept == 0 {
            return Err(Problem::new(ErrorKind::Invalid(format!(
                "ring of radius ({}, {}) m around ({:.2}, {:.2}) has no area inside the field's ball bounds",
                ring.r0, ring.r1, centre.x, centre.y
            )))
            .or_near("Ring"));
        }
        let share = kept as f64 / SUPPORT_TRIALS as f64;
        cost = 1.0 / share;
        check_cost(
            &format!(
                "the ring of radius ({}, {}) m around ({:.2}, {:.2}), cut to the field,",
                ring.r0, ring.r1, centre.x, centre.y
            ),
            share,
            cost,
            &format!("{kept} of {SUPPORT_TRIALS} trial draws lie inside the field"),
        )
        .map_err(|p| p.or_near("Ring"))?;
    }
    Ok((Shape::Ring(ring), cost))
}

/// The `Cells` of a partition; where they are `sampled`, each with area inside the field, drawn
/// in proportion to their areas.
fn cells_shape(
    partition: &str,
    cells: &[String],
    ctx: &SamplingContext<'_>,
    sampled: bool,
) -> Result<(Shape, f64), Problem> {
    let f = &ctx.field;
    let Some(part) = ctx.partitions.iter().find(|p| p.name() == partition) else {
        return Err(Problem::at(
            partition,
            ErrorKind::UnknownName {
                what: "partition".into(),
                found: partition.to_owned(),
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
    // Area-weighted draws: a rectangle cell costs one, the rest-of-field cell draws over
    // the field and rejects the others' rectangles (field area / its area).
    let mut weighted_cost = 0.0;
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
        if sampled && matches!(part.cells()[i].region, CellRegion::Rest(_)) {
            let share = area / f.area();
            check_cost(
                &format!("cell `{cell}` of partition `{partition}` (the rest of the field)"),
                share,
                1.0 / share,
                "its area over the field's",
            )
            .map_err(|p| Problem::at(cell, p.kind))?;
            weighted_cost += f.area();
        } else {
            weighted_cost += area;
        }
        total += area;
        indices.push(i);
        cumulative_area.push(total);
    }
    let shape = Shape::Cells {
        partition: Arc::clone(part),
        cells: indices,
        cumulative_area,
    };
    Ok((shape, if sampled { weighted_cost / total } else { 1.0 }))
}
