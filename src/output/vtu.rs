//! ParaView output: one XML UnstructuredGrid (`.vtu`, ASCII) per increment and a `.pvd`
//! collection that lists them.
//!
//! Files in the output directory, for a scene with id `ID` (step `NNNN` = 0000 for the
//! unloaded state, then the increment number):
//!
//! * `ID_NNNN.vtu`: the mesh (VTK_TRIANGLE = 5 for T3, VTK_QUADRATIC_TRIANGLE = 22 for T6 and
//!   VTK_LAGRANGE_TRIANGLE = 69 for T10, whose node orders are ours). Point data `displacement` (m, 3 components, z = 0). Cell data `stress`
//!   (Pa; sx, sy, txy: the mean over the element's Gauss points), `plastic_multiplier` (the sum
//!   of the accumulated plastic multipliers of the element's Gauss points: > 0 in the plastic
//!   zone) and `material` (index). Field data `load_factor` and `step`.
//! * `ID_contact_NNNN.vtu` (scenes with contacts): one VTK_VERTEX (1) per contact element at
//!   its node, with point and cell data `displacement` (of the node), `contact_force` (P_t, P_n,
//!   0: N per unit thickness; P_n < 0 is compression), `opening` (m, the normal opening, a
//!   total quantity) and `status`: **0 = open** (opening > 0), **1 = stick**, **2 = slip** (a
//!   friction multiplier grew in this increment, or |P_t| = mu |P_n| within a relative
//!   [`crate::contact::SLIP_TOLERANCE`];
//!   a frictionless contact in contact is always slipping). Exact (Signorini) contacts follow the
//!   penalty ones, with P_n = -lambda and opening = gap.
//! * `ID.pvd`: the series, timestep = step number (load factors may go down on unloading),
//!   part 0 the mesh and part 1 the contacts. Rewritten after every increment, so a run that
//!   stops still leaves a readable series.

use crate::contact::SLIP_TOLERANCE;
use crate::element::ElementKind;
use crate::mesh::Mesh;
use crate::point::Origin;
use crate::report::format::write_atomic;
use crate::stepping::Analysis;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// Contact status codes written to the `status` array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactStatus {
    /// The normal opening is positive.
    Open = 0,
    /// Closed, no slip.
    Stick = 1,
    /// Closed and sliding.
    Slip = 2,
}

/// One contact's values for output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactValues {
    /// Node position (m).
    pub position: [f64; 2],
    /// Global dofs of the node.
    pub dofs: (usize, usize),
    /// (P_t, P_n).
    pub force: [f64; 2],
    /// Normal opening (m).
    pub opening: f64,
    /// Status.
    pub status: ContactStatus,
}

/// A ParaView series being written.
pub struct VtuSeries {
    dir: PathBuf,
    id: String,
    /// (step, file names) of the series so far.
    entries: Vec<(usize, Vec<String>)>,
    /// Accumulated multipliers of each contact point before the current increment.
    previous: Vec<Vec<f64>>,
}

impl VtuSeries {
    /// A series in `dir` named after `id` (characters other than letters, digits, `-`, `_`
    /// and `.` become `_`); `analysis` gives the state before the first increment.
    pub fn new(dir: &Path, id: &str, analysis: &Analysis) -> Self {
        let id: String = id
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        VtuSeries {
            dir: dir.to_path_buf(),
            id: if id.is_empty() { "scene".into() } else { id },
            entries: Vec::new(),
            previous: contact_accumulated(analysis),
        }
    }

    /// The `.pvd` file of the series.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.id))
    }

    /// Writes the state after increment `step` (0: the initial state) and rewrites the `.pvd`.
    /// Returns the files written.
    pub fn write(
        &mut self,
        step: usize,
        mesh: &Mesh,
        analysis: &Analysis,
    ) -> io::Result<Vec<PathBuf>> {
        let contacts = contact_values(analysis, &self.previous);
        self.previous = contact_accumulated(analysis);
        let mut names = vec![format!("{}_{step:04}.vtu", self.id)];
        let mut written = Vec::new();
        let p = self.dir.join(&names[0]);
        write_atomic(&p, mesh_vtu(mesh, analysis, step).as_bytes())?;
        written.push(p);
        if !contacts.is_empty() {
            names.push(format!("{}_contact_{step:04}.vtu", self.id));
            let p = self.dir.join(&names[1]);
            write_atomic(&p, contact_vtu(&contacts, analysis, step).as_bytes())?;
            written.push(p);
        }
        self.entries.retain(|(s, _)| *s != step);
        self.entries.push((step, names));
        let pvd = self.pvd_path();
        write_atomic(&pvd, self.pvd().as_bytes())?;
        written.push(pvd);
        Ok(written)
    }

    fn pvd(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (step, files) in &self.entries {
            for (part, f) in files.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "    <DataSet timestep=\"{step}\" group=\"\" part=\"{part}\" file=\"{}\"/>",
                    xml_escape(f)
                );
            }
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn contact_accumulated(analysis: &Analysis) -> Vec<Vec<f64>> {
    analysis
        .model
        .points
        .iter()
        .filter(|p| matches!(p.origin, Origin::Contact { .. }))
        .map(|p| {
            p.law
                .as_ref()
                .map_or(Vec::new(), |l| l.accumulated.iter().copied().collect())
        })
        .collect()
}

/// The contact values of the current state; `previous` holds each contact point's accumulated
/// multipliers before the increment (an empty or short list counts as no growth).
pub fn contact_values(analysis: &Analysis, previous: &[Vec<f64>]) -> Vec<ContactValues> {
    let mut out = Vec::new();
    let contacts = analysis
        .model
        .points
        .iter()
        .filter(|p| matches!(p.origin, Origin::Contact { .. }));
    for (k, p) in contacts.enumerate() {
        let force = [
            p.stress.get(0).copied().unwrap_or(0.0),
            p.stress.get(1).copied().unwrap_or(0.0),
        ];
        let (opening, status) = match &p.law {
            Some(law) if !law.accumulated.is_empty() => {
                let n = law.accumulated.len();
                let opening = law.accumulated[n - 1];
                let status = if opening > 0.0 {
                    ContactStatus::Open
                } else {
                    let mu = if n == 3 { law.a[(0, 1)] } else { 0.0 };
                    let grew = n == 3
                        && (0..2).any(|j| {
                            let before = previous
                                .get(k)
                                .and_then(|v| v.get(j))
                                .copied()
                                .unwrap_or(law.accumulated[j]);
                            law.accumulated[j] - before > 0.0
                        });
                    let limit = mu * force[1].abs();
                    let at_limit = force[0].abs() >= limit - SLIP_TOLERANCE * limit;
                    if grew || at_limit {
                        ContactStatus::Slip
                    } else {
                        ContactStatus::Stick
                    }
                };
                (opening, status)
            }
            _ => (0.0, ContactStatus::Stick),
        };
        out.push(ContactValues {
            position: p.position,
            dofs: (
                p.dofs.first().copied().unwrap_or(0),
                p.dofs.get(1).copied().unwrap_or(0),
            ),
            force,
            opening,
            status,
        });
    }
    for c in &analysis.model.exact {
        let open = c.force == 0.0 && c.gap > 0.0;
        out.push(ContactValues {
            position: c.element.position,
            dofs: c.element.dofs,
            force: [0.0, -c.force],
            opening: c.gap,
            status: if open {
                ContactStatus::Open
            } else {
                ContactStatus::Slip
            },
        });
    }
    out
}

fn num(s: &mut String, v: f64) {
    // Shortest round-trip form in scientific notation; never NaN in practice, but keep the file
    // readable if it happens.
    if v.is_finite() {
        let _ = write!(s, "{v:e} ");
    } else {
        s.push_str("0 ");
    }
}

fn field_data(s: &mut String, analysis: &Analysis, step: usize) {
    let _ = write!(
        s,
        "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"load_factor\" NumberOfTuples=\"1\" format=\"ascii\">{:e}</DataArray>\n      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">{step}</DataArray>\n    </FieldData>\n",
        if analysis.factor.is_finite() { analysis.factor } else { 0.0 }
    );
}

fn array_open(s: &mut String, ty: &str, name: &str, comps: usize) {
    let _ = write!(
        s,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">\n          "
    );
}

fn array_close(s: &mut String) {
    s.push_str("\n        </DataArray>\n");
}

/// The `.vtu` text of the mesh with its displacement, stress and plastic multipliers.
pub fn mesh_vtu(mesh: &Mesh, analysis: &Analysis, step: usize) -> String {
    let ne = mesh.elements.len();
    let mut stress = vec![[0.0f64; 3]; ne];
    let mut count = vec![0usize; ne];
    let mut plastic = vec![0.0f64; ne];
    for p in &analysis.model.points {
        if let Origin::Continuum { element, .. } = p.origin {
            if element < ne {
                for (j, s) in stress[element].iter_mut().enumerate() {
                    *s += p.stress.get(j).copied().unwrap_or(0.0);
                }
                count[element] += 1;
                if let Some(l) = &p.law {
                    plastic[element] += l.accumulated.iter().sum::<f64>();
                }
            }
        }
    }
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <UnstructuredGrid>\n");
    field_data(&mut s, analysis, step);
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{ne}\">",
        mesh.nodes.len()
    );
    s.push_str("      <PointData Vectors=\"displacement\">\n");
    array_open(&mut s, "Float64", "displacement", 3);
    for n in 0..mesh.nodes.len() {
        num(&mut s, analysis.u.get(2 * n).copied().unwrap_or(0.0));
        num(&mut s, analysis.u.get(2 * n + 1).copied().unwrap_or(0.0));
        s.push_str("0 ");
    }
    array_close(&mut s);
    s.push_str("      </PointData>\n      <CellData Scalars=\"plastic_multiplier\">\n");
    array_open(&mut s, "Float64", "stress", 3);
    for (st, &c) in stress.iter().zip(&count) {
        for v in st {
            num(&mut s, if c > 0 { v / c as f64 } else { 0.0 });
        }
    }
    array_close(&mut s);
    array_open(&mut s, "Float64", "plastic_multiplier", 1);
    for &v in &plastic {
        num(&mut s, v);
    }
    array_close(&mut s);
    array_open(&mut s, "Int32", "material", 1);
    for e in &mesh.elements {
        let _ = write!(s, "{} ", e.material);
    }
    array_close(&mut s);
    s.push_str("      </CellData>\n      <Points>\n");
    array_open(&mut s, "Float64", "coordinates", 3);
    for x in &mesh.nodes {
        num(&mut s, x[0]);
        num(&mut s, x[1]);
        s.push_str("0 ");
    }
    array_close(&mut s);
    s.push_str("      </Points>\n      <Cells>\n");
    array_open(&mut s, "Int64", "connectivity", 1);
    for e in &mesh.elements {
        for n in &e.nodes {
            let _ = write!(s, "{n} ");
        }
    }
    array_close(&mut s);
    array_open(&mut s, "Int64", "offsets", 1);
    let mut off = 0;
    for e in &mesh.elements {
        off += e.nodes.len();
        let _ = write!(s, "{off} ");
    }
    array_close(&mut s);
    array_open(&mut s, "UInt8", "types", 1);
    for e in &mesh.elements {
        let t = match e.kind {
            ElementKind::T3 => 5,
            ElementKind::T6 => 22,
            ElementKind::T10 => 69,
        };
        let _ = write!(s, "{t} ");
    }
    array_close(&mut s);
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// The `.vtu` text of the contact elements (one vertex each).
pub fn contact_vtu(contacts: &[ContactValues], analysis: &Analysis, step: usize) -> String {
    let n = contacts.len();
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <UnstructuredGrid>\n");
    field_data(&mut s, analysis, step);
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    let disp = |c: &ContactValues| {
        [
            analysis.u.get(c.dofs.0).copied().unwrap_or(0.0),
            analysis.u.get(c.dofs.1).copied().unwrap_or(0.0),
        ]
    };
    for data in ["PointData", "CellData"] {
        let _ = writeln!(
            s,
            "      <{data} Vectors=\"contact_force\" Scalars=\"status\">"
        );
        array_open(&mut s, "Float64", "displacement", 3);
        for c in contacts {
            let d = disp(c);
            num(&mut s, d[0]);
            num(&mut s, d[1]);
            s.push_str("0 ");
        }
        array_close(&mut s);
        array_open(&mut s, "Float64", "contact_force", 3);
        for c in contacts {
            num(&mut s, c.force[0]);
            num(&mut s, c.force[1]);
            s.push_str("0 ");
        }
        array_close(&mut s);
        array_open(&mut s, "Float64", "opening", 1);
        for c in contacts {
            num(&mut s, c.opening);
        }
        array_close(&mut s);
        array_open(&mut s, "Int32", "status", 1);
        for c in contacts {
            let _ = write!(s, "{} ", c.status as i32);
        }
        array_close(&mut s);
        let _ = writeln!(s, "      </{data}>");
    }
    s.push_str("      <Points>\n");
    array_open(&mut s, "Float64", "coordinates", 3);
    for c in contacts {
        num(&mut s, c.position[0]);
        num(&mut s, c.position[1]);
        s.push_str("0 ");
    }
    array_close(&mut s);
    s.push_str("      </Points>\n      <Cells>\n");
    array_open(&mut s, "Int64", "connectivity", 1);
    for i in 0..n {
        let _ = write!(s, "{i} ");
    }
    array_close(&mut s);
    array_open(&mut s, "Int64", "offsets", 1);
    for i in 0..n {
        let _ = write!(s, "{} ", i + 1);
    }
    array_close(&mut s);
    array_open(&mut s, "UInt8", "types", 1);
    for _ in 0..n {
        s.push_str("1 ");
    }
    array_close(&mut s);
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}
