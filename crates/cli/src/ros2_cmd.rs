//! `hri ros2 ...`: ROS 2 over DDS.

use anyhow::Result;
use clap::Subcommand;

/// The `hri ros2` commands.
#[derive(Subcommand, Debug)]
pub enum Ros2Command {
    /// Message rate and latency of a VPack, a 640x480 image and a 100x100 occupancy grid over DDS on
    /// loopback, side by side with the in-process bus (ping-pong, one message in flight).
    Bench {
        /// Round trips per payload and bus.
        #[arg(long, default_value_t = 500)]
        round_trips: usize,
        /// The DDS domain to use (pick one no other test uses).
        #[arg(long, default_value_t = 42)]
        domain: u16,
    },
}

pub fn run(command: Ros2Command) -> Result<()> {
    match command {
        Ros2Command::Bench { round_trips, domain } => bench(round_trips, domain),
    }
}

fn bench(n: usize, domain: u16) -> Result<()> {
    use hri_ros2::bench::{bench_dds, bench_inprocess, bench_payloads};
    println!(
        "{:<22} {:>9}  {:<13} {:>7} {:>12} {:>12}  {:>14}",
        "payload", "bytes", "bus", "trips", "latency µs", "rate /s", "DDS/in-process"
    );
    for (name, topic, msg) in bench_payloads() {
        let inproc = bench_inprocess(name, topic, &msg, n)?;
        let dds = bench_dds(name, topic, &msg, n, domain, std::time::Duration::from_secs(2))?;
        for r in [&inproc, &dds] {
            let ratio = if r.bus == "DDS loopback" {
                format!("{:.0}x latency", r.latency_us / inproc.latency_us.max(1e-9))
            } else {
                String::new()
            };
            println!(
                "{:<22} {:>9}  {:<13} {:>7} {:>12.1} {:>12.0}  {:>14}",
                r.payload, r.bytes, r.bus, r.round_trips, r.latency_us, r.rate_per_s, ratio
            );
        }
        if dds.round_trips < n {
            println!("  ({} of {n} DDS pings got no echo within 2 s)", n - dds.round_trips);
        }
    }
    Ok(())
}
