//! CPU time by pipeline stage: each stage thread measures its own CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`) from start to end, and the run reports the
//! sums beside the process's total, so that a stage that waits (free speed)
//! or one that saturates the cores shows in the run's last log line.

use std::sync::Mutex;
use std::time::Duration;

/// The stages whose threads are timed (the discriminant indexes the sums,
/// in [`UsageStage::ALL`]'s order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UsageStage {
    Source = 0,
    Statistics,
    Adaptation,
    ToneMapping,
    Sink,
}

impl UsageStage {
    const ALL: [UsageStage; 5] = [
        UsageStage::Source,
        UsageStage::Statistics,
        UsageStage::Adaptation,
        UsageStage::ToneMapping,
        UsageStage::Sink,
    ];

    fn name(self) -> &'static str {
        match self {
            UsageStage::Source => "source",
            UsageStage::Statistics => "statistics",
            UsageStage::Adaptation => "adaptation",
            UsageStage::ToneMapping => "tone mapping",
            UsageStage::Sink => "sink",
        }
    }
}

/// CPU seconds of the calling thread (0 where the clock is unavailable).
pub fn thread_cpu_s() -> f64 {
    clock_s(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// CPU seconds of the whole process (every thread, FFmpeg's included).
pub fn process_cpu_s() -> f64 {
    clock_s(libc::CLOCK_PROCESS_CPUTIME_ID)
}

fn clock_s(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    if unsafe { libc::clock_gettime(clock, &mut ts) } != 0 {
        return 0.0;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The CPU seconds the stages' threads used, summed per stage.
#[derive(Debug)]
pub struct StageUsage {
    started_cpu: f64,
    by_stage: Mutex<[(f64, u32); 5]>,
}

impl Default for StageUsage {
    fn default() -> Self {
        StageUsage {
            started_cpu: process_cpu_s(),
            by_stage: Mutex::new([(0.0, 0); 5]),
        }
    }
}

impl StageUsage {
    /// Runs `f` on this thread and adds its CPU time to `stage`.
    pub fn timed<R>(&self, stage: UsageStage, f: impl FnOnce() -> R) -> R {
        let t0 = thread_cpu_s();
        let r = f();
        let dt = thread_cpu_s() - t0;
        let i = stage as usize;
        if let Ok(mut b) = self.by_stage.lock() {
            b[i].0 += dt;
            b[i].1 += 1;
        }
        r
    }

    /// The report at the end of a run that took `wall`.
    pub fn report(&self, wall: Duration) -> UsageReport {
        let b = self.by_stage.lock().map(|b| *b).unwrap_or_default();
        UsageReport {
            stages: UsageStage::ALL
                .iter()
                .zip(b)
                .map(|(s, (cpu, threads))| (s.name(), cpu, threads))
                .collect(),
            process_cpu_s: process_cpu_s() - self.started_cpu,
            wall_s: wall.as_secs_f64(),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// CPU time by stage over a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UsageReport {
    /// (stage, CPU seconds of its threads, threads).
    pub stages: Vec<(&'static str, f64, u32)>,
    /// CPU seconds of the whole process during the run.
    pub process_cpu_s: f64,
    pub wall_s: f64,
    pub cores: usize,
}

impl UsageReport {
    /// CPU seconds outside the stages' own threads: FFmpeg's decoder and
    /// encoder threads, the read-ahead thread, the runtime.
    pub fn other_cpu_s(&self) -> f64 {
        let stages: f64 = self.stages.iter().map(|s| s.1).sum();
        (self.process_cpu_s - stages).max(0.0)
    }

    /// One line: each stage's CPU seconds, the rest, and how busy the cores
    /// were (process CPU / (wall × cores)).
    pub fn line(&self) -> String {
        let mut s = String::from("CPU by stage:");
        for (name, cpu, threads) in &self.stages {
            s += &format!(" {name} {cpu:.2} s");
            if *threads > 1 {
                s += &format!(" ({threads} threads)");
            }
            s.push(',');
        }
        let busy = self.process_cpu_s / (self.wall_s * self.cores as f64).max(1e-9);
        s + &format!(
            " other threads (decoder, encoder, read-ahead) {:.2} s; {:.2} CPU-s in {:.2} s on {} cores ({:.0}% busy)",
            self.other_cpu_s(),
            self.process_cpu_s,
            self.wall_s,
            self.cores,
            100.0 * busy
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_busy_stage_is_counted_and_a_sleeping_one_is_not() {
        let u = StageUsage::default();
        // Spins until this thread has used `s` CPU seconds (not wall time,
        // so that a loaded machine does not change the outcome).
        let spin = |s: f64| {
            let t = thread_cpu_s();
            let mut x = 0u64;
            while thread_cpu_s() - t < s {
                x = std::hint::black_box(x.wrapping_add(1));
            }
        };
        u.timed(UsageStage::ToneMapping, || spin(0.05));
        std::thread::scope(|s| {
            s.spawn(|| u.timed(UsageStage::ToneMapping, || spin(0.05)));
        });
        u.timed(UsageStage::Sink, || {
            std::thread::sleep(Duration::from_millis(60))
        });
        let r = u.report(Duration::from_millis(200));
        let get = |n: &str| r.stages.iter().find(|s| s.0 == n).unwrap();
        let tone = get("tone mapping");
        assert_eq!(tone.2, 2);
        assert!(tone.1 >= 0.1, "{r:?}");
        assert!(get("sink").1 < 0.03, "{r:?}");
        assert_eq!(get("source").1, 0.0);
        assert!(r.process_cpu_s >= tone.1 * 0.9, "{r:?}");
        assert!(r.line().contains("tone mapping 0.") && r.line().contains("(2 threads)"));
    }
}
