//! Snapshots for ParaView: VTK XML files (ASCII, full precision) plus `.pvd`
//! collections that index them by simulated time.
//!
//! Layout under the output directory `dir`:
//!
//! ```text
//! dir/particles.pvd                  collection of every particle snapshot so far
//! dir/contacts.pvd                   collection of every contact snapshot so far
//! dir/vtk/particles_NNNNNN.vtu       UnstructuredGrid, one VTK_VERTEX per particle
//! dir/vtk/contacts_NNNNNN.vtp        PolyData, one line per particle-particle contact
//! ```
//!
//! `NNNNNN` is the step number, zero-padded to six digits (more digits past 999999).
//! Open `particles.pvd` (and `contacts.pvd`) in ParaView; apply a Glyph filter with
//! sphere glyphs scaled by `radius` (scale factor 2: the glyph source has diameter 1)
//! to see the grains, and a Tube filter scaled by `normal_force` to see force chains.
//!
//! Every file is written to a temporary name in the same directory and renamed into
//! place, so a killed run leaves complete snapshots and a valid collection listing
//! each of them. Numbers are written with `{:e}`, which round-trips f64 exactly.
//! Units are SI: m, m/s, N, s.

use crate::solver::engine::Engine;
use crate::V3;
use std::fmt::Display;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// VTK cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Writes VTK snapshots of an engine and keeps the `.pvd` collections up to date.
#[derive(Debug)]
pub struct VtkWriter {
    /// The output directory; snapshots go to `dir/vtk/`, collections to `dir/`.
    dir: PathBuf,
    /// One entry per snapshot, in the order written: (simulated time in s, the
    /// zero-padded step label `NNNNNN` of its file names).
    entries: Vec<(f64, String)>,
}

impl VtkWriter {
    /// A writer for the output directory `dir`; creates `dir/vtk/` (and `dir`) if
    /// needed. Starts with an empty collection: the first snapshot rewrites any
    /// `particles.pvd` / `contacts.pvd` already in `dir`.
    pub fn new(dir: &Path) -> io::Result<Self> {
        fs::create_dir_all(dir.join("vtk"))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
    }

    /// A writer that continues the collections of `entries` (a resumed run).
    pub fn resume(dir: &Path, entries: Vec<(f64, String)>) -> io::Result<Self> {
        fs::create_dir_all(dir.join("vtk"))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            entries,
        })
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The snapshots written so far: (simulated time in s, step label `NNNNNN`).
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Write `vtk/particles_NNNNNN.vtu` and `vtk/contacts_NNNNNN.vtp` for the engine's
    /// current state (`NNNNNN` = `world().step`), then rewrite `particles.pvd` and
    /// `contacts.pvd` listing every snapshot so far at `timestep` = simulated time (s).
    /// A second snapshot at the same step replaces the first.
    ///
    /// Particle arrays (PointData, in the engine's array order):
    /// - `radius`: radius, m;
    /// - `velocity`: velocity, m/s (leapfrog: half a step behind the positions);
    /// - `force`: net force of the last step including gravity, N;
    /// - `material`: index into the material table (Int32);
    /// - `id`: the particle's stable id, its index in the scene's input order (Int32).
    ///
    /// Contact arrays (CellData, one line from centre A to centre B per touching
    /// particle-particle contact of [`Engine::contacts`]; wall contacts are left out):
    /// - `normal_force`: magnitude of the normal component of the force on A, N,
    ///   compression positive (`-force . normal`, normal from A to B);
    /// - `force`: force on A, N (3 components);
    /// - `id_a`, `id_b`: stable ids of the two particles (Int32).
    ///
    /// Contact forces are those of the last force computation: call this after
    /// [`Engine::compute_forces`] (as [`Engine::contacts`] requires; after a fused
    /// [`Engine::step`] only the slots of shared particles are written, and
    /// `contacts` panics with a message saying so).
    pub fn snapshot(&mut self, e: &dyn Engine) -> io::Result<()> {
        let w = e.world();
        let label = format!("{:06}", w.step);
        let vtk = self.dir.join("vtk");
        write_atomic(&vtk.join(format!("particles_{label}.vtu")), |out| {
            write_particles(out, e)
        })?;
        write_atomic(&vtk.join(format!("contacts_{label}.vtp")), |out| write_contacts(out, e))?;
        self.entries.retain(|(_, l)| *l != label);
        self.entries.push((w.time, label));
        write_atomic(&self.dir.join("particles.pvd"), |out| {
            write_collection(out, &self.entries, "particles", "vtu")
        })?;
        write_atomic(&self.dir.join("contacts.pvd"), |out| {
            write_collection(out, &self.entries, "contacts", "vtp")
        })
    }
}

/// Write `path` through `body` into a temporary file next to it, then rename it into
/// place: readers and a killed process only ever see a complete file. (Renaming
/// needs no fsync to be atomic with respect to the process being killed.)
fn write_atomic(path: &Path, body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "VTK output path has no file name"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut out = BufWriter::new(File::create(&tmp)?);
        body(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// An Int32 value, or an error naming the array when it does not fit.
fn int32(v: u32, what: &str) -> io::Result<i32> {
    i32::try_from(v).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{what} {v} does not fit a VTK Int32 array"),
        )
    })
}

/// One `<DataArray>` of scalars, `per_line` values per text line.
fn scalar_array<T: Display>(
    out: &mut impl Write,
    ty: &str,
    name: &str,
    values: impl IntoIterator<Item = T>,
    per_line: usize,
) -> io::Result<()> {
    writeln!(out, "<DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">")?;
    let mut k = 0;
    for v in values {
        if k > 0 {
            out.write_all(if k % per_line == 0 { b"\n" } else { b" " })?;
        }
        write!(out, "{v}")?;
        k += 1;
    }
    if k > 0 {
        out.write_all(b"\n")?;
    }
    writeln!(out, "</DataArray>")
}

/// One Float64 `<DataArray>` in full precision.
fn f64_array<'a>(out: &mut impl Write, name: &str, values: impl IntoIterator<Item = &'a f64>) -> io::Result<()> {
    scalar_array(out, "Float64", name, values.into_iter().map(|v| Exp(*v)), 6)
}

/// One Float64 `<DataArray>` of 3-vectors in full precision, one vector per line.
fn v3_array<'a>(out: &mut impl Write, name: &str, values: impl IntoIterator<Item = &'a V3>) -> io::Result<()> {
    if name.is_empty() {
        writeln!(
            out,
            "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
        )?;
    } else {
        writeln!(
            out,
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
        )?;
    }
    for v in values {
        writeln!(out, "{:e} {:e} {:e}", v.x, v.y, v.z)?;
    }
    writeln!(out, "</DataArray>")
}

/// f64 shown with `{:e}` (exact round trip).
struct Exp(f64);

impl Display for Exp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:e}", self.0)
    }
}

/// `<FieldData>` with the simulated time (s) and step, which ParaView shows for a file
/// opened on its own.
fn field_data(out: &mut impl Write, e: &dyn Engine) -> io::Result<()> {
    let w = e.world();
    writeln!(out, "<FieldData>")?;
    writeln!(
        out,
        "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">\n{:e}\n</DataArray>",
        w.time
    )?;
    writeln!(
        out,
        "<DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">\n{}\n</DataArray>",
        w.step
    )?;
    writeln!(out, "</FieldData>")
}

fn header(out: &mut impl Write, ty: &str) -> io::Result<()> {
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"{ty}\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )
}

/// The particles as an UnstructuredGrid of vertices.
fn write_particles(out: &mut impl Write, e: &dyn Engine) -> io::Result<()> {
    let p = &e.world().particles;
    let n = p.len();
    let ids =
        p.id.iter()
            .map(|&i| int32(i, "particle id"))
            .collect::<io::Result<Vec<_>>>()?;
    header(out, "UnstructuredGrid")?;
    writeln!(out, "<UnstructuredGrid>")?;
    field_data(out, e)?;
    writeln!(out, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">")?;
    writeln!(out, "<PointData Scalars=\"radius\" Vectors=\"velocity\">")?;
    f64_array(out, "radius", &p.radius)?;
    v3_array(out, "velocity", &p.vel)?;
    v3_array(out, "force", &p.force)?;
    scalar_array(out, "Int32", "material", p.material.iter().map(|&m| i32::from(m)), 20)?;
    scalar_array(out, "Int32", "id", ids, 20)?;
    writeln!(out, "</PointData>")?;
    writeln!(out, "<Points>")?;
    v3_array(out, "", &p.pos)?;
    writeln!(out, "</Points>")?;
    writeln!(out, "<Cells>")?;
    scalar_array(out, "Int64", "connectivity", 0..n, 20)?;
    scalar_array(out, "Int64", "offsets", 1..=n, 20)?;
    scalar_array(out, "UInt8", "types", std::iter::repeat_n(VTK_VERTEX, n), 40)?;
    writeln!(out, "</Cells>")?;
    writeln!(out, "</Piece>")?;
    writeln!(out, "</UnstructuredGrid>")?;
    writeln!(out, "</VTKFile>")
}

/// The particle-particle contacts as PolyData lines between the centres. The points
/// are every particle centre (in array order), so a line is the pair of indices.
fn write_contacts(out: &mut impl Write, e: &dyn Engine) -> io::Result<()> {
    let p = &e.world().particles;
    let contacts: Vec<_> = e.contacts().into_iter().filter_map(|c| c.b.map(|b| (c, b))).collect();
    let pid = |i: u32| int32(p.id[i as usize], "particle id");
    let id_a = contacts.iter().map(|(c, _)| pid(c.a)).collect::<io::Result<Vec<_>>>()?;
    let id_b = contacts.iter().map(|&(_, b)| pid(b)).collect::<io::Result<Vec<_>>>()?;
    header(out, "PolyData")?;
    writeln!(out, "<PolyData>")?;
    field_data(out, e)?;
    writeln!(
        out,
        "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        p.len(),
        contacts.len()
    )?;
    writeln!(out, "<CellData Scalars=\"normal_force\" Vectors=\"force\">")?;
    let fn_: Vec<f64> = contacts.iter().map(|(c, _)| -c.force.dot(&c.normal)).collect();
    f64_array(out, "normal_force", &fn_)?;
    v3_array(out, "force", contacts.iter().map(|(c, _)| &c.force))?;
    scalar_array(out, "Int32", "id_a", id_a, 20)?;
    scalar_array(out, "Int32", "id_b", id_b, 20)?;
    writeln!(out, "</CellData>")?;
    writeln!(out, "<Points>")?;
    v3_array(out, "", &p.pos)?;
    writeln!(out, "</Points>")?;
    writeln!(out, "<Lines>")?;
    scalar_array(
        out,
        "Int64",
        "connectivity",
        contacts.iter().flat_map(|&(c, b)| [c.a, b]),
        20,
    )?;
    scalar_array(out, "Int64", "offsets", (1..=contacts.len()).map(|k| 2 * k), 20)?;
    writeln!(out, "</Lines>")?;
    writeln!(out, "</Piece>")?;
    writeln!(out, "</PolyData>")?;
    writeln!(out, "</VTKFile>")
}

/// A `.pvd` collection of `vtk/<stem>_<label>.<ext>` at each entry's time.
fn write_collection(out: &mut impl Write, entries: &[(f64, String)], stem: &str, ext: &str) -> io::Result<()> {
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(out, "<Collection>")?;
    for (time, label) in entries {
        writeln!(
            out,
            "<DataSet timestep=\"{time:e}\" group=\"\" part=\"0\" file=\"vtk/{stem}_{label}.{ext}\"/>"
        )?;
    }
    writeln!(out, "</Collection>")?;
    writeln!(out, "</VTKFile>")
}
