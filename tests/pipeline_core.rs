//! The pipeline's stages end to end with in-memory sources and sinks.

use adaptone::colour::Primaries;
use adaptone::io::{
    Frame, FramePixels, FrameSink, FrameSource, IoError, OutputFormat, OutputFrame, OutputPixels,
    PixelSpace, SinkSummary, SourceInfo, TimeBase, Timestamp,
};
use adaptone::kernel::reference::Reference;
use adaptone::model::{Display, Encoding, Init, ModelParams};
use adaptone::pipeline::config::ModelSpec;
use adaptone::pipeline::{Control, Progress, RunError, RunSettings, Stage, run};
use adaptone::units::Seconds;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Frames of uniform grey at the given luminances and times (ms).
struct VecSource {
    info: SourceInfo,
    frames: Vec<(f32, i64)>,
    next: usize,
    fail_at: Option<usize>,
}

impl VecSource {
    fn new(frames: Vec<(f32, i64)>) -> Self {
        VecSource {
            info: SourceInfo {
                width: 8,
                height: 6,
                frame_count: Some(frames.len() as u64),
                ..Default::default()
            },
            frames,
            next: 0,
            fail_at: None,
        }
    }
}

impl FrameSource for VecSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if Some(self.next) == self.fail_at {
            return Err(IoError::Decode {
                path: "mem".into(),
                format: "test",
                reason: "broken frame".into(),
            });
        }
        let Some(&(y, ms)) = self.frames.get(self.next) else {
            return Ok(None);
        };
        let i = self.next;
        self.next += 1;
        // A gradient around y so that pixels differ.
        let data = (0..48).map(|k| {
            let v = y * (0.5 + k as f32 / 48.0);
            [v, v, v * (1.0 + (i % 3) as f32 * 0.1)]
        });
        Ok(Some(Frame {
            index: i as u64,
            pts: Timestamp::new(ms, TimeBase::new(1, 1000).unwrap()),
            width: 8,
            height: 6,
            pixels: FramePixels::Linear {
                space: PixelSpace::LinearRgb(Primaries::BT709),
                data: data.collect(),
            },
            white: None,
        }))
    }
}

#[derive(Clone, Default)]
struct MemSink {
    frames: Arc<Mutex<Vec<OutputFrame>>>,
    finished: Arc<Mutex<Option<bool>>>,
}

impl FrameSink for MemSink {
    fn format(&self) -> OutputFormat {
        OutputFormat::Rgb8(Encoding::Srgb)
    }
    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError> {
        self.frames.lock().unwrap().push(frame);
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        *self.finished.lock().unwrap() = Some(true);
        Ok(SinkSummary {
            path: PathBuf::from("mem"),
            frames: self.frames.lock().unwrap().len() as u64,
        })
    }
    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        *self.finished.lock().unwrap() = Some(false);
        Ok(SinkSummary {
            path: PathBuf::from("mem.partial"),
            frames: self.frames.lock().unwrap().len() as u64,
        })
    }
}

fn settings(workers: usize, trace: Option<PathBuf>, init: Init) -> RunSettings {
    RunSettings {
        model: ModelSpec {
            params: ModelParams::default(),
            init,
            onset: Seconds(0.0),
            scene_white: Default::default(),
            chromatic: Default::default(),
            stat_stride: adaptone::model::statistic::StatStride::Every(1),
        },
        display: Display::default(),
        trace,
        workers,
        queue: 2,
        progress: Progress::Quiet,
        handle_signals: false,
        kernel: adaptone::kernel::auto::KernelConfig {
            mode: adaptone::kernel::auto::KernelMode::Reference,
            ..Default::default()
        },
        resume: None,
    }
}

fn step_input() -> Vec<(f32, i64)> {
    // 0.5 s dim, then bright with irregular frame times (VFR), one duplicate.
    let mut v = vec![(1.0, 0), (1.0, 250), (1.0, 500)];
    let mut t = 500;
    for (k, dt) in [17, 33, 42, 17, 500, 0, 41, 17, 33].iter().enumerate() {
        t += dt;
        v.push((if k < 9 { 1000.0 } else { 1.0 }, t));
    }
    v
}

#[test]
fn frames_and_timestamps_pass_through_in_order() {
    let input = step_input();
    let sink = MemSink::default();
    let report = run(
        Box::new(VecSource::new(input.clone())),
        Box::new(sink.clone()),
        Arc::new(Reference),
        settings(3, None, Init::Steady),
        Arc::new(Control::default()),
    )
    .unwrap();
    assert_eq!(report.frames_written, input.len() as u64);
    let frames = sink.frames.lock().unwrap();
    let pts: Vec<i64> = frames.iter().map(|f| f.pts.ticks).collect();
    assert_eq!(pts, input.iter().map(|f| f.1).collect::<Vec<_>>());
    assert!(frames.iter().enumerate().all(|(i, f)| f.index == i as u64));
    assert_eq!(*sink.finished.lock().unwrap(), Some(true));
}

#[test]
fn trace_matches_the_model_library_and_worker_count_does_not_matter() {
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for workers in [1usize, 4] {
        let trace = dir.path().join(format!("t{workers}.csv"));
        let sink = MemSink::default();
        run(
            Box::new(VecSource::new(step_input())),
            Box::new(sink.clone()),
            Arc::new(Reference),
            settings(workers, Some(trace.clone()), Init::Dark),
            Arc::new(Control::default()),
        )
        .unwrap();
        let bytes: Vec<Vec<[u8; 3]>> = sink
            .frames
            .lock()
            .unwrap()
            .iter()
            .map(|f| match &f.pixels {
                OutputPixels::Rgb8(v) => v.clone(),
                _ => panic!("format"),
            })
            .collect();
        outputs.push((std::fs::read(&trace).unwrap(), bytes));
    }
    assert_eq!(
        outputs[0].0, outputs[1].0,
        "trace differs between 1 and 4 workers"
    );
    assert_eq!(
        outputs[0].1, outputs[1].1,
        "pixels differ between 1 and 4 workers"
    );

    // The trace's states equal the library's own updates with the same goals and dt.
    let text = String::from_utf8(outputs[0].0.clone()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..13],
        adaptone::trace::COLUMNS[..13].to_vec().as_slice()
    );
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut a = adaptone::model::Adaptation::new(ModelParams::default(), Init::Dark);
    let input = step_input();
    let mut prev: Option<i64> = None;
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |name: &str| f[col(name)].parse::<f64>().unwrap();
        let dt = prev
            .map(|p| (input[k].1 - p) as f64 / 1000.0)
            .unwrap_or(0.0);
        assert_eq!(num("dt_s"), dt, "frame {k}");
        let stat = adaptone::model::FrameStatistic::from_goals(num("g_cone"), num("g_rod"));
        let s = a.advance(&stat, Seconds(dt)).unwrap();
        assert_eq!(num("a_cone"), s.state.a_cone, "frame {k}");
        assert_eq!(num("b_rod"), s.state.b_rod, "frame {k}");
        assert_eq!(f[col("black")], if k == 0 { "1" } else { "0" });
        prev = Some(input[k].1);
    }
    // Frame 0 of a dark start is black.
    assert!(outputs[0].1[0].iter().all(|p| *p == [0, 0, 0]));
}

#[test]
fn a_source_error_is_reported_once_with_its_frame_and_output_kept_as_partial() {
    let mut src = VecSource::new(step_input());
    src.fail_at = Some(5);
    let sink = MemSink::default();
    let err = run(
        Box::new(src),
        Box::new(sink.clone()),
        Arc::new(Reference),
        settings(2, None, Init::Steady),
        Arc::new(Control::default()),
    )
    .unwrap_err();
    match err {
        RunError::Failed { error, report } => {
            assert_eq!(error.stage, Stage::Source);
            assert_eq!(error.frame, Some(5));
            assert_eq!(
                report.frames_written, 5,
                "every frame before the failure is written"
            );
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(*sink.finished.lock().unwrap(), Some(false));
}

#[test]
fn timestamps_going_backwards_stop_the_run_naming_both_frames() {
    let mut input = step_input();
    input[6].1 = input[5].1 - 10;
    let err = run(
        Box::new(VecSource::new(input)),
        Box::new(MemSink::default()),
        Arc::new(Reference),
        settings(2, None, Init::Steady),
        Arc::new(Control::default()),
    )
    .unwrap_err();
    let RunError::Failed { error, .. } = err else {
        panic!()
    };
    assert_eq!(error.stage, Stage::Adaptation);
    assert_eq!(error.frame, Some(6));
    let msg = error.to_string();
    assert!(
        msg.contains("backwards") && msg.contains("frame 5"),
        "{msg}"
    );
}

#[test]
fn stop_drains_and_marks_interrupted() {
    let control = Arc::new(Control::default());
    control.stop();
    let sink = MemSink::default();
    let err = run(
        Box::new(VecSource::new(step_input())),
        Box::new(sink.clone()),
        Arc::new(Reference),
        settings(2, None, Init::Steady),
        control,
    )
    .unwrap_err();
    assert!(matches!(err, RunError::Interrupted { .. }), "{err:?}");
    assert_eq!(*sink.finished.lock().unwrap(), Some(false));
}

// ------------------------------------------------ large frames, budget

use adaptone::kernel::auto::{KernelConfig, KernelMode, kernel_for};
use std::sync::atomic::{AtomicU64, Ordering};

/// 24 frames of 1024² pixels (12.6 MB of f32 RGB each), counting reads.
struct Big {
    info: SourceInfo,
    next: u64,
    read: Arc<AtomicU64>,
}
impl FrameSource for Big {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.next == 24 {
            return Ok(None);
        }
        let i = self.next;
        self.next += 1;
        self.read.fetch_add(1, Ordering::SeqCst);
        Ok(Some(Frame {
            index: i,
            pts: Timestamp::new(i as i64 * 40, TimeBase::new(1, 1000).unwrap()),
            width: 1024,
            height: 1024,
            pixels: FramePixels::Linear {
                space: PixelSpace::LinearRgb(Primaries::BT709),
                data: vec![[50.0, 60.0, 40.0]; 1024 * 1024],
            },
            white: None,
        }))
    }
}
struct Counting {
    read: Arc<AtomicU64>,
    written: u64,
    most: Arc<AtomicU64>,
    /// Fail writing this frame.
    fail_at: Option<u64>,
}
impl FrameSink for Counting {
    fn format(&self) -> OutputFormat {
        OutputFormat::Rgb8(Encoding::Srgb)
    }
    fn write(&mut self, _: OutputFrame) -> Result<(), IoError> {
        if Some(self.written) == self.fail_at {
            return Err(IoError::Decode {
                path: "mem".into(),
                format: "test",
                reason: "disk full".into(),
            });
        }
        let in_flight = self.read.load(Ordering::SeqCst) - self.written;
        self.most.fetch_max(in_flight, Ordering::SeqCst);
        self.written += 1;
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        Ok(SinkSummary {
            path: PathBuf::from("mem"),
            frames: self.written,
        })
    }
    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.finish()
    }
}

/// Runs the 24 large frames through a counting sink that fails at
/// `fail_at`, with `queue`; returns the run's result and the most frames
/// the sink saw read and not yet written.
fn big_run(
    queue: usize,
    fail_at: Option<u64>,
) -> (Result<adaptone::pipeline::RunReport, RunError>, u64) {
    let (read, most) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let source = Big {
        info: SourceInfo {
            width: 1024,
            height: 1024,
            frame_count: Some(24),
            ..Default::default()
        },
        next: 0,
        read: read.clone(),
    };
    let sink = Counting {
        read,
        written: 0,
        most: most.clone(),
        fail_at,
    };
    let config = KernelConfig {
        mode: KernelMode::Simd,
        ..Default::default()
    };
    let mut s = settings(2, None, Init::Steady);
    s.queue = queue;
    s.kernel = config;
    let result = run(
        Box::new(source),
        Box::new(sink),
        Arc::from(kernel_for(config)),
        s,
        Arc::new(Control::default()),
    );
    (result, most.load(Ordering::SeqCst))
}

/// Large frames are bounded by the frame budget, not only by the channels:
/// with `queue: 8` the channels would let 58 frames of 16 MB live at once
/// (`frames_in_flight_bound(2, 8)`); the budget admits 10 (160 MiB), and the
/// sink never sees more than that many read and not yet written (plus the
/// one the source holds while it waits).
#[test]
fn large_frames_are_bounded_by_the_frame_budget() {
    let (result, most) = big_run(8, None);
    let report = result.unwrap();
    assert_eq!(report.frames_written, 24);
    // 1024² pixels: 12.6 MB of f32 RGB in, 3.1 MB of RGB8 out.
    assert_eq!(report.frame_limit, Some(10));
    assert!(
        (2..=11).contains(&most),
        "{most} frames read and not written"
    );
}

/// A sink that fails while the source waits for the budget: the run ends
/// with the sink's error instead of hanging (the sink closes the budget).
#[test]
fn a_failing_sink_does_not_leave_the_source_waiting_for_the_budget() {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(big_run(2, Some(2)).0.map(|r| r.frames_written));
    });
    let result = rx
        .recv_timeout(std::time::Duration::from_secs(120))
        .expect("the run hung after the sink failed");
    match result {
        Err(RunError::Failed { error, report }) => {
            assert_eq!(error.stage, Stage::Sink, "{error:?}");
            assert_eq!(report.frames_written, 2);
            assert!(
                report.frames_read < 24,
                "{} frames read",
                report.frames_read
            );
        }
        other => panic!("expected the sink's error, got {other:?}"),
    }
}

/// Y'CbCr 4:2:0 output, kept as copies. With `scribble`, the sink hands
/// each frame's planes back to the pipeline (`write_returning`) after
/// overwriting every sample and changing the planes' lengths, and records
/// the luma buffer's address, so that a later frame mapped into a recycled
/// buffer shows it.
#[derive(Clone, Default)]
struct YuvSink {
    scribble: bool,
    frames: Arc<Mutex<Vec<adaptone::io::YuvPlanes8>>>,
    returned: Arc<Mutex<Vec<usize>>>,
    reused: Arc<Mutex<usize>>,
}

impl FrameSink for YuvSink {
    fn format(&self) -> OutputFormat {
        OutputFormat::Yuv {
            bits: 8,
            chroma: adaptone::io::Chroma::Cs420,
            encoding: Encoding::Bt1886.into(),
        }
    }
    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError> {
        self.write_returning(frame).map(|_| ())
    }
    fn write_returning(&mut self, frame: OutputFrame) -> Result<Option<OutputPixels>, IoError> {
        let OutputPixels::Yuv8(mut p) = frame.pixels else {
            panic!("expected 8-bit Y'CbCr planes");
        };
        self.frames.lock().unwrap().push(p.clone());
        if !self.scribble {
            return Ok(None);
        }
        let addr = p.y.as_ptr() as usize;
        if self.returned.lock().unwrap().contains(&addr) {
            *self.reused.lock().unwrap() += 1;
        }
        self.returned.lock().unwrap().push(addr);
        for plane in [&mut p.y, &mut p.u, &mut p.v] {
            plane.iter_mut().for_each(|s| *s = 0xab);
        }
        let n = p.y.len();
        p.y.truncate(n - 5);
        p.u.push(7);
        p.width += 2;
        p.signal.bits = 10;
        Ok(Some(OutputPixels::Yuv8(p)))
    }
    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError> {
        Ok(SinkSummary {
            path: PathBuf::from("mem"),
            frames: self.frames.lock().unwrap().len() as u64,
        })
    }
    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError> {
        self.finish()
    }
}

/// 10-bit HDR10 4:2:0 frames (8×6) of varying codes, for the fused pass.
struct YuvSource {
    info: SourceInfo,
    n: usize,
    next: usize,
}

impl FrameSource for YuvSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        if self.next == self.n {
            return Ok(None);
        }
        let i = self.next;
        self.next += 1;
        let code = |k: usize, lo: usize, span: usize| (lo + (k * 37 + i * 11) % span) as u16;
        let planes = adaptone::io::YuvPlanes {
            signal: adaptone::kernel::yuv::hdr10_signal(),
            chroma: adaptone::io::Chroma::Cs420,
            width: 8,
            height: 6,
            y: (0..48).map(|k| code(k, 64, 876)).collect(),
            u: (0..12).map(|k| code(k, 400, 224)).collect(),
            v: (0..12).map(|k| code(k + 5, 400, 224)).collect(),
        };
        Ok(Some(Frame {
            index: i as u64,
            pts: Timestamp::new(i as i64 * 40, TimeBase::new(1, 1000).unwrap()),
            width: 8,
            height: 6,
            pixels: FramePixels::Yuv(planes),
            white: None,
        }))
    }
}

/// The sink hands its output planes back (`pipeline::recycle`) and a later
/// frame is mapped into them: the output is the same as with fresh planes,
/// whatever the returned buffers held and however long they were, on the
/// fused Y'CbCr pass and on the linear frame's 4:2:0 pass.
#[test]
fn recycled_output_planes_change_no_output() {
    let n = 12;
    for fused in [true, false] {
        let mut runs = Vec::new();
        for scribble in [false, true] {
            let sink = YuvSink {
                scribble,
                ..Default::default()
            };
            let source: Box<dyn FrameSource> = if fused {
                Box::new(YuvSource {
                    info: SourceInfo {
                        width: 8,
                        height: 6,
                        frame_count: Some(n as u64),
                        ..Default::default()
                    },
                    n,
                    next: 0,
                })
            } else {
                Box::new(VecSource::new(step_input()))
            };
            let mut s = settings(2, None, Init::Dark);
            s.kernel.mode = adaptone::kernel::auto::KernelMode::Auto;
            run(
                source,
                Box::new(sink.clone()),
                Arc::new(adaptone::kernel::simd::Simd),
                s,
                Arc::new(Control::default()),
            )
            .unwrap();
            if scribble {
                assert!(
                    *sink.reused.lock().unwrap() > 0,
                    "no frame was mapped into a returned buffer (fused: {fused})"
                );
            }
            runs.push(sink.frames.lock().unwrap().clone());
        }
        assert!(!runs[0].is_empty());
        for (a, b) in runs[0].iter().zip(&runs[1]) {
            assert_eq!((a.width, a.height), (b.width, b.height));
            assert_eq!((&a.y, &a.u, &a.v), (&b.y, &b.u, &b.v), "fused: {fused}");
            assert_eq!(a.signal, b.signal);
        }
        assert_eq!(runs[0].len(), runs[1].len());
    }
}
