use soccer_engine::config::Scenario;
use soccer_engine::eval::{Controller, evaluate};
use soccer_engine::interrupt::Stop;
use soccer_engine::report::text::rows_csv;
use soccer_engine::robot::Robot;

/// The shipped shooter (README, "The learned shooter"): the policy on the learned walking skill,
/// its kick played by the kick drill's policy, the balls left of the goal's axis played in the
/// mirror image.
const SHIPPED: &str = "policies/skill_shooter.bin";
/// The shooter on the hand-written walker, shipped beside it.
const ON_THE_WALKER: &str = "policies/walk_prior.bin";

/// The rows `policy` plays on the first `n` positions of the 200 set at 30 s, checked to be those
/// positions, with its layout.
fn first_rows(policy: &str, n: usize) -> (String, soccer_engine::task::layout::PolicyLayout) {
    let scenario = crate::util::first_of_eval_200(n);
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let controller = Controller::from_checkpoint(policy.as_ref()).expect("the policy reads");
    let Controller::Policy(_, Some(layout)) = &controller else {
        panic!("{policy} records its layout")
    };
    let layout = (**layout).clone();
    let rows = evaluate(
        &scenario,
        &robot,
        &controller,
        Some(30.0),
        (n, 2),
        &Stop::new(),
    )
    .expect("evaluates");
    // The same positions as eval_200.ron's first ones, so the README's rows start with these.
    let full = Scenario::load("scenarios/eval_200.ron".as_ref()).expect("loads");
    let first = full.evaluation_positions().unwrap().unwrap();
    for (row, p) in rows.iter().zip(&first) {
        assert_eq!((row.x, row.y), (p.x, p.y));
    }
    (rows_csv(&scenario, &rows), layout)
}

#[test]
fn the_shipped_policy_plays_the_first_positions_of_the_200_set_as_the_readme_says() {
    let (rows, layout) = first_rows(SHIPPED, 6);
    let soccer_engine::control::Prior::Walk(w) = &layout.actions.prior else {
        panic!("the shipped policy plays on a walk prior: {layout:?}")
    };
    assert_eq!(w.skill.as_deref(), Some("policies/walk_skill_stepping.bin"));
    assert_eq!(w.kick.as_deref(), Some("policies/skill_kick.bin"));
    assert!(
        w.mirror_left,
        "it plays the balls left of the goal's axis mirrored"
    );
    assert_eq!(
        w.kick_sha256,
        Some(soccer_engine::config::sha256_file_hex("policies/skill_kick.bin".as_ref()).unwrap())
    );
    insta::assert_snapshot!("skill_shooter_first_rows", rows);
}

#[test]
fn the_shooter_on_the_hand_written_walker_plays_its_pinned_rows() {
    let (rows, layout) = first_rows(ON_THE_WALKER, 4);
    assert!(
        !layout.actions.prior.is_gait(),
        "it plays on the walking prior"
    );
    insta::assert_snapshot!("shipped_policy_first_rows", rows);
}

#[test]
fn a_shipped_policy_with_one_flipped_bit_is_refused_naming_its_block() {
    let mut bytes = std::fs::read(ON_THE_WALKER).expect("the shipped policy");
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
        SHIPPED,
        "policies/skill_kick.bin",
        ON_THE_WALKER,
        "policies/cosine_prior.bin",
        "policies/walk_skill.bin",
        "policies/walk_skill_stepping.bin",
    ] {
        let blocks = soccer_engine::run_folder::checkpoint_file::read(p.as_ref()).expect(p);
        assert!(blocks.checksummed, "{p}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_shooter_rebound_to_its_skill_moved_elsewhere_plays_the_same_rows() {
    use crate::util::{display, engine, stderr};
    let base = std::env::temp_dir().join(format!("soccer_rebind_{}", std::process::id()));
    std::fs::create_dir_all(&base).expect("a folder");
    let at = |name: &str| display(&base.join(name));
    // The skill the shooter walks on, copied elsewhere.
    std::fs::copy("policies/walk_skill_stepping.bin", base.join("skill.bin")).expect("copied");
    let strip = |args: &[&str]| {
        let mut all = vec!["strip"];
        all.extend(args);
        engine(&all)
    };
    // The kick first, then the shooter that plays it, both walking on the moved file.
    let kick = strip(&[
        "policies/skill_kick.bin",
        "--walk-skill",
        &at("skill.bin"),
        "--out",
        &at("kick.bin"),
    ]);
    assert!(kick.status.success(), "{}", stderr(&kick));
    let shooter = strip(&[
        SHIPPED,
        "--walk-skill",
        &at("skill.bin"),
        "--kick",
        &at("kick.bin"),
        "--out",
        &at("shooter.bin"),
    ]);
    assert!(shooter.status.success(), "{}", stderr(&shooter));
    assert!(
        !stderr(&shooter).contains("another walking skill"),
        "the same skill"
    );
    let (moved, layout) = first_rows(&at("shooter.bin"), 3);
    let soccer_engine::control::Prior::Walk(w) = &layout.actions.prior else {
        panic!("a walk prior")
    };
    assert_eq!(w.skill.as_deref(), Some(at("skill.bin").as_str()));
    assert_eq!(w.kick.as_deref(), Some(at("kick.bin").as_str()));
    assert_eq!(
        moved,
        first_rows(SHIPPED, 3).0,
        "the same skill, the same rows"
    );

    // Another skill, with the kick still walking on the old one: refused, nothing written.
    let other = strip(&[
        SHIPPED,
        "--walk-skill",
        "policies/candidates/walk_skill_consolidated.bin",
        "--out",
        &at("other.bin"),
    ]);
    assert!(!other.status.success());
    assert!(
        stderr(&other).contains("another walking skill"),
        "{}",
        stderr(&other)
    );
    assert!(
        stderr(&other).contains("its kick policy") && stderr(&other).contains("rebind it"),
        "{}",
        stderr(&other)
    );
    assert!(!base.join("other.bin").exists());
    // A locomotion policy has no walk prior to rebind.
    let skill = strip(&[
        "policies/walk_skill.bin",
        "--walk-skill",
        &at("skill.bin"),
        "--out",
        &at("skill2.bin"),
    ]);
    assert!(stderr(&skill).contains("--walk-skill") && !skill.status.success());
    std::fs::remove_dir_all(&base).ok();
}
