//! Fibers read from a list of end points (a CT scan, another generator): CSV with a header
//! naming the columns `x1,y1,z1,x2,y2,z2` (mm, any order, other columns ignored), one fiber
//! per line; blank lines and lines starting with `#` are skipped.
//!
//! ```text
//! # fibers of specimen B3, CT scan 2024-05 (mm)
//! x1,y1,z1,x2,y2,z2
//! 10.0,20.0,30.0,40.0,50.0,35.0
//! ```

use nalgebra::Point3;
use rand::RngCore;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::distribution::{FiberDistribution, FiberRequest, segment_inside, trim_to_specimen};
use super::{Fiber, FiberError, InsidePolicy};

/// The CSV columns, in the order of a fiber's (a, b).
const COLUMNS: [&str; 6] = ["x1", "y1", "z1", "x2", "y2", "z2"];

/// A fiber list file as a [`FiberDistribution`]: the fibers are those of the file (the count
/// and L_f of the request are not used). Policy reject: a listed fiber that leaves the
/// specimen is an error ([`FiberError::ListOutside`], a measured fiber cannot be redrawn);
/// policy trim: it is cut at the surface about its midpoint (the midpoint must be inside).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FiberList {
    /// The CSV file.
    pub path: PathBuf,
}

impl FiberDistribution for FiberList {
    fn name(&self) -> String {
        format!("fiber list {}", self.path.display())
    }

    fn generate(
        &self,
        request: &FiberRequest<'_>,
        _rng: &mut dyn RngCore,
    ) -> Result<Vec<Fiber>, FiberError> {
        let specimen = request.specimen;
        let outside = |line| FiberError::ListOutside {
            path: self.path.clone(),
            line,
            specimen: specimen.name(),
        };
        let mut fibers = Vec::new();
        for (line, f) in read_numbered(&self.path)? {
            match request.inside {
                InsidePolicy::Reject => {
                    if !segment_inside(specimen, &f.a, &f.b) {
                        return Err(outside(line));
                    }
                    fibers.push(f);
                }
                InsidePolicy::Trim => {
                    let trimmed = trim_to_specimen(specimen, &f.midpoint(), &f.direction, f.length)
                        .ok_or_else(|| outside(line))?;
                    fibers.push(trimmed);
                }
            }
        }
        Ok(fibers)
    }
}

/// Read a fiber list (format in the module docs). Errors name the file, the 1-based line, the
/// column and the bad text: unreadable file, missing or incomplete header, wrong number of
/// fields, a field that is not a finite number, coinciding ends, no fiber at all.
pub fn read_fiber_list(path: &Path) -> Result<Vec<Fiber>, FiberError> {
    Ok(read_numbered(path)?.into_iter().map(|(_, f)| f).collect())
}

/// Write `fibers` as a fiber list CSV (header `x1,y1,z1,x2,y2,z2`, shortest round-trip
/// formatting, so [`read_fiber_list`] gives back the same bits).
pub fn write_fiber_list(path: &Path, fibers: &[Fiber]) -> Result<(), FiberError> {
    let io = |source| FiberError::ListIo {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{}", COLUMNS.join(",")).map_err(io)?;
    for f in fibers {
        writeln!(
            w,
            "{:?},{:?},{:?},{:?},{:?},{:?}",
            f.a.x, f.a.y, f.a.z, f.b.x, f.b.y, f.b.z
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

fn read_numbered(path: &Path) -> Result<Vec<(usize, Fiber)>, FiberError> {
    let text = std::fs::read_to_string(path).map_err(|source| FiberError::ListIo {
        path: path.to_path_buf(),
        source,
    })?;
    parse(path, &text)
}

fn parse(path: &Path, text: &str) -> Result<Vec<(usize, Fiber)>, FiberError> {
    let err = |line: usize, field: &str, value: &str, fix: &str| FiberError::ListParse {
        path: path.to_path_buf(),
        line,
        field: field.into(),
        value: value.into(),
        fix: fix.into(),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(err(
            1,
            "header",
            "",
            "the file is empty: write the header x1,y1,z1,x2,y2,z2 and one fiber per line (mm)",
        ));
    };
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let mut column = [0usize; 6];
    for (k, name) in COLUMNS.iter().enumerate() {
        column[k] = names.iter().position(|n| n == name).ok_or_else(|| {
            err(
                header_line,
                "header",
                header,
                &format!("the header has no column `{name}`: it must name x1,y1,z1,x2,y2,z2"),
            )
        })?;
    }
    let mut fibers = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(err(
                line,
                "line",
                row,
                &format!(
                    "expected {} comma-separated fields as in the header, found {}",
                    names.len(),
                    fields.len()
                ),
            ));
        }
        let mut x = [0.0f64; 6];
        for (k, name) in COLUMNS.iter().enumerate() {
            let s = fields[column[k]];
            x[k] = match s.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => return Err(err(line, name, s, "expected a finite number (mm)")),
            };
        }
        let f = Fiber::new(Point3::new(x[0], x[1], x[2]), Point3::new(x[3], x[4], x[5]))
            .ok_or_else(|| {
                err(
                    line,
                    "line",
                    row,
                    "the two ends coincide: zero-length fiber",
                )
            })?;
        fibers.push((line, f));
    }
    if fibers.is_empty() {
        return Err(err(
            header_line,
            "line",
            "",
            "no fiber after the header: list at least one fiber, or remove the fibers section",
        ));
    }
    Ok(fibers)
}
