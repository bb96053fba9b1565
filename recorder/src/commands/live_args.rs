//! The live-view options of `recorder` (record): Foxglove WebSocket and Rerun gRPC.

use std::net::SocketAddr;

use clap::Args;

/// Default Foxglove WebSocket address: loopback only, Foxglove's usual port.
pub const DEFAULT_LIVE_BIND: &str = "127.0.0.1:8765";

#[derive(Debug, Args)]
pub struct LiveArgs {
    /// Serve the recording live over the Foxglove WebSocket protocol (open Foxglove →
    /// "Open connection" → ws://127.0.0.1:8765). Viewers never slow the loop down.
    #[arg(long)]
    pub live: bool,
    /// Address for `--live` (implies it). Loopback by default; 0.0.0.0:8765 exposes the robot's
    /// data to the whole network. Port 0 picks a free port (printed at start).
    #[arg(long, value_name = "ADDR")]
    pub live_bind: Option<SocketAddr>,
    /// Stream to a Rerun viewer over gRPC, e.g. rerun+http://127.0.0.1:9876/proxy (start one
    /// with `rerun`). Desktop builds only (feature `rerun`).
    #[arg(long, value_name = "URL")]
    pub rerun_connect: Option<String>,
}

impl LiveArgs {
    /// The WebSocket address asked for, if any.
    pub fn foxglove_bind(&self) -> Option<SocketAddr> {
        match self.live_bind {
            Some(addr) => Some(addr),
            None if self.live => Some(DEFAULT_LIVE_BIND.parse().expect("valid default")),
            None => None,
        }
    }

    pub fn any(&self) -> bool {
        self.foxglove_bind().is_some() || self.rerun_connect.is_some()
    }
}
