//! Spatial partitions of the field: split lines, regular grids and named rectangles.
//!
//! Every cell has a stable name, and every point of the plane lies in exactly one cell: boundary
//! points join the upper side of a split line (the paper's rule, section III-H: points on x = 0
//! or y = 0 belong to the x ≥ 0 and y ≥ 0 sides), and the outer cells extend beyond the field, so
//! a ball that rolled off the field still has a cell.

use std::num::NonZeroUsize;

use serde::{Deserialize, Serialize};

use crate::config::num::{Bounds, Finite};
use crate::error::{ErrorKind, Problem};
use crate::geometry::{Interval, Point, Rect};

/// A named partition of the field, as written in a scenario's `partitions` list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartitionSpec {
    /// The label stages, distributions and reports refer to.
    pub name: String,
    /// How the field is cut.
    pub split: SplitSpec,
}

/// How a partition cuts the field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SplitSpec {
    /// The paper's four quadrants around the point `(x_m, y_m)`: cells `upper_left`,
    /// `upper_right`, `lower_left`, `lower_right`, where "upper" is x ≥ `x_m` (towards the goal)
    /// and "left" is y ≥ `y_m` (DESIGN.md).
    Quadrants {
        /// The split line on x, in metres.
        x_m: Finite,
        /// The split line on y, in metres.
        y_m: Finite,
    },
    /// Split lines on x and y, each list strictly increasing and inside the field. Cells are
    /// named `x{i}_y{j}` (i, j counted from the most negative side, from 0; `x{i}` or `y{j}` when
    /// only one axis is split), or by `names`, given x-major: all cells of the lowest x band from
    /// low y to high y, then the next band.
    Lines {
        /// Split lines on x, in metres.
        x_m: Vec<Finite>,
        /// Split lines on y, in metres.
        y_m: Vec<Finite>,
        /// Optional cell names, x-major; default `x{i}_y{j}`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        names: Option<Vec<String>>,
    },
    /// A regular grid of `nx` × `ny` equal cells over the field's ball-sampling bounds, named like
    /// `Lines` (e.g. `Grid(nx: 1, ny: 4)` gives the equal-width y bands of section IV-D).
    Grid {
        /// Number of cells along x.
        nx: NonZeroUsize,
        /// Number of cells along y.
        ny: NonZeroUsize,
        /// Optional cell names, x-major; default `x{i}_y{j}`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        names: Option<Vec<String>>,
    },
    /// Named rectangles `[x0, x1) × [y0, y1)` that must not overlap, plus the cell `rest` for
    /// every point in none of them. An edge on or beyond the field's edge extends to infinity.
    Rects {
        /// The rectangles.
        cells: Vec<NamedRect>,
        /// Name of the cell holding every point outside the rectangles.
        rest: String,
    },
}

/// One named rectangle of a `Rects` partition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedRect {
    /// Cell name.
    pub name: String,
    /// Extent on x, metres.
    pub x_m: Bounds,
    /// Extent on y, metres.
    pub y_m: Bounds,
}

/// Most cells a partition may have (every report lists them all).
pub const MAX_CELLS: usize = 10_000;

/// A resolved partition: its cells and the rule that finds the cell of a point.
#[derive(Clone, Debug, PartialEq)]
pub struct Partition {
    name: String,
    cells: Vec<Cell>,
    layout: Layout,
}

/// One cell of a partition.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Stable name.
    pub name: String,
    /// The cell's region of the plane.
    pub region: CellRegion,
}

/// The region of the plane one cell covers.
#[derive(Clone, Debug, PartialEq)]
pub enum CellRegion {
    /// A half-open rectangle `[x.lo, x.hi) × [y.lo, y.hi)`, possibly unbounded.
    Rect(Rect),
    /// Everything outside the listed rectangles.
    Rest(Vec<Rect>),
}

#[derive(Clone, Debug, PartialEq)]
enum Layout {
    /// Split lines; `index[i * (ys.len() + 1) + j]` is the cell of band i on x and band j on y.
    Lines {
        xs: Vec<f64>,
        ys: Vec<f64>,
        index: Vec<usize>,
    },
    /// Rectangles first, then the rest cell.
    Rects,
}

impl Partition {
    /// Resolves a partition over the field's ball-sampling bounds `field`.
    pub fn resolve(spec: &PartitionSpec, field: &Rect) -> Result<Partition, Problem> {
        let name = &spec.name;
        check_path_name(name, "partition name", &[])?;
        if ROW_COLUMNS.contains(&name.as_str()) {
            return Err(Problem::invalid(
                name,
                format!(
                    "partition name `{name}` is a column of the trial rows ({}): name it otherwise",
                    ROW_COLUMNS.join(", ")
                ),
            ));
        }
        let partition = match &spec.split {
            SplitSpec::Quadrants { x_m, y_m } => {
                let (xs, ys) = (vec![x_m.get()], vec![y_m.get()]);
                check_lines(name, "x_m", &xs, field.x)?;
                check_lines(name, "y_m", &ys, field.y)?;
                // Band order: (x<, y<), (x<, y≥), (x≥, y<), (x≥, y≥); cells in the paper's order.
                let names = ["upper_left", "upper_right", "lower_left", "lower_right"];
                let index = vec![3, 2, 1, 0];
                Self::from_lines(
                    name,
                    xs,
                    ys,
                    index,
                    names.iter().map(|s| s.to_string()).collect(),
                )
            }
            SplitSpec::Lines { x_m, y_m, names } => {
                let xs: Vec<f64> = x_m.iter().map(|v| v.get()).collect();
                let ys: Vec<f64> = y_m.iter().map(|v| v.get()).collect();
                check_lines(name, "x_m", &xs, field.x)?;
                check_lines(name, "y_m", &ys, field.y)?;
                Self::lines_with_names(name, xs, ys, names.as_deref())?
            }
            SplitSpec::Grid { nx, ny, names } => {
                // Before the cut lines are built: a huge grid must not allocate them.
                check_cell_count(name, nx.get(), ny.get())?;
                let cuts = |iv: Interval, n: NonZeroUsize| -> Vec<f64> {
                    (1..n.get())
                        .map(|k| iv.lo + iv.width() * k as f64 / n.get() as f64)
                        .collect()
                };
                Self::lines_with_names(
                    name,
                    cuts(field.x, *nx),
                    cuts(field.y, *ny),
                    names.as_deref(),
                )?
            }
            SplitSpec::Rects { cells, rest } => Self::from_rects(name, cells, rest, field)?,
        };
        let mut seen = std::collections::HashSet::new();
        for cell in &partition.cells {
            check_label(&cell.name, "cell name")?;
            if !seen.insert(cell.name.as_str()) {
                return Err(Problem::at(
                    &cell.name,
                    ErrorKind::Duplicate {
                        what: format!("cell of partition `{name}`"),
                        name: cell.name.clone(),
                    },
                ));
            }
        }
        Ok(partition)
    }

    fn lines_with_names(
        name: &str,
        xs: Vec<f64>,
        ys: Vec<f64>,
        names: Option<&[String]>,
    ) -> Result<Partition, Problem> {
        let (nx, ny) = (xs.len() + 1, ys.len() + 1);
        check_cell_count(name, nx, ny)?;
        let names = match names {
            Some(given) if given.len() != nx * ny => {
                return Err(Problem::invalid(
                    name,
                    format!(
                        "partition `{name}` has {nx} × {ny} = {} cells but `names` lists {}",
                        nx * ny,
                        given.len()
                    ),
                ));
            }
            Some(given) => given.to_vec(),
            None => (0..nx)
                .flat_map(|i| (0..ny).map(move |j| default_cell_name(i, j, nx, ny)))
                .collect(),
        };
        Ok(Self::from_lines(
            name,
            xs,
            ys,
            (0..nx * ny).collect(),
            names,
        ))
    }

    fn from_lines(
        name: &str,
        xs: Vec<f64>,
        ys: Vec<f64>,
        index: Vec<usize>,
        names: Vec<String>,
    ) -> Partition {
        let band = |cuts: &[f64], i: usize| {
            let lo = if i == 0 {
                f64::NEG_INFINITY
            } else {
                cuts[i - 1]
            };
            let hi = cuts.get(i).copied().unwrap_or(f64::INFINITY);
            Interval::new(lo, hi)
        };
        let ny = ys.len() + 1;
        let mut regions = vec![None; names.len()];
        for (band_index, &cell) in index.iter().enumerate() {
            let (i, j) = (band_index / ny, band_index % ny);
            regions[cell] = Some(Rect::new(band(&xs, i), band(&ys, j)));
        }
        let cells = names
            .into_iter()
            .zip(regions)
            .map(|(name, r)| Cell {
                name,
                region: CellRegion::Rect(r.expect("every cell has a band")),
            })
            .collect();
        Partition {
            name: name.to_owned(),
            cells,
            layout: Layout::Lines { xs, ys, index },
        }
    }

    fn from_rects(
        name: &str,
        specs: &[NamedRect],
        rest: &str,
        field: &Rect,
    ) -> Result<Partition, Problem> {
        let extend = |b: Bounds, f: Interval| {
            let lo = if b.lo() <= f.lo {
                f64::NEG_INFINITY
            } else {
                b.lo()
            };
            let hi = if b.hi() >= f.hi {
                f64::INFINITY
            } else {
                b.hi()
            };
            Interval::new(lo, hi)
        };
        let mut rects: Vec<Rect> = Vec::with_capacity(specs.len());
        for spec in specs {
            let rect = Rect::new(extend(spec.x_m, field.x), extend(spec.y_m, field.y));
            if rect.intersect(field).is_none() {
                return Err(Problem::invalid(
                    &spec.name,
                    format!(
                        "cell `{}` of partition `{name}` lies outside the field's ball bounds",
                        spec.name
                    ),
                ));
            }
            if let Some(other) = specs
                .iter()
                .zip(&rects)
                .find(|(_, r)| r.intersect(&rect).is_some())
            {
                return Err(Problem::invalid(
                    &spec.name,
                    format!(
                        "cells `{}` and `{}` of partition `{name}` overlap; rectangles must not overlap",
                        other.0.name, spec.name
                    ),
                ));
            }
            rects.push(rect);
        }
        let mut cells: Vec<Cell> = specs
            .iter()
            .zip(&rects)
            .map(|(s, r)| Cell {
                name: s.name.clone(),
                region: CellRegion::Rect(*r),
            })
            .collect();
        cells.push(Cell {
            name: rest.to_owned(),
            region: CellRegion::Rest(rects),
        });
        Ok(Partition {
            name: name.to_owned(),
            cells,
            layout: Layout::Rects,
        })
    }

    /// The partition's label.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The cells, in their stable order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The cell names, in order.
    pub fn cell_names(&self) -> Vec<String> {
        self.cells.iter().map(|c| c.name.clone()).collect()
    }

    /// Index of the cell named `name`.
    pub fn cell_index(&self, name: &str) -> Option<usize> {
        self.cells.iter().position(|c| c.name == name)
    }

    /// Index of the one cell that holds `p`.
    pub fn cell_of(&self, p: Point) -> usize {
        match &self.layout {
            Layout::Lines { xs, ys, index } => {
                // Number of split lines at or below the coordinate: boundary points go up.
                let i = xs.partition_point(|&s| s <= p.x);
                let j = ys.partition_point(|&s| s <= p.y);
                index[i * (ys.len() + 1) + j]
            }
            Layout::Rects => self
                .cells
                .iter()
                .position(|c| matches!(&c.region, CellRegion::Rect(r) if r.contains_half_open(p)))
                .unwrap_or(self.cells.len() - 1),
        }
    }

    /// Name of the cell that holds `p`.
    pub fn cell_name_of(&self, p: Point) -> &str {
        &self.cells[self.cell_of(p)].name
    }

    /// Area in m² of cell `index` inside `field`.
    pub fn cell_area_in(&self, index: usize, field: &Rect) -> f64 {
        match &self.cells[index].region {
            CellRegion::Rect(r) => r.intersect(field).map_or(0.0, |r| r.area()),
            CellRegion::Rest(holes) => {
                field.area()
                    - holes
                        .iter()
                        .filter_map(|h| h.intersect(field))
                        .map(|r| r.area())
                        .sum::<f64>()
            }
        }
    }
}

/// Refuses a partition of more than [`MAX_CELLS`] cells.
fn check_cell_count(name: &str, nx: usize, ny: usize) -> Result<(), Problem> {
    if nx.saturating_mul(ny) > MAX_CELLS {
        return Err(Problem::invalid(
            name,
            format!(
                "partition `{name}` would have {nx} × {ny} cells; at most {MAX_CELLS} are allowed"
            ),
        ));
    }
    Ok(())
}

fn default_cell_name(i: usize, j: usize, nx: usize, ny: usize) -> String {
    match (nx > 1, ny > 1) {
        (true, true) => format!("x{i}_y{j}"),
        (true, false) => format!("x{i}"),
        (false, true) => format!("y{j}"),
        (false, false) => "all".to_owned(),
    }
}

fn check_lines(name: &str, axis: &str, cuts: &[f64], field: Interval) -> Result<(), Problem> {
    if let Some(w) = cuts.windows(2).find(|w| w[0] >= w[1]) {
        return Err(Problem::invalid(
            name,
            format!(
                "partition `{name}`: `{axis}` split lines must be strictly increasing, found {} then {}",
                w[0], w[1]
            ),
        ));
    }
    if let Some(c) = cuts.iter().find(|&&c| c <= field.lo || c >= field.hi) {
        return Err(Problem::invalid(
            name,
            format!(
                "partition `{name}`: split line {axis} = {c} is not inside the field's ball bounds ({}, {}), so a cell would be empty",
                field.lo, field.hi
            ),
        ));
    }
    Ok(())
}

/// Checks that a label can be used in CSV headers, file names and references: letters, digits,
/// `_`, `-` and `.`.
pub fn check_label(label: &str, what: &str) -> Result<(), Problem> {
    let ok = !label.is_empty()
        && label
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if ok {
        Ok(())
    } else {
        Err(Problem::invalid(
            label,
            format!(
                "{what} `{label}` must be non-empty and use only letters, digits, `_`, `-` and `.`"
            ),
        ))
    }
}

/// Longest label that becomes a file or folder name (with room for what the engine appends:
/// `_trial_<n>.gif`, `_outcomes.svg`).
pub const MAX_PATH_NAME: usize = 64;

/// Checks a label that becomes a file or folder name (a stage's folder, a run folder, a file in
/// `plots/` or `replays/`): [`check_label`]'s characters, not starting with `.` (so neither
/// `.`, `..` nor a hidden name), at most [`MAX_PATH_NAME`] characters, and none of `reserved`
/// (the entries its folder already holds).
pub fn check_path_name(label: &str, what: &str, reserved: &[&str]) -> Result<(), Problem> {
    check_label(label, what)?;
    let problem = if label.starts_with('.') {
        Some(format!(
            "{what} `{label}` becomes a file or folder name and must not start with `.`"
        ))
    } else if label.len() > MAX_PATH_NAME {
        Some(format!(
            "{what} `{label}` becomes a file or folder name and must be at most {MAX_PATH_NAME} \
             characters (it has {})",
            label.len()
        ))
    } else if reserved.iter().any(|r| r.eq_ignore_ascii_case(label)) {
        Some(format!(
            "{what} `{label}` is the name of a file the run folder already holds ({}): name it \
             otherwise",
            reserved.join(", ")
        ))
    } else {
        None
    };
    problem.map_or(Ok(()), |m| Err(Problem::invalid(label, m)))
}

/// The columns of the trial rows (`engine eval`, `rows.csv`) beside the partitions' own: a
/// partition may not take one of these names.
pub const ROW_COLUMNS: [&str; 7] = [
    "index", "x", "y", "outcome", "time_s", "attempts", "touches",
];

#[cfg(test)]
mod tests {
    use super::*;

    fn field() -> Rect {
        Rect::new(Interval::new(-5.5, 5.5), Interval::new(-4.0, 4.0))
    }

    fn resolve(split: SplitSpec) -> Result<Partition, Problem> {
        Partition::resolve(
            &PartitionSpec {
                name: "p".into(),
                split,
            },
            &field(),
        )
    }

    fn f(v: f64) -> Finite {
        Finite::new(v).unwrap()
    }

    fn quadrants() -> Partition {
        resolve(SplitSpec::Quadrants {
            x_m: f(0.0),
            y_m: f(0.0),
        })
        .unwrap()
    }

    #[test]
    fn quadrants_follow_the_paper_names_and_boundary_rule() {
        let q = quadrants();
        assert_eq!(
            q.cell_names(),
            ["upper_left", "upper_right", "lower_left", "lower_right"]
        );
        assert_eq!(q.cell_name_of(Point::new(3.0, 2.0)), "upper_left");
        assert_eq!(q.cell_name_of(Point::new(3.0, -2.0)), "upper_right");
        assert_eq!(q.cell_name_of(Point::new(-3.0, 2.0)), "lower_left");
        assert_eq!(q.cell_name_of(Point::new(-3.0, -2.0)), "lower_right");
        // Boundary points join the x ≥ 0 and y ≥ 0 sides.
        assert_eq!(q.cell_name_of(Point::new(0.0, 0.0)), "upper_left");
        assert_eq!(q.cell_name_of(Point::new(0.0, -1.0)), "upper_right");
        assert_eq!(q.cell_name_of(Point::new(-1.0, 0.0)), "lower_left");
        assert_eq!(q.cell_name_of(Point::new(-1e-12, -1e-12)), "lower_right");
    }

    #[test]
    fn every_point_lies_in_exactly_one_cell() {
        let partitions = [
            quadrants(),
            resolve(SplitSpec::Grid {
                nx: NonZeroUsize::new(3).unwrap(),
                ny: NonZeroUsize::new(4).unwrap(),
                names: None,
            })
            .unwrap(),
            resolve(SplitSpec::Rects {
                cells: vec![
                    NamedRect {
                        name: "a".into(),
                        x_m: Bounds::new(0.0, 5.5).unwrap(),
                        y_m: Bounds::new(-1.0, 1.0).unwrap(),
                    },
                    NamedRect {
                        name: "b".into(),
                        x_m: Bounds::new(-2.0, 0.0).unwrap(),
                        y_m: Bounds::new(-1.0, 1.0).unwrap(),
                    },
                ],
                rest: "rest".into(),
            })
            .unwrap(),
        ];
        let coords = [
            -9.0,
            -5.5,
            -4.0,
            -2.0,
            -1.0,
            -0.5,
            0.0,
            0.5,
            1.0,
            11.0 / 3.0 - 5.5,
            4.0,
            5.5,
            9.0,
        ];
        for p in &partitions {
            for &x in &coords {
                for &y in &coords {
                    let pt = Point::new(x, y);
                    let holders = p
                        .cells()
                        .iter()
                        .filter(|c| match &c.region {
                            CellRegion::Rect(r) => r.contains_half_open(pt),
                            CellRegion::Rest(holes) => {
                                !holes.iter().any(|h| h.contains_half_open(pt))
                            }
                        })
                        .count();
                    assert_eq!(
                        holders,
                        1,
                        "{pt:?} in {holders} cells of {:?}",
                        p.cell_names()
                    );
                    let c = &p.cells()[p.cell_of(pt)];
                    assert!(match &c.region {
                        CellRegion::Rect(r) => r.contains_half_open(pt),
                        CellRegion::Rest(_) => true,
                    });
                }
            }
        }
    }

    #[test]
    fn a_rect_touching_the_field_edge_holds_the_edge() {
        let p = resolve(SplitSpec::Rects {
            cells: vec![NamedRect {
                name: "front".into(),
                x_m: Bounds::new(0.0, 5.5).unwrap(),
                y_m: Bounds::new(-4.0, 4.0).unwrap(),
            }],
            rest: "back".into(),
        })
        .unwrap();
        assert_eq!(p.cell_name_of(Point::new(5.5, 4.0)), "front");
        assert_eq!(p.cell_name_of(Point::new(-0.1, 0.0)), "back");
        assert!((p.cell_area_in(1, &field()) - 5.5 * 8.0).abs() < 1e-12);
    }

    #[test]
    fn grid_names_cells_and_splits_evenly() {
        let g = resolve(SplitSpec::Grid {
            nx: NonZeroUsize::new(1).unwrap(),
            ny: NonZeroUsize::new(4).unwrap(),
            names: None,
        })
        .unwrap();
        assert_eq!(g.cell_names(), ["y0", "y1", "y2", "y3"]);
        assert_eq!(g.cell_name_of(Point::new(0.0, 2.0)), "y3");
        assert_eq!(g.cell_name_of(Point::new(0.0, 1.999)), "y2");
        for i in 0..4 {
            assert!((g.cell_area_in(i, &field()) - 22.0).abs() < 1e-12);
        }
        let g = resolve(SplitSpec::Grid {
            nx: NonZeroUsize::new(2).unwrap(),
            ny: NonZeroUsize::new(2).unwrap(),
            names: None,
        })
        .unwrap();
        assert_eq!(g.cell_names(), ["x0_y0", "x0_y1", "x1_y0", "x1_y1"]);
    }

    #[test]
    fn lines_take_names_x_major_and_check_their_count() {
        let p = resolve(SplitSpec::Lines {
            x_m: vec![f(-1.3)],
            y_m: vec![],
            names: Some(vec!["behind".into(), "front".into()]),
        })
        .unwrap();
        assert_eq!(p.cell_name_of(Point::new(-1.3, 0.0)), "front");
        assert_eq!(p.cell_name_of(Point::new(-1.31, 0.0)), "behind");
        let err = resolve(SplitSpec::Lines {
            x_m: vec![f(0.0)],
            y_m: vec![],
            names: Some(vec!["one".into()]),
        })
        .unwrap_err();
        assert!(
            matches!(err.kind, ErrorKind::Invalid(ref m) if m.contains("2 cells")),
            "{err:?}"
        );
    }

    #[test]
    fn bad_partitions_are_refused() {
        let outside = resolve(SplitSpec::Lines {
            x_m: vec![f(6.0)],
            y_m: vec![],
            names: None,
        })
        .unwrap_err();
        assert!(matches!(outside.kind, ErrorKind::Invalid(ref m) if m.contains("not inside")));
        let unsorted = resolve(SplitSpec::Lines {
            x_m: vec![f(1.0), f(0.0)],
            y_m: vec![],
            names: None,
        })
        .unwrap_err();
        assert!(
            matches!(unsorted.kind, ErrorKind::Invalid(ref m) if m.contains("strictly increasing"))
        );
        let dup = resolve(SplitSpec::Lines {
            x_m: vec![f(0.0)],
            y_m: vec![],
            names: Some(vec!["a".into(), "a".into()]),
        })
        .unwrap_err();
        assert!(matches!(dup.kind, ErrorKind::Duplicate { .. }));
        let overlap = resolve(SplitSpec::Rects {
            cells: vec![
                NamedRect {
                    name: "a".into(),
                    x_m: Bounds::new(0.0, 2.0).unwrap(),
                    y_m: Bounds::new(0.0, 2.0).unwrap(),
                },
                NamedRect {
                    name: "b".into(),
                    x_m: Bounds::new(1.0, 3.0).unwrap(),
                    y_m: Bounds::new(1.0, 3.0).unwrap(),
                },
            ],
            rest: "r".into(),
        })
        .unwrap_err();
        assert!(matches!(overlap.kind, ErrorKind::Invalid(ref m) if m.contains("overlap")));
    }
}
