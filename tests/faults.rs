//! Injected faults through the binary (issue 9, items 4–6): a full disk, a
//! read-only folder, a folder whose path goes through a file, an input cut
//! while it is read, SIGKILL and SIGTERM at random moments, two runs on the
//! same output, and a long run's memory and trace. `docs/RELIABILITY.md`
//! has the table of guarantees and the commands of the longer versions
//! (`scripts/kill-trials.sh`, `examples/long_run.rs`).
//!
//! The full-disk and read-only cases need `mount` (root); where it is not
//! allowed they say so on stderr and return.

#![cfg(target_os = "linux")]

use adaptone::io::atomic::partial_path;
use adaptone::io::video::probe;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_adaptone");

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A pipeline file: the synthetic tunnel at 64×36, `frames` frames at 30 fps.
fn pipeline(dir: &Path, frames: u32) -> PathBuf {
    let p = dir.join("p.yaml");
    std::fs::write(
        &p,
        format!(
            "input: {{kind: synthetic, scene: tunnel, width: 64, height: 36, fps: 30, duration_s: {}}}\n\
             output: {{kind: null}}\nworkers: 1\n",
            frames as f64 / 30.0
        ),
    )
    .unwrap();
    p
}

fn command(file: &Path, sets: &[String]) -> Command {
    let mut c = Command::new(BIN);
    c.args(["run", "--quiet"]).arg(file);
    for s in sets {
        c.arg("--set").arg(s);
    }
    c
}

fn run(file: &Path, sets: &[String]) -> Output {
    command(file, sets).output().unwrap()
}

fn video(path: &Path) -> String {
    format!(
        "output={{kind: video, path: {}, codec: libx264, preset: ultrafast}}",
        path.display()
    )
}

fn png_seq(pattern: &Path) -> String {
    format!("output={{kind: png-sequence, path: {}}}", pattern.display())
}

fn exr_seq(pattern: &Path) -> String {
    format!("output={{kind: exr-sequence, path: {}}}", pattern.display())
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A mount point that is unmounted (lazily) when dropped.
struct Mount(PathBuf);

impl Mount {
    fn tmpfs(dir: &Path, size: &str) -> Option<Mount> {
        std::fs::create_dir_all(dir).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        }
        ok.then(|| Mount(dir.to_path_buf()))
    }

    /// `dir` as a read-only view of `src` (root bypasses permission bits, not a
    /// read-only mount).
    fn read_only(src: &Path, dir: &Path) -> Option<Mount> {
        std::fs::create_dir_all(dir).unwrap();
        let bind = Command::new("mount")
            .arg("--bind")
            .arg(src)
            .arg(dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !bind {
            eprintln!("skipped: cannot bind-mount here (needs root)");
            return None;
        }
        let m = Mount(dir.to_path_buf());
        let ro = Command::new("mount")
            .args(["-o", "remount,bind,ro"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        ro.then_some(m)
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

/// Exit 1, a message naming `name`, no panic.
fn failed_naming(o: &Output, name: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains(name), "the message names {name}: {e}");
    assert!(!e.contains("panicked"), "{e}");
}

/// No temporary or lock file left in `dir`.
fn no_leftovers(dir: &Path) {
    for n in names(dir) {
        assert!(
            !n.contains(".tmp-") && !n.ends_with(".lock"),
            "{n} left in {}",
            dir.display()
        );
    }
}

#[test]
fn a_full_disk_fails_naming_the_file_and_keeps_what_was_written() {
    let d = tempfile::tempdir().unwrap();
    let file = pipeline(d.path(), 240);
    let full = d.path().join("full");
    let Some(_m) = Mount::tmpfs(&full, "48k") else {
        return;
    };
    let none = ["trace=null".to_string(), "plot=null".to_string()];
    let clear = || {
        for n in names(&full) {
            std::fs::remove_file(full.join(n)).unwrap();
        }
    };
    // Video: the muxer's writes fail; what reached the disk is the partial file.
    for ext in ["mkv", "mp4"] {
        clear();
        let out = full.join(format!("a.{ext}"));
        let o = run(&file, &[video(&out), none[0].clone(), none[1].clone()]);
        failed_naming(&o, &format!("a.{ext}"));
        assert_eq!(
            names(&full),
            vec![format!("a.partial.{ext}")],
            "{}",
            stderr(&o)
        );
    }
    // Sequences: every frame written before the disk filled is kept, whole.
    for (set, ext) in [
        (png_seq(&full.join("f_%04d.png")), "png"),
        (exr_seq(&full.join("f_%04d.exr")), "exr"),
    ] {
        clear();
        let big = format!("input.width={}", 320);
        let o = run(
            &file,
            &[
                set,
                big,
                "input.height=180".into(),
                none[0].clone(),
                none[1].clone(),
            ],
        );
        failed_naming(&o, &full.display().to_string());
        let frames: Vec<String> = names(&full)
            .into_iter()
            .filter(|n| n.ends_with(ext) && !n.starts_with('.'))
            .collect();
        assert!(frames.len() < 240, "the disk filled: {}", stderr(&o));
        assert!(!full.join("timestamps.csv").exists());
        for f in &frames {
            match ext {
                "png" => {
                    image::open(full.join(f)).unwrap();
                }
                _ => {
                    adaptone::io::exr::read_exr(&full.join(f)).unwrap();
                }
            }
        }
        no_leftovers(&full);
    }
    // The trace: its rows so far are kept as t.partial.csv.
    clear();
    let o = run(
        &file,
        &[
            format!("trace={}", full.join("t.csv").display()),
            "input.duration_s=60".into(),
            none[1].clone(),
        ],
    );
    failed_naming(&o, "t.csv");
    assert_eq!(names(&full), vec!["t.partial.csv".to_string()]);
    let text = std::fs::read_to_string(full.join("t.partial.csv")).unwrap();
    assert!(text.starts_with("frame,pts_s"));
    // The plot: the trace (elsewhere) is complete, the plot fails, no file.
    clear();
    let o = run(
        &file,
        &[
            format!("trace={}", d.path().join("t.csv").display()),
            format!("plot={}", full.join("p.png").display()),
        ],
    );
    failed_naming(&o, "p.png");
    assert!(names(&full).is_empty(), "{:?}", names(&full));
    assert!(d.path().join("t.csv").exists());
}

#[test]
fn a_read_only_folder_or_a_file_in_the_path_fails_before_anything_is_written() {
    let d = tempfile::tempdir().unwrap();
    let file = pipeline(d.path(), 30);
    let src = d.path().join("src");
    std::fs::create_dir_all(&src).unwrap();
    std::fs::write(src.join("keep.txt"), "x").unwrap();
    let afile = d.path().join("afile");
    std::fs::write(&afile, "x").unwrap();
    let ro = d.path().join("ro");
    let mount = Mount::read_only(&src, &ro);
    let mut dirs = vec![afile.join("sub")];
    if mount.is_some() {
        dirs.push(ro.clone());
    }
    for dir in dirs {
        let name = dir.display().to_string();
        let name = name.as_str();
        let cases = [
            vec![video(&dir.join("a.mkv"))],
            vec![video(&dir.join("a.mp4"))],
            vec![png_seq(&dir.join("f_%04d.png"))],
            vec![exr_seq(&dir.join("f_%04d.exr"))],
            vec![format!("trace={}", dir.join("t.csv").display())],
            vec![
                format!("trace={}", d.path().join("t.csv").display()),
                format!("plot={}", dir.join("p.png").display()),
            ],
        ];
        for sets in cases {
            let o = run(&file, &sets);
            failed_naming(&o, name);
            assert_eq!(names(&src), vec!["keep.txt".to_string()], "{sets:?}");
            assert_eq!(std::fs::read(&afile).unwrap(), b"x");
        }
    }
}

/// Frames of a synthetic scene at 64×36 written as a video or EXR sequence
/// (the input of the cut-input tests).
fn make_input(dir: &Path, set: String, frames: u32) {
    let file = pipeline(dir, frames);
    let o = run(&file, &[set]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Starts `cmd`, waits until the trace's temporary file of the child has
/// `rows` rows, then calls `cut`; returns the child's output.
fn cut_while_running(mut cmd: Command, trace: &Path, rows: u64, cut: impl FnOnce()) -> Output {
    let child = cmd.stderr(Stdio::piped()).spawn().unwrap();
    let tmp = adaptone::io::atomic::temp_path(trace);
    let tmp = tmp.with_file_name(
        tmp.file_name()
            .unwrap()
            .to_string_lossy()
            .replace(&std::process::id().to_string(), &child.id().to_string()),
    );
    let start = Instant::now();
    while std::fs::read(&tmp)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count() as u64)
        .unwrap_or(0)
        < rows
    {
        assert!(start.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(Duration::from_millis(2));
    }
    cut();
    child.wait_with_output().unwrap()
}

#[test]
fn an_input_cut_while_it_is_read_fails_naming_it_and_keeps_the_frames_before() {
    let d = tempfile::tempdir().unwrap();
    // A video input of 1500 frames, truncated to a third once 100 are out.
    let input = d.path().join("in.mkv");
    make_input(d.path(), video(&input), 1500);
    let len = std::fs::metadata(&input).unwrap().len();
    let yaml = d.path().join("v.yaml");
    std::fs::write(
        &yaml,
        format!(
            "input: {{kind: video, path: {}}}\noutput: {{kind: null}}\nworkers: 1\nqueue: 1\n",
            input.display()
        ),
    )
    .unwrap();
    let out = d.path().join("out.mkv");
    let trace = d.path().join("t.csv");
    let cmd = command(&yaml, &[video(&out), format!("trace={}", trace.display())]);
    let o = cut_while_running(cmd, &trace, 100, || {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&input)
            .unwrap();
        f.set_len(len / 3).unwrap();
    });
    failed_naming(&o, "in.mkv");
    assert!(!out.exists() && !trace.exists());
    let p = probe(&partial_path(&out)).unwrap();
    let rows = std::fs::read_to_string(partial_path(&trace))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(p.pts.len() >= 100 && p.pts.len() < 1500, "{}", p.pts.len());
    assert_eq!(p.pts.len(), rows, "the trace matches the partial output");
    no_leftovers(d.path());

    // An EXR sequence: a later frame truncated, another removed, mid-run.
    let seq = d.path().join("exr");
    make_input(d.path(), exr_seq(&seq.join("f_%04d.exr")), 300);
    let yaml = d.path().join("e.yaml");
    std::fs::write(
        &yaml,
        format!(
            "input: {{kind: exr-sequence, path: {}, timestamps: {}}}\noutput: {{kind: null}}\nworkers: 1\nqueue: 1\n",
            seq.join("f_%04d.exr").display(),
            seq.join("timestamps.csv").display()
        ),
    )
    .unwrap();
    let pngs = d.path().join("png");
    let cmd = command(
        &yaml,
        &[
            png_seq(&pngs.join("o_%04d.png")),
            format!("trace={}", trace.display()),
        ],
    );
    let o = cut_while_running(cmd, &trace, 50, || {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(seq.join("f_0200.exr"))
            .unwrap();
        f.set_len(100).unwrap();
        std::fs::remove_file(seq.join("f_0250.exr")).unwrap();
    });
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("f_0200.exr") || e.contains("f_0250.exr"), "{e}");
    let written: Vec<String> = names(&pngs)
        .into_iter()
        .filter(|n| n.ends_with(".png"))
        .collect();
    assert!(!pngs.join("timestamps.csv").exists());
    let partial = std::fs::read_to_string(pngs.join("timestamps.partial.csv")).unwrap();
    assert_eq!(partial.lines().count() - 1, written.len());
    assert!(written.len() >= 50 && written.len() < 300);
    no_leftovers(&pngs);
}

/// A small deterministic generator (SplitMix64) for the trial delays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn signal(pid: u32, sig: &str) {
    let _ = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status();
}

/// What a killed run left at the final name: nothing, or the whole output.
/// Returns true when the output is complete.
fn final_is_absent_or_complete(kind: &str, dir: &Path, frames: usize) -> bool {
    match kind {
        "mkv" => {
            let out = dir.join("a.mkv");
            if !out.exists() {
                return false;
            }
            let p = probe(&out).unwrap_or_else(|e| panic!("half-written final file: {e}"));
            assert_eq!(p.pts.len(), frames, "a final file has every frame");
            true
        }
        _ => {
            // Each frame file is whole; the sequence is complete when its
            // timestamps CSV is there, and then every frame is.
            let pngs: Vec<String> = names(dir)
                .into_iter()
                .filter(|n| n.starts_with("f_") && n.ends_with(".png"))
                .collect();
            for n in &pngs {
                image::open(dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
            }
            let complete = dir.join("timestamps.csv").exists();
            if complete {
                assert_eq!(pngs.len(), frames);
                let rows = std::fs::read_to_string(dir.join("timestamps.csv")).unwrap();
                assert_eq!(rows.lines().count() - 1, frames);
            }
            complete
        }
    }
}

/// `trials` runs per output kind, each killed with `sig` after a random
/// delay in `[lo, hi)` ms (every third SIGKILL trial is followed by a run
/// of the same output, which must succeed and clean up); returns a line
/// per kind: trials, complete and absent outputs.
pub fn kill_trials(sig: &str, trials: usize, seed: u64, lo: u64, hi: u64) -> Vec<String> {
    let frames = 60;
    let mut rng = Rng(seed);
    let mut report = Vec::new();
    for kind in ["mkv", "png"] {
        let (mut complete, mut absent) = (0, 0);
        for trial in 0..trials {
            let d = tempfile::tempdir().unwrap();
            let file = pipeline(d.path(), frames as u32);
            let out = d.path().join("out");
            let set = match kind {
                "mkv" => video(&out.join("a.mkv")),
                _ => png_seq(&out.join("f_%04d.png")),
            };
            let mut child = command(
                &file,
                &[set, format!("trace={}", out.join("t.csv").display())],
            )
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
            let delay = lo + rng.below(hi - lo);
            std::thread::sleep(Duration::from_millis(delay));
            signal(child.id(), sig);
            let status = child.wait().unwrap();
            let done = final_is_absent_or_complete(kind, &out, frames);
            if sig == "TERM" {
                // Exit 0 exactly when the output is complete; 130 when not
                // (or killed by the signal before its handler was installed).
                match status.code() {
                    Some(0) => assert!(done, "exit 0 with an incomplete output"),
                    Some(130) | None => {
                        assert!(!done, "exit {:?} with a complete output", status.code())
                    }
                    c => panic!("exit {c:?} after SIGTERM"),
                }
            }
            if done {
                complete += 1;
            } else {
                absent += 1;
            }
            // The next run of the same output removes what the killed one left.
            if sig == "KILL" && trial % 3 == 0 {
                let set = match kind {
                    "mkv" => video(&out.join("a.mkv")),
                    _ => png_seq(&out.join("f_%04d.png")),
                };
                let o = run(
                    &file,
                    &[set, format!("trace={}", out.join("t.csv").display())],
                );
                assert!(o.status.success(), "{}", stderr(&o));
                assert!(final_is_absent_or_complete(kind, &out, frames));
                no_leftovers(&out);
            }
        }
        report.push(format!(
            "SIG{sig} {kind}: {trials} trials at {lo}–{hi} ms: {complete} complete, {absent} absent, 0 half-written"
        ));
    }
    report
}

/// How long one trial's run takes here, in ms (the delays scale with it).
fn one_run_ms() -> u64 {
    let d = tempfile::tempdir().unwrap();
    let file = pipeline(d.path(), 60);
    let t = Instant::now();
    let o = run(
        &file,
        &[
            video(&d.path().join("a.mkv")),
            format!("trace={}", d.path().join("t.csv").display()),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    t.elapsed().as_millis() as u64
}

#[test]
fn sigkill_at_random_moments_never_leaves_a_half_written_output() {
    let ms = one_run_ms();
    let n = std::env::var("ADAPTONE_KILL_TRIALS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    for line in kill_trials("KILL", n, 9, 0, ms * 2 + 1) {
        eprintln!("{line}");
    }
}

#[test]
fn sigterm_near_the_end_leaves_a_valid_output() {
    // Interrupt around the end of a run (the last frames, the trailer,
    // the rename).
    let ms = one_run_ms();
    let n = std::env::var("ADAPTONE_KILL_TRIALS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    for line in kill_trials("TERM", n, 11, ms * 6 / 10, ms * 16 / 10 + 1) {
        eprintln!("{line}");
    }
}

#[test]
fn two_runs_on_the_same_output_one_wins_the_other_names_it() {
    let d = tempfile::tempdir().unwrap();
    let file = pipeline(d.path(), 300);
    for (i, set) in [
        video(&d.path().join("a.mkv")),
        png_seq(&d.path().join("seq/f_%04d.png")),
        format!("trace={}", d.path().join("t.csv").display()),
    ]
    .into_iter()
    .enumerate()
    {
        let sets = [set, format!("input.duration_s={}", 10)];
        let a = command(&file, &sets)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let b = command(&file, &sets)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (pa, pb) = (a.id(), b.id());
        let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let (win, lose, winner) = match (oa.status.code(), ob.status.code()) {
            (Some(0), Some(1)) => (&oa, &ob, pa),
            (Some(1), Some(0)) => (&ob, &oa, pb),
            c => panic!("case {i}: exits {c:?}: {} / {}", stderr(&oa), stderr(&ob)),
        };
        let _ = win;
        let e = stderr(lose);
        assert!(
            e.contains(&format!("another run (process {winner})")),
            "case {i}: {e}"
        );
        match i {
            0 => assert_eq!(probe(&d.path().join("a.mkv")).unwrap().pts.len(), 300),
            1 => assert_eq!(
                std::fs::read_to_string(d.path().join("seq/timestamps.csv"))
                    .unwrap()
                    .lines()
                    .count(),
                301
            ),
            _ => assert_eq!(
                std::fs::read_to_string(d.path().join("t.csv"))
                    .unwrap()
                    .lines()
                    .count(),
                301
            ),
        }
        no_leftovers(d.path());
        assert!(!partial_path(&d.path().join("a.mkv")).exists());
    }
}

fn vm_rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let l = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

/// Runs `frames` frames at 64×36 to null with a trace, sampling the child's
/// VmRSS against the trace rows written so far; returns the samples
/// (rows, KiB) and the trace's row count.
pub fn long_run(dir: &Path, frames: u64) -> (Vec<(u64, u64)>, usize) {
    let file = pipeline(dir, 1);
    let trace = dir.join("t.csv");
    let mut child = command(
        &file,
        &[
            "input.fps=25".into(),
            format!("input.duration_s={}", frames as f64 / 25.0),
            format!("trace={}", trace.display()),
        ],
    )
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let tmp = dir.join(format!(".t.csv.tmp-{}", child.id()));
    let mut samples = Vec::new();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            assert!(s.success());
            break;
        }
        let rows = std::fs::metadata(&tmp).map(|m| m.len()).unwrap_or(0);
        if let Some(k) = vm_rss_kib(child.id()) {
            samples.push((rows, k));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // Sizes to rows: the file grows by whole rows of about the same length.
    let text = std::fs::read_to_string(&trace).unwrap();
    let rows = text.lines().count() - 1;
    let per_row = (text.len() as f64 / (rows + 1) as f64).max(1.0);
    let samples = samples
        .into_iter()
        .map(|(bytes, k)| ((bytes as f64 / per_row) as u64, k))
        .collect();
    (samples, rows)
}

#[test]
fn a_long_run_keeps_memory_flat_and_every_trace_row() {
    let d = tempfile::tempdir().unwrap();
    let frames = 3000;
    let (samples, rows) = long_run(d.path(), frames);
    assert_eq!(rows as u64, frames);
    let text = std::fs::read_to_string(d.path().join("t.csv")).unwrap();
    for (i, l) in text.lines().skip(1).enumerate() {
        assert!(l.starts_with(&format!("{i},")), "row {i}: {l}");
    }
    let max_in = |lo: u64, hi: u64| {
        samples
            .iter()
            .filter(|(r, _)| (lo..hi).contains(r))
            .map(|s| s.1)
            .max()
    };
    let (first, last) = (max_in(0, 1000), max_in(frames - 1000, frames + 1));
    eprintln!("VmRSS: first 1000 frames {first:?} KiB, last 1000 {last:?} KiB");
    if let (Some(a), Some(b)) = (first, last) {
        assert!(b < a + 4096, "RSS grew: {a} → {b} KiB");
    }
}
