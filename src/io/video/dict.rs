//! FFmpeg dictionaries (tags) read and copied without assuming UTF-8.
//!
//! ffmpeg-next's `DictionaryRef::get` and `iter` turn the C strings into
//! `&str` unchecked, and a file's tags are whatever bytes it holds: found by
//! fuzzing (`tests/data/fuzz/video/`), a Matroska tag that is not UTF-8 broke
//! `str`'s invariants. Here tags are read as bytes and converted with
//! replacement for display, and copied between files as the bytes they are.

use ffmpeg_next::ffi;
use std::ffi::{CStr, CString};

/// Every entry of `dict` as raw bytes, in order.
///
/// # Safety
/// `dict` is null or a live `AVDictionary`.
unsafe fn raw_entries(dict: *const ffi::AVDictionary) -> Vec<(Vec<u8>, Vec<u8>)> {
    let mut out = Vec::new();
    if dict.is_null() {
        return out;
    }
    let empty = c"";
    let mut prev: *const ffi::AVDictionaryEntry = std::ptr::null();
    loop {
        // SAFETY: the caller's dictionary; entries live as long as it does.
        #[allow(clippy::unnecessary_cast)] // the constant's type differs between FFmpeg versions
        let e = unsafe {
            ffi::av_dict_get(
                dict,
                empty.as_ptr(),
                prev,
                ffi::AV_DICT_IGNORE_SUFFIX as i32,
            )
        };
        if e.is_null() {
            return out;
        }
        // SAFETY: an entry's key and value are NUL-terminated C strings.
        unsafe {
            if !(*e).key.is_null() && !(*e).value.is_null() {
                out.push((
                    CStr::from_ptr((*e).key).to_bytes().to_vec(),
                    CStr::from_ptr((*e).value).to_bytes().to_vec(),
                ));
            }
        }
        prev = e;
    }
}

/// Every entry of `dict` as text (bytes that are not UTF-8 replaced).
///
/// # Safety
/// `dict` is null or a live `AVDictionary`.
pub(crate) unsafe fn entries(dict: *const ffi::AVDictionary) -> Vec<(String, String)> {
    // SAFETY: forwarded from the caller.
    unsafe { raw_entries(dict) }
        .into_iter()
        .map(|(k, v)| {
            (
                String::from_utf8_lossy(&k).into_owned(),
                String::from_utf8_lossy(&v).into_owned(),
            )
        })
        .collect()
}

/// The value of `key` (compared without regard to ASCII case, as FFmpeg
/// does) among `entries`.
pub(crate) fn get<'a>(entries: &'a [(String, String)], key: &str) -> Option<&'a str> {
    entries
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case(key))
        .map(|(_, v)| v.as_str())
}

/// Copies the entries of `from` whose key `keep` accepts into `*to`, byte
/// for byte.
///
/// # Safety
/// `from` is null or a live dictionary; `to` points to a dictionary pointer
/// (null or live) that FFmpeg may reallocate.
pub(crate) unsafe fn copy(
    from: *const ffi::AVDictionary,
    to: *mut *mut ffi::AVDictionary,
    keep: impl Fn(&[u8]) -> bool,
) {
    // SAFETY: forwarded from the caller.
    for (k, v) in unsafe { raw_entries(from) } {
        if !keep(&k) {
            continue;
        }
        if let (Ok(k), Ok(v)) = (CString::new(k), CString::new(v)) {
            // SAFETY: av_dict_set copies both strings.
            unsafe {
                ffi::av_dict_set(to, k.as_ptr(), v.as_ptr(), 0);
            }
        }
    }
}

/// Sets `key` to `value` in `*to`.
///
/// # Safety
/// As for [`copy`].
pub(crate) unsafe fn set(to: *mut *mut ffi::AVDictionary, key: &str, value: &str) {
    if let (Ok(k), Ok(v)) = (CString::new(key), CString::new(value)) {
        // SAFETY: av_dict_set copies both strings.
        unsafe {
            ffi::av_dict_set(to, k.as_ptr(), v.as_ptr(), 0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_that_are_not_utf8_are_read_and_copied() {
        let mut d: *mut ffi::AVDictionary = std::ptr::null_mut();
        let bad = CString::new(vec![b'T', 0xFF, 0xFE, b'x']).unwrap();
        // SAFETY: a dictionary made and freed here.
        unsafe {
            ffi::av_dict_set(&mut d, c"title".as_ptr(), bad.as_ptr(), 0);
            set(&mut d, "language", "eng");
            let e = entries(d);
            assert_eq!(get(&e, "TITLE"), Some("T\u{FFFD}\u{FFFD}x"));
            assert_eq!(get(&e, "language"), Some("eng"));
            let mut to: *mut ffi::AVDictionary = std::ptr::null_mut();
            copy(d, &mut to, |k| k != b"language");
            let raw = raw_entries(to);
            assert_eq!(raw, vec![(b"title".to_vec(), vec![b'T', 0xFF, 0xFE, b'x'])]);
            ffi::av_dict_free(&mut to);
            ffi::av_dict_free(&mut d);
        }
    }
}
