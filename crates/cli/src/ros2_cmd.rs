//! `hri ros2 ...`: ROS 2 over DDS.

use anyhow::Result;
use clap::Subcommand;

/// The `hri ros2` commands.
#[derive(Subcommand, Debug)]
pub enum Ros2Command {
    /// Message rate and latency of a VPack, a 640x480 image and a 100x100 occupancy grid over DDS on
    /// loopback, side by side with the in-process bus: ping-pong (one message in flight: latency), then a
    /// one-way stream (up to `--window` unreceived: the rate a subscriber sees).
    Bench {
        /// Round trips per payload and bus.
        #[arg(long, default_value_t = 500)]
        round_trips: usize,
        /// Messages per payload and bus in the stream.
        #[arg(long, default_value_t = 2000)]
        stream: usize,
        /// At most this many messages sent and not yet received in the stream.
        #[arg(long, default_value_t = 8)]
        window: usize,
        /// The DDS domain to use (pick one no other test uses).
        #[arg(long, default_value_t = 42)]
        domain: u16,
    },
}

pub fn run(command: Ros2Command) -> Result<()> {
    match command {
        Ros2Command::Bench { round_trips, stream, window, domain } => {
            bench(round_trips, domain)?;
            bench_stream(stream, window, domain)
        }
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

fn bench_stream(n: usize, window: usize, domain: u16) -> Result<()> {
    use hri_ros2::bench::{bench_payloads, stream_dds, stream_inprocess};
    anyhow::ensure!(n > 0 && window > 0, "--stream and --window must be at least 1");
    println!("\none-way stream, {n} messages, at most {window} unreceived (DDS: the topic's ROS 2 QoS)");
    println!(
        "{:<22} {:>9}  {:<13} {:>9} {:>12} {:>10}  {:>14}",
        "payload", "bytes", "bus", "received", "msgs /s", "MB/s", "DDS/in-process"
    );
    for (name, topic, msg) in bench_payloads() {
        let inproc = stream_inprocess(name, topic, &msg, n, window)?;
        let dds = stream_dds(name, topic, &msg, n, window, domain)?;
        for r in [&inproc, &dds] {
            let ratio = if r.bus == "DDS loopback" {
                format!("{:.3}x rate", r.rate_per_s / inproc.rate_per_s.max(1e-9))
            } else {
                String::new()
            };
            println!(
                "{:<22} {:>9}  {:<13} {:>9} {:>12.0} {:>10.1}  {:>14}",
                r.payload,
                r.bytes,
                r.bus,
                format!("{}/{}", r.received, r.sent),
                r.rate_per_s,
                r.mb_per_s,
                ratio
            );
        }
    }
    Ok(())
}
