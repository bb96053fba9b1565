//! `recorder urdf [--robot] > leg.urdf`: the URDF of the configured leg (or of the whole
//! four-legged robot), generated from the model's parameters. The leg's URDF is also attached to
//! every recording (`minibot_leg.urdf`).

use std::path::PathBuf;

use clap::Args;

use super::record::{load_config, nominal_leg};

#[derive(Debug, Args)]
pub struct UrdfArgs {
    /// TOML configuration whose preset and joint names to use (default: the built-in one).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The four-legged robot (body plate and a leg at each corner, links `fl/hip` …) instead of
    /// the one leg whose links are the recording's `/tf` frames.
    #[arg(long)]
    pub robot: bool,
}

pub fn run(args: UrdfArgs) -> anyhow::Result<()> {
    let (config, _) = load_config(args.config.as_deref())?;
    print!("{}", urdf_for(&config, args.robot));
    Ok(())
}

/// The URDF text for `config`: the leg, or the robot with `robot`.
pub fn urdf_for(config: &recorder::Config, robot: bool) -> String {
    let leg = nominal_leg(config);
    // A loaded config has exactly three joints (validated).
    let names: [&str; 3] = std::array::from_fn(|j| config.joints[j].name.as_str());
    if robot {
        recorder::log_format::robot_urdf(&leg, &dynamics::BodyParams::default(), names)
    } else {
        recorder::log_format::leg_urdf(&leg, names)
    }
}
