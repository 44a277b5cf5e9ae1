//! The scene format: one TOML file describes a problem (mesh, materials, supports, loads, rigid
//! bodies, contacts, load schedule) that both the validation harness and users run. Unknown
//! fields are rejected. Every field, its unit and its default are documented in `docs/scene-format.md`.

use crate::contact::{ContactElement, Counterpart, ExactContact};
use crate::material::Material;
use crate::mesh::generate::{annular_sector, rectangle, Axis, Pattern};
use crate::mesh::gmsh::{read_msh_with, MaterialMap};
use crate::mesh::Mesh;
use crate::model::Model;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// An input error: which file, where, and how to fix it.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: cannot read the scene file: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax or an unknown / missing / mistyped field.
    #[error("{path}: {message}")]
    Parse {
        /// File.
        path: PathBuf,
        /// The toml crate's message (it names the line, column and field).
        message: String,
    },
    /// A value that parses but makes no sense.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// The field, e.g. `material[0].poisson`.
        field: String,
        /// What was expected and what was found.
        message: String,
    },
}

/// A scene file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene id (kebab-case), e.g. `hertz-tubes`.
    pub id: String,
    /// One-line title.
    pub title: String,
    /// The mesh.
    pub mesh: MeshSpec,
    /// Materials; elements refer to them by index (generated meshes use material 0).
    pub material: Vec<Material>,
    /// Prescribed displacements on node sets.
    #[serde(default)]
    pub support: Vec<Support>,
    /// Edge tractions.
    #[serde(default)]
    pub traction: Vec<Traction>,
    /// Nodal forces on node sets.
    #[serde(default)]
    pub nodal_force: Vec<NodalForce>,
    /// Rigid bodies with their own translation dofs.
    #[serde(default)]
    pub rigid_body: Vec<RigidBody>,
    /// Contact surfaces.
    #[serde(default)]
    pub contact: Vec<ContactSpec>,
    /// The load schedule.
    pub load: LoadSchedule,
    /// Post-processing parameters of the benchmark this scene belongs to (read by
    /// [`crate::benchmark`]); ignored by `epcontact run`.
    #[serde(default)]
    pub benchmark: Option<toml::Table>,
}

/// How the mesh is made.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, tag = "generator", rename_all = "kebab-case")]
pub enum MeshSpec {
    /// A rectangle with sides `bottom`, `right`, `top`, `left`.
    Rectangle {
        /// x axis (m).
        x: Axis,
        /// y axis (m).
        y: Axis,
        /// Cell split.
        pattern: Pattern,
    },
    /// An annular sector with sides `inner`, `outer`, `start` (first angle), `end`.
    Annulus {
        /// Radial axis (m).
        radius: Axis,
        /// Angular axis (degrees, counter-clockwise from +x).
        angle: Axis,
        /// Cell split.
        pattern: Pattern,
    },
    /// A Gmsh `.msh` 4.1 ASCII file (see [`crate::mesh::gmsh`]): 2D physical groups are
    /// materials, 1D groups edge and node sets, 0D groups node sets.
    Gmsh {
        /// The `.msh` file, relative to the scene file's directory (or absolute).
        file: PathBuf,
        /// 2D physical group names in `[[material]]` order: the group named `materials[i]`
        /// uses `material[i]`. Absent: groups in increasing physical tag order.
        #[serde(default)]
        materials: Option<Vec<String>>,
    },
}

/// Prescribed displacement components on a node set, per unit load factor (m). A component left
/// out is free; `0.0` fixes it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    /// Node set name.
    pub set: String,
    /// x displacement per unit load factor.
    #[serde(default)]
    pub x: Option<f64>,
    /// y displacement per unit load factor.
    #[serde(default)]
    pub y: Option<f64>,
}

/// A traction on an edge set, per unit load factor: either a vector (Pa) or a normal pressure
/// (Pa, positive pushing along the edge's right-hand normal of its node order).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traction {
    /// Edge set name.
    pub set: String,
    /// Traction vector (Pa).
    #[serde(default)]
    pub value: Option<[f64; 2]>,
    /// Normal pressure (Pa) along the right-hand normal of the edge order.
    #[serde(default)]
    pub pressure: Option<f64>,
}

/// A force on every node of a node set, per unit load factor (N per unit thickness, each node).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodalForce {
    /// Node set name.
    pub set: String,
    /// Force vector per node.
    pub value: [f64; 2],
}

/// A rigid body: two translation dofs; each either prescribed (m per unit load factor) or loaded.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBody {
    /// Name that contacts refer to.
    pub name: String,
    /// Prescribed x translation per unit load factor (absent: free).
    #[serde(default)]
    pub x: Option<f64>,
    /// Prescribed y translation per unit load factor (absent: free).
    #[serde(default)]
    pub y: Option<f64>,
    /// Force on the body per unit load factor (N per unit thickness).
    #[serde(default)]
    pub force: [f64; 2],
}

/// Contact elements on the nodes of an edge set of body 1 against a flat surface of body 2.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Edge set of body 1 (tributary lengths come from its edges: L/2 per end node for linear
    /// edges, L/6, L/6, 2L/3 for quadratic ones).
    pub set: String,
    /// `ground` (a fixed rigid obstacle) or the name of a rigid body.
    pub against: String,
    /// A point of body 2's surface (m); the clearance of each node is (x - point) . normal.
    pub point: [f64; 2],
    /// Outward unit normal of body 2.
    pub normal: [f64; 2],
    /// Normal stiffness E_n per unit length (Pa/m); required unless `exact`.
    #[serde(default)]
    pub normal_stiffness: f64,
    /// Tangential stiffness E_t per unit length (Pa/m); defaults to the normal stiffness.
    #[serde(default)]
    pub tangential_stiffness: Option<f64>,
    /// Coulomb coefficient mu (0: frictionless).
    #[serde(default)]
    pub friction: f64,
    /// Only nodes whose clearance is at most this (m) get an element.
    #[serde(default)]
    pub max_clearance: Option<f64>,
    /// Exact (rigid, Signorini) contact instead of the penalty element (frictionless only).
    #[serde(default)]
    pub exact: bool,
}

/// The load schedule: the load factors reached at the end of each increment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSchedule {
    /// Load factors, in order (unloading allowed).
    pub factors: Vec<f64>,
}

/// The first float of a TOML tree that is not finite (`nan`, `inf` are TOML floats), with its
/// field path (`traction[0].value[1]`).
fn first_non_finite(v: &toml::Value, at: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some((at, *x)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_non_finite(x, format!("{at}[{i}]"))),
        toml::Value::Table(t) => t.iter().find_map(|(k, x)| {
            let sub = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            first_non_finite(x, sub)
        }),
        _ => None,
    }
}

fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        path: path.to_path_buf(),
        field: field.into(),
        message: message.into(),
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn read(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Scene::parse(&text, path)
    }

    /// Parses and validates scene text (`path` is used in messages).
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let parse_error = |e: toml::de::Error| SceneError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let scene: Scene = toml::from_str(text).map_err(parse_error)?;
        // Parsed twice: deserializing from text keeps the line numbers in the messages of
        // unknown or mistyped fields; the table gives the paths of non-finite numbers.
        let table: toml::Table = toml::from_str(text).map_err(parse_error)?;
        if let Some((field, x)) = first_non_finite(&toml::Value::Table(table), String::new()) {
            return Err(invalid(
                path,
                field,
                format!("must be a finite number, found {x}"),
            ));
        }
        scene.validate(path)?;
        Ok(scene)
    }

    fn validate(&self, path: &Path) -> Result<(), SceneError> {
        if self.material.is_empty() {
            return Err(invalid(
                path,
                "material",
                "at least one [[material]] is needed",
            ));
        }
        for (i, m) in self.material.iter().enumerate() {
            m.validate()
                .map_err(|e| invalid(path, format!("material[{i}]"), e))?;
        }
        if let MeshSpec::Gmsh {
            materials: Some(list),
            ..
        } = &self.mesh
        {
            if list.len() != self.material.len() {
                return Err(invalid(
                    path,
                    "mesh.materials",
                    format!(
                        "expected one 2D physical group name per [[material]] ({}), found {} names",
                        self.material.len(),
                        list.len()
                    ),
                ));
            }
            if let Some(dup) = list
                .iter()
                .enumerate()
                .find(|(i, n)| list[..*i].contains(n))
            {
                return Err(invalid(
                    path,
                    "mesh.materials",
                    format!("expected distinct group names, found '{}' twice", dup.1),
                ));
            }
        }
        if self.load.factors.is_empty() || self.load.factors.iter().any(|f| !f.is_finite()) {
            return Err(invalid(
                path,
                "load.factors",
                "a non-empty list of finite load factors is needed",
            ));
        }
        for (i, t) in self.traction.iter().enumerate() {
            if t.value.is_some() == t.pressure.is_some() {
                return Err(invalid(
                    path,
                    format!("traction[{i}]"),
                    "give exactly one of `value` or `pressure`",
                ));
            }
        }
        for (i, c) in self.contact.iter().enumerate() {
            let n = (c.normal[0].powi(2) + c.normal[1].powi(2)).sqrt();
            if !((n - 1.0).abs() <= 1e-9) {
                return Err(invalid(
                    path,
                    format!("contact[{i}].normal"),
                    format!("must be a unit vector, has length {n}"),
                ));
            }
            if !c.exact && !(c.normal_stiffness > 0.0) {
                return Err(invalid(
                    path,
                    format!("contact[{i}].normal_stiffness"),
                    "a positive penalty stiffness is needed unless exact = true",
                ));
            }
            if !c.exact && c.tangential_stiffness.is_some_and(|t| !(t > 0.0)) {
                return Err(invalid(
                    path,
                    format!("contact[{i}].tangential_stiffness"),
                    "must be > 0 (or left out: it defaults to the normal stiffness)",
                ));
            }
            if c.exact && c.friction != 0.0 {
                return Err(invalid(
                    path,
                    format!("contact[{i}].friction"),
                    "exact contact is frictionless: set friction = 0 or exact = false",
                ));
            }
            if !(c.friction >= 0.0) {
                return Err(invalid(
                    path,
                    format!("contact[{i}].friction"),
                    "must be >= 0",
                ));
            }
            if c.against != "ground" && !self.rigid_body.iter().any(|b| b.name == c.against) {
                return Err(invalid(
                    path,
                    format!("contact[{i}].against"),
                    format!(
                        "'{}' is neither `ground` nor a [[rigid_body]] name",
                        c.against
                    ),
                ));
            }
        }
        for (i, b) in self.rigid_body.iter().enumerate() {
            if b.name == "ground" || self.rigid_body[..i].iter().any(|o| o.name == b.name) {
                return Err(invalid(
                    path,
                    format!("rigid_body[{i}].name"),
                    format!(
                        "'{}' is {}: contacts name their body, so give it a name of its own",
                        b.name,
                        if b.name == "ground" {
                            "reserved for the fixed ground"
                        } else {
                            "taken by an earlier rigid body"
                        }
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Builds the mesh; a relative Gmsh `file` is taken relative to the current directory (use
    /// [`Scene::build_mesh_for`] to resolve it against the scene file).
    pub fn build_mesh(&self) -> Result<Mesh, String> {
        self.build_mesh_in(Path::new(""))
    }

    /// Builds the mesh of the scene file `scene_path` (a relative Gmsh `file` is taken relative
    /// to that file's directory).
    pub fn build_mesh_for(&self, scene_path: &Path) -> Result<Mesh, String> {
        self.build_mesh_in(scene_path.parent().unwrap_or(Path::new("")))
    }

    fn build_mesh_in(&self, dir: &Path) -> Result<Mesh, String> {
        let mesh = match &self.mesh {
            MeshSpec::Rectangle { x, y, pattern } => rectangle(x, y, *pattern)?,
            MeshSpec::Annulus {
                radius,
                angle,
                pattern,
            } => annular_sector(radius, angle, *pattern)?,
            MeshSpec::Gmsh { file, materials } => {
                let map = match materials {
                    Some(list) => MaterialMap::ByName(list.clone()),
                    None => MaterialMap::ByTag,
                };
                let mesh = read_msh_with(&dir.join(file), &map).map_err(|e| e.to_string())?;
                if let Some(e) = mesh
                    .elements
                    .iter()
                    .find(|e| e.material >= self.material.len())
                {
                    return Err(format!(
                        "{}: expected at most {} 2D physical groups (one per [[material]]), found a group with material index {}; add [[material]] entries or a `materials` list",
                        dir.join(file).display(),
                        self.material.len(),
                        e.material
                    ));
                }
                mesh
            }
        };
        mesh.check()?;
        Ok(mesh)
    }

    /// Builds the mesh and the model (supports, loads, rigid bodies, contacts).
    pub fn build(&self, path: &Path) -> Result<(Mesh, Model), SceneError> {
        self.build_mapped(path, &|x| x)
    }

    /// [`Scene::build`] with every node moved by `map` before the model is built (node and edge
    /// sets are kept, so `map` must keep boundary nodes on their boundary), e.g. to skew the
    /// elements of a generated mesh. The moved mesh is checked again: an inverted element is
    /// an error.
    pub fn build_mapped(
        &self,
        path: &Path,
        map: &dyn Fn([f64; 2]) -> [f64; 2],
    ) -> Result<(Mesh, Model), SceneError> {
        let mut mesh = self
            .build_mesh_for(path)
            .map_err(|e| invalid(path, "mesh", e))?;
        for x in &mut mesh.nodes {
            *x = map(*x);
        }
        mesh.check().map_err(|e| invalid(path, "mesh", e))?;
        let nn = mesh.nodes.len();
        let mut model = Model::new(&mesh, &self.material, 2 * self.rigid_body.len())
            .map_err(|e| invalid(path, "mesh", e))?;
        // Prescribed value and the support that set it, per dof.
        let mut fixed: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
        for (i, s) in self.support.iter().enumerate() {
            let set = mesh
                .node_set(&s.set)
                .map_err(|e| invalid(path, format!("support[{i}].set"), e))?;
            for &n in set {
                for (j, v) in [s.x, s.y].into_iter().enumerate() {
                    let Some(v) = v else { continue };
                    if let Some(&(w, k)) = fixed.get(&(2 * n + j)).filter(|(w, _)| *w != v) {
                        return Err(invalid(
                            path,
                            format!("support[{i}].{}", ["x", "y"][j]),
                            format!(
                                "node {n} is also in support[{k}] (set '{}') with {} = {w}, \
                                 here {v}: a dof takes one prescribed value; give the \
                                 shared nodes the same value or split the sets",
                                self.support[k].set,
                                ["x", "y"][j]
                            ),
                        ));
                    }
                    fixed.insert(2 * n + j, (v, i));
                }
            }
        }
        let mut fixed: std::collections::BTreeMap<usize, f64> =
            fixed.into_iter().map(|(d, (v, _))| (d, v)).collect();
        for (k, b) in self.rigid_body.iter().enumerate() {
            for (j, v) in [b.x, b.y].into_iter().enumerate() {
                let dof = 2 * nn + 2 * k + j;
                match v {
                    Some(v) => {
                        fixed.insert(dof, v);
                    }
                    None => model.load[dof] += b.force[j],
                }
            }
        }
        model.prescribed = fixed.into_iter().collect();
        for (i, t) in self.traction.iter().enumerate() {
            let edges = mesh
                .edge_set(&t.set)
                .map_err(|e| invalid(path, format!("traction[{i}].set"), e))?;
            match (t.value, t.pressure) {
                (Some(v), _) => model.add_edge_load(&mesh, edges, &|_, _| v),
                (_, Some(p)) => model.add_edge_load(&mesh, edges, &|_, n| [p * n[0], p * n[1]]),
                _ => unreachable!("validated: exactly one of value or pressure"),
            }
        }
        for (i, f) in self.nodal_force.iter().enumerate() {
            let set = mesh
                .node_set(&f.set)
                .map_err(|e| invalid(path, format!("nodal_force[{i}].set"), e))?;
            for &n in set {
                model.load[2 * n] += f.value[0];
                model.load[2 * n + 1] += f.value[1];
            }
        }
        let mut index = 0;
        for (i, c) in self.contact.iter().enumerate() {
            let edges = mesh
                .edge_set(&c.set)
                .map_err(|e| invalid(path, format!("contact[{i}].set"), e))?;
            let counterpart = match self.rigid_body.iter().position(|b| b.name == c.against) {
                Some(k) => Counterpart::Dofs(2 * nn + 2 * k, 2 * nn + 2 * k + 1),
                None => Counterpart::Ground,
            };
            let nodes = tributary_lengths(&mesh, edges);
            let mut kept = 0;
            for &(node, length) in &nodes {
                let x = mesh.nodes[node];
                let clearance =
                    (x[0] - c.point[0]) * c.normal[0] + (x[1] - c.point[1]) * c.normal[1];
                if c.max_clearance.is_some_and(|m| clearance > m) {
                    continue;
                }
                kept += 1;
                let element = ContactElement {
                    dofs: (2 * node, 2 * node + 1),
                    counterpart,
                    normal: c.normal,
                    length,
                    normal_stiffness: c.normal_stiffness,
                    tangential_stiffness: c.tangential_stiffness.unwrap_or(c.normal_stiffness),
                    friction: c.friction,
                    clearance,
                    position: x,
                };
                if c.exact {
                    model.exact.push(ExactContact::new(element));
                } else {
                    model.points.push(element.point(index));
                    index += 1;
                }
            }
            if kept == 0 {
                return Err(invalid(
                    path,
                    format!("contact[{i}].max_clearance"),
                    format!(
                        "no node of set '{}' ({} nodes) has a clearance <= {}: the contact \
                         would have no element; raise max_clearance or check point and normal",
                        c.set,
                        nodes.len(),
                        c.max_clearance.unwrap_or(f64::INFINITY)
                    ),
                ));
            }
        }
        Ok((mesh, model))
    }
}

/// Tributary length of every node of an edge set (sorted by node): L/2 to each end of a linear
/// edge; L/6, L/6, 2L/3 (the consistent weights of a uniform pressure) for a quadratic edge,
/// L/8, L/8, 3L/8, 3L/8 for a cubic one.
pub fn tributary_lengths(mesh: &Mesh, edges: &[crate::mesh::Edge]) -> Vec<(usize, f64)> {
    let mut map = std::collections::BTreeMap::new();
    for e in edges {
        let (a, b) = (mesh.nodes[e.nodes[0]], mesh.nodes[e.nodes[1]]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let w: &[f64] = match e.nodes.len() {
            2 => &[0.5, 0.5],
            3 => &[1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
            _ => &[1.0 / 8.0, 1.0 / 8.0, 3.0 / 8.0, 3.0 / 8.0],
        };
        for (&n, &wi) in e.nodes.iter().zip(w) {
            *map.entry(n).or_insert(0.0) += wi * len;
        }
    }
    map.into_iter().collect()
}
