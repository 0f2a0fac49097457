//! Single-band GeoTIFF grids (f32, f64, i16, i32 samples; stripped or tiled), read with the
//! pure-Rust `tiff` crate.
//!
//! Georeferencing: ModelPixelScale (tag 33550) + one ModelTiepoint (33922), or a
//! ModelTransformation (34264) without rotation or shear. Raster type (GTRasterTypeGeoKey in
//! the GeoKeyDirectory, 34735): PixelIsArea (the default) maps raster (0, 0) to the outer
//! corner of the first cell, so node values sit at cell centres half a cell in; PixelIsPoint
//! maps raster (0, 0) to the first node itself. Geographic (degree) models are refused: the
//! sampler works in projected metres. GDAL_NODATA (42113, ASCII) and NaN are nodata.

use super::error::BathyError;
use super::grid::{Grid, MAX_CELLS};
use std::fs::File;
use std::io::BufReader;
use std::path::Path;
use tiff::decoder::{ifd::Value, Decoder, DecodingResult, Limits};
use tiff::tags::Tag;
use tiff::ColorType;

/// GTModelTypeGeoKey, GTRasterTypeGeoKey, ProjLinearUnitsGeoKey.
const MODEL_TYPE_KEY: u16 = 1024;
const RASTER_TYPE_KEY: u16 = 1025;
const LINEAR_UNITS_KEY: u16 = 3076;
/// ModelTypeGeographic; RasterPixelIsPoint; Linear_Meter.
const MODEL_GEOGRAPHIC: u16 = 2;
const PIXEL_IS_POINT: u16 = 2;
const LINEAR_METRE: u16 = 9001;

type Dec = Decoder<BufReader<File>>;

/// Reads a single-band GeoTIFF grid.
pub(crate) fn read(path: &Path) -> Result<(String, Grid), BathyError> {
    let file = File::open(path).map_err(|source| BathyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let tiff_err = |source| BathyError::Tiff {
        path: path.to_path_buf(),
        source,
    };
    let mut limits = Limits::default();
    limits.decoding_buffer_size = (MAX_CELLS as usize) * 8 + 1024;
    let mut dec = Decoder::new(BufReader::new(file))
        .map_err(tiff_err)?
        .with_limits(limits);
    let (w, h) = dec.dimensions().map_err(tiff_err)?;
    Grid::check_size(path, u64::from(w), u64::from(h))?;
    check_band(path, &mut dec)?;
    let point = pixel_is_point(path, &mut dec)?;
    let (x0, y0, dx, dy) = georef(path, &mut dec, point)?;
    let nodata = gdal_nodata(path, &mut dec)?;
    let tiled = matches!(dec.get_chunk_type(), tiff::decoder::ChunkType::Tile);
    let (kind, values) = samples(path, dec.read_image().map_err(tiff_err)?, nodata)?;
    let (nx, ny) = (w as usize, h as usize);
    if values.len() != nx * ny {
        let what = format!("{} samples for a {nx} x {ny} image", values.len());
        return Err(BathyError::Unsupported {
            path: path.to_path_buf(),
            what,
        });
    }
    let reg = if point {
        "PixelIsPoint: nodes on the tie point"
    } else {
        "PixelIsArea: nodes at cell centres"
    };
    let layout = if tiled { "tiled" } else { "stripped" };
    let format = format!("GeoTIFF {kind} {layout} ({reg})");
    Ok((
        format,
        Grid {
            nx,
            ny,
            x0,
            y0,
            dx,
            dy,
            values,
        },
    ))
}

fn unsupported(path: &Path, what: impl Into<String>) -> BathyError {
    BathyError::Unsupported {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

/// Refuses anything but one gray band.
fn check_band(path: &Path, dec: &mut Dec) -> Result<(), BathyError> {
    match dec.colortype() {
        Ok(ColorType::Gray(_)) => Ok(()),
        Ok(ColorType::Multiband { num_samples, .. }) => Err(unsupported(
            path,
            format!(
                "{num_samples} bands (SamplesPerPixel); one band of depths or elevations is read"
            ),
        )),
        Ok(other) => Err(unsupported(
            path,
            format!("colour type {other:?}; one band of depths or elevations is read"),
        )),
        Err(source) => Err(BathyError::Tiff {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// A tag's value, None if absent; a decoding error is the file's.
fn tag(path: &Path, dec: &mut Dec, tag: Tag) -> Result<Option<Value>, BathyError> {
    dec.find_tag(tag).map_err(|source| BathyError::Tiff {
        path: path.to_path_buf(),
        source,
    })
}

fn f64s(path: &Path, dec: &mut Dec, t: Tag, name: &str) -> Result<Option<Vec<f64>>, BathyError> {
    match tag(path, dec, t)? {
        None => Ok(None),
        Some(v) => v.into_f64_vec().map(Some).map_err(|_| {
            unsupported(
                path,
                format!("{name} ({}) is not a list of doubles", t.to_u16()),
            )
        }),
    }
}

/// Whether the raster is PixelIsPoint, from the GeoKeyDirectory; refuses degree or non-metre
/// models.
fn pixel_is_point(path: &Path, dec: &mut Dec) -> Result<bool, BathyError> {
    let Some(dir) = tag(path, dec, Tag::GeoKeyDirectoryTag)? else {
        return Ok(false);
    };
    let keys = dir
        .into_u16_vec()
        .map_err(|_| unsupported(path, "GeoKeyDirectory (34735) is not SHORTs"))?;
    let n = keys.get(3).copied().unwrap_or(0) as usize;
    let mut point = false;
    for entry in keys.get(4..).unwrap_or(&[]).chunks_exact(4).take(n) {
        // [key, location, count, value]; location 0 means the value is inline.
        let (key, location, value) = (entry[0], entry[1], entry[3]);
        match (key, location) {
            (MODEL_TYPE_KEY, 0) if value == MODEL_GEOGRAPHIC => {
                return Err(unsupported(path, "geographic model (GTModelTypeGeoKey = 2, degrees); reproject to a projected CRS in metres"))
            }
            (RASTER_TYPE_KEY, 0) => point = value == PIXEL_IS_POINT,
            (LINEAR_UNITS_KEY, 0) if value != LINEAR_METRE => {
                return Err(unsupported(path, format!("ProjLinearUnitsGeoKey = {value}, not metres (9001)")))
            }
            _ => {}
        }
    }
    Ok(point)
}

/// The centre of node (0, 0) and the signed node spacing (x0, y0, dx, dy), map metres.
fn georef(path: &Path, dec: &mut Dec, point: bool) -> Result<(f64, f64, f64, f64), BathyError> {
    // Raster coordinates of node (0, 0).
    let off = if point { 0.0 } else { 0.5 };
    let scale = f64s(path, dec, Tag::ModelPixelScaleTag, "ModelPixelScale")?;
    let tie = f64s(path, dec, Tag::ModelTiepointTag, "ModelTiepoint")?;
    let matrix = f64s(
        path,
        dec,
        Tag::ModelTransformationTag,
        "ModelTransformation",
    )?;
    let (x0, y0, dx, dy) = match (scale, tie, matrix) {
        (Some(s), Some(t), None) if s.len() >= 2 && t.len() == 6 => {
            // Raster (I, J) is at map (X, Y); y goes down the rows.
            let (i, j, x, y) = (t[0], t[1], t[3], t[4]);
            (x + (off - i) * s[0], y - (off - j) * s[1], s[0], -s[1])
        }
        (Some(_), Some(t), None) if t.len() > 6 => {
            return Err(unsupported(path, format!("{} tie points (ModelTiepoint, 33922); one is read", t.len() / 6)))
        }
        (_, _, Some(m)) if m.len() == 16 => {
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err(unsupported(path, "ModelTransformation (34264) rotates or shears the raster; resample it north-up"));
            }
            (m[0] * off + m[3], m[5] * off + m[7], m[0], m[5])
        }
        (None, None, None) => return Err(unsupported(path, "no georeferencing: needs ModelPixelScale (33550) + ModelTiepoint (33922) or ModelTransformation (34264)")),
        _ => return Err(unsupported(path, "malformed georeferencing tags (33550/33922/34264)")),
    };
    let ok = [x0, y0, dx, dy].iter().all(|v| v.is_finite()) && dx != 0.0 && dy != 0.0;
    if !ok {
        return Err(unsupported(
            path,
            format!("georeferencing gives origin ({x0}, {y0}) and cell {dx} x {dy}"),
        ));
    }
    Ok((x0, y0, dx, dy))
}

/// GDAL_NODATA (42113), an ASCII number.
fn gdal_nodata(path: &Path, dec: &mut Dec) -> Result<Option<f64>, BathyError> {
    let Some(v) = tag(path, dec, Tag::GdalNodata)? else {
        return Ok(None);
    };
    let text = v
        .into_string()
        .map_err(|_| unsupported(path, "GDAL_NODATA (42113) is not ASCII"))?;
    let text = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
    text.parse::<f64>().map(Some).map_err(|_| {
        unsupported(
            path,
            format!("GDAL_NODATA (42113) {text:?} is not a number"),
        )
    })
}

/// Samples as f64, NaN for nodata; the sample type's name.
fn samples(
    path: &Path,
    image: DecodingResult,
    nodata: Option<f64>,
) -> Result<(&'static str, Vec<f64>), BathyError> {
    // Nodata is compared in the file's own type (f32 -9999.0 against f32 samples).
    fn conv<T: Copy + PartialEq>(v: Vec<T>, nodata: Option<T>, f: impl Fn(T) -> f64) -> Vec<f64> {
        v.into_iter()
            .map(|s| if Some(s) == nodata { f64::NAN } else { f(s) })
            .map(|z| if z.is_finite() { z } else { f64::NAN })
            .collect()
    }
    let int = |nd: Option<f64>| nd.filter(|n| n.fract() == 0.0);
    Ok(match image {
        DecodingResult::F32(v) => ("f32", conv(v, nodata.map(|n| n as f32), f64::from)),
        DecodingResult::F64(v) => ("f64", conv(v, nodata, |s| s)),
        DecodingResult::I16(v) => ("i16", conv(v, int(nodata).map(|n| n as i16), f64::from)),
        DecodingResult::I32(v) => ("i32", conv(v, int(nodata).map(|n| n as i32), f64::from)),
        other => {
            let kind = match other {
                DecodingResult::U8(_) => "u8",
                DecodingResult::U16(_) => "u16",
                DecodingResult::U32(_) => "u32",
                DecodingResult::U64(_) => "u64",
                DecodingResult::I8(_) => "i8",
                DecodingResult::I64(_) => "i64",
                DecodingResult::F16(_) => "f16",
                _ => "other",
            };
            return Err(unsupported(
                path,
                format!("sample format {kind}; f32, f64, i16 and i32 are read"),
            ));
        }
    })
}
