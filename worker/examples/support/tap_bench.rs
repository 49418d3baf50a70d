//! What the tapping examples (`bench_tapping`, `tapping_digest`) share: their command line
//! `[a|b] [N] [xi_percent] [taps] [seed] [rules] [max_collisions]` (defaults a 1000 3 10 1
//! engine 1e8; `rules` is a preset of `--rules`: engine, program or text; `max_collisions` the
//! cap per settle, `--max-collisions`) and the process's CPU time.

use rand_chacha::ChaCha20Rng;
use worker::models::tapping::{TapParameters, rules};

/// One replica's set-up from the command line.
pub struct TapBench {
    /// Disk type, `a` or `b`.
    pub kind: String,
    /// The disks' parameters (type A or B with N disks).
    pub params: TapParameters,
    /// Intensity, a fraction.
    pub xi: f64,
    /// Intensity in percent, as given.
    pub xi_percent: f64,
    /// Taps after the initial packing.
    pub taps: u64,
    /// The replica's random stream (from the seed).
    pub rng: ChaCha20Rng,
    /// The rules preset.
    pub rules: String,
}

/// Parses `[a|b] [N] [xi_percent] [taps] [seed] [rules] [max_collisions]`.
pub fn from_args() -> TapBench {
    let args: Vec<String> = std::env::args().collect();
    let kind = args.get(1).map_or("a", String::as_str).to_string();
    let n: usize = args.get(2).map_or(1000, |s| s.parse().expect("N"));
    let xi_percent: f64 = args.get(3).map_or(3.0, |s| s.parse().expect("xi"));
    let taps: u64 = args.get(4).map_or(10, |s| s.parse().expect("taps"));
    let seed: u64 = args.get(5).map_or(1, |s| s.parse().expect("seed"));
    let mut params = match kind.as_str() {
        "a" => TapParameters::type_a(),
        "b" => TapParameters::type_b(),
        other => panic!("type {other}: a or b"),
    };
    params.disks = n;
    let preset = args.get(6).map_or("engine", String::as_str);
    let parsed = rules::Preset::parse(preset).expect("rules: engine, program or text");
    rules::apply_preset(&mut params, parsed);
    if let Some(cap) = args.get(7) {
        params.max_collisions = cap.parse::<f64>().expect("max_collisions") as u64;
    }
    TapBench {
        kind,
        params,
        xi: xi_percent / 100.0,
        xi_percent,
        taps,
        rng: proto::seed::realization_rng(seed, 0x7a9, 0),
        rules: preset.to_string(),
    }
}

/// CPU time (user + system) of this process in seconds, from /proc/self/stat (Linux; 10 ms
/// resolution).
pub fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // fields after the parenthesised command name; utime and stime are fields 14 and 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}
