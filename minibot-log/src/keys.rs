//! Metadata record names and keys. Values are strings (MCAP metadata is a string map); the typed
//! records in `metadata/` are the one codec that writes and reads them.

/// Run information, written at start.
pub const META_RECORDER: &str = "recorder";
/// Nominal robot model (what the analyzer starts from).
pub const META_ROBOT: &str = "robot";
/// Encoder/motor calibration per joint.
pub const META_CALIBRATION: &str = "calibration";
/// The sim plant's TRUE parameters (sim backend only).
pub const META_SIM_TRUTH: &str = "sim_truth";
/// An independent plant's parameters, as that plant writes them (tests/plant: the MuJoCo leg
/// re-running a file, or in the loop with `recorder --sim-plant`). A string map the plant
/// defines; the format reads no key of it.
pub const META_PLANT_TRUTH: &str = "plant_truth";
/// Written when the run ends (missing after a power cut / kill -9).
pub const META_RUN_END: &str = "run_end";

// --- recorder ---
pub const KEY_SOFTWARE_VERSION: &str = "software_version";
/// The log format's version ([`LOG_FORMAT_VERSION`]); readers refuse others.
pub const KEY_LOG_FORMAT_VERSION: &str = "log_format_version";
/// Bumped whenever a message's fields or a metadata key change meaning or type. 2: `duty` and
/// `q_rad` as float, sample times as offsets from the message's log_time. 3: message indexes;
/// `driver.decay` as `fast`/`slow` (was Rust's `Debug` of the enum) and required;
/// `sim_truth.initial_q_rad` comma-separated; the friction level and its parameters, the
/// drive's current limit and the actuation delay `delay_s` in every model record. Files without the key are version 1.
pub const LOG_FORMAT_VERSION: u32 = 3;
pub const KEY_BACKEND: &str = "backend";
pub const KEY_COMMAND_LINE: &str = "command_line";
pub const KEY_PROFILE: &str = "profile";
pub const KEY_LOOP_RATE_HZ: &str = "loop_rate_hz";
pub const KEY_DUTY_LIMIT: &str = "duty_limit";
pub const KEY_DRY_RUN: &str = "dry_run";
pub const KEY_LOG_TIME_CLOCK: &str = "log_time_clock";
pub const KEY_REALTIME_MINUS_MONOTONIC_NANOS: &str = "realtime_minus_monotonic_nanos";
pub const KEY_START_REALTIME_NANOS: &str = "start_realtime_nanos";
pub const KEY_JOINT_NAMES: &str = "joint_names";
/// What `duty[i]` at tick k means: held from sample_time k to k+1.
pub const KEY_DUTY_SEMANTICS: &str = "duty_semantics";

// --- robot (nominal) ---
pub const KEY_PRESET: &str = "preset";
pub const KEY_LEG_D_M: &str = "leg.d_m";
pub const KEY_LEG_L2_M: &str = "leg.l2_m";
pub const KEY_LEG_L3_M: &str = "leg.l3_m";
pub const KEY_LEG_M1_KG: &str = "leg.m1_kg";
pub const KEY_LEG_M2_KG: &str = "leg.m2_kg";
pub const KEY_LEG_M3_KG: &str = "leg.m3_kg";
pub const KEY_GRAVITY_M_S2: &str = "leg.gravity_m_s2";
pub const KEY_PWM_FREQUENCY_HZ: &str = "pwm_frequency_hz";
/// The actuation delay of a model record, s: tick k's duty reaches the motors this long after
/// the tick's sample time (`robot`: the nominal 0; `sim_truth`: the sim's; a `--params` file:
/// what `analyzer fit` estimated).
pub const KEY_DELAY_S: &str = "delay_s";

/// The leg's parameters with their metadata keys, in one place for the model codec and a
/// parameter file's writer.
pub fn leg_fields(leg: &dynamics::LegParams) -> [(&'static str, f64); 7] {
    [
        (KEY_LEG_D_M, leg.d_m),
        (KEY_LEG_L2_M, leg.l2_m),
        (KEY_LEG_L3_M, leg.l3_m),
        (KEY_LEG_M1_KG, leg.m1_kg),
        (KEY_LEG_M2_KG, leg.m2_kg),
        (KEY_LEG_M3_KG, leg.m3_kg),
        (KEY_GRAVITY_M_S2, leg.gravity_m_s2),
    ]
}

/// Per-joint key: `joint{index}.{field}`, e.g. `joint1.counts_per_rad`.
pub fn joint_key(index: usize, field: &str) -> String {
    format!("joint{index}.{field}")
}

// Per-joint fields (robot/calibration/sim_truth).
pub const JF_NAME: &str = "name";
pub const JF_RESISTANCE_OHM: &str = "motor.resistance_ohm";
pub const JF_TORQUE_CONSTANT_NM_PER_A: &str = "motor.torque_constant_nm_per_a";
pub const JF_GEAR_RATIO: &str = "motor.gear_ratio";
pub const JF_EFFICIENCY: &str = "motor.efficiency";
pub const JF_NO_LOAD_CURRENT_A: &str = "motor.no_load_current_a";
pub const JF_SUPPLY_VOLTAGE_V: &str = "driver.supply_voltage_v";
pub const JF_DROP_OFFSET_V: &str = "driver.drop_offset_v";
pub const JF_DROP_RESISTANCE_OHM: &str = "driver.drop_resistance_ohm";
/// `fast` (PWM on EN, coasting off phase) or `slow`.
pub const JF_DECAY: &str = "driver.decay";
pub const JF_ROTOR_INERTIA_KG_M2: &str = "motor.rotor_inertia_kg_m2";
pub const JF_COULOMB_NM: &str = "friction.coulomb_nm";
pub const JF_VISCOUS_NM_S_PER_RAD: &str = "friction.viscous_nm_s_per_rad";
pub const JF_FRICTION_SMOOTHING_RAD_S: &str = "friction.smoothing_rad_s";
/// `coulomb_viscous`, `stribeck` or `stiction` (`dynamics::FrictionModel`).
pub const JF_FRICTION_MODEL: &str = "friction.model";
/// Breakaway (static) friction τ_s, N·m (Stribeck and stiction levels).
pub const JF_BREAKAWAY_NM: &str = "friction.breakaway_nm";
pub const JF_STRIBECK_VELOCITY_RAD_S: &str = "friction.stribeck_velocity_rad_s";
pub const JF_STICK_TIME_CONSTANT_SECS: &str = "friction.stick_time_constant_secs";
/// The drive's mean-current limit, A, or `none` (the bare bridge).
pub const JF_CURRENT_LIMIT_A: &str = "driver.current_limit_a";
pub const JF_ENCODER_CYCLES_PER_REV: &str = "encoder_cycles_per_rev";
/// `x4`, `x2` or `x1`: what one count is (`counts_per_rad` follows).
pub const JF_ENCODER_DECODING: &str = "encoder_decoding";
pub const JF_COUNTS_PER_OUTPUT_REV: &str = "counts_per_output_rev";
pub const JF_COUNTS_PER_RAD: &str = "counts_per_rad";
pub const JF_MOTOR_INVERTED: &str = "motor_inverted";
pub const JF_ENCODER_INVERTED: &str = "encoder_inverted";
pub const JF_EN_PIN: &str = "en_pin";
pub const JF_IN1_PIN: &str = "in1_pin";
pub const JF_IN2_PIN: &str = "in2_pin";
pub const JF_ENCODER_A_PIN: &str = "encoder_a_pin";
pub const JF_ENCODER_B_PIN: &str = "encoder_b_pin";
pub const JF_PWM_KIND: &str = "pwm";
pub const KEY_ZERO_POSE: &str = "zero_pose";

// --- sim_truth ---
pub const KEY_SEED: &str = "seed";
pub const KEY_SIM_IDEAL: &str = "ideal";
pub const KEY_MODEL: &str = "model";
pub const KEY_INTEGRATOR: &str = "integrator";
pub const KEY_TIMING_JITTER_NANOS: &str = "timing_jitter_std_nanos";
pub const KEY_ENCODER_NOISE_STD_COUNTS: &str = "encoder_noise_std_counts";
pub const KEY_INITIAL_Q_RAD: &str = "initial_q_rad";

// --- run_end ---
pub const KEY_EXIT_REASON: &str = "exit_reason";
pub const KEY_TICKS: &str = "ticks";
pub const KEY_DROPPED_RECORDS: &str = "dropped_records";
pub const KEY_WORST_LATENESS_NANOS: &str = "worst_lateness_nanos";
pub const KEY_OVERRUNS: &str = "overruns";
/// Per joint (`joint{i}.soft_limit_ticks`): ticks whose duty the soft limit cut or braked.
pub const JF_SOFT_LIMIT_TICKS: &str = "soft_limit_ticks";
/// Per joint (`joint{i}.current_limit_ticks`): ticks whose duty the current guard lowered.
pub const JF_CURRENT_LIMIT_TICKS: &str = "current_limit_ticks";
/// With `exit_reason` = [`EXIT_REASON_STALL`]: the name of the joint that stalled.
pub const KEY_STALLED_JOINT: &str = "stalled_joint";
/// The `exit_reason` of a run the stall protection stopped.
pub const EXIT_REASON_STALL: &str = "stall";

// --- part (recordings split with `--split-secs`) ---
/// Written at the start of every part of a split recording.
pub const META_PART: &str = "part";
/// 0 for the first part.
pub const KEY_PART_INDEX: &str = "index";
/// The file name of the part before this one ("" for the first).
pub const KEY_PREVIOUS_PART: &str = "previous_part";
/// In the `run_end` of a part that was closed for the next one: that part's file name.
pub const KEY_NEXT_PART: &str = "next_part";
/// In every split part's `run_end`: the ticks in this part (`ticks` in the last part is the run's).
pub const KEY_PART_TICKS: &str = "part_ticks";
/// The `exit_reason` of a part closed because the next one began.
pub const EXIT_REASON_SPLIT: &str = "split";
