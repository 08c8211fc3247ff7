//! Packing files: CSV with header `x,y,z,r` and an optional `material` column, metres,
//! written with 17 significant digits so every code reads the same numbers.

use crate::compile::scene::SceneError;
use crate::V3;
use std::io::Write;
use std::path::Path;

/// One row of a packing file.
#[derive(Clone, Debug, PartialEq)]
pub struct PackingRow {
    /// Centre, m.
    pub pos: V3,
    /// Radius, m.
    pub r: f64,
    /// Material name, when the file has the column.
    pub material: Option<String>,
    /// Line of the file the row came from (0 when not read from a file).
    pub line: u64,
}

/// Read and check a packing file.
pub fn read(path: &Path) -> Result<Vec<PackingRow>, SceneError> {
    let text = std::fs::read(path).map_err(|e| SceneError::Packing {
        path: path.display().to_string(),
        msg: format!("cannot read: {e}"),
    })?;
    parse(&text).map_err(|msg| SceneError::Packing {
        path: path.display().to_string(),
        msg,
    })
}

/// Parse packing CSV bytes; the error names the line and the column.
pub fn parse(bytes: &[u8]) -> Result<Vec<PackingRow>, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let headers = rdr
        .headers()
        .map_err(|e| format!("cannot read the header: {e}"))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (Some(ix), Some(iy), Some(iz), Some(ir)) = (col("x"), col("y"), col("z"), col("r")) else {
        return Err(format!(
            "header must name the columns x,y,z,r (optional material); found `{}`",
            headers.iter().collect::<Vec<_>>().join(",")
        ));
    };
    let im = col("material");
    let mut rows = Vec::new();
    let mut lines = LineCounter::new(bytes);
    for rec in rdr.records() {
        let rec = rec.map_err(|e| match e.position() {
            Some(p) => format!("line {}: {e}", lines.line_at(p.byte())),
            None => e.to_string(),
        })?;
        let line = rec.position().map(|p| lines.line_at(p.byte())).unwrap_or(0);
        let num = |idx: usize, name: &str| -> Result<f64, String> {
            let s = rec
                .get(idx)
                .ok_or_else(|| format!("line {line}: missing column {name}"))?;
            let v: f64 = s
                .parse()
                .map_err(|_| format!("line {line}: column {name} = `{s}` is not a number"))?;
            if !v.is_finite() {
                return Err(format!("line {line}: column {name} = {s} is not finite"));
            }
            Ok(v)
        };
        let pos = V3::new(num(ix, "x")?, num(iy, "y")?, num(iz, "z")?);
        let r = num(ir, "r")?;
        if !(r > 0.0 && r <= 1.0) {
            return Err(format!("line {line}: column r = {r} must be in (0, 1] m"));
        }
        let material = im
            .and_then(|i| rec.get(i))
            .map(str::to_string)
            .filter(|s| !s.is_empty());
        rows.push(PackingRow { pos, r, material, line });
    }
    if rows.is_empty() {
        return Err("no particle rows after the header".into());
    }
    Ok(rows)
}

/// Line numbers from byte offsets (the csv crate's own line count is off after blank
/// lines and with CRLF endings). Offsets must be asked for in increasing order; the
/// count runs on from the last one, so a whole file costs O(size).
struct LineCounter<'a> {
    bytes: &'a [u8],
    offset: usize,
    line: u64,
}

impl<'a> LineCounter<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        LineCounter {
            bytes,
            offset: 0,
            line: 1,
        }
    }
    /// 1-based line of the first non-newline byte at or after `offset`.
    fn line_at(&mut self, offset: u64) -> u64 {
        let b = self.bytes;
        let mut o = (offset as usize).min(b.len());
        while o < b.len() && (b[o] == b'\n' || b[o] == b'\r') {
            o += 1;
        }
        if o >= self.offset {
            self.line += b[self.offset..o].iter().filter(|&&c| c == b'\n').count() as u64;
            self.offset = o;
        }
        self.line
    }
}

/// Write a packing file (17 significant digits).
pub fn write(path: &Path, rows: &[PackingRow]) -> std::io::Result<()> {
    let with_mat = rows.iter().any(|r| r.material.is_some());
    let mut f = crate::atomic::AtomicFile::create(path)?;
    writeln!(f, "x,y,z,r{}", if with_mat { ",material" } else { "" })?;
    for r in rows {
        write!(f, "{:.16e},{:.16e},{:.16e},{:.16e}", r.pos.x, r.pos.y, r.pos.z, r.r)?;
        if with_mat {
            write!(f, ",{}", r.material.as_deref().unwrap_or(""))?;
        }
        writeln!(f)?;
    }
    f.commit()
}

/// The particles as packing rows, in id order (the order they were created in), so the
/// file does not depend on the solver's internal cell ordering.
pub fn rows_of(p: &crate::solver::world::Particles) -> Vec<PackingRow> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    order
        .into_iter()
        .map(|i| PackingRow {
            pos: p.pos[i],
            r: p.radius[i],
            material: None,
            line: 0,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let rows = vec![
            PackingRow {
                pos: V3::new(0.1, -1.0 / 3.0, 2e-3 * std::f64::consts::PI),
                r: 0.41e-3 / 7.0,
                material: Some("sand".into()),
                line: 0,
            },
            PackingRow {
                pos: V3::new(1e-300, 5.0, -0.0),
                r: 1.1e-4,
                material: None,
                line: 0,
            },
        ];
        let dir = crate::testdir::tempdir().unwrap();
        let p = dir.path().join("p.csv");
        write(&p, &rows).unwrap();
        let back = read(&p).unwrap();
        assert_eq!(back[0].pos, rows[0].pos);
        assert_eq!(back[0].r, rows[0].r);
        assert_eq!(back[1].pos, rows[1].pos);
        assert_eq!(back[1].material, None);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse(b"x,y,z,r\n0,0,0,1e-3\n0,zero,0,1e-3\n").unwrap_err();
        assert!(e.contains("line 3") && e.contains("column y"), "{e}");
        // Comment lines count: the bad value is on line 4 of the file.
        let e = parse(b"x,y,z,r\n# a comment\n0,0,0,1e-3\n0,zero,0,1e-3\n").unwrap_err();
        assert!(e.contains("line 4"), "{e}");
        let e = parse(b"x,y,z,r\n0,0,0,1e-3\n\n\n0,zero,0,1e-3\n").unwrap_err();
        assert!(e.contains("line 5"), "{e}");
        let e = parse(b"x,y,z,r\r\n0,0,0,1e-3\r\n0,zero,0,1e-3\r\n").unwrap_err();
        assert!(e.contains("line 3"), "{e}");
        let e = parse(b"a,b,c\n1,2,3\n").unwrap_err();
        assert!(e.contains("header"), "{e}");
        let e = parse(b"x,y,z,r\n0,0,0,-1\n").unwrap_err();
        assert!(e.contains("column r"), "{e}");
        assert!(parse(b"").is_err());
        assert!(parse(b"x,y,z,r\n").is_err());
    }
}
