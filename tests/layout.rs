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
