use crate::util::{engine, stderr, stdout};

#[test]
fn engine_layout_shows_59_observations_and_12_actions() {
    let out = engine(&["layout"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.starts_with("observation: 59 values"), "{text}");
    assert!(text.contains("actions: 12 values"), "{text}");
    insta::assert_snapshot!("observation_and_action_layout", text);
}

#[test]
fn a_scenario_s_layout_lists_its_extras_and_command_outputs() {
    let out = engine(&["layout", "scenarios/walk_prior/full_region.ron"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.starts_with("observation: 79 values (paper Table I, then 20 extra)"),
        "{text}"
    );
    for part in [
        "59..61   gait_clock_sin_cos",
        "61..76   smoothed_action",
        "76..79   prior_command",
        "actions: 15 values",
        "14       command_yaw_rate_scale",
    ] {
        assert!(text.contains(part), "`{part}` in {text}");
    }
    // The paper's scenarios keep the paper's layout.
    let paper = stdout(&engine(&["layout", "scenarios/full_region.ron"]));
    assert!(paper.starts_with("observation: 59 values (paper Table I, then 0 extra)"));
    assert!(paper.contains("actions: 12 values"));
}
