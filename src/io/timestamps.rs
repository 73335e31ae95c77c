//! Timing of frame sequences, exact throughout: frame rates as rationals,
//! decimal seconds parsed exactly into nanosecond ticks, per-frame timestamp
//! CSV files, and the check that timestamps increase.
//!
//! # Frame rates
//! [`FrameRate`] accepts `24`, `24000/1001` and decimals. A decimal is taken
//! **exactly as written**: `29.97` is 2997/100 frames per second, not the
//! NTSC rate 30000/1001 (which differs by 0.1 ‰, i.e. 3.6 ms per hour).
//! Write `30000/1001` for NTSC; [`FrameRate::ntsc_hint`] spots the likely
//! slip so callers can warn.
//!
//! # Timestamp CSV files
//! ```text
//! # comment lines start with '#'; blank lines are ignored
//! pts_s,note
//! 0,first
//! 0.041708333,
//! 0.5
//! ```
//! * The first line that is neither blank nor a comment is the header; it
//!   must have a column named `pts_s` (in any position). Other columns are
//!   allowed and ignored; a data row may stop after its `pts_s` field.
//! * One data row per frame, in frame order: row *k* times frame *k*. Extra
//!   rows after the last frame are ignored; fewer rows than frames is an error.
//! * Fields are separated by commas; a field may be double-quoted (`""` is a
//!   quote inside). Spaces around a value are ignored. A UTF-8 BOM is skipped.
//! * `pts_s` is seconds as decimal text: `12`, `-0.5`, `0.041708333`,
//!   `1.5e-3` (an exact fraction such as `1001/24000` is accepted too).
//!   It is converted exactly into nanosecond ticks
//!   ([`TimeBase::NANOS`]); digits below 1 ns are rounded to the nearest
//!   nanosecond (halves away from zero), the only rounding anywhere.
//! * A line may be at most [`MAX_CSV_LINE_BYTES`] long and a file may hold
//!   at most [`MAX_CSV_ROWS`] data rows (limits against hostile input).

use super::IoError;
use super::frame::{TimeBase, Timestamp};
use std::fmt;
use std::path::{Path, PathBuf};

/// A frame rate in frames per second, the exact fraction `num/den` (both > 0,
/// in lowest terms).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameRate {
    num: i64,
    den: i64,
}

/// Largest numerator or denominator of a frame rate (so that it fits the
/// OpenEXR `framesPerSecond` attribute, a 32-bit rational).
const MAX_RATE_PART: i64 = i32::MAX as i64;

impl FrameRate {
    /// `num/den` frames per second, reduced; `None` unless both are > 0 and the
    /// reduced parts fit in 31 bits.
    pub const fn new(num: i64, den: i64) -> Option<Self> {
        if num <= 0 || den <= 0 {
            return None;
        }
        let g = gcd(num as u128, den as u128) as i64;
        let (num, den) = (num / g, den / g);
        if num <= MAX_RATE_PART && den <= MAX_RATE_PART {
            Some(FrameRate { num, den })
        } else {
            None
        }
    }

    /// Numerator (frames).
    pub fn num(&self) -> i64 {
        self.num
    }

    /// Denominator (seconds).
    pub fn den(&self) -> i64 {
        self.den
    }

    /// Frames per second as a float (for messages).
    pub fn as_f64(&self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// The time base with one tick per frame: `den/num` seconds.
    pub fn time_base(&self) -> TimeBase {
        TimeBase {
            num: self.den,
            den: self.num,
        }
    }

    /// The timestamp of frame `k` (frame 0 at 0 s): `k` ticks of [`Self::time_base`].
    pub fn timestamp(&self, k: i64) -> Timestamp {
        Timestamp::new(k, self.time_base())
    }

    /// The interval between frames, `den/num` s, as a timestamp one tick long.
    pub fn from_interval(interval: &Timestamp) -> Option<Self> {
        // interval = ticks·num/den s → rate = den/(ticks·num).
        let n = interval.ticks as i128 * interval.base.num as i128;
        let d = interval.base.den as i128;
        if n <= 0 {
            return None;
        }
        let g = gcd(n as u128, d as u128) as i128;
        let (n, d) = (n / g, d / g);
        FrameRate::new(i64::try_from(d).ok()?, i64::try_from(n).ok()?)
    }

    /// Parses `24`, `24000/1001` or a decimal such as `29.97` (exact: 2997/100).
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let bad = |why: &str| format!("frame rate '{text}': {why}");
        if let Some((n, d)) = t.split_once('/') {
            let n: i64 = n
                .trim()
                .parse()
                .map_err(|_| bad("the numerator is not a whole number"))?;
            let d: i64 = d
                .trim()
                .parse()
                .map_err(|_| bad("the denominator is not a whole number"))?;
            return FrameRate::new(n, d).ok_or_else(|| bad("both parts must be > 0 and below 2³¹"));
        }
        let dec = Decimal::parse(t).map_err(|e| bad(&e))?;
        let (n, d) = dec.as_fraction().ok_or_else(|| bad("too many digits"))?;
        FrameRate::new(
            i64::try_from(n).map_err(|_| bad("out of range"))?,
            i64::try_from(d).map_err(|_| bad("out of range"))?,
        )
        .ok_or_else(|| bad("must be > 0, and its fraction must have parts below 2³¹"))
    }

    /// The NTSC rate `N·1000/1001` that a decimal such as `29.97`, `23.976` or
    /// `59.94` was probably meant to be, if this rate is within 0.01 % of one
    /// but not equal to it.
    pub fn ntsc_hint(&self) -> Option<FrameRate> {
        let f = self.as_f64();
        let n = (f * 1.001).round();
        if !(1.0..=1000.0).contains(&n) {
            return None;
        }
        let ntsc = FrameRate::new(n as i64 * 1000, 1001)?;
        let close = ((f - ntsc.as_f64()) / ntsc.as_f64()).abs() < 1e-4;
        (close && ntsc != *self).then_some(ntsc)
    }
}

impl fmt::Display for FrameRate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

impl std::str::FromStr for FrameRate {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        FrameRate::parse(s)
    }
}

/// Accepts a YAML/JSON number (`24`, `29.97`, taken as the decimal it is
/// written as) or a string (`"24000/1001"`).
impl<'de> serde::Deserialize<'de> for FrameRate {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = d.deserialize_any(NumberOrText("a frame rate such as 24, 25, 24000/1001"))?;
        FrameRate::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// An exact time in seconds, read from decimal text or a number (for lists of
/// timestamps and durations in options). Held as nanosecond ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ExactSeconds(pub Timestamp);

impl ExactSeconds {
    /// Parses decimal seconds (see [`parse_seconds`]).
    pub fn parse(text: &str) -> Result<Self, String> {
        parse_seconds(text).map(ExactSeconds)
    }

    /// Whole nanoseconds.
    pub fn nanos(&self) -> i64 {
        self.0.ticks
    }
}

impl<'de> serde::Deserialize<'de> for ExactSeconds {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = d.deserialize_any(NumberOrText("a time in seconds such as 0.3 or \"1/24\""))?;
        ExactSeconds::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// Visits a number or a string and returns it as decimal text. A float is
/// written with Rust's shortest round-trip formatting, so `0.3` in YAML gives
/// the text "0.3" (and then exactly 3/10), not 0.299999999999999988898.
struct NumberOrText(&'static str);

impl serde::de::Visitor<'_> for NumberOrText {
    type Value = String;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }
    fn visit_u64<E>(self, v: u64) -> Result<String, E> {
        Ok(v.to_string())
    }
    fn visit_i64<E>(self, v: i64) -> Result<String, E> {
        Ok(v.to_string())
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<String, E> {
        if v.is_finite() {
            Ok(format!("{v}"))
        } else {
            Err(E::custom(format!("{v} is not a finite number")))
        }
    }
    fn visit_str<E>(self, v: &str) -> Result<String, E> {
        Ok(v.to_string())
    }
}

/// Parses seconds as decimal text (`12`, `-0.5`, `1.5e-3`) or an exact fraction
/// (`1001/24000`) into nanosecond ticks. Digits below 1 ns are rounded to the
/// nearest nanosecond, halves away from zero.
pub fn parse_seconds(text: &str) -> Result<Timestamp, String> {
    let t = text.trim();
    if let Some((n, d)) = t.split_once('/') {
        let n: i128 = n
            .trim()
            .parse()
            .map_err(|_| format!("'{text}' is not a number of seconds"))?;
        let d: i128 = d
            .trim()
            .parse()
            .map_err(|_| format!("'{text}' is not a number of seconds"))?;
        if d <= 0 {
            return Err(format!("'{text}': the denominator must be > 0"));
        }
        let ns = n
            .checked_mul(1_000_000_000)
            .map(|v| div_round(v, d))
            .and_then(|v| i64::try_from(v).ok())
            .ok_or_else(|| format!("'{text}' is out of range"))?;
        return Ok(Timestamp::new(ns, TimeBase::NANOS));
    }
    let dec = Decimal::parse(t).map_err(|e| format!("'{text}' {e}"))?;
    dec.nanos()
        .map(|ns| Timestamp::new(ns, TimeBase::NANOS))
        .ok_or_else(|| format!("'{text}' is out of range (±292 years)"))
}

/// A decimal number `mantissa · 10^exp10`, exactly as written.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Decimal {
    mantissa: i128,
    exp10: i32,
}

impl Decimal {
    /// `[+-]digits[.digits][(e|E)[+-]digits]`, at least one digit, at most 36
    /// significant digits.
    fn parse(t: &str) -> Result<Decimal, String> {
        let err = || "is not a decimal number".to_string();
        let (neg, rest) = match t.as_bytes().first() {
            Some(b'-') => (true, &t[1..]),
            Some(b'+') => (false, &t[1..]),
            _ => (false, t),
        };
        let (num, exp) = match rest.find(['e', 'E']) {
            Some(i) => (&rest[..i], Some(&rest[i + 1..])),
            None => (rest, None),
        };
        let (int, frac) = match num.split_once('.') {
            Some((a, b)) => (a, b),
            None => (num, ""),
        };
        if int.is_empty() && frac.is_empty() {
            return Err(err());
        }
        if !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
            return Err(err());
        }
        let digits = format!("{int}{frac}");
        let significant = digits.trim_start_matches('0');
        if significant.len() > 36 {
            return Err("has too many digits (at most 36)".into());
        }
        let mut mantissa: i128 = 0;
        for b in significant.bytes() {
            mantissa = mantissa * 10 + (b - b'0') as i128;
        }
        let mut exp10 = -(frac.len() as i64);
        if let Some(e) = exp {
            let e: i64 = match e.strip_prefix('+') {
                Some(p) if !p.starts_with(['+', '-']) => p.parse().map_err(|_| err())?,
                _ => e.parse().map_err(|_| err())?,
            };
            if e.abs() > 1000 {
                return Err("has an exponent out of range".into());
            }
            exp10 += e;
        }
        Ok(Decimal {
            mantissa: if neg { -mantissa } else { mantissa },
            exp10: exp10 as i32,
        })
    }

    /// The value as a fraction `n/d` with d > 0 (not reduced), if it fits.
    fn as_fraction(&self) -> Option<(i128, i128)> {
        if self.exp10 >= 0 {
            let p = 10i128.checked_pow(self.exp10 as u32)?;
            Some((self.mantissa.checked_mul(p)?, 1))
        } else {
            let p = 10i128.checked_pow((-self.exp10) as u32)?;
            let g = gcd(self.mantissa.unsigned_abs(), p as u128).max(1) as i128;
            Some((self.mantissa / g, p / g))
        }
    }

    /// The value in whole nanoseconds, rounded half away from zero.
    fn nanos(&self) -> Option<i64> {
        if self.mantissa == 0 {
            return Some(0);
        }
        let e = self.exp10 + 9;
        let v = if e >= 0 {
            self.mantissa.checked_mul(10i128.checked_pow(e as u32)?)?
        } else if -e > 38 {
            0 // far below half a nanosecond
        } else {
            div_round(self.mantissa, 10i128.pow((-e) as u32))
        };
        i64::try_from(v).ok()
    }
}

/// `n/d` rounded to the nearest integer, halves away from zero (d > 0).
fn div_round(n: i128, d: i128) -> i128 {
    let q = n / d;
    let r = n % d;
    if 2 * r.abs() >= d { q + n.signum() } else { q }
}

const fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        let r = a % b;
        a = b;
        b = r;
    }
    a
}

/// Seconds as decimal text: exact when the time is a whole number of
/// nanoseconds (shortest form: `0`, `0.5`, `0.041708333`), else rounded to
/// the nearest nanosecond (9 decimals). What [`parse_seconds`] reads back to
/// the same nanosecond.
pub fn seconds_text(ts: &Timestamp) -> String {
    // ts = ticks·num/den s → ns = ticks·num·1e9/den.
    let n = (ts.ticks as i128)
        .checked_mul(ts.base.num as i128)
        .and_then(|v| v.checked_mul(1_000_000_000));
    let Some(n) = n else {
        return format!("{:.9}", ts.seconds());
    };
    let ns = div_round(n, ts.base.den as i128);
    let neg = ns < 0;
    let a = ns.unsigned_abs();
    let (whole, frac) = (a / 1_000_000_000, a % 1_000_000_000);
    let mut s = if neg {
        format!("-{whole}")
    } else {
        whole.to_string()
    };
    if frac != 0 {
        let f = format!("{frac:09}");
        s.push('.');
        s.push_str(f.trim_end_matches('0'));
    }
    s
}

/// One timed row of a timestamps CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimestampRow {
    /// Line number in the file, from 1.
    pub line: usize,
    /// The time, in nanosecond ticks.
    pub pts: Timestamp,
}

/// The column every timestamps CSV file must have.
pub const PTS_COLUMN: &str = "pts_s";

/// The longest line accepted in a timestamps or trace CSV file: 64 KiB.
/// Real lines are under 1 KiB; a longer one is refused with its line number.
pub const MAX_CSV_LINE_BYTES: usize = 64 * 1024;

/// The most data rows accepted in a timestamps or trace CSV file: 10⁸
/// (over 11 days of frames at 100 fps). Each row costs memory, so an
/// endless file is refused at this row instead of exhausting it.
pub const MAX_CSV_ROWS: usize = 100_000_000;

/// The error text for a line over [`MAX_CSV_LINE_BYTES`].
pub(crate) fn line_too_long(len: usize) -> String {
    format!(
        "the line is {len} bytes long, more than the {MAX_CSV_LINE_BYTES} accepted \
         (MAX_CSV_LINE_BYTES)"
    )
}

/// The error text for a file over `max` data rows.
pub(crate) fn too_many_rows(max: usize) -> String {
    format!("more than {max} data rows (MAX_CSV_ROWS)")
}

/// Reads a timestamps CSV file (format in the [module docs](self)).
pub fn read_timestamps_csv(path: &Path) -> Result<Vec<TimestampRow>, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::open(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| IoError::Timestamps {
        path: path.to_path_buf(),
        line: 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count(),
        reason: "the file is not UTF-8 text".into(),
    })?;
    parse_timestamps_csv(&text, path)
}

/// Parses the text of a timestamps CSV file; `path` is for messages.
pub fn parse_timestamps_csv(text: &str, path: &Path) -> Result<Vec<TimestampRow>, IoError> {
    parse_timestamps_csv_limited(text, path, MAX_CSV_ROWS)
}

/// [`parse_timestamps_csv`] with at most `max_rows` data rows.
pub(crate) fn parse_timestamps_csv_limited(
    text: &str,
    path: &Path,
    max_rows: usize,
) -> Result<Vec<TimestampRow>, IoError> {
    let err = |line: usize, reason: String| IoError::Timestamps {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut column: Option<usize> = None;
    let mut rows = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        if raw.len() > MAX_CSV_LINE_BYTES {
            return Err(err(line, line_too_long(raw.len())));
        }
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let fields = split_csv_line(raw).map_err(|r| err(line, r))?;
        match column {
            None => {
                let c = fields
                    .iter()
                    .position(|f| f.trim() == PTS_COLUMN)
                    .ok_or_else(|| {
                        err(
                            line,
                            format!(
                                "the header must have a '{PTS_COLUMN}' column (seconds); found {}",
                                fields
                                    .iter()
                                    .map(|f| format!("'{}'", f.trim()))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        )
                    })?;
                column = Some(c);
            }
            Some(c) => {
                let value = fields.get(c).map(|f| f.trim()).ok_or_else(|| {
                    err(
                        line,
                        format!(
                            "no value in column {} ({PTS_COLUMN}): the row has {} field(s)",
                            c + 1,
                            fields.len()
                        ),
                    )
                })?;
                if value.is_empty() {
                    return Err(err(
                        line,
                        format!("column {} ({PTS_COLUMN}) is empty", c + 1),
                    ));
                }
                let pts = parse_seconds(value).map_err(|e| {
                    err(
                        line,
                        format!(
                            "column {} ({PTS_COLUMN}): {e}; expected seconds as decimal text",
                            c + 1
                        ),
                    )
                })?;
                if rows.len() == max_rows {
                    return Err(err(line, too_many_rows(max_rows)));
                }
                rows.push(TimestampRow { line, pts });
            }
        }
    }
    if column.is_none() {
        return Err(err(
            1,
            format!("the file has no header line (it must have a '{PTS_COLUMN}' column)"),
        ));
    }
    Ok(rows)
}

/// Splits one CSV line into fields: commas separate, `"…"` quotes (with `""`
/// for a quote inside).
fn split_csv_line(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = false,
                c => cur.push(c),
            }
        } else {
            match c {
                ',' => {
                    fields.push(std::mem::take(&mut cur));
                    was_quoted = false;
                }
                '"' if cur.trim().is_empty() && !was_quoted => {
                    cur.clear();
                    quoted = true;
                    was_quoted = true;
                }
                '"' => return Err(format!("unexpected '\"' in field {}", fields.len() + 1)),
                c => cur.push(c),
            }
        }
    }
    if quoted {
        return Err(format!(
            "field {} has an opening '\"' without a closing one",
            fields.len() + 1
        ));
    }
    fields.push(cur);
    Ok(fields)
}

/// Checks that frame timestamps increase, one frame at a time. Equal
/// timestamps are an error unless duplicates are allowed.
#[derive(Clone, Debug)]
pub struct MonotonicCheck {
    path: PathBuf,
    allow_duplicates: bool,
    prev: Option<(u64, Timestamp)>,
}

impl MonotonicCheck {
    /// A check whose errors name `path` (the timestamps file or the source).
    pub fn new(path: impl Into<PathBuf>, allow_duplicates: bool) -> Self {
        MonotonicCheck {
            path: path.into(),
            allow_duplicates,
            prev: None,
        }
    }

    /// Checks frame `frame` at `pts` (from CSV line `line`, if any) against the
    /// frame before it.
    pub fn check(
        &mut self,
        frame: u64,
        pts: Timestamp,
        line: Option<usize>,
    ) -> Result<(), IoError> {
        if let Some((prev_frame, prev)) = self.prev {
            match pts.cmp_exact(&prev) {
                std::cmp::Ordering::Less => {
                    return Err(IoError::NonMonotonic {
                        path: self.path.clone(),
                        line,
                        frame,
                        prev_frame,
                        s: seconds_text(&pts),
                        prev_s: seconds_text(&prev),
                    });
                }
                std::cmp::Ordering::Equal if !self.allow_duplicates => {
                    return Err(IoError::DuplicateTimestamp {
                        path: self.path.clone(),
                        line,
                        frame,
                        prev_frame,
                        s: seconds_text(&pts),
                    });
                }
                _ => {}
            }
        }
        self.prev = Some((frame, pts));
        Ok(())
    }
}

/// Writes a timestamps CSV (atomically): header `pts_s,file,pts_ticks,time_base`,
/// one row per frame. `pts_s` is [`seconds_text`]; `pts_ticks` and
/// `time_base` (`num/den` seconds per tick) give the exact value.
pub fn write_timestamps_csv(path: &Path, rows: &[(String, Timestamp)]) -> Result<(), IoError> {
    let mut text = String::from("pts_s,file,pts_ticks,time_base\n");
    for (file, ts) in rows {
        let file = if file.contains([',', '"']) {
            format!("\"{}\"", file.replace('"', "\"\""))
        } else {
            file.clone()
        };
        text.push_str(&format!(
            "{},{file},{},{}/{}\n",
            seconds_text(ts),
            ts.ticks,
            ts.base.num,
            ts.base.den
        ));
    }
    super::atomic::write_atomically(
        path,
        |tmp| std::fs::write(tmp, text.as_bytes()).map_err(|e| IoError::write(path, e)),
        |reason| IoError::write(path, reason),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn rows_over_the_limit_are_refused() {
        assert_eq!(MAX_CSV_ROWS, 100_000_000);
        let text = "pts_s\n# c\n0\n1\n\n2\n3\n";
        let p = Path::new("rows.csv");
        assert_eq!(parse_timestamps_csv_limited(text, p, 4).unwrap().len(), 4);
        let e = parse_timestamps_csv_limited(text, p, 3)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "rows.csv: line 7: more than 3 data rows (MAX_CSV_ROWS)");
    }

    use super::*;

    fn ns(text: &str) -> i64 {
        parse_seconds(text).unwrap().ticks
    }

    #[test]
    fn decimal_seconds_are_exact() {
        assert_eq!(ns("0"), 0);
        assert_eq!(ns("0.3"), 300_000_000);
        assert_eq!(ns("-0.5"), -500_000_000);
        assert_eq!(ns("+12"), 12_000_000_000);
        assert_eq!(ns("1.5e-3"), 1_500_000);
        assert_eq!(ns("15E-1"), 1_500_000_000);
        assert_eq!(ns("1e+2"), 100_000_000_000);
        assert_eq!(ns(".25"), 250_000_000);
        assert_eq!(ns("3."), 3_000_000_000);
        assert_eq!(ns(" 0.041708333 "), 41_708_333);
        // Below 1 ns: rounded to nearest, halves away from zero.
        assert_eq!(ns("0.0417083333333333"), 41_708_333);
        assert_eq!(ns("0.0000000005"), 1);
        assert_eq!(ns("-0.0000000005"), -1);
        assert_eq!(ns("0.00000000049999"), 0);
        assert_eq!(ns("1e-60"), 0);
        assert_eq!(ns("1001/24000"), 41_708_333);
        for bad in [
            "", "-", ".", "1.2.3", "abc", "1e", "1e+", "e5", "0x10", "1,5", "inf", "NaN", "1e+-3",
            "1/0",
        ] {
            assert!(parse_seconds(bad).is_err(), "{bad:?} accepted");
        }
        assert!(parse_seconds("1e300").is_err());
        assert!(parse_seconds("9300000000").is_err()); // > i64 ns
    }

    #[test]
    fn seconds_text_round_trips() {
        for t in ["0", "0.3", "-0.5", "12", "0.041708333", "1800"] {
            let ts = parse_seconds(t).unwrap();
            assert_eq!(seconds_text(&ts), t);
        }
        let ntsc = FrameRate::new(24000, 1001).unwrap();
        assert_eq!(seconds_text(&ntsc.timestamp(1)), "0.041708333");
        assert_eq!(seconds_text(&ntsc.timestamp(24)), "1.001");
        assert_eq!(
            seconds_text(&FrameRate::new(30, 1).unwrap().timestamp(2)),
            "0.066666667"
        );
    }

    #[test]
    fn frame_rates() {
        let r = FrameRate::parse("24000/1001").unwrap();
        assert_eq!((r.num(), r.den()), (24000, 1001));
        assert_eq!(
            r.time_base(),
            TimeBase {
                num: 1001,
                den: 24000
            }
        );
        assert_eq!(
            FrameRate::parse("25").unwrap(),
            FrameRate::new(25, 1).unwrap()
        );
        assert_eq!(
            FrameRate::parse("48/2").unwrap(),
            FrameRate::new(24, 1).unwrap()
        );
        assert_eq!(
            FrameRate::parse("29.97").unwrap(),
            FrameRate::new(2997, 100).unwrap()
        );
        assert_eq!(
            FrameRate::parse("12.5").unwrap(),
            FrameRate::new(25, 2).unwrap()
        );
        assert_eq!(
            FrameRate::parse("29.97").unwrap().ntsc_hint(),
            FrameRate::new(30000, 1001)
        );
        assert_eq!(
            FrameRate::parse("23.976").unwrap().ntsc_hint(),
            FrameRate::new(24000, 1001)
        );
        assert_eq!(FrameRate::parse("30000/1001").unwrap().ntsc_hint(), None);
        assert_eq!(FrameRate::parse("30").unwrap().ntsc_hint(), None);
        for bad in [
            "0",
            "-24",
            "24/0",
            "0/1",
            "abc",
            "",
            "1/2/3",
            "1e400",
            "24 fps",
            "3000000000",
        ] {
            assert!(FrameRate::parse(bad).is_err(), "{bad:?} accepted");
        }
        assert_eq!(
            FrameRate::parse("24000/1001").unwrap().to_string(),
            "24000/1001"
        );
        assert_eq!(FrameRate::parse("30").unwrap().to_string(), "30");
        let iv = FrameRate::new(24000, 1001).unwrap().timestamp(1);
        assert_eq!(FrameRate::from_interval(&iv), FrameRate::new(24000, 1001));
        assert_eq!(
            FrameRate::from_interval(&Timestamp::new(0, TimeBase::NANOS)),
            None
        );
    }

    #[test]
    fn csv_fields() {
        assert_eq!(split_csv_line("a,b,,c").unwrap(), ["a", "b", "", "c"]);
        assert_eq!(split_csv_line("\"x,y\",2").unwrap(), ["x,y", "2"]);
        assert_eq!(
            split_csv_line(" \"say \"\"hi\"\"\" ,3").unwrap(),
            ["say \"hi\" ", "3"]
        );
        assert!(split_csv_line("\"open,2").is_err());
        assert!(split_csv_line("a\"b,2").is_err());
    }
}
