//! Taking a trained policy out of the engine: `policy.onnx`, which maps raw observations to the
//! actions the engine applies (the normaliser, the policy network, its mean action and the clip
//! to [-1, 1], all inside the file), and `contract.json`, which fixes what the numbers are: every
//! observation and action value by name, units and frame, the decision period, the smoothing,
//! the prior, the robot's joint order and nominal angles, and the configuration hash of the run
//! that trained it.
//!
//! The normaliser runs in float64 as the engine's does ((x − mean) / √(var + 1e-8), then cast
//! to float32 and clipped to ±5), so the file agrees with the engine to float32 rounding of the
//! network's sums.

pub mod onnx;

use std::path::{Path, PathBuf};

use burn::tensor::Tensor;
use onnx::{DataType, Initializer, Io, Model, Node};

use crate::config::Scenario;
use crate::rl::config::Activation;
use crate::rl::normalizer::CLIP;
use crate::rl::policy::ACTION_LIMIT;
use crate::rl::policy::Policy;
use crate::robot::Robot;
use crate::task::layout::{PolicyLayout, observation_ranges};

/// The `format` field of a contract.
pub const CONTRACT_FORMAT: &str = "soccer_engine policy contract 1";
/// The ONNX graph's input name.
pub const INPUT: &str = "obs";
/// The ONNX graph's output name.
pub const OUTPUT: &str = "action";

fn values(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("float32 weights")
}

fn values1(t: Tensor<1>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("float32 biases")
}

/// The policy as an ONNX model: input [`INPUT`] `[batch, observations]`, output [`OUTPUT`]
/// `[batch, actions]`, both float32.
pub fn policy_model(policy: &Policy, doc: &str, metadata: Vec<(String, String)>) -> Model {
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let node = |op: &'static str, inputs: &[&str], output: &str| Node {
        op,
        inputs: inputs.iter().map(|s| (*s).to_owned()).collect(),
        outputs: vec![output.to_owned()],
        int_attrs: Vec::new(),
    };
    let norm = &policy.norm;
    let d = policy.obs_dim();
    let mut x = INPUT.to_owned();
    if norm.count > 0.0 {
        let std: Vec<f64> = (0..d).map(|k| (norm.variance(k) + 1e-8).sqrt()).collect();
        inits.push(Initializer::f64("obs_mean", &[d], &norm.mean));
        inits.push(Initializer::f64("obs_std", &[d], &std));
        inits.push(Initializer::f32("obs_clip_lo", &[], &[-CLIP]));
        inits.push(Initializer::f32("obs_clip_hi", &[], &[CLIP]));
        let mut cast = node("Cast", &[INPUT], "obs_f64");
        cast.int_attrs.push(("to", DataType::Double as i64));
        nodes.push(cast);
        nodes.push(node("Sub", &["obs_f64", "obs_mean"], "obs_centred"));
        nodes.push(node("Div", &["obs_centred", "obs_std"], "obs_z64"));
        let mut back = node("Cast", &["obs_z64"], "obs_z");
        back.int_attrs.push(("to", DataType::Float as i64));
        nodes.push(back);
        nodes.push(node(
            "Clip",
            &["obs_z", "obs_clip_lo", "obs_clip_hi"],
            "obs_normalised",
        ));
        x = "obs_normalised".to_owned();
    }
    let layers = &policy.model.policy.layers;
    for (k, layer) in layers.iter().enumerate() {
        let w = layer.weight.val();
        let [fan_in, fan_out] = w.dims();
        let (wn, bn) = (format!("w{k}"), format!("b{k}"));
        inits.push(Initializer::f32(&wn, &[fan_in, fan_out], &values(w)));
        let prod = format!("h{k}_matmul");
        nodes.push(node("MatMul", &[&x, &wn], &prod));
        let sum = format!("h{k}_linear");
        match &layer.bias {
            Some(b) => {
                inits.push(Initializer::f32(&bn, &[fan_out], &values1(b.val())));
                nodes.push(node("Add", &[&prod, &bn], &sum));
            }
            None => nodes.push(node("Identity", &[&prod], &sum)),
        }
        x = sum;
        if k + 1 < layers.len() {
            let out = format!("h{k}");
            match policy.activation {
                Activation::Relu => nodes.push(node("Relu", &[&x], &out)),
                Activation::Tanh => nodes.push(node("Tanh", &[&x], &out)),
                Activation::Swish => {
                    let s = format!("h{k}_sigmoid");
                    nodes.push(node("Sigmoid", &[&x], &s));
                    nodes.push(node("Mul", &[&x, &s], &out));
                }
            }
            x = out;
        }
    }
    // The policy edge (crate::rl::policy::policy_edge): the mean action clipped to the action box.
    inits.push(Initializer::f32("action_lo", &[], &[-ACTION_LIMIT]));
    inits.push(Initializer::f32("action_hi", &[], &[ACTION_LIMIT]));
    nodes.push(node("Clip", &[&x, "action_lo", "action_hi"], OUTPUT));
    Model {
        name: "policy".into(),
        doc: doc.to_owned(),
        nodes,
        initializers: inits,
        input: Io {
            name: INPUT.into(),
            width: d,
            doc: "raw observations, in the order of contract.json's `observation`".into(),
        },
        output: Io {
            name: OUTPUT.into(),
            width: policy.act_dim(),
            doc: "actions in [-1, 1], in the order of contract.json's `action`".into(),
        },
        metadata,
    }
}

/// The contract of a policy with `layout`, trained in a run with `config_hash`, on `robot`,
/// stepping physics at `dt` seconds.
pub fn contract(
    layout: &PolicyLayout,
    robot: &Robot,
    dt: f64,
    (config_hash, steps, activation): (&str, u64, Activation),
    policy: &Policy,
) -> serde_json::Value {
    use serde_json::json;
    let mut observation: Vec<serde_json::Value> = observation_ranges()
        .into_iter()
        .map(|(p, r)| {
            json!({"name": p.name, "start": r.start, "len": p.len, "units": p.units,
                   "frame": p.frame, "group": p.group})
        })
        .collect();
    for (name, r, units) in layout.extra_ranges() {
        observation.push(
            json!({"name": name, "start": r.start, "len": r.len(), "units": units,
            "frame": "-", "group": "observation extras (beyond the paper)"}),
        );
    }
    let a = &layout.actions;
    let scales = a.residual_scale_deg.radians();
    let joints = robot.model.actuated_names();
    let mut action: Vec<serde_json::Value> = Vec::new();
    for (k, name) in layout.action_names().into_iter().enumerate() {
        if k < crate::control::LEG_JOINTS {
            let j = &robot.model.joints[robot.model.actuated[k]];
            action.push(json!({
                "index": k, "name": name, "kind": "residual",
                "joint": joints[k],
                "scale_rad": f64::from(scales[k % 6]),
                "joint_limits_rad": [j.limits.0, j.limits.1],
                "nominal_rad": robot.nominal[k],
            }));
        } else {
            action.push(json!({"index": k, "name": name, "kind": "command_scale"}));
        }
    }
    let period = a.decision_period.get();
    json!({
        "format": CONTRACT_FORMAT,
        "onnx": {"file": "policy.onnx", "input": INPUT, "output": OUTPUT,
                 "input_shape": ["batch", policy.obs_dim()],
                 "output_shape": ["batch", policy.act_dim()],
                 "ir_version": onnx::IR_VERSION, "opset": onnx::OPSET,
                 "inside": "observation normaliser ((x - mean) / sqrt(var + 1e-8) in float64, \
                            cast to float32, clipped to +-5), the policy MLP, its mean action, \
                            the clip to [-1, 1]"},
        "trained": {"config_hash": config_hash, "env_steps": steps,
                    "hidden_activation": format!("{activation:?}")},
        "observation_len": layout.observation_len(),
        "observation": observation,
        "action_len": layout.action_len(),
        "action": action,
        "action_range": [-ACTION_LIMIT, ACTION_LIMIT],
        "physics_dt_s": dt,
        "decision_period_steps": period,
        "decision_period_s": (dt * period as f64 * 1e9).round() / 1e9,
        "smoothing": {"alpha": a.smoothing_alpha.get(),
                      "rule": "u_t = alpha * u_(t-1) + (1 - alpha) * a_t (paper Eq. 1), u_0 = 0"},
        "residual_targets": crate::task::action::TARGET_RULE,
        "action_spec": serde_json::to_value(a).expect("serialises"),
        "observation_extras": serde_json::to_value(&layout.observation_extras).expect("serialises"),
        "robot": {
            "name": robot.model.name,
            "joint_order": joints,
            "nominal_rad": robot.nominal,
            "kp": robot.kp,
            "kd": robot.kd,
        },
    })
}

/// Writes `policy.onnx` and `contract.json` of the policy `stored` (read from `checkpoint`)
/// into `out` (created if missing), each atomically; the layout is the checkpoint's, or
/// `scenario`'s where the checkpoint records none (a scenario whose layout differs is refused).
/// Returns the files written with their sizes.
pub fn export(
    (stored, checkpoint): (&crate::rl::checkpoint::Stored, &Path),
    scenario: Option<&Scenario>,
    robot: &Robot,
    out: &Path,
) -> Result<Vec<(PathBuf, usize)>, String> {
    let policy = stored.policy(&burn::tensor::Device::flex())?;
    let h = &stored.header;
    let given = scenario.map(|s| s.policy_layout());
    let layout = match (&h.layout, given) {
        (Some(a), Some(b)) if *a != b => {
            return Err(format!(
                "{}: the policy's layout ({}) differs from the scenario's ({})",
                checkpoint.display(),
                crate::rl::checkpoint::describe(a),
                crate::rl::checkpoint::describe(&b)
            ));
        }
        (Some(a), _) => a.clone(),
        (None, Some(b)) => b,
        (None, None) => {
            return Err(format!(
                "{}: the checkpoint records no layout; give --scenario with the task it was \
                 trained on",
                checkpoint.display()
            ));
        }
    };
    if layout.observation_len() != policy.obs_dim() || layout.action_len() != policy.act_dim() {
        return Err(format!(
            "{}: the policy maps {} observations to {} actions, its layout says {} and {}",
            checkpoint.display(),
            policy.obs_dim(),
            policy.act_dim(),
            layout.observation_len(),
            layout.action_len()
        ));
    }
    let dt = match scenario {
        Some(s) => crate::sim::SimParams::from_scenario(s.spec()).dt_seconds(),
        None => crate::sim::SimParams::default().dt_seconds(),
    };
    let doc = format!(
        "soccer_engine policy from {} ({} environment steps, config {})",
        checkpoint
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        h.counters.steps,
        h.config_hash
    );
    let metadata = vec![
        ("config_hash".to_owned(), h.config_hash.clone()),
        ("contract".to_owned(), "contract.json".to_owned()),
    ];
    let model = policy_model(&policy, &doc, metadata).to_bytes();
    let contract = contract(
        &layout,
        robot,
        dt,
        (&h.config_hash, h.counters.steps, policy.activation),
        &policy,
    );
    let text = serde_json::to_string_pretty(&contract).expect("serialises") + "\n";
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut written = Vec::new();
    for (name, bytes) in [("policy.onnx", model), ("contract.json", text.into_bytes())] {
        let path = out.join(name);
        crate::run_folder::write_atomic(&path, &bytes)?;
        written.push((path, bytes.len()));
    }
    Ok(written)
}
