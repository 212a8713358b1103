//! `engine robot`: describe a robot's links, joints, bodies, mass and joint order.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use super::failure::Failure;

/// The arguments of `engine robot`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
FILE is a URDF or a robot drive file (RON: the URDF, nominal angles and PD gains). For a URDF, a
drive file of the same name beside it (r1.urdf -> r1.ron) gives the nominal pose; without one the
nominal pose is all zeros.

Examples:
  engine robot assets/robots/r1/r1.urdf")]
pub struct Args {
    /// The URDF or drive file.
    file: PathBuf,
}

/// Loads the robot of `args` and prints its description.
pub fn exec(args: Args) -> Result<ExitCode, Failure> {
    use crate::robot::{JointKind, Robot, RobotModel};
    let path = args.file.as_path();
    let is_urdf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    let sibling = path.with_extension("ron");
    let (model, drives) = if !is_urdf {
        let r = Robot::load(path)?;
        (r.model.clone(), Some((path.to_owned(), r)))
    } else if sibling.is_file() {
        let r = Robot::load(&sibling)?;
        let same = std::fs::canonicalize(&r.urdf).ok() == std::fs::canonicalize(path).ok();
        if same {
            (r.model.clone(), Some((sibling, r)))
        } else {
            (RobotModel::load(path)?, None)
        }
    } else {
        (RobotModel::load(path)?, None)
    };
    let mut out = io::BufWriter::new(io::stdout().lock());
    writeln!(out, "robot `{}` ({})", model.name, path.display())?;
    writeln!(
        out,
        "{} links, {} joints ({} actuated), {} rigid bodies after merging fixed joints, total mass {:.3} kg",
        model.links.len(),
        model.joints.len(),
        model.actuated.len(),
        model.bodies.len(),
        model.total_mass()
    )?;
    writeln!(out, "\njoints:")?;
    writeln!(
        out,
        "  {:<28} {:<10} {:<22} {:>9} {:>9} {:>7} {:>7}",
        "name", "type", "axis (child frame)", "lower", "upper", "N·m", "rad/s"
    )?;
    for j in &model.joints {
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Fixed => "fixed",
        };
        if j.kind == JointKind::Fixed {
            writeln!(
                out,
                "  {:<28} {kind:<10} {} -> {}",
                j.name, model.links[j.parent].name, model.links[j.child].name
            )?;
        } else {
            let axis = format!("({:.4}, {:.4}, {:.4})", j.axis.x, j.axis.y, j.axis.z);
            writeln!(
                out,
                "  {:<28} {kind:<10} {axis:<22} {:>9.4} {:>9.4} {:>7.1} {:>7.1}",
                j.name, j.limits.0, j.limits.1, j.effort, j.velocity
            )?;
        }
    }
    writeln!(out, "\nbodies:")?;
    for b in &model.bodies {
        let merged = model
            .links
            .iter()
            .filter(|l| model.bodies[l.body].name == b.name)
            .count()
            - 1;
        writeln!(
            out,
            "  {:<28} {:>8.4} kg  {} shapes  {merged} fixed links merged",
            b.name,
            b.mass,
            b.shapes.len()
        )?;
    }
    writeln!(out, "\njoint order (actions, observations, targets):")?;
    for (k, name) in model.actuated_names().iter().enumerate() {
        match &drives {
            Some((_, r)) => writeln!(
                out,
                "  {k:>2} {name:<28} nominal {:>7.4} rad  kp {:>6.1}  kd {:>4.1}",
                r.nominal[k], r.kp[k], r.kd[k]
            )?,
            None => writeln!(out, "  {k:>2} {name}")?,
        }
    }
    let zero = vec![0.0; model.actuated.len()];
    let describe = |angles: &[f64]| {
        let (lo, hi) = model.z_extent(angles);
        (-lo, hi - lo)
    };
    let (root0, height0) = describe(&zero);
    writeln!(
        out,
        "\nzero pose: root {root0:.4} m above the lowest point, overall height {height0:.4} m"
    )?;
    match &drives {
        Some((file, r)) => {
            let (root, height) = describe(&r.nominal);
            writeln!(
                out,
                "nominal pose ({}): root {root:.4} m above the soles, overall height {height:.4} m",
                file.display()
            )?;
        }
        None => writeln!(out, "nominal pose: no drive file, so the zero pose")?,
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}
