//! A criterion measurement of the process's CPU time (`CLOCK_PROCESS_CPUTIME_ID`, all
//! threads), for benches on shared machines: wall time under load also counts the time
//! slices other processes got. Falls back to wall time where the clock is missing.
//!
//! Select it with `SATRENDER_BENCH_CLOCK=cpu` (the default is criterion's wall time).

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::Throughput;
use std::time::Instant;

/// Process CPU time in nanoseconds, if the platform has the clock.
#[cfg(unix)]
fn cpu_nanos() -> Option<u64> {
    use nix::time::{clock_gettime, ClockId};
    let t = clock_gettime(ClockId::CLOCK_PROCESS_CPUTIME_ID).ok()?;
    Some(u64::try_from(t.tv_sec()).ok()? * 1_000_000_000 + u64::try_from(t.tv_nsec()).ok()?)
}

#[cfg(not(unix))]
fn cpu_nanos() -> Option<u64> {
    None
}

/// CPU time of the whole process (all threads).
pub struct CpuTime {
    start: Instant,
}

impl CpuTime {
    /// Whether the environment asks for CPU time.
    pub fn selected() -> bool {
        std::env::var("SATRENDER_BENCH_CLOCK").is_ok_and(|v| v == "cpu") && cpu_nanos().is_some()
    }

    fn now(&self) -> u64 {
        cpu_nanos().unwrap_or_else(|| self.start.elapsed().as_nanos() as u64)
    }
}

impl Default for CpuTime {
    fn default() -> Self {
        Self { start: Instant::now() }
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        self.now()
    }

    fn end(&self, i: u64) -> u64 {
        self.now().saturating_sub(i)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        self
    }
}

/// Nanosecond values formatted as criterion formats wall time.
impl ValueFormatter for CpuTime {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        WallTime.formatter().scale_values(typical, values)
    }

    fn scale_throughputs(
        &self,
        typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        WallTime.formatter().scale_throughputs(typical, throughput, values)
    }

    fn scale_for_machines(&self, values: &mut [f64]) -> &'static str {
        WallTime.formatter().scale_for_machines(values)
    }
}
