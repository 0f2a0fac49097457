//! The refusals of the bathymetry readers and the line sampler.

use std::path::PathBuf;

/// Why a map could not be read or a line could not be sampled. Every message names the file
/// and, where there is one, the line of text, the tag, or the point along the line.
#[derive(Debug, thiserror::Error)]
pub enum BathyError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The map file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file's extension names no format this module reads.
    #[error("{path}: unknown map format (extension {ext:?}); expected .tif/.tiff, .asc, or .xyz/.csv/.txt")]
    UnknownFormat {
        /// The map file.
        path: PathBuf,
        /// Its extension, as given.
        ext: String,
    },
    /// A text map (ESRI ASCII grid, XYZ) is malformed at a line.
    #[error("{path}, line {line}: {what}")]
    Malformed {
        /// The map file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        what: String,
    },
    /// A GeoTIFF the decoder cannot read (truncated, corrupt, unsupported compression).
    #[error("{path}: TIFF: {source}")]
    Tiff {
        /// The map file.
        path: PathBuf,
        /// The decoder's error.
        source: tiff::TiffError,
    },
    /// A GeoTIFF feature this reader refuses (names the tag or layout).
    #[error("{path}: unsupported GeoTIFF: {what}")]
    Unsupported {
        /// The map file.
        path: PathBuf,
        /// The tag, sample format or layout refused.
        what: String,
    },
    /// The grid is too large to hold.
    #[error("{path}: {cells} cells exceed the limit of {max} cells; crop the map around the line")]
    TooLarge {
        /// The map file.
        path: PathBuf,
        /// Cells the file declares.
        cells: u64,
        /// [`super::MAX_CELLS`].
        max: u64,
    },
    /// The grid has fewer than 2 x 2 nodes: nothing to interpolate between.
    #[error("{path}: a {nx} x {ny} grid: bilinear sampling needs at least 2 x 2 nodes")]
    TooSmall {
        /// The map file.
        path: PathBuf,
        /// Columns.
        nx: u64,
        /// Rows.
        ny: u64,
    },
    /// Soundings that span no area (fewer than three, or all on one line) or repeat a position.
    #[error("{path}: {what}")]
    Degenerate {
        /// The map file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The map holds no valid value at all.
    #[error("{path}: no valid depth in the map (every value is nodata or NaN)")]
    NoValidDepth {
        /// The map file.
        path: PathBuf,
    },
    /// `VerticalSense::Auto` met both signs.
    #[error("{path}: values span {min} to {max}, both signs: say whether they are depths (positive down) or elevations (positive up)")]
    MixedSense {
        /// The map file.
        path: PathBuf,
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
    },
    /// A line text that is not "X0,Y0:X1,Y1" with finite numbers.
    #[error("line {text:?}: {what} (expected \"X0,Y0:X1,Y1\" in projected metres)")]
    BadLine {
        /// The text given.
        text: String,
        /// What is wrong.
        what: String,
    },
    /// A vertical-sense text that is not depth, elevation or auto.
    #[error("vertical sense {0:?}: expected depth, elevation or auto")]
    BadSense(String),
    /// The sampling step is not in (0, line length].
    #[error("sampling step {step} m: must be > 0 and <= the line length {length} m")]
    BadStep {
        /// The step asked for, m.
        step: f64,
        /// The line's length, m.
        length: f64,
    },
    /// The step would give more samples than [`super::MAX_CELLS`].
    #[error("sampling step {step} m over {length} m: more than {max} samples")]
    TooManySamples {
        /// The step asked for, m.
        step: f64,
        /// The line's length, m.
        length: f64,
        /// The most samples taken.
        max: u64,
    },
    /// The line leaves the map's data extent.
    #[error("{path}: the line's {which} ({x}, {y}) is outside the map's {extent}")]
    OutsideExtent {
        /// The map file.
        path: PathBuf,
        /// "start", "end", or "point 123.4 m along the line".
        which: String,
        /// Map x of the point, m.
        x: f64,
        /// Map y of the point, m.
        y: f64,
        /// The extent, in words.
        extent: String,
    },
    /// A sample needs a nodata cell.
    #[error("{path}: the line crosses nodata {distance} m along it, at ({x}, {y}): a surrounding grid node has no value")]
    NoData {
        /// The map file.
        path: PathBuf,
        /// Distance along the line, m.
        distance: f64,
        /// Map x, m.
        x: f64,
        /// Map y, m.
        y: f64,
    },
    /// The line crosses a hole in scattered soundings.
    #[error("{path}: the line crosses a hole in the soundings {distance} m along it, at ({x}, {y}): a triangle edge of {edge} m exceeds {limit} m (3x the median nearest-neighbour spacing)")]
    Hole {
        /// The map file.
        path: PathBuf,
        /// Distance along the line, m.
        distance: f64,
        /// Map x, m.
        x: f64,
        /// Map y, m.
        y: f64,
        /// The longest edge of the triangle crossed, m.
        edge: f64,
        /// The longest edge allowed, m.
        limit: f64,
    },
}
