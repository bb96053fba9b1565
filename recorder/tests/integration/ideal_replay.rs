//! With `--sim-ideal`, a replay of the logged duty through the plant built
//! from the file's `sim_truth` metadata (each logged interval in the plant's
//! sub-steps, as the sim steps it) reproduces the logged angles: the file holds
//! everything needed.

use crate::common::Log;
use crate::common::*;

use dynamics::{DecayMode, LegState, Plant, SpatialLeg, Vector3};
use minibot_log::*;

#[test]
fn ideal_sim_replays_to_machine_precision() {
    let dir = temp_dir("ideal");
    let out = dir.join("run.mcap");
    run_ok(
        sim_fast()
            .args(["--sim-ideal", "--profile", "chirp"])
            // A leg that sticks, with a delay: the replay below steps both as the sim does.
            .args(["--sim-friction", "stiction", "--sim-delay-s", "0.00047"])
            .args([
                "--amplitude",
                "0.5,0.4,0.3",
                "--frequency",
                "0.5",
                "--chirp-to",
                "4",
                "--duration",
                "2",
            ])
            .arg("--out")
            .arg(&out),
    );
    let log = Log::open(&out);
    assert_eq!(log.meta(META_SIM_TRUTH, KEY_SIM_IDEAL), Some("true"));
    // The plant exactly as the file's codec reads it back.
    let truth = SimTruthRecord::from_metadata(&log.metadata[META_SIM_TRUTH]).unwrap();
    assert!(
        truth
            .model
            .actuators
            .iter()
            .all(|a| a.driver.decay == DecayMode::Fast)
    );
    let plant = Plant::with_actuators(SpatialLeg::new(truth.model.leg), truth.model.actuators);
    let mut state = LegState::default();
    let mut worst = 0.0f64;
    // The truth's actuation delay: tick k's duty acts from δ after its sample, tick k−1's
    // until then (zero before tick 0's), blended by their times within the RK4 step that holds
    // the switch. The sim resolves it to 1 ns, as it does every time, and cuts each interval
    // into equal steps of at most the plant's sub-step (stiction: T_s/4).
    let delay_nanos = (truth.model.delay_s * 1e9).round() as u64;
    assert_eq!(delay_nanos, 470_000);
    let (_, substep_secs) = plant.substep_secs().expect("a stick-slip plant sub-steps");
    let substep_nanos = (substep_secs * 1e9) as u64;
    let mut acting = Vector3::zeros();
    // The exact angle is in the counts (2^30 cycles per motor turn with --sim-ideal); `q_rad`
    // is a float for plots.
    let counts_per_rad = [0, 1, 2].map(|j| {
        log.meta_f64(META_CALIBRATION, &joint_key(j, JF_COUNTS_PER_RAD))
            .unwrap()
    });
    for w in log.joints.windows(2) {
        let ((ta, a), (tb, b)) = (&w[0], &w[1]);
        let span_nanos =
            (b.sample_time_nanos(*tb, 0).unwrap() - a.sample_time_nanos(*ta, 0).unwrap()) as u64;
        let duty = Vector3::from_iterator(a.duty.iter().map(|&d| f64::from(d)));
        let steps = span_nanos.div_ceil(substep_nanos).max(1);
        let h = span_nanos as f64 * 1e-9 / steps as f64;
        let switch_secs = delay_nanos.min(span_nanos) as f64 * 1e-9;
        for i in 0..steps {
            let w = ((switch_secs - i as f64 * h) / h).clamp(0.0, 1.0);
            let duties: &[(Vector3<f64>, f64)] = if w == 0.0 {
                &[(duty, 1.0)]
            } else if w == 1.0 {
                &[(acting, 1.0)]
            } else {
                &[(acting, w), (duty, 1.0 - w)]
            };
            let x = dynamics::rk4_step(
                |_, x| plant.derivative_blended(x, duties),
                0.0,
                &state.to_vector(),
                h,
            );
            state = LegState::from_vector(&x);
        }
        acting = duty;
        for (j, cpr) in counts_per_rad.iter().enumerate() {
            let q = b.counts[j] as f64 / cpr;
            worst = worst.max((state.q_rad[j] - q).abs());
        }
    }
    let travel: f64 = log
        .joints
        .iter()
        .map(|(_, m)| f64::from(m.q_rad[1]).abs())
        .fold(0.0, f64::max);
    assert!(
        travel > 0.1,
        "the leg hardly moved ({travel} rad): the check would be empty"
    );
    assert!(worst < 1e-9, "replay differs by {worst} rad");
}
