//! Gmsh meshes: a hand-written reader of the `.msh` format version 4.1, ASCII (binary files and
//! other versions are rejected with a message saying how to re-save them).
//!
//! What is read, and what it becomes:
//!
//! * elements of type 2 (3-node triangle) -> [`ElementKind::T3`], type 9 (6-node triangle) ->
//!   [`ElementKind::T6`], type 21 (10-node triangle) -> [`ElementKind::T10`]; Gmsh's node
//!   order is ours: corners, then the inner nodes of the sides (0,1), (1,2), (2,0), each from
//!   the side's first corner (one mid-side node for type 9, two third-point nodes for 21), then
//!   (type 21) the centroid. Clockwise triangles are flipped. One mesh holds one kind only.
//! * 2D physical groups name materials. With a `materials` list, the material index of an
//!   element is the position of its group's name in that list (every 2D group must be listed and
//!   every listed name must exist). Without a list, 2D groups get indices 0, 1, ... in increasing
//!   physical tag order; a file without any 2D physical group gives every triangle material 0.
//! * 1D physical groups become edge sets of elements of type 1 (2-node line, edges `[a, b]`) or
//!   type 8 (3-node line, edges `[a, b, mid]`) or type 26 (4-node line, edges `[a, b, m1, m2]`,
//!   m1 nearer a); Gmsh's orders are the same, and the line's inner nodes must be its
//!   triangle side's. An edge on the boundary of the mesh is oriented so that its triangle lies
//!   on its right: the right-hand normal of its node order points into the body, so a positive
//!   scene `pressure` pushes on the body. Edges are then chained in order along the curve.
//! * node sets: the nodes of every physical group (0D points of element type 15, 1D and 2D
//!   groups), plus `all`.
//! * A group without a `$PhysicalNames` entry is named by its tag (e.g. `"3"`).
//!
//! Everything else (`$NodeData`, `$Periodic`, ...) is skipped; partitioned meshes, 3D elements,
//! quadrangles and nodes off the z = 0 plane are errors. Every error names the file, the line and
//! what was expected and found; no input panics.

use super::{Edge, Element, Mesh};
use crate::element::ElementKind;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// A mesh file that cannot be used: the file, the line (1-based; 0 when the error is about the
/// whole file) and a message saying what was expected and what was found.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{path}: cannot read the mesh file: {source}", path = .path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The content is wrong.
    #[error("{path}:{line}: {message}", path = .path.display())]
    Invalid {
        /// File.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
}

impl MeshError {
    /// The line the error points at (0 for I/O errors).
    pub fn line(&self) -> usize {
        match self {
            MeshError::Io { .. } => 0,
            MeshError::Invalid { line, .. } => *line,
        }
    }
}

/// How 2D physical groups map to material indices.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum MaterialMap {
    /// Groups in increasing physical tag order get 0, 1, ...
    #[default]
    ByTag,
    /// The index of the group's name in this list.
    ByName(Vec<String>),
}

/// Reads a `.msh` 4.1 ASCII file, with 2D groups numbered by tag order.
pub fn read_msh(path: &Path) -> Result<Mesh, MeshError> {
    read_msh_with(path, &MaterialMap::ByTag)
}

/// Reads a `.msh` 4.1 ASCII file with the given material mapping.
pub fn read_msh_with(path: &Path, materials: &MaterialMap) -> Result<Mesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
            let text = String::from_utf8_lossy(valid);
            let binary = text.contains("$MeshFormat") && is_binary_header(&text);
            return Err(MeshError::Invalid {
                path: path.to_path_buf(),
                line,
                message: if binary {
                    binary_message()
                } else {
                    "expected ASCII text, found bytes that are not UTF-8".to_string()
                },
            });
        }
    };
    parse_msh_with(&text, path, materials)
}

/// Parses `.msh` 4.1 ASCII text (`path` is used in messages), groups numbered by tag order.
pub fn parse_msh(text: &str, path: &Path) -> Result<Mesh, MeshError> {
    parse_msh_with(text, path, &MaterialMap::ByTag)
}

/// Parses `.msh` 4.1 ASCII text with the given material mapping.
pub fn parse_msh_with(text: &str, path: &Path, materials: &MaterialMap) -> Result<Mesh, MeshError> {
    Parser {
        path,
        lines: text.lines().collect(),
    }
    .parse(materials)
}

fn binary_message() -> String {
    "expected an ASCII .msh file (`4.1 0 8`), found a binary one: binary .msh is not supported; \
     re-save it as ASCII (gmsh -format msh41 without -bin, or Mesh.Binary = 0)"
        .to_string()
}

fn is_binary_header(text: &str) -> bool {
    let mut lines = text.lines().skip_while(|l| l.trim() != "$MeshFormat");
    lines.next();
    lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .is_some_and(|t| t == "1")
}

/// A token and its 1-based line.
#[derive(Clone, Copy)]
struct Tok<'a> {
    text: &'a str,
    line: usize,
}

/// Sections: name -> (line of `$Name`, body lines with their numbers).
struct Section<'a> {
    line: usize,
    end_line: usize,
    body: Vec<(usize, &'a str)>,
}

struct Parser<'a> {
    path: &'a Path,
    lines: Vec<&'a str>,
}

/// Entity (dim, tag) -> physical tags.
type Entities = HashMap<(u8, i64), Vec<i64>>;

struct Cursor<'a, 'p> {
    toks: Vec<Tok<'a>>,
    pos: usize,
    section: &'static str,
    end_line: usize,
    parser: &'p Parser<'a>,
}

impl<'a> Cursor<'a, '_> {
    fn next(&mut self, what: &str) -> Result<Tok<'a>, MeshError> {
        match self.toks.get(self.pos) {
            Some(t) => {
                self.pos += 1;
                Ok(*t)
            }
            None => Err(self.parser.err(
                self.end_line,
                format!(
                    "expected {what} in ${}, found ${} (the section ends early)",
                    self.section, self.section
                ),
            )),
        }
    }

    fn uint(&mut self, what: &str) -> Result<(u64, usize), MeshError> {
        let t = self.next(what)?;
        t.text.parse::<u64>().map(|v| (v, t.line)).map_err(|_| {
            self.parser.err(
                t.line,
                format!(
                    "expected {what} (a non-negative integer) in ${}, found '{}'",
                    self.section,
                    clip(t.text)
                ),
            )
        })
    }

    fn int(&mut self, what: &str) -> Result<(i64, usize), MeshError> {
        let t = self.next(what)?;
        t.text.parse::<i64>().map(|v| (v, t.line)).map_err(|_| {
            self.parser.err(
                t.line,
                format!(
                    "expected {what} (an integer) in ${}, found '{}'",
                    self.section,
                    clip(t.text)
                ),
            )
        })
    }

    fn float(&mut self, what: &str) -> Result<(f64, usize), MeshError> {
        let t = self.next(what)?;
        match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((v, t.line)),
            _ => Err(self.parser.err(
                t.line,
                format!(
                    "expected {what} (a finite number) in ${}, found '{}'",
                    self.section,
                    clip(t.text)
                ),
            )),
        }
    }

    fn finish(&self) -> Result<(), MeshError> {
        match self.toks.get(self.pos) {
            Some(t) => Err(self.parser.err(
                t.line,
                format!(
                    "expected $End{}, found more data '{}' (a count in the section is too small?)",
                    self.section,
                    clip(t.text)
                ),
            )),
            None => Ok(()),
        }
    }
}

fn clip(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

fn element_type_name(t: u64) -> &'static str {
    match t {
        1 => "2-node line",
        2 => "3-node triangle",
        3 => "4-node quadrangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        8 => "3-node line",
        9 => "6-node triangle",
        10 => "9-node quadrangle",
        11 => "10-node tetrahedron",
        15 => "1-node point",
        16 => "8-node quadrangle",
        20 => "9-node incomplete triangle",
        21 => "10-node triangle",
        26 => "4-node line",
        _ => "element",
    }
}

/// A limit on counts read from the file, so that a corrupt count cannot make us reserve memory.
const MAX_COUNT: u64 = 100_000_000;

/// A triangle side: (element, its counter-clockwise start node, its inner nodes from that start).
type Side = (usize, usize, Vec<usize>);

/// One element read from `$Elements`.
struct RawElement {
    tag: u64,
    line: usize,
    dim: u8,
    entity: i64,
    kind: u64,
    nodes: Vec<u64>,
}

impl<'a> Parser<'a> {
    fn err(&self, line: usize, message: impl Into<String>) -> MeshError {
        MeshError::Invalid {
            path: self.path.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    fn sections(&self) -> Result<BTreeMap<String, Section<'a>>, MeshError> {
        let mut out: BTreeMap<String, Section<'a>> = BTreeMap::new();
        let mut i = 0;
        while i < self.lines.len() {
            let l = self.lines[i].trim();
            if l.is_empty() {
                i += 1;
                continue;
            }
            let Some(name) = l.strip_prefix('$') else {
                return Err(self.err(
                    i + 1,
                    format!(
                        "expected a section header such as $MeshFormat, found '{}'",
                        clip(l)
                    ),
                ));
            };
            if name.starts_with("End") {
                return Err(self.err(
                    i + 1,
                    format!(
                        "expected a section header, found '{}' without its start",
                        clip(l)
                    ),
                ));
            }
            let end = format!("$End{name}");
            let start = i;
            let mut body = Vec::new();
            i += 1;
            loop {
                if i >= self.lines.len() {
                    return Err(self.err(
                        start + 1,
                        format!("expected {end} to close ${name}, found the end of the file",),
                    ));
                }
                let t = self.lines[i].trim();
                if t == end {
                    break;
                }
                if t.starts_with("$End") || (t.starts_with('$') && name != "Comments") {
                    return Err(self.err(
                        i + 1,
                        format!(
                            "expected {end} to close ${name} (line {}), found '{}'",
                            start + 1,
                            clip(t)
                        ),
                    ));
                }
                body.push((i + 1, self.lines[i]));
                i += 1;
            }
            if out.contains_key(name) {
                return Err(self.err(
                    start + 1,
                    format!("expected one ${name} section, found a second one"),
                ));
            }
            out.insert(
                name.to_string(),
                Section {
                    line: start + 1,
                    end_line: i + 1,
                    body,
                },
            );
            i += 1;
        }
        Ok(out)
    }

    fn cursor<'p>(&'p self, section: &'static str, s: &Section<'a>) -> Cursor<'a, 'p> {
        let toks = s
            .body
            .iter()
            .flat_map(|&(line, l)| l.split_whitespace().map(move |text| Tok { text, line }))
            .collect();
        Cursor {
            toks,
            pos: 0,
            section,
            end_line: s.end_line,
            parser: self,
        }
    }

    fn parse(&self, materials: &MaterialMap) -> Result<Mesh, MeshError> {
        let last_line = self.lines.len().max(1);
        let sections = self.sections()?;
        // $MeshFormat
        let Some(fmt) = sections.get("MeshFormat") else {
            return Err(self.err(
                1,
                "expected a $MeshFormat section (a Gmsh .msh file), found none",
            ));
        };
        let mut c = self.cursor("MeshFormat", fmt);
        let version = c.next("the version 4.1")?;
        if version.text != "4.1" {
            return Err(self.err(
                version.line,
                format!(
                    "expected .msh version 4.1, found '{}'; re-save with gmsh -format msh41",
                    clip(version.text)
                ),
            ));
        }
        let ft = c.next("the file type 0 (ASCII)")?;
        if ft.text == "1" {
            return Err(self.err(ft.line, binary_message()));
        }
        if ft.text != "0" {
            return Err(self.err(
                ft.line,
                format!("expected file type 0 (ASCII), found '{}'", clip(ft.text)),
            ));
        }
        let _ = c.next("the data size")?;
        c.finish()?;
        if let Some(s) = sections.get("PartitionedEntities") {
            return Err(self.err(
                s.line,
                "expected an unpartitioned mesh, found $PartitionedEntities; save without partitions",
            ));
        }
        // $PhysicalNames: (dim, tag) -> name
        let mut names: BTreeMap<(u8, i64), String> = BTreeMap::new();
        if let Some(s) = sections.get("PhysicalNames") {
            self.physical_names(s, &mut names)?;
        }
        // $Entities
        let entities = match sections.get("Entities") {
            Some(s) => self.entities(s)?,
            None => Entities::new(),
        };
        // $Nodes
        let Some(ns) = sections.get("Nodes") else {
            return Err(self.err(last_line, "expected a $Nodes section, found none"));
        };
        let (node_tags, coords, node_lines) = self.nodes(ns)?;
        let Some(es) = sections.get("Elements") else {
            return Err(self.err(last_line, "expected an $Elements section, found none"));
        };
        let raw = self.elements(es)?;
        self.build(
            materials,
            &names,
            &entities,
            &node_tags,
            &coords,
            &node_lines,
            &raw,
            &sections,
        )
    }

    fn physical_names(
        &self,
        s: &Section<'a>,
        names: &mut BTreeMap<(u8, i64), String>,
    ) -> Result<(), MeshError> {
        let mut it = s.body.iter().filter(|(_, l)| !l.trim().is_empty());
        let Some(&(line, first)) = it.next() else {
            return Err(self.err(
                s.end_line,
                "expected the number of physical names in $PhysicalNames, found nothing",
            ));
        };
        let n: u64 = first.trim().parse().map_err(|_| {
            self.err(
                line,
                format!(
                    "expected the number of physical names (an integer), found '{}'",
                    clip(first.trim())
                ),
            )
        })?;
        let mut count = 0u64;
        for &(line, l) in it {
            count += 1;
            if count > n {
                return Err(self.err(
                    line,
                    format!(
                        "expected {n} physical names, found more: '{}'",
                        clip(l.trim())
                    ),
                ));
            }
            let mut parts = l.trim().splitn(3, char::is_whitespace);
            let dim = parts.next().unwrap_or("");
            let tag = parts.next().unwrap_or("");
            let name = parts.next().unwrap_or("").trim();
            let dim: u8 = match dim.parse() {
                Ok(d) if d <= 3 => d,
                _ => {
                    return Err(self.err(
                        line,
                        format!(
                            "expected a dimension 0..3 in $PhysicalNames, found '{}'",
                            clip(dim)
                        ),
                    ))
                }
            };
            let tag: i64 = tag.parse().map_err(|_| {
                self.err(
                    line,
                    format!(
                        "expected a physical tag (an integer) in $PhysicalNames, found '{}'",
                        clip(tag)
                    ),
                )
            })?;
            if name.len() < 2 || !name.starts_with('"') || !name.ends_with('"') {
                return Err(self.err(
                    line,
                    format!(
                        "expected a quoted name such as \"soil\" in $PhysicalNames, found '{}'",
                        clip(name)
                    ),
                ));
            }
            let name = name[1..name.len() - 1].to_string();
            if name.is_empty() {
                return Err(self.err(line, "expected a non-empty physical name, found \"\""));
            }
            if names.insert((dim, tag), name).is_some() {
                return Err(self.err(
                    line,
                    format!("expected one name per physical group, found a second name for dimension {dim} tag {tag}"),
                ));
            }
        }
        if count < n {
            return Err(self.err(
                s.end_line,
                format!("expected {n} physical names, found {count}"),
            ));
        }
        Ok(())
    }

    fn entities(&self, s: &Section<'a>) -> Result<Entities, MeshError> {
        let mut c = self.cursor("Entities", s);
        let mut counts = [0u64; 4];
        for (d, n) in counts.iter_mut().enumerate() {
            let what = [
                "the number of points",
                "the number of curves",
                "the number of surfaces",
                "the number of volumes",
            ][d];
            *n = c.uint(what)?.0;
        }
        let mut out = Entities::new();
        for (d, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                let (tag, line) = c.int("an entity tag")?;
                let ncoord = if d == 0 { 3 } else { 6 };
                for _ in 0..ncoord {
                    c.float("an entity bounding coordinate")?;
                }
                let (np, _) = c.uint("the number of physical tags")?;
                if np > MAX_COUNT {
                    return Err(self.err(
                        line,
                        format!("expected a plausible number of physical tags, found {np}"),
                    ));
                }
                let mut phys = Vec::new();
                for _ in 0..np {
                    phys.push(c.int("a physical tag")?.0);
                }
                if d > 0 {
                    let (nb, _) = c.uint("the number of bounding entities")?;
                    for _ in 0..nb {
                        c.int("a bounding entity tag")?;
                    }
                }
                if out.insert((d as u8, tag), phys).is_some() {
                    return Err(self.err(
                        line,
                        format!("expected unique entity tags, found dimension {d} tag {tag} twice"),
                    ));
                }
            }
        }
        c.finish()?;
        Ok(out)
    }

    #[allow(clippy::type_complexity)]
    fn nodes(&self, s: &Section<'a>) -> Result<(Vec<u64>, Vec<[f64; 3]>, Vec<usize>), MeshError> {
        let mut c = self.cursor("Nodes", s);
        let (nblocks, hline) = c.uint("the number of node blocks")?;
        let (nnodes, _) = c.uint("the number of nodes")?;
        c.uint("the smallest node tag")?;
        c.uint("the largest node tag")?;
        let (mut tags, mut coords, mut lines) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..nblocks {
            let (dim, bline) = c.uint("an entity dimension")?;
            if dim > 3 {
                return Err(self.err(
                    bline,
                    format!("expected an entity dimension 0..3, found {dim}"),
                ));
            }
            c.int("an entity tag")?;
            let (parametric, pline) = c.uint("the parametric flag 0 or 1")?;
            if parametric > 1 {
                return Err(self.err(
                    pline,
                    format!("expected the parametric flag 0 or 1, found {parametric}"),
                ));
            }
            let (n, _) = c.uint("the number of nodes in the block")?;
            let start = tags.len();
            for _ in 0..n {
                let (t, line) = c.uint("a node tag")?;
                tags.push(t);
                lines.push(line);
                if tags.len() as u64 > nnodes {
                    return Err(self.err(
                        line,
                        format!("expected {nnodes} nodes in all (header), found more"),
                    ));
                }
            }
            let npar = if parametric == 1 { dim as usize } else { 0 };
            for slot in lines.iter_mut().skip(start) {
                let (x, line) = c.float("a node x coordinate")?;
                let (y, _) = c.float("a node y coordinate")?;
                let (z, _) = c.float("a node z coordinate")?;
                for _ in 0..npar {
                    c.float("a parametric coordinate")?;
                }
                coords.push([x, y, z]);
                *slot = line;
            }
        }
        c.finish()?;
        if tags.len() as u64 != nnodes {
            return Err(self.err(
                hline,
                format!("expected {nnodes} nodes (header), found {}", tags.len()),
            ));
        }
        Ok((tags, coords, lines))
    }

    fn elements(&self, s: &Section<'a>) -> Result<Vec<RawElement>, MeshError> {
        let mut c = self.cursor("Elements", s);
        let (nblocks, hline) = c.uint("the number of element blocks")?;
        let (nelem, _) = c.uint("the number of elements")?;
        c.uint("the smallest element tag")?;
        c.uint("the largest element tag")?;
        let mut out = Vec::new();
        for _ in 0..nblocks {
            let (dim, bline) = c.uint("an entity dimension")?;
            if dim > 3 {
                return Err(self.err(
                    bline,
                    format!("expected an entity dimension 0..3, found {dim}"),
                ));
            }
            let (entity, _) = c.int("an entity tag")?;
            let (kind, kline) = c.uint("an element type")?;
            let (n, _) = c.uint("the number of elements in the block")?;
            let (nn, edim) = match kind {
                15 => (1, 0),
                1 => (2, 1),
                8 => (3, 1),
                26 => (4, 1),
                2 => (3, 2),
                9 => (6, 2),
                21 => (10, 2),
                _ => {
                    return Err(self.err(
                        kline,
                        format!(
                            "expected element type 2 (3-node triangle), 9 (6-node triangle) or 21 (10-node triangle) (or lines 1, 8, 26 and points 15), found type {kind} ({}); mesh with triangles only (no recombination, no 3D)",
                            element_type_name(kind)
                        ),
                    ))
                }
            };
            if edim != dim {
                return Err(self.err(
                    kline,
                    format!("expected an element of dimension {dim} in this block, found type {kind} ({}, dimension {edim})", element_type_name(kind)),
                ));
            }
            for _ in 0..n {
                let (tag, line) = c.uint("an element tag")?;
                let mut nodes = Vec::new();
                for _ in 0..nn {
                    let t = c.next("a node tag of the element")?;
                    if t.line != line {
                        return Err(self.err(
                            t.line,
                            format!(
                                "expected {nn} node tags for the {} on line {line}, found fewer",
                                element_type_name(kind)
                            ),
                        ));
                    }
                    let v = t.text.parse::<u64>().map_err(|_| {
                        self.err(t.line, format!("expected a node tag (a non-negative integer) in $Elements, found '{}'", clip(t.text)))
                    })?;
                    nodes.push(v);
                }
                out.push(RawElement {
                    tag,
                    line,
                    dim: dim as u8,
                    entity,
                    kind,
                    nodes,
                });
                if out.len() as u64 > nelem {
                    return Err(self.err(
                        line,
                        format!("expected {nelem} elements in all (header), found more"),
                    ));
                }
            }
        }
        c.finish()?;
        if out.len() as u64 != nelem {
            return Err(self.err(
                hline,
                format!("expected {nelem} elements (header), found {}", out.len()),
            ));
        }
        Ok(out)
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        &self,
        materials: &MaterialMap,
        names: &BTreeMap<(u8, i64), String>,
        entities: &Entities,
        node_tags: &[u64],
        coords: &[[f64; 3]],
        node_lines: &[usize],
        raw: &[RawElement],
        sections: &BTreeMap<String, Section<'a>>,
    ) -> Result<Mesh, MeshError> {
        let names_line = sections.get("PhysicalNames").map_or(1, |s| s.line);
        let entities_line = sections.get("Entities").map_or(1, |s| s.line);
        // Node tags -> file index.
        let mut by_tag: HashMap<u64, usize> = HashMap::new();
        for (i, &t) in node_tags.iter().enumerate() {
            if let Some(j) = by_tag.insert(t, i) {
                return Err(self.err(
                    node_lines[i],
                    format!(
                        "expected unique node tags, found tag {t} again (first on line {})",
                        node_lines[j]
                    ),
                ));
            }
        }
        let scale = coords
            .iter()
            .flat_map(|p| [p[0].abs(), p[1].abs()])
            .fold(1.0f64, f64::max);
        for (i, p) in coords.iter().enumerate() {
            if p[2].abs() > 1e-12 * scale {
                return Err(self.err(
                    node_lines[i],
                    format!(
                        "expected a 2D mesh in the plane z = 0, found node {} at z = {}",
                        node_tags[i], p[2]
                    ),
                ));
            }
        }
        let phys_of = |dim: u8, entity: i64, line: usize| -> Result<&[i64], MeshError> {
            if entities.is_empty() {
                return Ok(&[]);
            }
            entities.get(&(dim, entity)).map(|v| v.as_slice()).ok_or_else(|| {
                self.err(
                    line,
                    format!("expected an entity of dimension {dim} tag {entity} declared in $Entities (line {entities_line}), found none"),
                )
            })
        };
        let group_name = |dim: u8, tag: i64| -> String {
            names
                .get(&(dim, tag))
                .cloned()
                .unwrap_or_else(|| tag.to_string())
        };
        // Material indices of the 2D groups.
        let mut groups2d: BTreeSet<i64> = BTreeSet::new();
        for phys in entities
            .iter()
            .filter(|((d, _), _)| *d == 2)
            .map(|(_, p)| p)
        {
            groups2d.extend(phys.iter().copied());
        }
        let material_of_group: BTreeMap<i64, usize> = match materials {
            MaterialMap::ByTag => groups2d.iter().enumerate().map(|(i, &t)| (t, i)).collect(),
            MaterialMap::ByName(list) => {
                let mut m = BTreeMap::new();
                for &t in &groups2d {
                    let name = group_name(2, t);
                    match list.iter().position(|n| *n == name) {
                        Some(i) => {
                            m.insert(t, i);
                        }
                        None => {
                            return Err(self.err(
                                names_line,
                                format!("expected every 2D physical group in the materials list [{}], found group '{name}' (tag {t}) missing from it", list.join(", ")),
                            ))
                        }
                    }
                }
                for n in list {
                    if !groups2d.iter().any(|&t| group_name(2, t) == *n) {
                        let have: Vec<String> =
                            groups2d.iter().map(|&t| group_name(2, t)).collect();
                        return Err(self.err(
                            names_line,
                            format!("expected a 2D physical group named '{n}' (from the materials list), found only [{}]", have.join(", ")),
                        ));
                    }
                }
                m
            }
        };
        // Triangles.
        let mut kind: Option<(ElementKind, usize)> = None;
        let mut used: Vec<Option<usize>> = vec![None; node_tags.len()];
        let mut mesh = Mesh::default();
        let mut order: Vec<usize> = Vec::new(); // file node index, in mesh order
        let mut tri_lines = Vec::new();
        let mut tri_tags = Vec::new();
        let mut tri_groups: Vec<Vec<i64>> = Vec::new();
        let resolve = |t: u64, line: usize| -> Result<usize, MeshError> {
            by_tag.get(&t).copied().ok_or_else(|| {
                self.err(
                    line,
                    format!("expected a node tag listed in $Nodes, found {t}"),
                )
            })
        };
        for e in raw.iter().filter(|e| e.dim == 2) {
            let k = match e.kind {
                2 => ElementKind::T3,
                9 => ElementKind::T6,
                _ => ElementKind::T10,
            };
            match kind {
                None => kind = Some((k, e.line)),
                Some((k0, l0)) if k0 != k => {
                    return Err(self.err(
                        e.line,
                        format!("expected one element kind ({k0:?}, as on line {l0}), found a {k:?} (element {}): meshes of mixed orders are not supported", e.tag),
                    ))
                }
                _ => {}
            }
            let phys = phys_of(2, e.entity, e.line)?;
            let material = if groups2d.is_empty() {
                0
            } else {
                let mats: BTreeSet<usize> = phys
                    .iter()
                    .filter_map(|t| material_of_group.get(t).copied())
                    .collect();
                match mats.len() {
                    1 => *mats.iter().next().unwrap_or(&0),
                    0 => {
                        return Err(self.err(
                            e.line,
                            format!("expected triangle {} (surface {}) in a 2D physical group (its material), found none", e.tag, e.entity),
                        ))
                    }
                    _ => {
                        return Err(self.err(
                            e.line,
                            format!("expected triangle {} (surface {}) in one 2D physical group, found several: {:?}", e.tag, e.entity, phys),
                        ))
                    }
                }
            };
            let mut nodes = Vec::new();
            for &t in &e.nodes {
                let fi = resolve(t, e.line)?;
                let idx = match used[fi] {
                    Some(i) => i,
                    None => {
                        let i = order.len();
                        order.push(fi);
                        used[fi] = Some(i);
                        i
                    }
                };
                nodes.push(idx);
            }
            tri_lines.push(e.line);
            tri_tags.push(e.tag);
            tri_groups.push(phys.to_vec());
            mesh.elements.push(Element {
                kind: k,
                nodes,
                material,
            });
        }
        let Some((kind, _)) = kind else {
            return Err(self.err(
                sections.get("Elements").map_or(1, |s| s.line),
                "expected triangles (element type 2, 9 or 21) in $Elements, found none",
            ));
        };
        if let Some(fi) = used.iter().position(|u| u.is_none()) {
            return Err(self.err(
                node_lines[fi],
                format!(
                    "expected every node to belong to a triangle, found node {} unused",
                    node_tags[fi]
                ),
            ));
        }
        mesh.nodes = order
            .iter()
            .map(|&fi| [coords[fi][0], coords[fi][1]])
            .collect();
        // Orientation and validity.
        for (i, e) in mesh.elements.iter_mut().enumerate() {
            let p: Vec<[f64; 2]> = e.nodes.iter().map(|&n| mesh.nodes[n]).collect();
            let area2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
            if area2 < 0.0 {
                e.reverse();
            }
            let c: Vec<[f64; 2]> = e.nodes.iter().map(|&n| mesh.nodes[n]).collect();
            let mut distinct = e.nodes.clone();
            distinct.sort_unstable();
            distinct.dedup();
            if distinct.len() != e.nodes.len() || crate::element::gauss_points(e.kind, &c).is_none()
            {
                return Err(self.err(
                    tri_lines[i],
                    format!("expected a valid triangle, found element {} degenerate or inverted (det J <= 0 at a Gauss point; corner area {:e})", tri_tags[i], 0.5 * area2.abs()),
                ));
            }
        }
        // Triangle sides -> (element, oriented counter-clockwise) for edge orientation.
        let mut sides: HashMap<(usize, usize), Vec<Side>> = HashMap::new();
        for (ei, e) in mesh.elements.iter().enumerate() {
            for (side, (a, b)) in [(0, 1), (1, 2), (2, 0)].into_iter().enumerate() {
                let (na, nb) = (e.nodes[a], e.nodes[b]);
                let inner = e.kind.side_inner_nodes(side).iter().map(|&k| e.nodes[k]);
                sides
                    .entry((na.min(nb), na.max(nb)))
                    .or_default()
                    .push((ei, na, inner.collect()));
            }
        }
        // Lines and points.
        let line_kind = match kind {
            ElementKind::T3 => 1,
            ElementKind::T6 => 8,
            ElementKind::T10 => 26,
        };
        let mut edge_sets: BTreeMap<String, Vec<Edge>> = BTreeMap::new();
        let mut node_sets: BTreeMap<String, BTreeSet<usize>> = BTreeMap::new();
        let mut set_dims: BTreeMap<String, u8> = BTreeMap::new();
        let mut claim = |name: &str, dim: u8, line: usize| -> Result<(), MeshError> {
            match set_dims.get(name) {
                Some(&d) if d != dim => Err(self.err(
                    line,
                    format!("expected distinct names for physical groups of different dimensions, found '{name}' for a {d}D and a {dim}D group"),
                )),
                _ => {
                    set_dims.insert(name.to_string(), dim);
                    Ok(())
                }
            }
        };
        if name_is_reserved(names) {
            return Err(self.err(
                names_line,
                "expected no physical group named 'all' (it is the set of every node), found one",
            ));
        }
        for e in raw.iter().filter(|e| e.dim < 2) {
            let phys = phys_of(e.dim, e.entity, e.line)?;
            if phys.is_empty() {
                continue;
            }
            if e.dim == 1 && e.kind != line_kind {
                return Err(self.err(
                    e.line,
                    format!("expected lines of type {line_kind} ({}) to match the {kind:?} triangles, found type {} ({})", element_type_name(line_kind), e.kind, element_type_name(e.kind)),
                ));
            }
            let mut nodes = Vec::new();
            for &t in &e.nodes {
                let fi = resolve(t, e.line)?;
                match used[fi] {
                    Some(i) => nodes.push(i),
                    None => {
                        return Err(self.err(
                            e.line,
                            format!("expected the nodes of element {} to belong to a triangle, found node {t} in none", e.tag),
                        ))
                    }
                }
            }
            let edge = if e.dim == 1 {
                let key = (nodes[0].min(nodes[1]), nodes[0].max(nodes[1]));
                let Some(adj) = sides.get(&key) else {
                    return Err(self.err(
                        e.line,
                        format!("expected line {} to be a side of a triangle, found nodes {:?} joined by no triangle", e.tag, e.nodes),
                    ));
                };
                // The line's inner nodes, from its first node, must be the triangle side's
                // (which run from the side's counter-clockwise start).
                let inner = &nodes[2..];
                let matches = |s: &Side| {
                    if s.1 == nodes[0] {
                        s.2.as_slice() == inner
                    } else {
                        s.2.iter().rev().eq(inner.iter())
                    }
                };
                if !adj.iter().all(matches) {
                    return Err(self.err(
                        e.line,
                        format!("expected the inner nodes of line {} to be the triangle side's, in order from its first node, found nodes {:?}", e.tag, &e.nodes[2..]),
                    ));
                }
                if nodes[0] == nodes[1] {
                    return Err(self.err(
                        e.line,
                        format!(
                            "expected a line between two nodes, found line {} degenerate",
                            e.tag
                        ),
                    ));
                }
                let mut n = nodes.clone();
                if adj.len() == 1 && adj[0].1 == n[0] {
                    // The triangle runs a -> b counter-clockwise: it is on the left; flip so
                    // it is on the right (right-hand normal into the body), the inner nodes
                    // with it.
                    n.swap(0, 1);
                    n[2..].reverse();
                }
                Some(Edge { nodes: n })
            } else {
                None
            };
            for &t in phys {
                let name = group_name(e.dim, t);
                claim(&name, e.dim, e.line)?;
                node_sets
                    .entry(name.clone())
                    .or_default()
                    .extend(nodes.iter().copied());
                if let Some(edge) = &edge {
                    edge_sets.entry(name).or_default().push(edge.clone());
                }
            }
        }
        for (ei, phys) in tri_groups.iter().enumerate() {
            for &t in phys {
                let name = group_name(2, t);
                claim(&name, 2, tri_lines[ei])?;
                node_sets
                    .entry(name)
                    .or_default()
                    .extend(mesh.elements[ei].nodes.iter().copied());
            }
        }
        // Physical groups named in $PhysicalNames but holding no element.
        for (&(d, t), n) in names {
            if !set_dims.contains_key(n) && (d != 2 || !material_of_group.contains_key(&t)) {
                return Err(self.err(
                    names_line,
                    format!("expected elements in physical group '{n}' (dimension {d}, tag {t}), found none"),
                ));
            }
        }
        mesh.node_sets = node_sets
            .into_iter()
            .map(|(k, v)| (k, v.into_iter().collect()))
            .collect();
        mesh.node_sets
            .insert("all".to_string(), (0..mesh.nodes.len()).collect());
        mesh.edge_sets = edge_sets.into_iter().map(|(k, v)| (k, chain(v))).collect();
        mesh.check().map_err(|m| self.err(0, m))?;
        Ok(mesh)
    }
}

fn name_is_reserved(names: &BTreeMap<(u8, i64), String>) -> bool {
    names.values().any(|n| n == "all")
}

/// Orders edges into chains along the curve: each chain starts at an edge whose start is no
/// other edge's end; closed loops follow, from their first edge in file order.
fn chain(edges: Vec<Edge>) -> Vec<Edge> {
    let mut by_start: HashMap<usize, Vec<usize>> = HashMap::new();
    let ends: BTreeSet<usize> = edges.iter().map(|e| e.nodes[1]).collect();
    for (i, e) in edges.iter().enumerate() {
        by_start.entry(e.nodes[0]).or_default().push(i);
    }
    for v in by_start.values_mut() {
        v.reverse();
    }
    let mut done = vec![false; edges.len()];
    let mut out = Vec::with_capacity(edges.len());
    let starts: Vec<usize> = (0..edges.len())
        .filter(|&i| !ends.contains(&edges[i].nodes[0]))
        .chain(0..edges.len())
        .collect();
    for s in starts {
        if done[s] {
            continue;
        }
        let mut cur = s;
        loop {
            done[cur] = true;
            out.push(edges[cur].clone());
            let next = by_start.get_mut(&edges[cur].nodes[1]).and_then(|v| {
                while let Some(&i) = v.last() {
                    if done[i] {
                        v.pop();
                    } else {
                        return Some(i);
                    }
                }
                None
            });
            match next {
                Some(i) => cur = i,
                None => break,
            }
        }
    }
    out
}
