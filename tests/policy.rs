use soccer_engine::config::Scenario;
use soccer_engine::eval::{Controller, evaluate};
use soccer_engine::interrupt::Stop;
use soccer_engine::report::text::rows_csv;
use soccer_engine::robot::Robot;

/// The shipped policy (README, "The learned shooter").
const SHIPPED: &str = "policies/walk_prior.bin";

#[test]
fn the_shipped_policy_plays_the_first_positions_of_the_200_set_as_the_readme_says() {
    let scenario = crate::util::first_of_eval_200(4);
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let policy = Controller::from_checkpoint(SHIPPED.as_ref()).expect("the shipped policy reads");
    let Controller::Policy(_, Some(layout)) = &policy else {
        panic!("the shipped policy records its layout")
    };
    assert!(
        !layout.actions.prior.is_gait(),
        "it plays on the walking prior"
    );
    let rows =
        evaluate(&scenario, &robot, &policy, Some(30.0), (4, 2), &Stop::new()).expect("evaluates");
    // The same positions as eval_200.ron's first four, so the README's rows start with these.
    let full = Scenario::load("scenarios/eval_200.ron".as_ref()).expect("loads");
    let first = full.evaluation_positions().unwrap().unwrap();
    for (row, p) in rows.iter().zip(&first) {
        assert_eq!((row.x, row.y), (p.x, p.y));
    }
    insta::assert_snapshot!("shipped_policy_first_rows", rows_csv(&scenario, &rows));
}

#[test]
fn a_shipped_policy_with_one_flipped_bit_is_refused_naming_its_block() {
    let mut bytes = std::fs::read(SHIPPED).expect("the shipped policy");
    bytes[200_003] ^= 0x40; // a bit of the networks
    let dir = std::env::temp_dir().join(format!("soccer_flipped_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch");
    let damaged = dir.join("walk_prior.bin");
    std::fs::write(&damaged, &bytes).expect("writes");
    let out = crate::util::engine(&[
        "eval",
        "scenarios/fixed_positions.ron",
        "--policy",
        &crate::util::display(&damaged),
    ]);
    let err = crate::util::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("walk_prior.bin: its model block does not match its SHA-256"),
        "{err}"
    );
    // Every shipped policy carries its digests, so none loads with the v1 note.
    for p in [
        "policies/walk_prior.bin",
        "policies/cosine_prior.bin",
        "policies/walk_skill.bin",
    ] {
        let blocks = soccer_engine::run_folder::checkpoint_file::read(p.as_ref()).expect(p);
        assert!(blocks.checksummed, "{p}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
