//! The observation and action layout (paper Table I): the name, index range, units and frame
//! of every part. This table is the contract a trained policy is bound to; `engine layout`
//! prints it and a snapshot test guards it.

/// One named part of the observation or action vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Part {
    /// Name.
    pub name: &'static str,
    /// Number of values.
    pub len: usize,
    /// Units.
    pub units: &'static str,
    /// Frame the values are expressed in.
    pub frame: &'static str,
    /// Table I group.
    pub group: &'static str,
}

const fn part(
    group: &'static str,
    name: &'static str,
    len: usize,
    units: &'static str,
    frame: &'static str,
) -> Part {
    Part {
        name,
        len,
        units,
        frame,
        group,
    }
}

const PROPRIO: &str = "proprioceptive state";
const JOINTS: &str = "joint state";
const STEER: &str = "steering command";
const TASK: &str = "soccer task information";
const KICK: &str = "kicking enhancement features";
const LOCAL: &str = "robot (base yaw frame)";

/// The 59 observation values, in order (Table I).
pub const OBSERVATION: [Part; 19] = [
    part(PROPRIO, "gravity_direction", 3, "unit vector", "robot base"),
    part(PROPRIO, "base_angular_velocity", 3, "rad/s", "robot base"),
    part(PROPRIO, "base_linear_velocity", 3, "m/s", "robot base"),
    part(
        JOINTS,
        "joint_angles",
        12,
        "rad, from nominal",
        "joint order",
    ),
    part(JOINTS, "joint_velocities", 12, "rad/s", "joint order"),
    part(STEER, "target_yaw_rate", 1, "rad/s", "robot"),
    part(
        TASK,
        "ball_position_and_distance",
        3,
        "m (x, y, distance)",
        LOCAL,
    ),
    part(
        TASK,
        "goal_position_and_distance",
        3,
        "m (x, y, distance)",
        LOCAL,
    ),
    part(
        TASK,
        "behind_ball_point_and_distance",
        3,
        "m (x, y, distance)",
        LOCAL,
    ),
    part(
        TASK,
        "ball_to_goal_direction",
        2,
        "unit vector (x, y)",
        LOCAL,
    ),
    part(TASK, "behind_ball_direction_error", 1, "rad", LOCAL),
    part(TASK, "shooting_direction_error", 1, "rad", LOCAL),
    part(TASK, "phase_move_to_kick_point", 1, "0 or 1", "-"),
    part(TASK, "phase_face_goal", 1, "0 or 1", "-"),
    part(TASK, "phase_kick_train", 1, "0 or 1", "-"),
    part(TASK, "phase_post_kick", 1, "0 or 1", "-"),
    part(
        KICK,
        "right_foot_to_ball_and_distance",
        3,
        "m (x, y, distance)",
        LOCAL,
    ),
    part(
        KICK,
        "left_foot_to_ball_and_distance",
        3,
        "m (x, y, distance)",
        LOCAL,
    ),
    part(KICK, "ball_planar_velocity", 2, "m/s (x, y)", LOCAL),
];

/// The 12 actions, in order: one residual per leg joint, in [-1, 1].
pub const ACTIONS: [&str; 12] = [
    "left_hip_pitch",
    "left_hip_roll",
    "left_hip_yaw",
    "left_knee",
    "left_ankle_pitch",
    "left_ankle_roll",
    "right_hip_pitch",
    "right_hip_roll",
    "right_hip_yaw",
    "right_knee",
    "right_ankle_pitch",
    "right_ankle_roll",
];

/// Size of the observation vector.
pub const OBSERVATION_LEN: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < OBSERVATION.len() {
        n += OBSERVATION[i].len;
        i += 1;
    }
    n
};

/// What a trained policy is bound to: the action path it drives (its prior and scales) and the
/// values appended to the paper's observation. A checkpoint records it; training from or resuming
/// a checkpoint with another layout is refused, and an evaluation plays the policy with it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolicyLayout {
    /// The action path.
    pub actions: crate::control::ActionSpec,
    /// The observation extras, in order.
    pub observation_extras: Vec<crate::control::ObsExtra>,
}

impl PolicyLayout {
    /// Whether a policy of `self` may start a run of `other` (`init_from`): the same layout, up
    /// to whether the walking prior clamps its command to the skill's trained ranges, which
    /// kick policy plays the kick and the phase scales c_t of the residuals (the same networks
    /// on the same inputs; a resume asks for the very same layout).
    pub fn starts(&self, other: &PolicyLayout) -> bool {
        let free = |l: &PolicyLayout| {
            let mut l = self.with_own_scales(l.without_kick());
            if let crate::control::Prior::Walk(w) = &mut l.actions.prior {
                w.clamp_command = false;
            }
            l
        };
        free(self) == free(other)
    }

    /// `l` with the residuals' phase scales c_t of `self`: what [`PolicyLayout::starts`] and
    /// [`PolicyLayout::kicks_for`] leave out of the comparison.
    fn with_own_scales(&self, mut l: PolicyLayout) -> PolicyLayout {
        l.actions.approach_scale = self.actions.approach_scale;
        l.actions.kick_scale = self.actions.kick_scale;
        l
    }

    /// This layout without the policies that play some phases for it (a walking prior's `kick`
    /// and `approach`) and without the mirror image it may play some episodes in
    /// (`mirror_left`, `mirror_right`): how the same networks are played, not what they read and
    /// do.
    pub fn without_kick(&self) -> PolicyLayout {
        let mut l = self.clone();
        if let crate::control::Prior::Walk(w) = &mut l.actions.prior {
            w.kick = None;
            w.kick_sha256 = None;
            w.approach = None;
            w.approach_sha256 = None;
            w.mirror_left = false;
            w.mirror_right = false;
        }
        l
    }

    /// Whether a kick policy of layout `kick` may play the kick of `self`: the same layout
    /// without the kick, up to how the files are named (paths are as read from one working
    /// directory; the skill is compared by its SHA-256) and the residuals' phase scales c_t
    /// (the kick plays through `self`'s).
    pub fn kicks_for(&self, kick: &PolicyLayout) -> bool {
        let unnamed = |l: &PolicyLayout| {
            let mut l = self.with_own_scales(l.without_kick());
            if let crate::control::Prior::Walk(w) = &mut l.actions.prior {
                w.skill = None;
                w.rules = None;
            }
            l
        };
        unnamed(self) == unnamed(kick)
    }

    /// Action values per decision.
    pub fn action_len(&self) -> usize {
        self.actions.action_len()
    }

    /// Observation values: the paper's 59 and the extras.
    pub fn observation_len(&self) -> usize {
        let a = self.action_len();
        OBSERVATION_LEN
            + self
                .observation_extras
                .iter()
                .map(|e| e.len(a))
                .sum::<usize>()
    }

    /// The action names: the 12 residuals, then the prior's command outputs.
    pub fn action_names(&self) -> Vec<&'static str> {
        let mut names = ACTIONS.to_vec();
        if self.actions.prior.command_len() == 3 {
            names.extend([
                "command_vx_scale",
                "command_vy_scale",
                "command_yaw_rate_scale",
            ]);
        }
        names
    }

    /// The extras as named parts after the paper's observation, with their index ranges.
    pub fn extra_ranges(&self) -> Vec<(&'static str, std::ops::Range<usize>, &'static str)> {
        let a = self.action_len();
        let mut start = OBSERVATION_LEN;
        self.observation_extras
            .iter()
            .map(|e| {
                let (name, units) = match e {
                    crate::control::ObsExtra::GaitClock => ("gait_clock_sin_cos", "-"),
                    crate::control::ObsExtra::SmoothedAction => ("smoothed_action", "action units"),
                    crate::control::ObsExtra::PriorCommand => {
                        ("prior_command", "m/s, m/s, rad/s (heading frame)")
                    }
                };
                let r = start..start + e.len(a);
                start = r.end;
                (name, r, units)
            })
            .collect()
    }
}

/// The observation parts with their index ranges `[start, end)`. The four phase flags are
/// Table I's "task state indicators (4)".
pub fn observation_ranges() -> Vec<(Part, std::ops::Range<usize>)> {
    let mut start = 0;
    OBSERVATION
        .iter()
        .map(|p| {
            let r = start..start + p.len;
            start = r.end;
            (*p, r)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observation_has_59_values_in_table_i_groups() {
        assert_eq!(OBSERVATION_LEN, 59);
        let group = |g: &str| {
            OBSERVATION
                .iter()
                .filter(|p| p.group == g)
                .map(|p| p.len)
                .sum::<usize>()
        };
        assert_eq!(group(PROPRIO), 9);
        assert_eq!(group(JOINTS), 24);
        assert_eq!(group(STEER), 1);
        assert_eq!(group(TASK), 17);
        assert_eq!(group(KICK), 8);
        assert_eq!(observation_ranges().last().map(|(_, r)| r.end), Some(59));
        assert_eq!(ACTIONS.len(), 12);
    }
}
