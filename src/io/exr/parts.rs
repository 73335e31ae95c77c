//! Which part, view and channels of an OpenEXR file make the image.
//!
//! * **Parts** (multi-part files): [`ExrSelect::part`] names one by its
//!   `name` attribute or by its index from 0. Without it, the first part in
//!   file order that holds a colour channel set is read (with
//!   [`ExrSelect::view`], the first such part of that view); a part with a
//!   lone channel (say, depth `Z`) is read only when no part has colours.
//! * **Views** (stereo and other multi-view files): a part can be one view
//!   (its `view` attribute), or hold several as channel-name prefixes,
//!   OpenEXR's multi-view convention: the view is the second-to-last
//!   component of a channel's name (`left.R`, `diffuse.left.R`) when that is
//!   one of the views of the `multiView` attribute, and a channel without
//!   one belongs to the default view, the first of `multiView`. Without
//!   `view`, the default view is read. In a file without `multiView`,
//!   `view: x` reads the channels whose second-to-last component is `x`.
//! * **Channels**, within the part and view: the first layer (the name
//!   before the last `.`; unprefixed channels first) with `R,G,B`; else
//!   `X,Y,Z`; else `Y,RY,BY` (luminance/chroma); else `Y`. A lone channel of
//!   any name is read as luminance, with a note saying so.

use exr::meta::header::Header;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Which part and view of a multi-part or multi-view OpenEXR file to read
/// (see the [module docs](self)). Both default to an automatic choice, which
/// [`HdrImage::selection`](super::HdrImage::selection) reports.
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExrSelect {
    /// A part of a multi-part file: its `name` attribute, or its index from 0
    /// (a name is matched first).
    #[serde(default, deserialize_with = "part_name")]
    pub part: Option<String>,
    /// A view of a multi-view file, e.g. `left`.
    #[serde(default)]
    pub view: Option<String>,
}

/// A part as a configuration file gives it: a name, or an index (YAML
/// `part: 4` is a number, `part: rgba_left` a string). For
/// `deserialize_with` on `Option<String>` fields.
pub fn part_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Key {
        Index(u64),
        Name(String),
    }
    Ok(Option::<Key>::deserialize(d)?.map(|k| match k {
        Key::Index(i) => i.to_string(),
        Key::Name(n) => n,
    }))
}

impl ExrSelect {
    /// True when neither a part nor a view is asked for.
    pub fn is_automatic(&self) -> bool {
        self.part.is_none() && self.view.is_none()
    }
}

/// The channels that make the image, as indices into the part's channel list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ColourSet {
    Rgb([usize; 3]),
    Xyz([usize; 3]),
    /// Luminance and the chroma differences (R−Y)/Y, (B−Y)/Y.
    Yc {
        y: usize,
        ry: usize,
        by: usize,
    },
    Luminance(usize),
    /// The only channel of the part/view, whatever its name: luminance.
    Lone(usize),
}

impl ColourSet {
    /// The channel indices, in the order the set names them.
    pub(super) fn channels(&self) -> Vec<usize> {
        match *self {
            ColourSet::Rgb(c) | ColourSet::Xyz(c) => c.to_vec(),
            ColourSet::Yc { y, ry, by } => vec![y, ry, by],
            ColourSet::Luminance(c) | ColourSet::Lone(c) => vec![c],
        }
    }
}

/// What to read.
#[derive(Debug)]
pub(super) struct Plan {
    pub part: usize,
    pub set: ColourSet,
    /// The part and/or view chosen automatically among several.
    pub selection: Option<String>,
    /// Other facts to report (lone channel, several usable layers).
    pub notes: Vec<String>,
}

#[derive(Debug)]
pub(super) enum ChooseError {
    /// The part or view asked for is not there.
    Select { field: &'static str, reason: String },
    /// The part to read is a deep image (`what` says which).
    Deep { what: String },
    /// No usable channel set; `found` lists the channels.
    Channels { found: String },
    /// A colour channel stored as `uint` (EXR's type for object IDs, not light).
    SampleType { channel: String },
}

/// Channel names that never hold light (alpha, depth, IDs, motion): a lone
/// channel of one of these is not read as luminance.
const NOT_LIGHT: &[&str] = &[
    "A",
    "AR",
    "AG",
    "AB",
    "Z",
    "ZBack",
    "id",
    "objectId",
    "materialId",
    "depth",
    "u",
    "v",
    "w",
];

fn label(index: usize, h: &Header) -> String {
    match &h.own_attributes.layer_name {
        Some(n) => format!("part {index} '{n}'"),
        None => format!("part {index}"),
    }
}

fn part_view(h: &Header) -> Option<String> {
    h.own_attributes.view_name.as_ref().map(|t| t.to_string())
}

fn views(h: &Header) -> Vec<String> {
    h.own_attributes
        .multi_view_names
        .iter()
        .flatten()
        .map(|t| t.to_string())
        .collect()
}

pub(super) fn deep_kind(h: &Header) -> &'static str {
    if h.blocks.has_tiles() {
        "deep tiled"
    } else {
        "deep scanline"
    }
}

/// A channel name split by the multi-view convention.
struct Name {
    index: usize,
    full: String,
    layer: String,
    view: Option<String>,
    base: String,
}

fn names(h: &Header, views: &[String], asked: Option<&str>) -> Vec<Name> {
    h.channels
        .list
        .iter()
        .enumerate()
        .map(|(index, c)| {
            let full = c.name.to_string();
            let parts: Vec<&str> = full.split('.').collect();
            let n = parts.len();
            let penult = (n >= 2).then(|| parts[n - 2]);
            let is_view = penult.is_some_and(|v| {
                if views.is_empty() {
                    Some(v) == asked
                } else {
                    views.iter().any(|x| x == v)
                }
            });
            let (view, layer) = if is_view {
                (penult.map(str::to_string), parts[..n - 2].join("."))
            } else {
                (views.first().cloned(), parts[..n - 1].join("."))
            };
            Name {
                index,
                layer,
                view,
                base: parts[n - 1].to_string(),
                full,
            }
        })
        .collect()
}

/// The channel set of one part, in the view asked for (or the default view).
struct Found {
    set: ColourSet,
    /// The views of the part's channels (`multiView`), and the one read.
    views: Vec<String>,
    view: Option<String>,
    notes: Vec<String>,
}

/// `part_asked`: the part was named by the user, so even a lone alpha,
/// depth or ID channel is read (as luminance), as asked.
fn channel_set(h: &Header, asked: Option<&str>, part_asked: bool) -> Result<Found, ChooseError> {
    let views = views(h);
    if let Some(v) = asked
        && !views.is_empty()
        && !views.iter().any(|x| x == v)
    {
        return Err(ChooseError::Select {
            field: "view",
            reason: format!("no view '{v}' (views: {})", views.join(", ")),
        });
    }
    let chosen = asked.map(str::to_string).or_else(|| views.first().cloned());
    let all = names(h, &views, asked);
    let selected: Vec<&Name> = all
        .iter()
        .filter(|c| chosen.is_none() || c.view == chosen)
        .collect();
    if let Some(v) = asked
        && selected.is_empty()
    {
        return Err(ChooseError::Select {
            field: "view",
            reason: format!(
                "no view '{v}': no multiView attribute and no channel named {v}.* \
                 (channels: {})",
                list(all.iter().map(|c| c.full.as_str()))
            ),
        });
    }
    let mut layers: BTreeMap<&str, BTreeMap<&str, usize>> = BTreeMap::new();
    for c in &selected {
        layers
            .entry(c.layer.as_str())
            .or_default()
            .insert(c.base.as_str(), c.index);
    }
    let mut usable = Vec::new();
    for (layer, ch) in &layers {
        let get = |n: &str| ch.get(n).copied();
        let set = match (get("R"), get("G"), get("B"), get("X"), get("Y"), get("Z")) {
            (Some(r), Some(g), Some(b), ..) => ColourSet::Rgb([r, g, b]),
            (.., Some(x), Some(y), Some(z)) => ColourSet::Xyz([x, y, z]),
            (.., Some(y), _) => match (get("RY"), get("BY")) {
                (Some(ry), Some(by)) => ColourSet::Yc { y, ry, by },
                _ => ColourSet::Luminance(y),
            },
            _ => continue,
        };
        usable.push((*layer, set));
    }
    let is_uint = |index: usize| {
        h.channels
            .list
            .get(index)
            .is_some_and(|c| c.sample_type == exr::meta::attribute::SampleType::U32)
    };
    if let Some((_, set)) = usable.first() {
        for index in set.channels() {
            if is_uint(index) {
                let channel = all
                    .iter()
                    .find(|c| c.index == index)
                    .map(|c| c.full.clone())
                    .unwrap_or_default();
                return Err(ChooseError::SampleType { channel });
            }
        }
    }
    let mut notes = Vec::new();
    let set = match usable.first() {
        Some(&(layer, set)) => {
            if usable.len() > 1 {
                notes.push(format!(
                    "the channels of layer '{layer}' are read; other layers with colour \
                     channels: {}",
                    list(usable[1..].iter().map(|(l, _)| *l))
                ));
            }
            set
        }
        None if selected.len() == 1
            && !is_uint(selected[0].index)
            && (part_asked || !NOT_LIGHT.contains(&selected[0].base.as_str())) =>
        {
            let c = selected[0];
            notes.push(format!(
                "'{}' is the only channel: read as luminance (a grey image)",
                c.full
            ));
            ColourSet::Lone(c.index)
        }
        None => {
            return Err(ChooseError::Channels {
                found: list(selected.iter().map(|c| c.full.as_str())),
            });
        }
    };
    Ok(Found {
        set,
        views,
        view: chosen,
        notes,
    })
}

/// Up to 16 items, comma-separated.
fn list<'a>(items: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<&str> = items.collect();
    let mut s = v
        .iter()
        .take(16)
        .map(|x| if x.is_empty() { "(none)" } else { x })
        .collect::<Vec<_>>()
        .join(",");
    if v.len() > 16 {
        s.push_str(&format!(",… ({} in all)", v.len()));
    }
    s
}

fn part_list(headers: &[Header]) -> String {
    let mut v: Vec<String> = headers
        .iter()
        .enumerate()
        .take(16)
        .map(|(i, h)| label(i, h).trim_start_matches("part ").to_string())
        .collect();
    if headers.len() > 16 {
        v.push(format!("… ({} in all)", headers.len()));
    }
    v.join(", ")
}

fn find_part(headers: &[Header], asked: &str) -> Result<usize, ChooseError> {
    let by_name = headers.iter().position(|h| {
        h.own_attributes
            .layer_name
            .as_ref()
            .is_some_and(|n| n == asked)
    });
    by_name
        .or_else(|| {
            asked
                .trim()
                .parse::<usize>()
                .ok()
                .filter(|&i| i < headers.len())
        })
        .ok_or_else(|| ChooseError::Select {
            field: "part",
            reason: format!(
                "no part '{asked}' (parts: {}; give a name or an index from 0)",
                part_list(headers)
            ),
        })
}

/// True when part `h` has view `v`: as its `view` attribute, or among its
/// channels.
fn part_has_view(h: &Header, v: &str) -> bool {
    match part_view(h) {
        Some(pv) => pv == v,
        None => {
            let vs = views(h);
            if vs.is_empty() {
                names(h, &vs, Some(v))
                    .iter()
                    .any(|c| c.view.as_deref() == Some(v))
            } else {
                vs.iter().any(|x| x == v)
            }
        }
    }
}

fn all_views(headers: &[Header]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for h in headers {
        for v in part_view(h).into_iter().chain(views(h)) {
            if !out.contains(&v) {
                out.push(v);
            }
        }
    }
    out
}

fn plan(headers: &[Header], index: usize, found: Found, part_auto: bool, view_auto: bool) -> Plan {
    let h = &headers[index];
    let mut what = Vec::new();
    if part_auto && headers.len() > 1 {
        let view = part_view(h)
            .map(|v| format!(" (view '{v}')"))
            .unwrap_or_default();
        what.push(format!("{}{view} of {}", label(index, h), headers.len()));
    }
    if view_auto
        && found.views.len() > 1
        && let Some(v) = &found.view
    {
        what.push(format!(
            "view '{v}' of {} ({})",
            found.views.len(),
            found.views.join(", ")
        ));
    }
    Plan {
        part: index,
        set: found.set,
        selection: (!what.is_empty()).then(|| what.join(", ")),
        notes: found.notes,
    }
}

/// Chooses the part, view and channels to read (rules in the module docs).
pub(super) fn choose(headers: &[Header], select: &ExrSelect) -> Result<Plan, ChooseError> {
    let asked_view = select.view.as_deref();
    let deep = |i: usize| ChooseError::Deep {
        what: if headers.len() > 1 {
            format!("{} ({})", deep_kind(&headers[i]), label(i, &headers[i]))
        } else {
            deep_kind(&headers[i]).to_string()
        },
    };
    if let Some(p) = &select.part {
        let index = find_part(headers, p)?;
        let h = &headers[index];
        let channel_view = match (part_view(h), asked_view) {
            (Some(pv), Some(v)) if pv != v => {
                return Err(ChooseError::Select {
                    field: "view",
                    reason: format!("{} is view '{pv}', not '{v}'", label(index, h)),
                });
            }
            // The part is one view: its channels carry no view prefix.
            (Some(_), _) => None,
            (None, v) => v,
        };
        if h.deep {
            return Err(deep(index));
        }
        let found = channel_set(h, channel_view, true)?;
        return Ok(plan(headers, index, found, false, asked_view.is_none()));
    }
    let candidates: Vec<usize> = (0..headers.len())
        .filter(|&i| asked_view.is_none_or(|v| part_has_view(&headers[i], v)))
        .collect();
    if let Some(v) = asked_view
        && candidates.is_empty()
    {
        let vs = all_views(headers);
        return Err(ChooseError::Select {
            field: "view",
            reason: if vs.is_empty() {
                format!("no view '{v}': the file has no views")
            } else {
                format!("no view '{v}' (views: {})", vs.join(", "))
            },
        });
    }
    let (mut lone, mut first_deep, mut failed) = (None, None, Vec::new());
    for &i in &candidates {
        let h = &headers[i];
        if h.deep {
            first_deep.get_or_insert(i);
            continue;
        }
        let channel_view = if part_view(h).is_some() {
            None
        } else {
            asked_view
        };
        match channel_set(h, channel_view, false) {
            Ok(f) if !matches!(f.set, ColourSet::Lone(_)) => {
                return Ok(plan(headers, i, f, true, asked_view.is_none()));
            }
            Ok(f) => {
                lone.get_or_insert((i, f));
            }
            Err(ChooseError::Channels { found }) => failed.push((i, found)),
            Err(e) => return Err(e),
        }
    }
    if let Some((i, f)) = lone {
        return Ok(plan(headers, i, f, true, asked_view.is_none()));
    }
    if let Some(i) = first_deep {
        return Err(deep(i));
    }
    let found = if headers.len() > 1 {
        failed
            .iter()
            .map(|(i, f)| format!("{}: {f}", label(*i, &headers[*i])))
            .collect::<Vec<_>>()
            .join("; ")
    } else {
        failed
            .into_iter()
            .map(|(_, f)| f)
            .next()
            .unwrap_or_default()
    };
    Err(ChooseError::Channels { found })
}
