//! One plane of samples ([`Plane`]): owned, or read in place from a decoded
//! picture without copying it (issue 13).
//!
//! A 1080p 10-bit 4:2:0 picture is 6 MB of samples. Copied into the
//! pipeline's own buffers it cost 3 % of a run's CPU to null, all of it
//! memory traffic (`docs/PERFORMANCE.md`, "Issue 13, eleventh session").
//! A decoder's pictures are never written once it has delivered them (it
//! only reads them as references for later pictures), so a plane can point
//! into one for as long as it holds a reference to it.

use std::any::Any;
use std::fmt;
use std::ops::{Deref, DerefMut};
use std::sync::Arc;

/// The `u16` samples of one plane, row-major without padding.
///
/// Reads see a slice (`Deref<Target = [u16]>`). A plane read in place is
/// copied into an owned buffer the first time it is written
/// ([`Plane::make_mut`], `DerefMut`, [`Plane::resize`]), so writing one never
/// touches the picture it came from.
#[derive(Clone)]
pub struct Plane(Repr);

#[derive(Clone)]
enum Repr {
    Owned(Vec<u16>),
    /// `len` samples at `ptr`, kept alive and unchanged by `keep`.
    Shared {
        ptr: *const u16,
        len: usize,
        _keep: Arc<dyn Any + Send + Sync>,
    },
}

// SAFETY: an owned plane is a `Vec<u16>`. A shared one only reads samples
// that `keep` (itself `Send + Sync`) keeps alive and that nothing writes
// while it lives (the contract of `Plane::shared`); writes go to a copy.
unsafe impl Send for Plane {}
// SAFETY: as for `Send`: `&Plane` gives only shared reads.
unsafe impl Sync for Plane {}

impl Plane {
    /// A plane of the `len` samples at `ptr`, read in place.
    ///
    /// # Safety
    ///
    /// `ptr` must be aligned for `u16` and point to `len` initialised
    /// samples that stay valid, and are not written by anyone, for as long
    /// as `keep` (or any clone of it) is alive.
    pub unsafe fn shared(ptr: *const u16, len: usize, keep: Arc<dyn Any + Send + Sync>) -> Self {
        Plane(Repr::Shared {
            ptr,
            len,
            _keep: keep,
        })
    }

    /// Whether the samples are read in place (not owned).
    pub fn is_shared(&self) -> bool {
        matches!(self.0, Repr::Shared { .. })
    }

    /// The samples as an owned, writable buffer (copied first if shared).
    pub fn make_mut(&mut self) -> &mut Vec<u16> {
        if let Repr::Shared { .. } = self.0 {
            let copy = self.to_vec();
            self.0 = Repr::Owned(copy);
        }
        match &mut self.0 {
            Repr::Owned(v) => v,
            Repr::Shared { .. } => unreachable!("made owned above"),
        }
    }

    /// [`Vec::resize`] of the owned samples.
    pub fn resize(&mut self, len: usize, value: u16) {
        self.make_mut().resize(len, value);
    }

    /// The samples as a `Vec` (copied if shared).
    pub fn into_vec(self) -> Vec<u16> {
        match self.0 {
            Repr::Owned(v) => v,
            Repr::Shared { .. } => self.to_vec(),
        }
    }
}

impl Deref for Plane {
    type Target = [u16];

    #[inline]
    fn deref(&self) -> &[u16] {
        match &self.0 {
            Repr::Owned(v) => v,
            // SAFETY: the contract of `Plane::shared`; `keep` is alive as
            // long as `self`.
            Repr::Shared { ptr, len, .. } => unsafe { std::slice::from_raw_parts(*ptr, *len) },
        }
    }
}

impl DerefMut for Plane {
    fn deref_mut(&mut self) -> &mut [u16] {
        self.make_mut()
    }
}

impl From<Vec<u16>> for Plane {
    fn from(v: Vec<u16>) -> Self {
        Plane(Repr::Owned(v))
    }
}

impl FromIterator<u16> for Plane {
    fn from_iter<I: IntoIterator<Item = u16>>(it: I) -> Self {
        Plane(Repr::Owned(it.into_iter().collect()))
    }
}

impl PartialEq for Plane {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl fmt::Debug for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&**self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shared_plane_reads_in_place_and_copies_on_write() {
        let data: Arc<Vec<u16>> = Arc::new((0..10).collect());
        let keep: Arc<dyn Any + Send + Sync> = data.clone();
        // SAFETY: `data` is kept alive by `keep` and never written.
        let mut p = unsafe { Plane::shared(data.as_ptr(), data.len(), keep) };
        assert!(p.is_shared());
        assert_eq!(p.as_ptr(), data.as_ptr(), "read in place, not copied");
        assert_eq!(&p[..], &data[..]);
        let q = p.clone();
        p[3] = 99;
        assert!(!p.is_shared());
        assert_eq!(p[3], 99);
        assert_eq!(data[3], 3, "the source is untouched");
        assert_eq!(q[3], 3, "a clone still reads the source");
        assert_eq!(q, Plane::from(data.to_vec()));
        p.resize(12, 7);
        assert_eq!(p.len(), 12);
        assert_eq!(p.into_vec()[11], 7);
        drop(data);
        // `q` keeps the samples alive after the last other handle went.
        assert_eq!(q.iter().map(|&v| v as u32).sum::<u32>(), 45);
    }
}
