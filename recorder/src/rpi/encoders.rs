//! Quadrature ×4 from GPIO edge events. One thread polls all six encoder
//! lines (rppal's synchronous interrupts), so edges of A and B are decoded in
//! the order the kernel queued them, with the kernel's timestamps and
//! per-line sequence numbers (gaps = events the kernel dropped).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use rppal::gpio::{Gpio, InputPin, Trigger};

use super::gpio_error;
use crate::{
    Config, EncoderInput, EncoderSample, HardwareError, JOINT_COUNT, QuadChannel,
    QuadratureDecoder, monotonic_nanos,
};

/// Encoder input on the Pi.
pub struct RpiEncoders {
    decoders: Arc<Mutex<[QuadratureDecoder; JOINT_COUNT]>>,
    quit: Arc<AtomicBool>,
    failed: Arc<Mutex<Option<String>>>,
    join: Option<JoinHandle<()>>,
}

impl RpiEncoders {
    pub fn open(gpio: &Gpio, config: &Config) -> Result<RpiEncoders, HardwareError> {
        let mut pins: Vec<InputPin> = Vec::new();
        let mut roles: Vec<(u8, usize, QuadChannel)> = Vec::new();
        let mut initial = [(false, false); JOINT_COUNT];
        for (j, jc) in config.joints.iter().enumerate() {
            for (pin, ch) in [
                (jc.encoder_a_pin, QuadChannel::A),
                (jc.encoder_b_pin, QuadChannel::B),
            ] {
                let mut input = gpio
                    .get(pin)
                    .map_err(|e| gpio_error(pin, e))?
                    .into_input_pullup();
                input
                    .set_interrupt(Trigger::Both, None)
                    .map_err(|e| gpio_error(pin, e))?;
                match ch {
                    QuadChannel::A => initial[j].0 = input.is_high(),
                    QuadChannel::B => initial[j].1 = input.is_high(),
                }
                roles.push((pin, j, ch));
                pins.push(input);
            }
        }
        let decoders = Arc::new(Mutex::new(std::array::from_fn(|j| {
            QuadratureDecoder::new(initial[j].0, initial[j].1)
        })));
        let quit = Arc::new(AtomicBool::new(false));
        let failed = Arc::new(Mutex::new(None));
        let (d, q, f, g) = (decoders.clone(), quit.clone(), failed.clone(), gpio.clone());
        let join = std::thread::Builder::new()
            .name("encoders".into())
            .spawn(move || {
                let refs: Vec<&InputPin> = pins.iter().collect();
                while !q.load(Ordering::Acquire) {
                    match g.poll_interrupts(&refs, false, Some(Duration::from_millis(20))) {
                        Ok(Some((pin, event))) => {
                            let n = pin.pin();
                            if let Some((_, j, ch)) = roles.iter().find(|(p, _, _)| *p == n) {
                                let level = matches!(event.trigger, Trigger::RisingEdge);
                                let t = event.timestamp.as_nanos() as u64;
                                d.lock().unwrap_or_else(|p| p.into_inner())[*j].edge(
                                    *ch,
                                    level,
                                    event.seqno,
                                    t,
                                );
                            }
                        }
                        Ok(None) => {}
                        Err(e) => {
                            *f.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
                            return;
                        }
                    }
                }
            })
            .map_err(|e| HardwareError::EncoderThread(e.to_string()))?;
        Ok(RpiEncoders {
            decoders,
            quit,
            failed,
            join: Some(join),
        })
    }
}

impl EncoderInput for RpiEncoders {
    fn read_all(&mut self) -> Result<[EncoderSample; JOINT_COUNT], HardwareError> {
        if let Some(e) = self
            .failed
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
        {
            return Err(HardwareError::EncoderThread(e));
        }
        // Counts include every edge the thread has taken off the kernel queue
        // by now: they are valid at (about) this instant.
        let now = monotonic_nanos();
        let d = self.decoders.lock().unwrap_or_else(|p| p.into_inner());
        Ok(std::array::from_fn(|j| EncoderSample {
            raw_counts: d[j].counts(),
            sample_time_nanos: now,
            illegal_transitions: d[j].illegal_transitions(),
            missed_events: d[j].missed_events(),
            exact_angle_rad: None,
        }))
    }
}

impl Drop for RpiEncoders {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Release);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}
