//! An external plant behind the simulated leg's pins and encoders (`--sim-plant`): a process
//! that integrates a leg we did not write (the MuJoCo leg of `tests/plant/plant_server.py`), in
//! the loop, so the recorder's soft limits and current guard act on that plant's state as they
//! do on the sim leg's.
//!
//! The protocol is line-based over the child's stdin and stdout (stderr is the recorder's):
//!
//! ```text
//! recorder → plant   {"protocol":1,"robot":{…},"pwm_frequency_hz":…,"initial_q_rad":[a,b,c]}
//! plant → recorder   {…}                         the plant_truth record: a string map
//! recorder → plant   <read_nanos> <d0> <d1> <d2> at every encoder read
//! plant → recorder   <q0> <q1> <q2>              the joint angles then, rad
//! recorder → plant   end of file                 the run is over; the plant exits
//! ```
//!
//! `read_nanos` is the read's CLOCK_MONOTONIC (or virtual) time; the duties are the ones the
//! bridges held since the previous read (signed, +q), i.e. the duty the loop wrote after that read
//! (all zero at the first read, which starts the plant's clock). The plant applies its own
//! actuation delay to them. Numbers are written with Rust's shortest round-trip formatting, so
//! both sides see the same f64.
//!
//! **Architecture Invariant:** the child never outlives the recorder's run: dropping the
//! [`PlantProcess`] closes its stdin and kills it if it has not exited 2 s later, and a recorder
//! killed outright leaves it reading end of file.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use dynamics::Vector3;

use crate::PlantProcessError;

/// The protocol's version, sent in the first line.
pub const PLANT_PROTOCOL_VERSION: u32 = 1;

/// What the recorder tells the plant in its first line.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlantHello {
    pub protocol: u32,
    /// The `robot` metadata record (the nominal robot the plant's parameters are drawn around).
    pub robot: BTreeMap<String, String>,
    pub pwm_frequency_hz: f64,
    /// The leg starts at rest here, rad.
    pub initial_q_rad: [f64; 3],
}

/// A running plant process.
pub struct PlantProcess {
    command: String,
    child: Child,
    stdin: Option<BufWriter<ChildStdin>>,
    stdout: BufReader<ChildStdout>,
    line: String,
}

impl PlantProcess {
    /// Starts `command` with `sh -c`, sends `hello` and reads the plant's `plant_truth` record.
    pub fn spawn(
        command: &str,
        hello: &PlantHello,
    ) -> Result<(PlantProcess, BTreeMap<String, String>), PlantProcessError> {
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|source| PlantProcessError::Spawn {
                command: command.to_string(),
                source,
            })?;
        let stdin = child.stdin.take().map(BufWriter::new);
        let stdout = BufReader::new(child.stdout.take().expect("stdout was piped"));
        let mut plant = PlantProcess {
            command: command.to_string(),
            child,
            stdin,
            stdout,
            line: String::new(),
        };
        let hello = serde_json::to_string(hello).expect("a string map and numbers serialise");
        plant.send(format_args!("{hello}"), "sending the hello line")?;
        plant.receive("before its plant_truth line")?;
        let truth: BTreeMap<String, String> =
            serde_json::from_str(plant.line.trim_end()).map_err(|_| plant.bad("plant_truth"))?;
        Ok((plant, truth))
    }

    /// The joint angles at `read_nanos`, after `duty_since_last_read` (signed, +q) acted since
    /// the previous read (with the plant's own delay).
    pub fn step(
        &mut self,
        read_nanos: u64,
        duty_since_last_read: &Vector3<f64>,
    ) -> Result<Vector3<f64>, PlantProcessError> {
        let d = duty_since_last_read;
        self.send(
            format_args!("{read_nanos} {:?} {:?} {:?}", d[0], d[1], d[2]),
            "sending a step",
        )?;
        self.receive("mid-run")?;
        let mut q = [0.0; 3];
        let mut fields = self.line.split_ascii_whitespace();
        for v in &mut q {
            *v = fields
                .next()
                .and_then(|f| f.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| self.bad("three finite joint angles"))?;
        }
        if fields.next().is_some() {
            return Err(self.bad("three finite joint angles"));
        }
        Ok(Vector3::new(q[0], q[1], q[2]))
    }

    fn send(
        &mut self,
        line: std::fmt::Arguments<'_>,
        what: &'static str,
    ) -> Result<(), PlantProcessError> {
        let command = &self.command;
        // A plant that has exited shows first as a broken pipe here, or as end of file on the
        // read when the write still fitted in the pipe: the same error either way.
        let io = |source: std::io::Error| match source.kind() {
            std::io::ErrorKind::BrokenPipe => PlantProcessError::Closed {
                command: command.clone(),
                when: "mid-run",
            },
            _ => PlantProcessError::Io {
                command: command.clone(),
                what,
                source,
            },
        };
        let stdin = self.stdin.as_mut().expect("open until drop");
        stdin.write_fmt(line).map_err(io)?;
        stdin.write_all(b"\n").map_err(io)?;
        stdin.flush().map_err(io)
    }

    fn receive(&mut self, when: &'static str) -> Result<(), PlantProcessError> {
        self.line.clear();
        let n = self
            .stdout
            .read_line(&mut self.line)
            .map_err(|source| PlantProcessError::Io {
                command: self.command.clone(),
                what: "reading its reply",
                source,
            })?;
        if n == 0 {
            return Err(PlantProcessError::Closed {
                command: self.command.clone(),
                when,
            });
        }
        Ok(())
    }

    fn bad(&self, what: &'static str) -> PlantProcessError {
        PlantProcessError::BadReply {
            command: self.command.clone(),
            what,
            line: self.line.trim_end().chars().take(200).collect(),
        }
    }
}

impl Drop for PlantProcess {
    fn drop(&mut self) {
        // End of file tells the plant the run is over (it may write its summary then).
        drop(self.stdin.take());
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            match self.child.try_wait() {
                Ok(Some(_)) | Err(_) => return,
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hello() -> PlantHello {
        PlantHello {
            protocol: PLANT_PROTOCOL_VERSION,
            robot: BTreeMap::from([("name".to_string(), "leg".to_string())]),
            pwm_frequency_hz: 20_000.0,
            initial_q_rad: [0.0, 0.1, -0.2],
        }
    }

    /// A plant in sh: echoes the hello's length as its truth, then answers each step with the
    /// read time in seconds and the duties (so the test sees what was sent, to the bit).
    const ECHO_PLANT: &str = r#"read hello; echo "{\"hello_bytes\":\"${#hello}\"}";
        while read t a b c; do echo "$t $a $c"; done"#;

    #[test]
    fn steps_send_the_read_time_and_duties_and_parse_the_angles() {
        let (mut plant, truth) = PlantProcess::spawn(ECHO_PLANT, &hello()).unwrap();
        let sent = serde_json::to_string(&hello()).unwrap();
        assert_eq!(truth["hello_bytes"], sent.len().to_string());
        let d = Vector3::new(0.1 + 0.2, -0.6, 1.0 / 3.0);
        let q = plant.step(1_000_000_007, &d).unwrap();
        assert_eq!(q, Vector3::new(1_000_000_007.0, 0.1 + 0.2, 1.0 / 3.0));
    }

    #[test]
    fn a_plant_that_dies_or_answers_nonsense_is_an_error_naming_it() {
        let (mut plant, _) = PlantProcess::spawn(
            r#"read hello; echo '{}'; read step; echo "1 2 nan""#,
            &hello(),
        )
        .unwrap();
        let e = plant.step(0, &Vector3::zeros()).unwrap_err().to_string();
        assert!(
            e.contains("three finite joint angles") && e.contains("1 2 nan"),
            "{e}"
        );
        let e = plant.step(1, &Vector3::zeros()).unwrap_err().to_string();
        assert!(e.contains("exited or closed its pipes mid-run"), "{e}");
        let e = PlantProcess::spawn("read hello; echo not-json", &hello())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("plant_truth") && e.contains("not-json"), "{e}");
    }

    #[test]
    fn dropping_the_handle_ends_a_plant_that_ignores_end_of_file() {
        let (plant, _) = PlantProcess::spawn(
            "read hello; echo '{}'; trap '' TERM; while :; do sleep 0.05; done",
            &hello(),
        )
        .unwrap();
        let pid = plant.child.id();
        let started = Instant::now();
        drop(plant);
        assert!(started.elapsed() < Duration::from_secs(4));
        // The shell is gone (killed and reaped): /proc has no such process.
        assert!(!std::path::Path::new(&format!("/proc/{pid}")).exists());
    }
}
