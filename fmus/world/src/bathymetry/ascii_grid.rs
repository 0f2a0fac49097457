//! ESRI ASCII grids (.asc): a header of `key value` lines (ncols, nrows, xllcorner or
//! xllcenter, yllcorner or yllcenter, cellsize or dx and dy, optional NODATA_value), then
//! nrows x ncols values, rows top (north) to bottom, in any line breaking.
//!
//! Corner registration puts node centres half a cell in from the corner; centre registration
//! puts the lower-left node on the given point. NaN, infinities and NODATA_value are nodata.

use super::error::BathyError;
use super::grid::Grid;
use std::collections::HashMap;
use std::path::Path;

/// Reads an ESRI ASCII grid.
pub(crate) fn read(path: &Path) -> Result<(String, Grid), BathyError> {
    let text = std::fs::read_to_string(path).map_err(|source| BathyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let (header, body_start) = header(path, &text)?;
    let h = Header::from_keys(path, &header)?;
    Grid::check_size(path, h.ncols, h.nrows)?;
    let (nx, ny) = (h.ncols as usize, h.nrows as usize);
    let mut values = Vec::with_capacity(nx * ny);
    for (k, line) in text.lines().enumerate().skip(body_start) {
        for tok in line.split_whitespace() {
            let v: f64 = tok
                .parse()
                .map_err(|_| malformed(path, k + 1, format!("{tok:?} is not a number")))?;
            if values.len() == nx * ny {
                return Err(malformed(
                    path,
                    k + 1,
                    format!("more than ncols x nrows = {} values", nx * ny),
                ));
            }
            let nodata = !v.is_finite() || h.nodata == Some(v);
            values.push(if nodata { f64::NAN } else { v });
        }
    }
    if values.len() < nx * ny {
        let last = text.lines().count();
        return Err(malformed(
            path,
            last,
            format!(
                "{} values, ncols x nrows = {} expected (truncated?)",
                values.len(),
                nx * ny
            ),
        ));
    }
    let (x0, y_bottom) = if h.corner {
        (h.xll + h.dx / 2.0, h.yll + h.dy / 2.0)
    } else {
        (h.xll, h.yll)
    };
    let y0 = y_bottom + (ny - 1) as f64 * h.dy;
    let grid = Grid {
        nx,
        ny,
        x0,
        y0,
        dx: h.dx,
        dy: -h.dy,
        values,
    };
    let reg = if h.corner {
        "corner-registered"
    } else {
        "centre-registered"
    };
    Ok((format!("ESRI ASCII grid ({reg})"), grid))
}

fn malformed(path: &Path, line: usize, what: String) -> BathyError {
    BathyError::Malformed {
        path: path.to_path_buf(),
        line,
        what,
    }
}

/// The header's `key value` pairs (keys lower-cased, with their line numbers) and the index of
/// the first data line.
fn header(path: &Path, text: &str) -> Result<(Keys, usize), BathyError> {
    let mut keys = HashMap::new();
    for (k, line) in text.lines().enumerate() {
        let mut toks = line.split_whitespace();
        let Some(key) = toks.next() else { continue };
        if !key.starts_with(|c: char| c.is_ascii_alphabetic()) || key.parse::<f64>().is_ok() {
            return Ok((keys, k));
        }
        let value = toks
            .next()
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| {
                malformed(path, k + 1, format!("header key {key:?} without a number"))
            })?;
        if keys
            .insert(key.to_ascii_lowercase(), (value, k + 1))
            .is_some()
        {
            return Err(malformed(
                path,
                k + 1,
                format!("header key {key:?} given twice"),
            ));
        }
    }
    Ok((keys, text.lines().count()))
}

/// Header keys (lower case) to (value, 1-based line).
type Keys = HashMap<String, (f64, usize)>;

/// The parsed header.
struct Header {
    ncols: u64,
    nrows: u64,
    xll: f64,
    yll: f64,
    corner: bool,
    dx: f64,
    dy: f64,
    nodata: Option<f64>,
}

impl Header {
    fn from_keys(path: &Path, keys: &Keys) -> Result<Self, BathyError> {
        let need = |k: &str| {
            keys.get(k)
                .copied()
                .ok_or_else(|| malformed(path, 1, format!("header has no {k}")))
        };
        let count = |k: &str| -> Result<u64, BathyError> {
            let (v, line) = need(k)?;
            (v >= 1.0 && v.fract() == 0.0 && v < 1e12)
                .then_some(v as u64)
                .ok_or_else(|| {
                    malformed(
                        path,
                        line,
                        format!("{k} {v} is not a positive whole number"),
                    )
                })
        };
        let either = |a: &str, b: &str| match (keys.get(a), keys.get(b)) {
            (Some(&(v, _)), None) => Ok((v, true)),
            (None, Some(&(v, _))) => Ok((v, false)),
            _ => Err(malformed(
                path,
                1,
                format!("header needs exactly one of {a} and {b}"),
            )),
        };
        let (xll, xc) = either("xllcorner", "xllcenter")?;
        let (yll, yc) = either("yllcorner", "yllcenter")?;
        if xc != yc {
            return Err(malformed(
                path,
                1,
                "x and y registration differ (corner vs center)".into(),
            ));
        }
        let (dx, dy) = match keys.get("cellsize") {
            Some(&(c, _)) => (c, c),
            None => match (keys.get("dx"), keys.get("dy")) {
                (Some(&(dx, _)), Some(&(dy, _))) => (dx, dy),
                _ => {
                    return Err(malformed(
                        path,
                        1,
                        "header has no cellsize (nor dx and dy)".into(),
                    ))
                }
            },
        };
        if !(dx > 0.0
            && dy > 0.0
            && dx.is_finite()
            && dy.is_finite()
            && xll.is_finite()
            && yll.is_finite())
        {
            return Err(malformed(
                path,
                1,
                format!(
                    "cell size {dx} x {dy} m and origin ({xll}, {yll}) must be finite, cells > 0"
                ),
            ));
        }
        let nodata = keys.get("nodata_value").map(|&(v, _)| v);
        Ok(Self {
            ncols: count("ncols")?,
            nrows: count("nrows")?,
            xll,
            yll,
            corner: xc,
            dx,
            dy,
            nodata,
        })
    }
}
