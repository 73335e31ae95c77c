//! Unit tests of the OpenEXR reader's attribute and selection rules (whole
//! files are written and read in tests/exr_real.rs).

use super::parts::{ChooseError, ColourSet, choose};
use super::*;
use exr::math::Vec2;
use exr::meta::attribute::{ChannelDescription, Chromaticities, SampleType, Text};
use exr::meta::header::Header;

fn chroma(p: &Primaries) -> Chromaticities {
    let v = |c: Xy| Vec2(c.x as f32, c.y as f32);
    Chromaticities {
        red: v(p.red),
        green: v(p.green),
        blue: v(p.blue),
        white: v(p.white),
    }
}

fn close(a: &crate::colour::Mat3, b: &crate::colour::Mat3, tol: f64) -> bool {
    (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
}

/// ACES AP0 as an EXR stores it (32-bit floats) snaps to the exact set,
/// whose matrix is the one SMPTE ST 2065-1 publishes.
#[test]
fn ap0_attribute_is_accepted_and_snapped() {
    let p = primaries_from(&chroma(&Primaries::ACES_AP0)).unwrap();
    assert_eq!(p, Primaries::ACES_AP0);
    let st_2065_1 = [
        [0.9525523959, 0.0000000000, 0.0000936786],
        [0.3439664498, 0.7281660966, -0.0721325464],
        [0.0000000000, 0.0000000000, 1.0088251844],
    ];
    assert!(close(&p.rgb_to_xyz(), &st_2065_1, 1e-9));
    // AP0 primaries with another white are not a standard set: kept as
    // stored (f32), and still give a matrix.
    let odd = Primaries {
        white: crate::colour::D65,
        ..Primaries::ACES_AP0
    };
    let p = primaries_from(&chroma(&odd)).unwrap();
    assert!(p != Primaries::ACES_AP0 && p.approx_eq(&odd));
    let w = crate::colour::mat3_vec(&p.rgb_to_xyz(), [1.0; 3]);
    let d65 = crate::colour::D65.to_xyz_unit_y();
    assert!((0..3).all(|k| (w[k] - d65[k]).abs() < 1e-6), "{w:?}");
}

#[test]
fn xyz_convention_is_accepted_and_gives_xyz_pixels() {
    let p = primaries_from(&chroma(&Primaries::XYZ)).unwrap();
    assert_eq!(p, Primaries::XYZ);
    let attrs = Attributes {
        primaries: Some(p),
        white_luminance: None,
        neutral: None,
        frames_per_second: None,
    };
    assert_eq!(attrs.rgb_space(), PixelSpace::Xyz);
}

#[test]
fn unusable_chromaticities_are_refused() {
    let with = |f: &dyn Fn(&mut Primaries)| {
        let mut p = Primaries::BT709;
        f(&mut p);
        primaries_from(&chroma(&p))
    };
    let e = with(&|p| p.red.x = f64::NAN).unwrap_err();
    assert!(e.contains("red"), "{e}");
    let e = with(&|p| p.white = Xy::new(0.3, 0.0)).unwrap_err();
    assert!(
        e.starts_with("white (0.3") && e.contains(", 0) is not"),
        "{e}"
    );
    let e = with(&|p| p.white = Xy::new(0.9, 0.3)).unwrap_err();
    assert!(e.contains("white"), "{e}");
    // Collinear primaries.
    let e = with(&|p| p.green = Xy::new(0.395, 0.195)).unwrap_err();
    assert!(e.contains("no RGB → XYZ matrix"), "{e}");
    // Imaginary but usable (y < 0, x + y > 1): accepted.
    assert!(with(&|p| p.blue = Xy::new(0.1, -0.2)).is_ok());
    assert!(with(&|p| p.red = Xy::new(0.9, 0.3)).is_ok());
}

#[test]
fn neutral_is_adopted_neutral_else_the_white_except_for_xyz() {
    let mut h = header("", 4, 4, &["B", "G", "R"]);
    h.shared_attributes.chromaticities = Some(chroma(&Primaries::ACES_AP0));
    let a = Attributes::of(&h).unwrap();
    assert_eq!(a.neutral, Some(Primaries::ACES_AP0.white));
    h.shared_attributes.chromaticities = Some(chroma(&Primaries::XYZ));
    assert_eq!(Attributes::of(&h).unwrap().neutral, None);
    h.own_attributes.adopted_neutral = Some(Vec2(0.3457, 0.3585));
    let n = Attributes::of(&h).unwrap().neutral.unwrap();
    assert!((n.x - 0.3457).abs() < 1e-6 && (n.y - 0.3585).abs() < 1e-6);
}

// ------------------------------------------------------------- selection

fn header(name: &str, w: usize, h: usize, channels: &[&str]) -> Header {
    let mut list: Vec<&str> = channels.to_vec();
    list.sort();
    let ch = list
        .iter()
        .map(|n| ChannelDescription::named(*n, SampleType::F16))
        .collect();
    let mut hd = Header::new(Text::from(name), (w, h), ch);
    if name.is_empty() {
        hd.own_attributes.layer_name = None;
    }
    hd
}

fn with_view(mut h: Header, view: &str) -> Header {
    h.own_attributes.view_name = Some(Text::from(view));
    h
}

fn with_views(mut h: Header, views: &[&str]) -> Header {
    h.own_attributes.multi_view_names = Some(views.iter().map(|v| Text::from(*v)).collect());
    h
}

fn sel(part: Option<&str>, view: Option<&str>) -> ExrSelect {
    ExrSelect {
        part: part.map(str::to_string),
        view: view.map(str::to_string),
    }
}

/// The names of the channels a plan reads.
fn read_names(h: &Header, set: &ColourSet) -> Vec<String> {
    set.channels()
        .iter()
        .map(|&i| h.channels.list[i].name.to_string())
        .collect()
}

fn select_error(e: ChooseError) -> (&'static str, String) {
    match e {
        ChooseError::Select { field, reason } => (field, reason),
        e => panic!("{e:?}"),
    }
}

#[test]
fn multi_part_default_view_and_explicit_parts() {
    let parts = vec![
        with_view(header("depth_left", 8, 8, &["Z"]), "left"),
        with_view(header("rgba_right", 8, 8, &["A", "B", "G", "R"]), "right"),
        with_view(header("rgba_left", 8, 8, &["A", "B", "G", "R"]), "left"),
        header("disparity", 8, 8, &["disparity.x", "disparity.y"]),
    ];
    // Automatic: the first part with colours, not the depth part before it.
    let p = choose(&parts, &ExrSelect::default()).unwrap();
    assert_eq!(p.part, 1);
    assert_eq!(
        p.selection.as_deref(),
        Some("part 1 'rgba_right' (view 'right') of 4")
    );
    assert_eq!(read_names(&parts[1], &p.set), ["R", "G", "B"]);
    // A view: the first colour part of that view.
    let p = choose(&parts, &sel(None, Some("left"))).unwrap();
    assert_eq!(p.part, 2);
    assert_eq!(
        p.selection.as_deref(),
        Some("part 2 'rgba_left' (view 'left') of 4")
    );
    // A part by name, and by index; an explicit choice is not reported.
    let p = choose(&parts, &sel(Some("rgba_left"), None)).unwrap();
    assert_eq!((p.part, p.selection), (2, None));
    let p = choose(&parts, &sel(Some("0"), None)).unwrap();
    assert_eq!(p.part, 0);
    assert!(matches!(p.set, ColourSet::Lone(0)));
    assert!(
        p.notes[0].contains("'Z' is the only channel"),
        "{:?}",
        p.notes
    );
    // Mistakes name what there is.
    let (f, r) = select_error(choose(&parts, &sel(Some("beauty"), None)).unwrap_err());
    assert_eq!(f, "part");
    assert!(r.contains("0 'depth_left', 1 'rgba_right'"), "{r}");
    let (f, r) = select_error(choose(&parts, &sel(Some("4"), None)).unwrap_err());
    assert!(f == "part" && r.contains("no part '4'"), "{r}");
    let (f, r) = select_error(choose(&parts, &sel(None, Some("centre"))).unwrap_err());
    assert!(f == "view" && r.contains("views: left, right"), "{r}");
    let (f, r) = select_error(choose(&parts, &sel(Some("rgba_right"), Some("left"))).unwrap_err());
    assert!(
        f == "view" && r.contains("is view 'right', not 'left'"),
        "{r}"
    );
    // No colour anywhere: every part's channels are listed.
    let e = choose(&parts[3..], &ExrSelect::default()).unwrap_err();
    let ChooseError::Channels { found } = e else {
        panic!("{e:?}")
    };
    assert_eq!(found, "disparity.x,disparity.y");
}

#[test]
fn single_part_views_are_channel_prefixes() {
    let names = [
        "B", "G", "R", "left.B", "left.G", "left.R", "right.B", "right.G", "right.R", "left.Z",
    ];
    let h = with_views(header("", 4, 4, &names), &["center", "left", "right"]);
    let parts = [h];
    let p = choose(&parts, &ExrSelect::default()).unwrap();
    assert_eq!(read_names(&parts[0], &p.set), ["R", "G", "B"]);
    assert_eq!(
        p.selection.as_deref(),
        Some("view 'center' of 3 (center, left, right)")
    );
    let p = choose(&parts, &sel(None, Some("right"))).unwrap();
    assert_eq!(
        read_names(&parts[0], &p.set),
        ["right.R", "right.G", "right.B"]
    );
    assert_eq!(p.selection, None);
    let p = choose(&parts, &sel(None, Some("center"))).unwrap();
    assert_eq!(read_names(&parts[0], &p.set), ["R", "G", "B"]);
    let (f, r) = select_error(choose(&parts, &sel(None, Some("top"))).unwrap_err());
    assert!(
        f == "view" && r.contains("views: center, left, right"),
        "{r}"
    );
    // Luminance-only views (like MultiView/Fog.exr).
    let fog = [with_views(
        header("", 4, 4, &["Y", "right.Y"]),
        &["left", "right"],
    )];
    let p = choose(&fog, &sel(None, Some("right"))).unwrap();
    assert_eq!(read_names(&fog[0], &p.set), ["right.Y"]);
    assert!(matches!(p.set, ColourSet::Luminance(_)));
}

#[test]
fn without_multi_view_a_view_is_a_prefix_and_layers_are_chosen() {
    let h = header(
        "",
        4,
        4,
        &[
            "left.R", "left.G", "left.B", "right.R", "right.G", "right.B",
        ],
    );
    let parts = [h];
    let p = choose(&parts, &sel(None, Some("right"))).unwrap();
    assert_eq!(
        read_names(&parts[0], &p.set),
        ["right.R", "right.G", "right.B"]
    );
    // No view asked: "left" and "right" are layers; the first is read, and
    // the other is named.
    let p = choose(&parts, &ExrSelect::default()).unwrap();
    assert_eq!(
        read_names(&parts[0], &p.set),
        ["left.R", "left.G", "left.B"]
    );
    assert!(p.notes[0].contains("layer 'left'") && p.notes[0].contains("right"));
    let (f, r) = select_error(choose(&parts, &sel(None, Some("middle"))).unwrap_err());
    assert!(f == "view" && r.contains("no view 'middle'"), "{r}");
    // Unprefixed channels come before a layer's.
    let h = [header(
        "",
        4,
        4,
        &["diffuse.R", "diffuse.G", "diffuse.B", "R", "G", "B"],
    )];
    let p = choose(&h, &ExrSelect::default()).unwrap();
    assert_eq!(read_names(&h[0], &p.set), ["R", "G", "B"]);
}

#[test]
fn channel_sets_in_order_of_preference() {
    let set = |names: &[&str]| {
        let h = [header("", 4, 4, names)];
        choose(&h, &ExrSelect::default()).map(|p| read_names(&h[0], &p.set))
    };
    assert_eq!(set(&["A", "B", "G", "R", "Y"]).unwrap(), ["R", "G", "B"]);
    assert_eq!(set(&["X", "Y", "Z"]).unwrap(), ["X", "Y", "Z"]);
    assert_eq!(set(&["BY", "RY", "Y"]).unwrap(), ["Y", "RY", "BY"]);
    assert_eq!(set(&["A", "BY", "RY", "Y"]).unwrap(), ["Y", "RY", "BY"]);
    assert_eq!(set(&["Y", "A"]).unwrap(), ["Y"]);
    assert_eq!(set(&["RY", "Y"]).unwrap(), ["Y"]);
    assert_eq!(set(&["G"]).unwrap(), ["G"]);
    assert_eq!(set(&["L"]).unwrap(), ["L"]);
    // A lone channel that never holds light is not taken for luminance.
    for lone in ["depth", "Z", "A", "id"] {
        assert!(
            matches!(set(&[lone]), Err(ChooseError::Channels { .. })),
            "{lone}"
        );
    }
    let e = set(&["u", "v"]).unwrap_err();
    assert!(matches!(e, ChooseError::Channels { found } if found == "u,v"));
}

#[test]
fn deep_parts_are_named() {
    let mut d = header("rgba.left", 4, 4, &["A", "B", "G", "R", "Z"]);
    d.deep = true;
    d.blocks = exr::meta::BlockDescription::ScanLines;
    let e = choose(std::slice::from_ref(&d), &ExrSelect::default()).unwrap_err();
    assert!(
        matches!(&e, ChooseError::Deep { what } if what == "deep scanline"),
        "{e:?}"
    );
    let parts = [d.clone(), d];
    let e = choose(&parts, &ExrSelect::default()).unwrap_err();
    assert!(
        matches!(&e, ChooseError::Deep { what } if what == "deep scanline (part 0 'rgba.left')"),
        "{e:?}"
    );
    let e = choose(&parts, &sel(Some("1"), None)).unwrap_err();
    assert!(
        matches!(&e, ChooseError::Deep { what } if what.contains("part 1")),
        "{e:?}"
    );
}

#[test]
fn sampling_rules() {
    let mut h = header("", 4, 4, &["BY", "RY", "Y", "R", "G", "B"]);
    // Sorted: B, BY, G, R, RY, Y.
    let yc = ColourSet::Yc { y: 5, ry: 4, by: 1 };
    assert!(check_sampling(&h, &yc).is_ok());
    h.channels.list[1].sampling = Vec2(2, 2);
    h.channels.list[4].sampling = Vec2(2, 2);
    assert!(check_sampling(&h, &yc).is_ok());
    h.channels.list[1].sampling = Vec2(4, 4);
    let e = check_sampling(&h, &yc).unwrap_err();
    assert!(e.contains("BY 4×4"), "{e}");
    let rgb = ColourSet::Rgb([3, 2, 0]);
    assert!(check_sampling(&h, &rgb).is_ok());
    h.channels.list[3].sampling = Vec2(2, 1);
    assert_eq!(check_sampling(&h, &rgb).unwrap_err(), "R 2×1");
}

/// `read_exr_scaled` gives the values of `read_exr` times the file's
/// factor, bit for bit (NaN and infinities included) with the same counts,
/// on every file in `tests/data` (the direct half RGB route and the others).
#[test]
fn scaled_reading_is_reading_then_scaling() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut read = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "exr") {
            continue;
        }
        let Ok(plain) = read_exr(&path) else { continue };
        for scale in [
            UnitScale {
                given: Some(2.5),
                default: 7.0,
            },
            UnitScale {
                given: None,
                default: 3.0,
            },
        ] {
            let factor = scale.of(plain.white_luminance);
            let want = plain.clone().scaled(factor);
            let got = read_exr_scaled(&path, &ExrSelect::default(), scale).unwrap();
            let bits = |v: &[[f32; 3]]| -> Vec<[u32; 3]> {
                v.iter().map(|p| p.map(f32::to_bits)).collect()
            };
            assert_eq!(bits(&got.pixels), bits(&want.pixels), "{}", path.display());
            assert_eq!(got.bad_pixels, plain.bad_pixels, "{}", path.display());
        }
        read += 1;
    }
    assert!(read >= 6, "only {read} files read");
}
