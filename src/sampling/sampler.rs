//! The resolved form of a distribution and its draws.

use std::f64::consts::TAU;
use std::sync::Arc;

use rand::{Rng, RngExt};

use crate::geometry::{Point, Rect, wrap_angle};
use crate::partition::{CellRegion, Partition};

/// Most draws one rejection step makes before it gives up with a [`SampleError`] (load-time
/// checks make this unreachable for any distribution they accept, short of bad luck at a
/// probability below 1e-40).
pub const MAX_ATTEMPTS: usize = 1_000_000;

/// A draw that could not produce a point.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("could not draw a ball position: {0}")]
pub struct SampleError(pub String);

/// Draws ball positions of one resolved distribution. Ordered sets (`Points` in order, `Frozen`)
/// keep their place between draws.
#[derive(Clone, Debug)]
pub struct BallSampler {
    pub(super) root: Node,
    pub(super) field: Rect,
}

#[derive(Clone, Debug)]
pub(super) enum Node {
    Uniform(Shape),
    Points {
        points: Vec<Point>,
        random: bool,
        next: usize,
    },
    Gaussian {
        mean: Point,
        std: (f64, f64),
    },
    Mixture {
        cumulative: Vec<f64>,
        parts: Vec<Node>,
    },
    Difference {
        from: Box<Node>,
        minus: Shape,
    },
    /// The cells of a partition by weight, then a point uniform in the cell drawn.
    Adaptive {
        /// One shape per cell, in the partition's order.
        cells: Vec<Shape>,
        /// Running sums of the cells' weights.
        cumulative: Vec<f64>,
        /// The cells' areas inside the field.
        areas: Vec<f64>,
        partition: Arc<Partition>,
    },
}

#[derive(Clone, Debug)]
pub(super) enum Shape {
    /// Already clipped to the field.
    Rect(Rect),
    Ring(Ring),
    Cells {
        partition: Arc<Partition>,
        cells: Vec<usize>,
        cumulative_area: Vec<f64>,
    },
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Ring {
    pub centre: Point,
    pub r0: f64,
    pub r1: f64,
    /// Absolute bearing of the sector's start, radians.
    pub start: f64,
    /// Sector width, radians, in (0, 2π].
    pub width: f64,
}

impl BallSampler {
    /// The next ball position.
    pub fn sample<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Point, SampleError> {
        self.root.sample(rng, &self.field)
    }

    /// The partition and the cells' areas of an `Adaptive` distribution (none for the others).
    pub fn adaptive_cells(&self) -> Option<(Arc<Partition>, Vec<f64>)> {
        match &self.root {
            Node::Adaptive {
                areas, partition, ..
            } => Some((Arc::clone(partition), areas.clone())),
            _ => None,
        }
    }

    /// Sets the cells' draw weights of an `Adaptive` distribution (one per cell, not all zero);
    /// the other distributions have none.
    pub fn set_cell_weights(&mut self, weights: &[f64]) -> Result<(), SampleError> {
        match &mut self.root {
            Node::Adaptive {
                cells, cumulative, ..
            } if weights.len() == cells.len() && weights.iter().any(|w| *w > 0.0) => {
                *cumulative = super::resolve::cumulative(weights);
                Ok(())
            }
            _ => Err(SampleError(format!(
                "{} cell weights for a distribution that does not take them",
                weights.len()
            ))),
        }
    }

    /// The next `n` ball positions.
    pub fn draw<R: Rng + ?Sized>(
        &mut self,
        n: usize,
        rng: &mut R,
    ) -> Result<Vec<Point>, SampleError> {
        (0..n).map(|_| self.sample(rng)).collect()
    }
}

fn uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn uniform_in<R: Rng + ?Sized>(rng: &mut R, r: &Rect) -> Point {
    Point::new(uniform(rng, r.x.lo, r.x.hi), uniform(rng, r.y.lo, r.y.hi))
}

/// Index of the first cumulative weight above a uniform draw in `[0, total)`.
fn pick<R: Rng + ?Sized>(rng: &mut R, cumulative: &[f64]) -> usize {
    let total = *cumulative.last().expect("non-empty weights");
    let u = total * rng.random::<f64>();
    cumulative
        .partition_point(|&c| c <= u)
        .min(cumulative.len() - 1)
}

/// A standard normal draw (Box–Muller, one of the pair).
fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]: keeps ln finite
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// Draws until `accept` holds, at most [`MAX_ATTEMPTS`] times.
fn reject<R: Rng + ?Sized>(
    rng: &mut R,
    what: &str,
    mut draw: impl FnMut(&mut R) -> Result<Point, SampleError>,
    accept: impl Fn(Point) -> bool,
) -> Result<Point, SampleError> {
    for _ in 0..MAX_ATTEMPTS {
        let p = draw(rng)?;
        if accept(p) {
            return Ok(p);
        }
    }
    Err(SampleError(format!(
        "{what}: no acceptable point in {MAX_ATTEMPTS} draws"
    )))
}

impl Node {
    pub(super) fn sample<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        field: &Rect,
    ) -> Result<Point, SampleError> {
        match self {
            Node::Uniform(shape) => shape.sample(rng, field),
            Node::Points {
                points,
                random,
                next,
            } => {
                let i = if *random {
                    (rng.random::<u64>() % points.len() as u64) as usize
                } else {
                    let i = *next;
                    *next = (i + 1) % points.len();
                    i
                };
                Ok(points[i])
            }
            Node::Gaussian { mean, std } => {
                let (m, s) = (*mean, *std);
                reject(
                    rng,
                    "gaussian",
                    |r| {
                        Ok(Point::new(
                            m.x + s.0 * standard_normal(r),
                            m.y + s.1 * standard_normal(r),
                        ))
                    },
                    |p| field.contains_closed(p),
                )
            }
            Node::Mixture { cumulative, parts } => {
                let i = pick(rng, cumulative);
                parts[i].sample(rng, field)
            }
            Node::Adaptive {
                cells, cumulative, ..
            } => cells[pick(rng, cumulative)].sample(rng, field),
            Node::Difference { from, minus } => {
                let minus = &*minus;
                reject(
                    rng,
                    "difference",
                    |r| from.sample(r, field),
                    |p| !minus.contains(p),
                )
            }
        }
    }
}

impl Shape {
    /// Whether `p` lies in the shape (for `Difference`).
    pub(super) fn contains(&self, p: Point) -> bool {
        match self {
            Shape::Rect(r) => r.contains_closed(p),
            Shape::Ring(ring) => ring.contains(p),
            Shape::Cells {
                partition, cells, ..
            } => cells.contains(&partition.cell_of(p)),
        }
    }

    /// A uniform draw inside the shape and the field.
    pub(super) fn sample<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        field: &Rect,
    ) -> Result<Point, SampleError> {
        match self {
            Shape::Rect(r) => Ok(uniform_in(rng, r)),
            Shape::Ring(ring) => reject(
                rng,
                "ring",
                |r| Ok(ring.sample(r)),
                |p| field.contains_closed(p),
            ),
            Shape::Cells {
                partition,
                cells,
                cumulative_area,
            } => {
                let cell = &partition.cells()[cells[pick(rng, cumulative_area)]];
                match &cell.region {
                    CellRegion::Rect(r) => {
                        let clipped = r
                            .intersect(field)
                            .ok_or_else(|| SampleError(format!("cell `{}` is empty", cell.name)))?;
                        Ok(uniform_in(rng, &clipped))
                    }
                    CellRegion::Rest(holes) => reject(
                        rng,
                        &cell.name,
                        |r| Ok(uniform_in(r, field)),
                        |p| !holes.iter().any(|h| h.contains_half_open(p)),
                    ),
                }
            }
        }
    }
}

impl Ring {
    fn contains(&self, p: Point) -> bool {
        let d = p.distance(self.centre);
        if !(self.r0 <= d && d <= self.r1) {
            return false;
        }
        if self.width >= TAU {
            return true;
        }
        let bearing = (p.y - self.centre.y).atan2(p.x - self.centre.x);
        let offset = wrap_angle(bearing - self.start).rem_euclid(TAU);
        offset <= self.width
    }

    /// A draw uniform in area over the sector (ignoring the field).
    pub(super) fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Point {
        let r = uniform(rng, self.r0 * self.r0, self.r1 * self.r1).sqrt();
        let a = self.start + self.width * rng.random::<f64>();
        Point::new(self.centre.x + r * a.cos(), self.centre.y + r * a.sin())
    }
}

/// The standard normal cumulative distribution Φ(z), from the complementary error function of
/// Numerical Recipes (`erfcc`, fractional error below 1.2e-7).
pub fn normal_cdf(z: f64) -> f64 {
    let x = -z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    0.5 * if x >= 0.0 { erfc } else { 2.0 - erfc }
}
