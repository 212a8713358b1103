//! Physical settings of the simulated field.

pub use crate::config::MassMatrix;

/// The ball's physical properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallPhysics {
    /// Radius, metres (size-5-like: 0.11).
    pub radius_m: f32,
    /// Mass, kg (0.43).
    pub mass_kg: f32,
    /// Friction coefficient.
    pub friction: f32,
    /// Restitution coefficient.
    pub restitution: f32,
    /// Linear damping, 1/s: a ball rolling at v stops after about v / damping metres.
    pub linear_damping: f32,
    /// Angular damping, 1/s.
    pub angular_damping: f32,
}

impl Default for BallPhysics {
    fn default() -> Self {
        // Damping 0.2 /s: measured, a ball rolling at 3 m/s stops after about 10 m (DESIGN.md: 8-12 m).
        BallPhysics {
            radius_m: 0.11,
            mass_kg: 0.43,
            friction: 0.6,
            restitution: 0.6,
            linear_damping: 0.2,
            angular_damping: 0.2,
        }
    }
}

/// Boards around the field (inner faces), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallGeometry {
    /// Inner faces on x.
    pub x: (f32, f32),
    /// Inner faces on y.
    pub y: (f32, f32),
    /// Height.
    pub height: f32,
    /// Restitution.
    pub restitution: f32,
}

/// How the robot's joints are simulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum JointModel {
    /// One reduced-coordinate multibody per robot; PD drives as implicit joint springs.
    #[default]
    Multibody,
    /// One rigid body per link held by impulse joints; PD drives as force-based joint motors.
    Impulse,
}

/// Settings of the physics world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    /// Physics step, seconds (paper: 0.01).
    pub dt: f32,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// How the robot's joints are simulated.
    pub joint_model: JointModel,
    /// How the robot's multibody assembles and factorises its mass matrix.
    pub mass_matrix: MassMatrix,
    /// Gravity along z, m/s² (DESIGN.md: -9.81).
    pub gravity_z: f32,
    /// Solver iterations per substep.
    pub solver_iterations: usize,
    /// Ground friction coefficient.
    pub ground_friction: f32,
    /// Friction coefficient of the robot's shapes.
    pub foot_friction: f32,
    /// The ball.
    pub ball: BallPhysics,
    /// Radius of the goal posts and bar, metres.
    pub post_radius_m: f32,
    /// Half thickness of the goal's nets, metres.
    pub net_thickness_m: f32,
    /// Restitution of the posts, bar and nets.
    pub goal_restitution: f32,
    /// Boards around the field, if any.
    pub walls: Option<WallGeometry>,
    /// Robot start position (x, y), metres.
    pub robot_xy: (f64, f64),
    /// Robot start heading, radians.
    pub robot_yaw_rad: f64,
    /// Height above the ground at which the soles start, metres.
    pub spawn_clearance_m: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt: 0.01,
            substeps: 1,
            joint_model: JointModel::Multibody,
            mass_matrix: MassMatrix::TreeSparse,
            gravity_z: -9.81,
            solver_iterations: 1,
            ground_friction: 1.0,
            foot_friction: 0.8,
            ball: BallPhysics::default(),
            post_radius_m: 0.05,
            net_thickness_m: 0.02,
            goal_restitution: 0.5,
            walls: None,
            robot_xy: (-1.3, 0.0),
            robot_yaw_rad: 0.0,
            spawn_clearance_m: 0.002,
        }
    }
}

impl SimParams {
    /// The physics step in seconds as the decimal it was written as (the f32 step's shortest
    /// decimal form, so 0.01 and not 0.009999999776), for what the engine writes out.
    pub fn dt_seconds(&self) -> f64 {
        self.dt
            .to_string()
            .parse()
            .expect("an f32 prints as a number")
    }

    /// The physics settings, ball and robot start of a scenario (other fields at their defaults).
    pub fn from_scenario(s: &crate::config::ScenarioSpec) -> SimParams {
        let p = &s.physics;
        let b = &p.ball;
        SimParams {
            dt: p.dt_s.get() as f32,
            substeps: p.substeps.get(),
            solver_iterations: p.solver_iterations.get(),
            mass_matrix: p.mass_matrix,
            ball: BallPhysics {
                radius_m: b.radius_m.get() as f32,
                mass_kg: b.mass_kg.get() as f32,
                friction: b.friction.get() as f32,
                restitution: b.restitution.get() as f32,
                linear_damping: b.linear_damping_per_s.get() as f32,
                angular_damping: b.angular_damping_per_s.get() as f32,
            },
            walls: s.field.walls.as_ref().map(|w| WallGeometry {
                x: (w.x_m.lo() as f32, w.x_m.hi() as f32),
                y: (w.y_m.lo() as f32, w.y_m.hi() as f32),
                height: w.height_m.get() as f32,
                restitution: w.restitution.get() as f32,
            }),
            robot_xy: (s.robot.x_m.get(), s.robot.y_m.get()),
            robot_yaw_rad: s.robot.yaw_deg.get().to_radians(),
            ..SimParams::default()
        }
    }
}
