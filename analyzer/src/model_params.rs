//! The model the analysis simulates: leg geometry and masses plus one drive per joint, from a
//! metadata record of the file (`robot` = nominal, `sim_truth` = the sim plant's true values) or
//! from a `--params FILE.toml` that overrides any of them.
//!
//! One key space serves both: the metadata keys of `recorder::log_format` (`leg.d_m`,
//! `joint0.motor.resistance_ohm`, …). A TOML file writes them as tables:
//!
//! ```toml
//! [leg]
//! m2_kg = 0.37
//! [joint1.friction]
//! coulomb_nm = 0.02
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use dynamics::{DecayMode, JointActuator, LegParams};
use recorder::log_format::{
    JF_COULOMB_NM, JF_DECAY, JF_DROP_OFFSET_V, JF_DROP_RESISTANCE_OHM, JF_EFFICIENCY,
    JF_FRICTION_SMOOTHING_RAD_S, JF_GEAR_RATIO, JF_NO_LOAD_CURRENT_A, JF_RESISTANCE_OHM,
    JF_ROTOR_INERTIA_KG_M2, JF_SUPPLY_VOLTAGE_V, JF_TORQUE_CONSTANT_NM_PER_A,
    JF_VISCOUS_NM_S_PER_RAD, KEY_GRAVITY_M_S2, KEY_LEG_D_M, KEY_LEG_L2_M, KEY_LEG_L3_M,
    KEY_LEG_M1_KG, KEY_LEG_M2_KG, KEY_LEG_M3_KG, joint_key, leg_fields,
};

use crate::recording::JOINTS;

/// Everything the simulation of a recording needs to know about the leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelParams {
    pub leg: LegParams,
    pub actuators: [JointActuator; JOINTS],
}

const LEG_KEYS: [&str; 7] = [
    KEY_LEG_D_M,
    KEY_LEG_L2_M,
    KEY_LEG_L3_M,
    KEY_LEG_M1_KG,
    KEY_LEG_M2_KG,
    KEY_LEG_M3_KG,
    KEY_GRAVITY_M_S2,
];

const JOINT_FIELDS: [&str; 12] = [
    JF_RESISTANCE_OHM,
    JF_TORQUE_CONSTANT_NM_PER_A,
    JF_GEAR_RATIO,
    JF_EFFICIENCY,
    JF_NO_LOAD_CURRENT_A,
    JF_ROTOR_INERTIA_KG_M2,
    JF_COULOMB_NM,
    JF_VISCOUS_NM_S_PER_RAD,
    JF_FRICTION_SMOOTHING_RAD_S,
    JF_SUPPLY_VOLTAGE_V,
    JF_DROP_OFFSET_V,
    JF_DROP_RESISTANCE_OHM,
];

impl ModelParams {
    /// All parameters from one metadata record; `record` names it in errors.
    pub fn from_metadata(values: &BTreeMap<String, String>, record: &str) -> Result<Self> {
        let num = |key: &str| -> Result<f64> {
            let v = values
                .get(key)
                .with_context(|| format!("metadata record `{record}` has no key `{key}`"))?;
            let x: f64 = v.trim().parse().with_context(|| {
                format!("metadata `{record}` key `{key}`: `{v}` is not a number")
            })?;
            if !x.is_finite() {
                bail!("metadata `{record}` key `{key}`: `{v}` is not finite");
            }
            Ok(x)
        };
        let leg = LegParams {
            d_m: num(KEY_LEG_D_M)?,
            l2_m: num(KEY_LEG_L2_M)?,
            l3_m: num(KEY_LEG_L3_M)?,
            m1_kg: num(KEY_LEG_M1_KG)?,
            m2_kg: num(KEY_LEG_M2_KG)?,
            m3_kg: num(KEY_LEG_M3_KG)?,
            gravity_m_s2: num(KEY_GRAVITY_M_S2)?,
        };
        let mut actuators = [JointActuator::default(); JOINTS];
        for (j, a) in actuators.iter_mut().enumerate() {
            let f = |field: &str| num(&joint_key(j, field));
            a.motor.resistance_ohm = f(JF_RESISTANCE_OHM)?;
            a.motor.torque_constant_nm_per_a = f(JF_TORQUE_CONSTANT_NM_PER_A)?;
            a.motor.gear_ratio = f(JF_GEAR_RATIO)?;
            a.motor.efficiency = f(JF_EFFICIENCY)?;
            a.motor.no_load_current_a = f(JF_NO_LOAD_CURRENT_A)?;
            a.motor.rotor_inertia_kg_m2 = f(JF_ROTOR_INERTIA_KG_M2)?;
            a.friction.coulomb_nm = f(JF_COULOMB_NM)?;
            a.friction.viscous_nm_s_per_rad = f(JF_VISCOUS_NM_S_PER_RAD)?;
            a.friction.smoothing_rad_s = f(JF_FRICTION_SMOOTHING_RAD_S)?;
            a.driver.supply_voltage_v = f(JF_SUPPLY_VOLTAGE_V)?;
            a.driver.drop_offset_v = f(JF_DROP_OFFSET_V)?;
            a.driver.drop_resistance_ohm = f(JF_DROP_RESISTANCE_OHM)?;
            let key = joint_key(j, JF_DECAY);
            a.driver.decay = match values.get(&key).map(String::as_str) {
                Some("Fast") | Some("fast") | None => DecayMode::Fast,
                Some("Slow") | Some("slow") => DecayMode::Slow,
                Some(other) => {
                    bail!("metadata `{record}` key `{key}`: `{other}` is not Fast or Slow")
                }
            };
        }
        let params = Self { leg, actuators };
        params.check(record)?;
        Ok(params)
    }

    /// `base` with the values of a TOML parameter file laid over it. Unknown keys are errors.
    pub fn with_overrides_from(base: &BTreeMap<String, String>, path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let table: toml::Table = text
            .parse()
            .with_context(|| format!("{} is not valid TOML", path.display()))?;
        let mut flat = BTreeMap::new();
        flatten("", &toml::Value::Table(table), &mut flat, path)?;
        let known: Vec<String> = LEG_KEYS
            .iter()
            .map(|k| k.to_string())
            .chain((0..JOINTS).flat_map(|j| {
                JOINT_FIELDS
                    .iter()
                    .chain([&JF_DECAY])
                    .map(move |f| joint_key(j, f))
            }))
            .collect();
        let mut values = base.clone();
        for (key, value) in flat {
            if !known.contains(&key) {
                bail!(
                    "{}: unknown parameter `{key}` (known: leg.*, joint0..joint2 motor/driver/friction keys; see docs/log-format.md)",
                    path.display()
                );
            }
            values.insert(key, value);
        }
        Self::from_metadata(&values, &path.display().to_string())
    }
}

impl ModelParams {
    /// Values the model cannot run with (a zero smoothing speed divides by zero, a negative mass
    /// makes M indefinite) are errors naming the key, not NaN predictions later.
    fn check(&self, record: &str) -> Result<()> {
        let leg = &self.leg;
        for (key, v) in leg_fields(leg)
            .into_iter()
            .filter(|(k, _)| *k != KEY_GRAVITY_M_S2)
        {
            if !(v > 0.0) {
                bail!("`{record}` key `{key}` = {v}: must be > 0");
            }
        }
        if !(leg.gravity_m_s2 >= 0.0) {
            bail!(
                "`{record}` key `{KEY_GRAVITY_M_S2}` = {}: must be ≥ 0",
                leg.gravity_m_s2
            );
        }
        for (j, a) in self.actuators.iter().enumerate() {
            let must = |field: &str, v: f64, ok: bool, what: &str| -> Result<()> {
                if ok {
                    Ok(())
                } else {
                    bail!(
                        "`{record}` key `{}` = {v}: must be {what}",
                        joint_key(j, field)
                    )
                }
            };
            let m = &a.motor;
            must(
                JF_RESISTANCE_OHM,
                m.resistance_ohm,
                m.resistance_ohm > 0.0,
                "> 0",
            )?;
            must(
                JF_TORQUE_CONSTANT_NM_PER_A,
                m.torque_constant_nm_per_a,
                m.torque_constant_nm_per_a > 0.0,
                "> 0",
            )?;
            must(JF_GEAR_RATIO, m.gear_ratio, m.gear_ratio > 0.0, "> 0")?;
            must(
                JF_EFFICIENCY,
                m.efficiency,
                m.efficiency > 0.0 && m.efficiency <= 1.0,
                "in (0, 1]",
            )?;
            must(
                JF_NO_LOAD_CURRENT_A,
                m.no_load_current_a,
                m.no_load_current_a >= 0.0,
                "≥ 0",
            )?;
            must(
                JF_ROTOR_INERTIA_KG_M2,
                m.rotor_inertia_kg_m2,
                m.rotor_inertia_kg_m2 >= 0.0,
                "≥ 0",
            )?;
            let f = &a.friction;
            must(JF_COULOMB_NM, f.coulomb_nm, f.coulomb_nm >= 0.0, "≥ 0")?;
            must(
                JF_VISCOUS_NM_S_PER_RAD,
                f.viscous_nm_s_per_rad,
                f.viscous_nm_s_per_rad >= 0.0,
                "≥ 0",
            )?;
            must(
                JF_FRICTION_SMOOTHING_RAD_S,
                f.smoothing_rad_s,
                f.smoothing_rad_s > 0.0,
                "> 0",
            )?;
            let d = &a.driver;
            must(
                JF_SUPPLY_VOLTAGE_V,
                d.supply_voltage_v,
                d.supply_voltage_v > 0.0,
                "> 0",
            )?;
            must(
                JF_DROP_OFFSET_V,
                d.drop_offset_v,
                d.drop_offset_v >= 0.0,
                "≥ 0",
            )?;
            must(
                JF_DROP_RESISTANCE_OHM,
                d.drop_resistance_ohm,
                d.drop_resistance_ohm >= 0.0,
                "≥ 0",
            )?;
        }
        Ok(())
    }
}

fn flatten(
    prefix: &str,
    value: &toml::Value,
    out: &mut BTreeMap<String, String>,
    path: &Path,
) -> Result<()> {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out, path)?;
            }
        }
        toml::Value::Float(x) => {
            out.insert(prefix.to_owned(), x.to_string());
        }
        toml::Value::Integer(x) => {
            out.insert(prefix.to_owned(), x.to_string());
        }
        toml::Value::String(s) => {
            out.insert(prefix.to_owned(), s.clone());
        }
        other => bail!(
            "{}: `{prefix}` = {other} is neither a number nor a string",
            path.display()
        ),
    }
    Ok(())
}
