//! The fused pass with repeated Y'CbCr code triples evaluated once
//! (`fused-simd-memo`; issue 13). A pixel's output is a pure function of its
//! three codes and of the frame's state, and decoded video repeats triples
//! (on the bench clip, the distinct triples of 32 rows are 23–54 % of their
//! pixels). The output is bit-identical to `fused-simd`'s: every value is
//! computed by the same lanes from the same codes, only fewer times.
//!
//! Each block row is taken in three passes:
//!
//! 1. **Look up** every interior strip's [`LANES`] triples in a
//!    direct-mapped table of the triples of the band's earlier rows
//!    (branch-free, so that the loads are gathers). A pixel whose triple is
//!    not there is a miss: it joins the row's misses with a value slot of
//!    its own.
//! 2. **Evaluate** the misses, [`LANES`] at a time (decode, the model's
//!    block, the BT.1886 encode), into their slots, and enter them in the
//!    table (a later triple of the same entry replaces an earlier one).
//! 3. **Store** each strip from its pixels' slots.
//!
//! The table starts empty every [`BAND_ROWS`] block rows, so that it and
//! the values stay in L2. Strips on the right and bottom edges take the
//! checked per-pixel loop of [`super::yuv420`].

// Lane loops index several arrays in lock step on purpose (they vectorise).
#![allow(clippy::needless_range_loop)]

use super::fast::{Encoders, LANES};
use super::yuv420::{BLOCKS, Out, Strip, YuvStrip, encode3};
use crate::model::Encoding;
use std::cell::RefCell;

/// Entries of the table: `2^TABLE_BITS`.
const TABLE_BITS: u32 = 16;
const ENTRIES: usize = 1 << TABLE_BITS;
/// Block rows that share a table.
pub const BAND_ROWS: usize = 32;
/// An empty entry (no triple of codes below 2¹⁰ has this key).
const EMPTY: u32 = u32::MAX;

/// Whether the memo pass takes input of `bits` per sample (its keys are
/// three 10-bit codes).
pub fn supports(bits: u32) -> bool {
    bits <= 10
}

/// The triple's key: 30 bits.
#[inline(always)]
fn key(y: u16, u: u16, v: u16) -> u32 {
    (y as u32 & 0x3ff) | (u as u32 & 0x3ff) << 10 | (v as u32 & 0x3ff) << 20
}

/// Its entry in the table.
#[inline(always)]
fn entry(key: u32) -> usize {
    (key.wrapping_mul(0x9E37_79B1) >> (32 - TABLE_BITS)) as usize
}

/// The band's table and values, and a block row's misses.
pub(crate) struct Memo {
    /// Per entry: the key of its triple ([`EMPTY`]: none), and its slot.
    keys: Box<[u32; ENTRIES]>,
    slots: Box<[u32; ENTRIES]>,
    /// Encoded R'G'B' per slot (the band's pixels at most).
    vals: [Vec<f32>; 3],
    /// Slots in use in this band.
    used: usize,
    /// The row's misses: codes (with a strip of slack) and slots.
    codes: [Vec<u16>; 3],
    mslot: Vec<u32>,
    misses: usize,
    /// Each interior lane's slot and key, strip by strip in the strips'
    /// lane order, and each strip's lanes that missed the table.
    lane_slot: Vec<u32>,
    lane_key: Vec<u32>,
    lane_codes: [Vec<u16>; 3],
    miss_mask: Vec<u32>,
}

thread_local! {
    /// One per thread, reused frame after frame (a pipeline worker maps
    /// every frame on its own thread).
    static MEMO: RefCell<Option<Memo>> = const { RefCell::new(None) };
}

impl Memo {
    fn new() -> Self {
        Self {
            keys: Box::new([EMPTY; ENTRIES]),
            slots: Box::new([0; ENTRIES]),
            vals: std::array::from_fn(|_| Vec::new()),
            used: 0,
            codes: std::array::from_fn(|_| Vec::new()),
            mslot: Vec::new(),
            misses: 0,
            lane_slot: Vec::new(),
            lane_key: Vec::new(),
            lane_codes: std::array::from_fn(|_| Vec::new()),
            miss_mask: Vec::new(),
        }
    }

    /// Sizes the buffers for rows of `nb` interior blocks.
    fn size(&mut self, nb: usize) {
        let row = 4 * nb;
        for v in &mut self.vals {
            v.resize(BAND_ROWS * row + LANES, 0.0);
        }
        for c in &mut self.codes {
            c.resize(row + LANES, 0);
        }
        self.mslot.resize(row + LANES, 0);
        self.lane_slot.resize(row, 0);
        self.lane_key.resize(row, 0);
        for c in &mut self.lane_codes {
            c.resize(row, 0);
        }
        self.miss_mask.resize(nb / BLOCKS, 0);
    }

    /// Starts a band: an empty table.
    fn start_band(&mut self) {
        self.keys.fill(EMPTY);
        self.used = 0;
    }

    /// Pass 1 for the interior strips `0 .. nb / BLOCKS` of block row `cy`:
    /// first every strip's lookups (gathers only, no stores between them),
    /// then the missing lanes.
    #[inline(always)]
    fn look_up(&mut self, src: &YuvStrip<'_>, cy: usize, nb: usize) {
        let strips = nb / BLOCKS;
        for s in 0..strips {
            let c = src.interior_codes(cy, s * BLOCKS);
            let (mut k, mut hit, mut slot) = ([0u32; LANES], [false; LANES], [0u32; LANES]);
            for i in 0..LANES {
                k[i] = key(c[0][i], c[1][i], c[2][i]);
                let e = entry(k[i]);
                // (A lane with a code beyond 10 bits never hits: its key
                // would alias an in-range triple's.)
                hit[i] = (self.keys[e] == k[i]) & ((c[0][i] | c[1][i] | c[2][i]) < 1024);
                slot[i] = self.slots[e];
            }
            let mut miss = 0u32;
            for i in 0..LANES {
                miss |= (!hit[i] as u32) << i;
            }
            self.lane_slot[s * LANES..][..LANES].copy_from_slice(&slot);
            self.lane_key[s * LANES..][..LANES].copy_from_slice(&k);
            for (lc, cc) in self.lane_codes.iter_mut().zip(&c) {
                lc[s * LANES..][..LANES].copy_from_slice(cc);
            }
            self.miss_mask[s] = miss;
        }
        // Each missing lane, in order: a triple an earlier lane of this row
        // entered is found again; a new one gets the next slot and enters
        // the table at once (its value is computed in pass 2, before any
        // strip of the row is stored).
        let (mut misses, mut used) = (0, self.used);
        for s in 0..strips {
            let mut miss = self.miss_mask[s];
            while miss != 0 {
                let l = s * LANES + miss.trailing_zeros() as usize;
                miss &= miss - 1;
                let k = self.lane_key[l];
                let e = entry(k);
                let c = [self.lane_codes[0][l], self.lane_codes[1][l], self.lane_codes[2][l]];
                let keyed = (c[0] | c[1] | c[2]) < 1024;
                if keyed && self.keys[e] == k {
                    self.lane_slot[l] = self.slots[e];
                    continue;
                }
                for ch in 0..3 {
                    self.codes[ch][misses] = c[ch];
                }
                self.mslot[misses] = used as u32;
                // Codes beyond 10 bits (not from a ≤ 10-bit decoder) have no
                // key of their own: evaluated, never entered.
                if keyed {
                    self.keys[e] = k;
                    self.slots[e] = used as u32;
                }
                self.lane_slot[l] = used as u32;
                misses += 1;
                used += 1;
            }
        }
        self.misses = misses;
        self.used = used;
    }

    /// Pass 2: the row's misses into their slots, and into the table.
    #[inline(always)]
    fn evaluate<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
        &mut self,
        src: &YuvStrip<'_>,
        block: &B,
    ) {
        let oetf = Encoders::get().table_f(Encoding::Bt1886);
        let mut s = 0;
        while s < self.misses {
            let px = src.decoder.decode_block_planar(
                self.codes[0][s..s + LANES].try_into().expect("a strip"),
                self.codes[1][s..s + LANES].try_into().expect("a strip"),
                self.codes[2][s..s + LANES].try_into().expect("a strip"),
            );
            let e = encode3(oetf, &block(&px));
            for l in 0..LANES.min(self.misses - s) {
                let t = self.mslot[s + l] as usize;
                for c in 0..3 {
                    self.vals[c][t] = e[c][l];
                }
            }
            s += LANES;
        }
    }

    /// Pass 3: the encoded R'G'B' of interior strip `s`.
    #[inline(always)]
    fn strip(&self, s: usize) -> [[f32; LANES]; 3] {
        let slot = &self.lane_slot[s * LANES..][..LANES];
        let len = self.vals[0].len();
        let vals = [&self.vals[0][..len], &self.vals[1][..len], &self.vals[2][..len]];
        let mut e = [[0f32; LANES]; 3];
        for c in 0..3 {
            for i in 0..LANES {
                e[c][i] = vals[c][(slot[i] as usize).min(len - 1)];
            }
        }
        e
    }
}

/// The memo pass's row loop: block rows `cy0 ..` (as many as `u_out`
/// holds) of `src` into the given slices of the output planes (luma rows
/// `2·cy0 ..`); `block` computes a strip's display-linear RGB. The same
/// contract and the same output as [`super::yuv420::rows`].
#[inline(always)]
pub(crate) fn rows<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    src: &YuvStrip<'_>,
    block: B,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
) {
    // Taken out of the thread-local and put back: the loop must not run
    // inside `LocalKey::with`'s closure, which is compiled without the
    // caller's target features (software `fmaf` and `floorf` calls).
    let mut memo = MEMO.with(|m| m.borrow_mut().take()).unwrap_or_else(Memo::new);
    rows_with(&mut memo, src, &block, cy0, y_out, u_out, v_out);
    MEMO.with(|m| *m.borrow_mut() = Some(memo));
}

#[inline(always)]
fn rows_with<B: Fn(&[[f32; LANES]; 3]) -> [[f32; LANES]; 3]>(
    memo: &mut Memo,
    src: &YuvStrip<'_>,
    block: &B,
    cy0: usize,
    y_out: &mut [u16],
    u_out: &mut [u16],
    v_out: &mut [u16],
) {
    let (w, h) = src.size();
    let cw = w.div_ceil(2);
    let rows = u_out.len() / cw.max(1);
    let oetf = Encoders::get().table_f(Encoding::Bt1886);
    // Interior blocks of a row: whole strips inside the picture.
    let nb = w / (2 * BLOCKS) * BLOCKS;
    memo.size(nb);
    let mut out = Out::new(w, y_out, u_out, v_out);
    for r in 0..rows {
        let cy = cy0 + r;
        let mut bx0 = 0;
        if r % BAND_ROWS == 0 {
            memo.start_band();
        }
        if 2 * cy + 1 < h && nb > 0 {
            memo.look_up(src, cy, nb);
            memo.evaluate(src, block);
            while bx0 < nb {
                out.interior(&memo.strip(bx0 / BLOCKS), r, bx0);
                bx0 += BLOCKS;
            }
        }
        while bx0 < cw {
            let (px, valid) = src.edge(cy, bx0);
            out.edge(&encode3(oetf, &block(&px)), &valid, r, bx0);
            bx0 += BLOCKS;
        }
    }
}
