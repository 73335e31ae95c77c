//! The built-in synthetic scenes: deterministic, exactly timed, in the
//! luminance ranges they promise, with saturated colours; and
//! `adaptone sample` writing them as an OpenEXR sequence.

use adaptone::colour::{Primaries, mat3_vec};
use adaptone::io::sequence::{SequenceSource, SequenceSourceOptions};
use adaptone::io::timestamps::{ExactSeconds, FrameRate, parse_seconds};
use adaptone::io::{Frame, FramePixels, FrameSource, PixelSpace, TimeBase, Timestamp};
use adaptone::synth::tunnel::{BLUE_709, GREEN_709, RED_709, RED_2020};
use adaptone::synth::{
    DarkRoomDirection, DarkRoomParams, DarkRoomScene, SCENE_SPACE, SyntheticScene, TunnelParams,
    TunnelScene, log_average, luminance,
};

fn data(f: &Frame) -> &[[f32; 3]] {
    match &f.pixels {
        FramePixels::Linear { space, data } => {
            assert_eq!(*space, SCENE_SPACE);
            data
        }
        _ => panic!("not linear"),
    }
}

fn small_tunnel() -> TunnelParams {
    TunnelParams {
        width: 320,
        height: 180,
        ..TunnelParams::default()
    }
}

fn secs(s: &str) -> ExactSeconds {
    ExactSeconds::parse(s).unwrap()
}

/// CIE xy of a scene pixel.
fn xy(px: [f32; 3]) -> (f64, f64) {
    let v = mat3_vec(&Primaries::BT2020.rgb_to_xyz(), px.map(|c| c as f64));
    let s = v[0] + v[1] + v[2];
    (v[0] / s, v[1] / s)
}

#[test]
fn frames_are_bit_identical_across_runs_and_thread_counts() {
    let p = small_tunnel();
    let a = TunnelScene::source(&p).unwrap();
    let b = TunnelScene::source(&p).unwrap().with_threads(3);
    let c = TunnelScene::source(&p).unwrap().with_threads(7);
    for k in [0, 77, 200, 301, 359] {
        let (fa, fb, fc) = (
            a.render(k).unwrap(),
            b.render(k).unwrap(),
            c.render(k).unwrap(),
        );
        let bits = |f: &Frame| {
            data(f)
                .iter()
                .flat_map(|p| p.map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&fa), bits(&fb), "frame {k}");
        assert_eq!(bits(&fa), bits(&fc), "frame {k}");
        assert_eq!(fa.pts, fb.pts);
    }
    // The source delivers the same frames as random access, in order.
    let mut s = TunnelScene::source(&TunnelParams {
        duration_s: Some(secs("0.1")),
        ..small_tunnel()
    })
    .unwrap();
    let mut k = 0;
    while let Some(f) = s.next_frame().unwrap() {
        assert_eq!(f.index, k);
        assert_eq!(data(&f), data(&a.render(k).unwrap()));
        k += 1;
    }
    assert_eq!(k, 3);
    // Different parameters give different pictures.
    let d = TunnelScene::source(&TunnelParams {
        lamp_spacing_m: 5.0,
        ..small_tunnel()
    })
    .unwrap();
    assert_ne!(data(&d.render(0).unwrap()), data(&a.render(0).unwrap()));
}

#[test]
fn timestamps_are_exact() {
    let fps = FrameRate::new(24000, 1001).unwrap();
    let s = TunnelScene::source(&TunnelParams {
        fps: Some(fps),
        duration_s: Some(secs("2.002")),
        ..small_tunnel()
    })
    .unwrap();
    assert_eq!(
        s.timing().len(),
        48,
        "2.002 s at 24000/1001 is exactly 48 frames"
    );
    assert_eq!(s.frame_rate(), Some(fps));
    let tb = TimeBase::new(1001, 24000).unwrap();
    for k in [0u64, 1, 47] {
        assert_eq!(s.render(k).unwrap().pts, Timestamp::new(k as i64, tb));
    }
    assert!(s.render(48).is_none());
    // Default: 30 fps for 12 s.
    let s = TunnelScene::source(&small_tunnel()).unwrap();
    assert_eq!(s.timing().len(), 360);
    assert_eq!(
        s.render(359).unwrap().pts,
        Timestamp::new(359, TimeBase::new(1, 30).unwrap())
    );
    // An explicit list, in nanoseconds.
    let s = TunnelScene::source(&TunnelParams {
        timestamps_s: Some(vec![secs("0"), secs("0.3"), secs("1/3"), secs("600")]),
        ..small_tunnel()
    })
    .unwrap();
    let pts: Vec<i64> = (0..4).map(|k| s.render(k).unwrap().pts.ticks).collect();
    assert_eq!(pts, [0, 300_000_000, 333_333_333, 600_000_000_000]);
    assert_eq!(s.frame_rate(), None);
    // Timing errors.
    for bad in [
        TunnelParams {
            timestamps_s: Some(vec![secs("1"), secs("0.5")]),
            ..small_tunnel()
        },
        TunnelParams {
            timestamps_s: Some(vec![secs("0")]),
            fps: Some(fps),
            ..small_tunnel()
        },
        TunnelParams {
            duration_s: Some(secs("-1")),
            ..small_tunnel()
        },
        TunnelParams {
            width: 0,
            ..small_tunnel()
        },
        TunnelParams {
            walking_speed_m_s: f64::NAN,
            ..small_tunnel()
        },
        TunnelParams {
            tunnel_height_m: 1.5,
            ..small_tunnel()
        },
        TunnelParams {
            sky_cd_m2: -5.0,
            ..small_tunnel()
        },
    ] {
        assert!(TunnelScene::source(&bad).is_err(), "{bad:?}");
    }
}

/// Pixels inside and outside the exit rectangle (shrunk by a pixel).
fn split_by_exit(scene: &TunnelScene, f: &Frame) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let r = scene
        .exit_rect_px(f.pts.seconds())
        .expect("inside the tunnel");
    let (mut inside, mut exit) = (Vec::new(), Vec::new());
    for (i, px) in data(f).iter().enumerate() {
        let (x, y) = ((i % f.width) as f64 + 0.5, (i / f.width) as f64 + 0.5);
        if x > r[0] + 1.0 && x < r[2] - 1.0 && y > r[1] + 1.0 && y < r[3] - 1.0 {
            exit.push(*px);
        } else if !(x > r[0] - 1.0 && x < r[2] + 1.0 && y > r[1] - 1.0 && y < r[3] + 1.0) {
            inside.push(*px);
        }
    }
    (inside, exit)
}

#[test]
fn tunnel_luminances_as_specified() {
    let p = small_tunnel();
    let scene = TunnelScene::new(&p).unwrap();
    let src = TunnelScene::source(&p).unwrap();
    let f0 = src.render(0).unwrap();
    let (inside, exit) = split_by_exit(&scene, &f0);
    assert!(
        exit.len() > 500 && inside.len() > 20_000,
        "{} {}",
        exit.len(),
        inside.len()
    );
    // The tunnel interior is dim…
    let g_in = log_average(&inside);
    assert!((5.0..50.0).contains(&g_in), "interior log-average {g_in}");
    let lamps = inside.iter().filter(|p| luminance(**p) > 1000.0).count();
    assert!(
        lamps > 0 && lamps < inside.len() / 50,
        "lamp fixtures {lamps}"
    );
    let dim = inside
        .iter()
        .filter(|p| (1.0..=100.0).contains(&luminance(**p)))
        .count();
    assert!(
        dim as f64 > 0.9 * inside.len() as f64,
        "{dim} of {} in 1–100 cd/m²",
        inside.len()
    );
    // … the exit is sunlit.
    let g_exit = log_average(&exit);
    assert!(g_exit >= 3000.0, "exit log-average {g_exit}");
    let bright = exit.iter().filter(|p| luminance(**p) >= 3000.0).count();
    assert!(
        bright as f64 > 0.9 * exit.len() as f64,
        "{bright} of {}",
        exit.len()
    );
    assert!(exit.iter().all(|p| luminance(*p) <= 20_000.0));
    // The whole first frame averages in the dim range: a viewer adapted to
    // it is dark-adapted relative to the outside.
    assert!(log_average(data(&f0)) < 100.0);

    // The fraction of bright pixels grows as the viewer walks out, and the
    // outside fills (nearly) the whole view at the end.
    let n = src.timing().len();
    let fractions: Vec<f64> = (0..=6)
        .map(|i| {
            let f = src.render((n - 1) * i / 6).unwrap();
            let d = data(&f);
            d.iter().filter(|p| luminance(**p) >= 3000.0).count() as f64 / d.len() as f64
        })
        .collect();
    assert!(fractions[0] < 0.15, "{fractions:?}");
    for w in fractions.windows(2).take(4) {
        assert!(w[1] > w[0], "{fractions:?}");
    }
    assert!(fractions[6] > 0.9, "{fractions:?}");
    let last = src.render(n - 1).unwrap();
    assert!(
        scene.exit_rect_px(last.pts.seconds()).is_none(),
        "outside at the end"
    );
    assert!(log_average(data(&last)) > 3000.0);
    // Exit rectangle grows.
    let area = |t: f64| {
        scene
            .exit_rect_px(t)
            .map(|r| (r[2] - r[0]) * (r[3] - r[1]))
            .unwrap()
    };
    assert!(area(0.0) < area(5.0) && area(5.0) < area(9.0));
}

#[test]
fn tunnel_has_saturated_colours() {
    let p = small_tunnel();
    let src = TunnelScene::source(&p).unwrap();
    let near = |px: [f32; 3], c: (f64, f64)| {
        let (x, y) = xy(px);
        (x - c.0).abs() < 0.005 && (y - c.1).abs() < 0.005
    };
    let count = |f: &Frame, c: (f64, f64), min_l: f64| {
        data(f)
            .iter()
            .filter(|p| luminance(**p) >= min_l && near(**p, c))
            .count()
    };
    // Inside, at t = 0: self-luminous signs.
    let f0 = src.render(0).unwrap();
    for (name, c) in [
        ("red", RED_709),
        ("green", GREEN_709),
        ("blue", BLUE_709),
        ("BT.2020 red", RED_2020),
    ] {
        assert!(count(&f0, c, 10.0) >= 4, "{name} sign inside");
    }
    // Outside, standing on the road: sunlit cars and signs.
    let f = src.render(src.timing().len() - 1).unwrap();
    for (name, c) in [
        ("red", RED_709),
        ("green", GREEN_709),
        ("blue", BLUE_709),
        ("BT.2020 red", RED_2020),
    ] {
        assert!(count(&f, c, 1000.0) >= 10, "{name} object outside");
    }
    // BT.2020 red is outside BT.709: negative green or blue in BT.709 RGB.
    let m = adaptone::colour::mat3_mul(
        &Primaries::BT709.xyz_to_rgb(),
        &Primaries::BT2020.rgb_to_xyz(),
    );
    let px = data(&f).iter().find(|p| near(**p, RED_2020)).unwrap();
    let rgb709 = mat3_vec(&m, px.map(|c| c as f64));
    assert!(rgb709[1] < 0.0 || rgb709[2] < 0.0, "{rgb709:?}");
    // Every scene pixel is finite and non-negative (BT.2020 holds them all).
    assert!(
        data(&f)
            .iter()
            .chain(data(&f0))
            .all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0))
    );
}

#[test]
fn dark_room_protocol() {
    let p = DarkRoomParams {
        width: 160,
        height: 90,
        ..Default::default()
    };
    let src = DarkRoomScene::source(&p).unwrap();
    let times: Vec<i64> = (0..src.timing().len())
        .map(|k| src.render(k).unwrap().pts.ticks)
        .collect();
    let expect: Vec<i64> = ["0", "0.3", "1", "3", "10", "30", "100", "300"]
        .iter()
        .map(|t| parse_seconds(t).unwrap().ticks)
        .collect();
    assert_eq!(times, expect);
    let f0 = src.render(0).unwrap();
    let g = log_average(data(&f0));
    assert!((g / 1000.0 - 1.0).abs() < 1e-4, "daylight log-average {g}");
    // The scene is constant.
    for k in 1..8 {
        assert_eq!(data(&src.render(k).unwrap()), data(&f0));
    }
    assert!(src.info().notes.iter().any(|n| n.contains("dark-adapted")));

    // Reverse: daylight until t = 0, then the dim room, over minutes.
    let p = DarkRoomParams {
        direction: DarkRoomDirection::LightToDark,
        room_cd_m2: 0.05,
        ..p
    };
    let src = DarkRoomScene::source(&p).unwrap();
    let n = src.timing().len();
    assert_eq!(n, 10);
    assert_eq!(src.render(n - 1).unwrap().pts.seconds(), 1800.0);
    let day = src.render(0).unwrap();
    assert!((log_average(data(&day)) / 1000.0 - 1.0).abs() < 1e-4);
    let room = src.render(1).unwrap();
    let g = log_average(data(&room));
    assert!((g / 0.05 - 1.0).abs() < 1e-4, "room log-average {g}");
    let l: Vec<f64> = data(&room).iter().map(|p| luminance(*p)).collect();
    let (lo, hi) = l
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(lo >= 0.005 && hi <= 1.0, "room range {lo} … {hi}");
    assert_eq!(data(&src.render(9).unwrap()), data(&room));
    // A constant rate works too.
    let src = DarkRoomScene::source(&DarkRoomParams {
        fps: FrameRate::new(10, 1),
        duration_s: Some(secs("2")),
        ..p
    })
    .unwrap();
    assert_eq!(src.timing().len(), 20);
}

#[test]
fn scenes_from_yaml() {
    let s: SyntheticScene = serde_saphyr::from_str(
        "tunnel:\n  width: 64\n  height: 36\n  fps: 24000/1001\n  duration_s: 0.5\n  road_cd_m2: 5000\n",
    )
    .unwrap();
    let SyntheticScene::Tunnel(p) = &s else {
        panic!()
    };
    assert_eq!(
        (p.width, p.height, p.road_cd_m2, p.lamp_cd_m2),
        (64, 36, 5000.0, 2000.0)
    );
    assert_eq!(s.open().unwrap().timing().len(), 12);
    let s: SyntheticScene =
        serde_saphyr::from_str("dark-room:\n  direction: light-to-dark\n  timestamps_s: [0, 0.5, 60]\n  width: 32\n  height: 18\n")
            .unwrap();
    let src = s.open().unwrap();
    assert_eq!(src.render(1).unwrap().pts.ticks, 500_000_000);
    for bad in [
        "tunnel:\n  widht: 64\n",
        "dark-room:\n  direction: sideways\n",
        "tunnel:\n  fps: 0\n",
        "cave: {}\n",
    ] {
        assert!(
            serde_saphyr::from_str::<SyntheticScene>(bad).is_err(),
            "{bad}"
        );
    }
}

#[test]
fn sample_command_writes_an_exr_sequence_that_reads_back() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("tunnel");
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_adaptone"))
            .args(["sample", "tunnel", "--out"])
            .arg(&out)
            .args([
                "--width",
                "48",
                "--height",
                "27",
                "--fps",
                "30000/1001",
                "--duration",
                "0.2",
                "-q",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "frame_0000.exr",
            "frame_0001.exr",
            "frame_0002.exr",
            "frame_0003.exr",
            "frame_0004.exr",
            "frame_0005.exr",
            "timestamps.csv"
        ]
    );

    // Read back with the EXR framesPerSecond: exact timestamps, and the
    // pixels are the scene's (absolute, whiteLuminance 1) to half precision.
    let pattern = out.join("frame_%04d.exr").to_string_lossy().into_owned();
    let mut back = SequenceSource::open(&SequenceSourceOptions::new(pattern.clone())).unwrap();
    let scene = TunnelScene::source(&TunnelParams {
        width: 48,
        height: 27,
        fps: FrameRate::new(30000, 1001),
        duration_s: Some(secs("0.2")),
        ..TunnelParams::default()
    })
    .unwrap();
    let mut k = 0;
    while let Some(f) = back.next_frame().unwrap() {
        let s = scene.render(k).unwrap();
        assert_eq!(f.pts, s.pts);
        let FramePixels::Linear { space, data: px } = &f.pixels else {
            panic!()
        };
        let PixelSpace::LinearRgb(pr) = space else {
            panic!("{space:?}")
        };
        assert_eq!(*pr, Primaries::BT2020);
        for (a, b) in px.iter().zip(data(&s)) {
            for c in 0..3 {
                assert_eq!(a[c], half::f16::from_f32(b[c]).to_f32());
            }
        }
        k += 1;
    }
    assert_eq!(k, 6);
    // And with the CSV: the same instants to the nanosecond.
    let mut csv = SequenceSource::open(&SequenceSourceOptions {
        timestamps: Some(out.join("timestamps.csv")),
        ..SequenceSourceOptions::new(pattern)
    })
    .unwrap();
    let f = (0..6)
        .map(|_| csv.next_frame().unwrap().unwrap())
        .last()
        .unwrap();
    assert_eq!(
        f.pts.ticks,
        (5.0f64 * 1001.0 / 30000.0 * 1e9).round() as i64
    );

    // A second run refuses to mix with the frames already there…
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--overwrite"));
    // … unless asked, and then stale frames do not survive.
    let o = run(&["--overwrite", "--timestamps", "0,1", "--space", "xyz"]);
    assert!(!o.status.success(), "--timestamps with --fps is ambiguous");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adaptone"))
        .args(["sample", "dark-room", "--out"])
        .arg(&out)
        .args([
            "--width",
            "16",
            "--height",
            "9",
            "--timestamps",
            "0,0.3,10",
            "--space",
            "xyz",
            "--overwrite",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let n = std::fs::read_dir(&out).unwrap().count();
    assert_eq!(n, 4, "3 frames + timestamps.csv");
    let img = adaptone::io::exr::read_exr(&out.join("frame_0002.exr")).unwrap();
    assert_eq!(img.space, PixelSpace::Xyz);
    assert_eq!(img.white_luminance, Some(1.0));
    assert_eq!(img.frames_per_second, None);
}

#[test]
fn the_committed_tiny_sample_reads_and_matches_the_scene() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/tunnel-32x18");
    let mut src = SequenceSource::open(&SequenceSourceOptions {
        timestamps: Some(dir.join("timestamps.csv")),
        ..SequenceSourceOptions::new(dir.join("frame_%04d.exr").to_string_lossy())
    })
    .unwrap();
    let scene = TunnelScene::source(&TunnelParams {
        width: 32,
        height: 18,
        timestamps_s: Some(["0", "4", "8", "11"].map(secs).to_vec()),
        ..TunnelParams::default()
    })
    .unwrap();
    let mut k = 0;
    while let Some(f) = src.next_frame().unwrap() {
        let s = scene.render(k).unwrap();
        assert_eq!(f.pts, s.pts);
        let FramePixels::Linear { data: px, .. } = &f.pixels else {
            panic!()
        };
        // Half precision (and libm differences between machines) only.
        for (a, b) in px.iter().zip(data(&s)) {
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-3 * b[c].abs() + 1e-6,
                    "{a:?} {b:?}"
                );
            }
        }
        k += 1;
    }
    assert_eq!(k, 4);
}
