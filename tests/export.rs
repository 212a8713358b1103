use soccer_engine::config::Scenario;
use soccer_engine::eval::Controller;
use soccer_engine::robot::Robot;
use soccer_engine::task::env::VecEnv;
use tract_onnx::prelude::*;

/// Observations the shipped policy meets: 16 environments of its training scenario, stepped
/// with its own actions for 63 decisions (1,008 rows, falls and resets included).
fn recorded_observations(policy: &soccer_engine::rl::policy::Policy) -> (Vec<f32>, usize) {
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let scenario = Scenario::load("scenarios/walk_prior/full_region.ron".as_ref()).expect("loads");
    let mut rng = soccer_engine::rng::stream(5, "export_test");
    let n = 16;
    let mut env = VecEnv::new(&scenario, &robot, n, &mut rng).expect("builds");
    let d = env.obs_len();
    let mut rows = Vec::new();
    for _ in 0..63 {
        let flat: Vec<f32> = env.obs.iter().flatten().copied().collect();
        rows.extend_from_slice(&flat);
        let a = policy.act(&flat, n);
        let actions: Vec<&[f32]> = a.chunks(env.act_len()).collect();
        env.step(&actions, &mut rng).expect("steps");
    }
    (rows, d)
}

#[test]
fn the_exported_onnx_file_gives_the_engines_actions_in_a_real_onnx_runtime() {
    let dir = std::env::temp_dir().join(format!("soccer_engine_export_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let robot = Robot::load("assets/robots/r1/r1.ron".as_ref()).expect("loads");
    let shipped = std::path::Path::new("policies/walk_prior.bin");
    let stored = soccer_engine::rl::checkpoint::read(shipped).expect("reads");
    let written = soccer_engine::export::export((&stored, shipped), None, &robot, &dir)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written.len(), 2);
    let Controller::Policy(policy, _) = Controller::from_checkpoint(shipped).expect("reads") else {
        unreachable!()
    };
    let (obs, d) = recorded_observations(&policy);
    let n = obs.len() / d;
    assert_eq!(n, 1008);
    let engine = policy.act(&obs, n);
    let a = policy.act_dim();
    let model = tract_onnx::onnx()
        .model_for_path(dir.join("policy.onnx"))
        .expect("tract reads the file")
        .with_input_fact(0, f32::fact([n, d]).into())
        .expect("input shape")
        .into_optimized()
        .expect("optimises")
        .into_runnable()
        .expect("runnable");
    let input = tract_ndarray::Array2::from_shape_vec((n, d), obs).expect("shape");
    let out = model.run(tvec!(Tensor::from(input).into())).expect("runs");
    let onnx = out[0]
        .to_plain_array_view::<f32>()
        .expect("float32 actions");
    assert_eq!(onnx.shape(), &[n, a]);
    let max_err = onnx
        .iter()
        .zip(&engine)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    eprintln!("ONNX vs engine, {n} observations: max |error| {max_err:.2e}");
    assert!(max_err <= 1e-5, "max error {max_err}");
    assert!(
        engine.iter().any(|v| v.abs() > 0.05),
        "the actions are not all near zero"
    );
    // The contract describes the same shapes, names and the robot's joint order.
    let contract: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("contract.json")).expect("written"))
            .expect("JSON");
    assert_eq!(contract["observation_len"], d);
    assert_eq!(contract["action_len"], a);
    let obs_parts = contract["observation"].as_array().expect("entries");
    let covered: u64 = obs_parts.iter().map(|p| p["len"].as_u64().unwrap()).sum();
    assert_eq!(covered as usize, d, "the entries cover the observation");
    assert_eq!(contract["action"][0]["joint"], "left_hip_pitch_joint");
    assert_eq!(contract["action"][12]["name"], "command_vx_scale");
    assert_eq!(
        contract["robot"]["joint_order"].as_array().unwrap().len(),
        12
    );
    assert_eq!(contract["decision_period_s"], 0.02);
    std::fs::remove_dir_all(&dir).ok();
}
