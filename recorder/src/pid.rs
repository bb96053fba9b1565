//! Position hold for `--hold a,b,c`.

use crate::JOINT_COUNT;

/// Simple PID in joint space for `--hold`: error in rad, output in duty.
#[derive(Debug, Clone)]
pub struct PidHold {
    pub target_rad: [f64; JOINT_COUNT],
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Integral is clamped so ki·∫e alone never exceeds this duty (anti-windup).
    pub integral_limit_duty: f64,
    integral: [f64; JOINT_COUNT],
    last_q: Option<[f64; JOINT_COUNT]>,
}

impl PidHold {
    pub fn new(target_rad: [f64; JOINT_COUNT], kp: f64, ki: f64, kd: f64, limit: f64) -> PidHold {
        PidHold {
            target_rad,
            kp,
            ki,
            kd,
            integral_limit_duty: limit,
            integral: [0.0; JOINT_COUNT],
            last_q: None,
        }
    }

    /// Duty per joint. Derivative acts on the measurement, so a target step
    /// does not kick the output.
    pub fn update(&mut self, q_rad: &[f64; JOINT_COUNT], dt_secs: f64) -> [f64; JOINT_COUNT] {
        let mut out = [0.0; JOINT_COUNT];
        for j in 0..JOINT_COUNT {
            let e = self.target_rad[j] - q_rad[j];
            if dt_secs > 0.0 {
                self.integral[j] += e * dt_secs;
                if self.ki > 0.0 {
                    let cap = self.integral_limit_duty / self.ki;
                    self.integral[j] = self.integral[j].clamp(-cap, cap);
                }
            }
            let qd = match self.last_q {
                Some(last) if dt_secs > 0.0 => (q_rad[j] - last[j]) / dt_secs,
                _ => 0.0,
            };
            out[j] = self.kp * e + self.ki * self.integral[j] - self.kd * qd;
        }
        self.last_q = Some(*q_rad);
        out
    }
}
