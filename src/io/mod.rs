//! Frame I/O, one module per format: decoded frames carry linear pixels in
//! absolute cd/m² and an exact presentation time.

pub mod atomic;
pub mod error;
pub mod exr;
pub mod exr_write;
pub mod frame;
pub mod guard;
pub mod hdr;
pub mod lock;
pub mod pattern;
pub mod plane;
pub mod png;
pub mod sequence;
pub mod sequence_sink;
pub mod timestamps;
pub mod video;

pub use error::IoError;
pub use frame::{
    Chroma, Frame, FramePixels, PixelSpace, TimeBase, Timestamp, YuvPlanes, YuvPlanes8,
};
pub use plane::Plane;

use crate::model::{Encoding, OutputEncoding};

/// Facts about a source, known before the first frame.
#[derive(Clone, Debug, Default)]
pub struct SourceInfo {
    /// What it is, for messages ("in.mkv: hevc 1920×1080 yuv420p10le PQ BT.2020").
    pub description: String,
    pub width: usize,
    pub height: usize,
    /// Number of frames, when known in advance.
    pub frame_count: Option<u64>,
    /// Extra facts to report (HDR10 mastering display, MaxCLL/MaxFALL, …).
    pub notes: Vec<String>,
}

/// A source of frames in presentation order.
pub trait FrameSource: Send {
    fn info(&self) -> &SourceInfo;
    /// The next frame, `Ok(None)` at the end. An error names the file and the
    /// frame index where reading failed; every frame before it was delivered.
    fn next_frame(&mut self) -> Result<Option<Frame>, IoError>;

    /// True when the frame last delivered can start a chunk of a split run:
    /// after [`FrameSource::seek_frame`] to it, the source delivers it and
    /// every later frame exactly as an unbroken read does (a video keyframe;
    /// any frame of a sequence).
    fn seek_point(&self) -> bool {
        true
    }

    /// Positions the source so that the next frame delivered is frame
    /// `index` (whose timestamp a full read gave as `pts`), with that index.
    /// The default reads and drops the frames before it (correct for any
    /// source, but as slow as reading them); video files and sequences seek.
    fn seek_frame(&mut self, index: u64, pts: Timestamp) -> Result<(), IoError> {
        let _ = pts;
        let mut read = 0u64;
        while read < index {
            if self.next_frame()?.is_none() {
                return Err(IoError::Seek {
                    what: self.info().description.clone(),
                    frame: index,
                    reason: format!("the source ends after {read} frames"),
                });
            }
            read += 1;
        }
        Ok(())
    }
}

/// What a sink wants the tone-mapping stage to produce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputFormat {
    /// Encoded RGB, 8 bits per channel.
    Rgb8(Encoding),
    /// Encoded RGB, 16 bits per channel (SDR, PQ or HLG).
    Rgb16(OutputEncoding),
    /// Linear BT.709 RGB relative to the display peak (after gamut mapping).
    DisplayLinear,
    /// Encoded Y'CbCr planes (BT.709 matrix, limited range) of `bits` bits,
    /// with the given chroma subsampling.
    Yuv {
        bits: u32,
        chroma: Chroma,
        encoding: OutputEncoding,
    },
}

/// The pixels of a tone-mapped frame.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputPixels {
    Rgb8(Vec<[u8; 3]>),
    Rgb16(Vec<[u16; 3]>),
    Linear(Vec<[f32; 3]>),
    Yuv(YuvPlanes),
    /// 8-bit Y'CbCr, as the fused passes write it for an 8-bit sink.
    Yuv8(YuvPlanes8),
}

/// A tone-mapped frame on its way to the sink.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputFrame {
    pub index: u64,
    /// The input frame's timestamp, unchanged.
    pub pts: Timestamp,
    pub width: usize,
    pub height: usize,
    pub pixels: OutputPixels,
}

/// What a sink wrote.
#[derive(Clone, Debug, Default)]
pub struct SinkSummary {
    /// Where the output is: the final path, or the partial one after `abort`.
    pub path: std::path::PathBuf,
    pub frames: u64,
}

/// A destination for tone-mapped frames, in presentation order.
pub trait FrameSink: Send {
    /// The pixel form this sink takes.
    fn format(&self) -> OutputFormat;
    fn write(&mut self, frame: OutputFrame) -> Result<(), IoError>;
    /// [`FrameSink::write`], handing the frame's pixels back once the sink
    /// is done with them, so that the pipeline can map a later frame into
    /// the same buffers instead of allocating and page-faulting new ones
    /// (`pipeline::recycle`). `None`: the sink kept them or dropped them
    /// (the default).
    fn write_returning(&mut self, frame: OutputFrame) -> Result<Option<OutputPixels>, IoError> {
        self.write(frame).map(|()| None)
    }
    /// Completes the output and moves it to its final path.
    fn finish(self: Box<Self>) -> Result<SinkSummary, IoError>;
    /// Completes what was written (playable, trailer written) and keeps it
    /// under a name that says it is partial; never at the final path.
    fn abort(self: Box<Self>) -> Result<SinkSummary, IoError>;
}

use std::path::Path;

/// Reads an HDR still by extension: `.exr` (OpenEXR) or `.hdr`/`.pic` (Radiance).
pub fn read_still(path: &Path) -> Result<exr::HdrImage, IoError> {
    read_still_with(path, &exr::ExrSelect::default())
}

/// [`read_still`], reading the part and view `select` asks for from an
/// OpenEXR file (asking for one from a Radiance file is an error).
pub fn read_still_with(path: &Path, select: &exr::ExrSelect) -> Result<exr::HdrImage, IoError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "exr" => exr::read_exr_with(path, select),
        "hdr" | "pic" | "rgbe" if !select.is_automatic() => Err(IoError::Select {
            path: path.to_path_buf(),
            field: if select.part.is_some() {
                "part"
            } else {
                "view"
            },
            reason: "a Radiance file has one image: part and view are for OpenEXR".into(),
        }),
        "hdr" | "pic" | "rgbe" => hdr::read_hdr(path),
        _ => Err(IoError::Unsupported {
            path: path.to_path_buf(),
            what: "file type",
            found: if ext.is_empty() {
                "(no extension)".into()
            } else {
                format!(".{ext}")
            },
            supported: ".exr (OpenEXR), .hdr (Radiance RGBE)",
        }),
    }
}
