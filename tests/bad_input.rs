//! Bad input never panics and always says where and what: a corpus of bad scene and mesh files
//! with expected message fragments (`tests/bad_inputs/expected.toml`), and proptest fuzzing of
//! both readers (byte-wise and line-wise mutations of valid files, and random text).

use epcontact::mesh::gmsh::{parse_msh, read_msh};
use epcontact::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use std::path::{Path, PathBuf};

const DIR: &str = "tests/bad_inputs";

/// Reads and builds a scene, or reads a mesh: the error message, if any.
fn outcome(path: &Path) -> Option<String> {
    if path.extension().is_some_and(|e| e == "msh") {
        read_msh(path).err().map(|e| e.to_string())
    } else {
        match Scene::read(path) {
            Err(e) => Some(e.to_string()),
            Ok(s) => s.build(path).err().map(|e| e.to_string()),
        }
    }
}

#[test]
fn corpus_of_bad_inputs() {
    let text = std::fs::read_to_string(Path::new(DIR).join("expected.toml")).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let mut checked = 0;
    for (file, frags) in &table {
        let path = PathBuf::from(DIR).join(file);
        assert!(path.exists(), "{file} listed but missing");
        let msg = outcome(&path).unwrap_or_else(|| panic!("{file}: expected an error, got none"));
        if std::env::var("SHOW").is_ok() {
            println!("MSG {file}: {msg}");
            continue;
        }
        assert!(
            msg.contains(file.as_str()),
            "{file}: message does not name the file: {msg}"
        );
        for f in frags.as_array().unwrap() {
            let f = f.as_str().unwrap();
            assert!(msg.contains(f), "{file}: expected '{f}' in: {msg}");
        }
        println!("{file}: {msg}");
        checked += 1;
    }
    // every bad file of the directory is listed (square.msh is the valid mesh the scenes use)
    for entry in std::fs::read_dir(DIR).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name != "expected.toml" && name != "square.msh" {
            assert!(table.contains_key(&name), "{name} is not in expected.toml");
        }
    }
    assert!(checked >= 20, "{checked}");
    println!("{checked} bad inputs checked");
}

#[test]
fn corpus_base_files_are_valid() {
    assert!(read_msh(&Path::new(DIR).join("square.msh")).is_ok());
}

/// Mutations of a text: (kind, position, byte).
fn mutations() -> impl Strategy<Value = Vec<(u8, usize, u8)>> {
    prop::collection::vec((0u8..8, any::<usize>(), any::<u8>()), 1..5)
}

const TOKENS: [&str; 12] = [
    "0",
    "-1",
    "4.1",
    "$Nodes",
    "$EndNodes",
    "\"x\"",
    "1e308",
    "nan",
    "99999999999999999999",
    "9",
    "2",
    " ",
];

fn mutate(base: &str, ops: &[(u8, usize, u8)]) -> String {
    let mut bytes = base.as_bytes().to_vec();
    let mut lines: Vec<String>;
    for &(kind, pos, b) in ops {
        match kind {
            // byte-wise: replace, insert, delete
            0..=2 if !bytes.is_empty() => {
                let i = pos % bytes.len();
                match kind {
                    0 => bytes[i] = b,
                    1 => bytes.insert(i, b),
                    _ => {
                        bytes.remove(i);
                    }
                }
            }
            // line-wise: delete, duplicate, swap, replace with a token, insert a token
            _ => {
                let text = String::from_utf8_lossy(&bytes).into_owned();
                lines = text.lines().map(str::to_string).collect();
                if lines.is_empty() {
                    continue;
                }
                let i = pos % lines.len();
                let j = (pos / 7 + b as usize) % lines.len();
                let tok = TOKENS[b as usize % TOKENS.len()].to_string();
                match kind {
                    3 => {
                        lines.remove(i);
                    }
                    4 => {
                        let l = lines[i].clone();
                        lines.insert(i, l);
                    }
                    5 => lines.swap(i, j),
                    6 => lines[i] = tok,
                    _ => {
                        let mut words: Vec<String> =
                            lines[i].split(' ').map(str::to_string).collect();
                        let k = (b as usize) % (words.len() + 1);
                        words.insert(k, tok);
                        lines[i] = words.join(" ");
                    }
                }
                bytes = (lines.join("\n") + "\n").into_bytes();
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

/// Fuzzes the mesh reader: every outcome is Ok or an error naming the file; never a panic.
fn fuzz_msh(base: &str, cases: u32) -> usize {
    let count = Cell::new(0usize);
    let path = Path::new("fuzz/mesh.msh");
    runner(cases)
        .run(&mutations(), |ops| {
            count.set(count.get() + 1);
            let text = mutate(base, &ops);
            if let Err(e) = parse_msh(&text, path) {
                let m = e.to_string();
                prop_assert!(m.contains("fuzz/mesh.msh:") && m.len() > 20, "{}", m);
            }
            Ok(())
        })
        .unwrap();
    count.get()
}

fn fuzz_random_text(cases: u32, as_mesh: bool) -> usize {
    let count = Cell::new(0usize);
    let path = Path::new(if as_mesh {
        "fuzz/random.msh"
    } else {
        "fuzz/random.toml"
    });
    let name = path.to_str().unwrap();
    let strategy = prop_oneof![
        "(\\$[A-Za-z]{0,12}\n|[0-9 .\n-]{0,40}|[ -~\n]{0,40}){0,12}",
        ".{0,200}",
        "([a-z_]{1,8} = [0-9\"\\[\\]., a-z]{0,12}\n|\\[\\[?[a-z_.]{1,10}\\]\\]?\n){0,10}",
    ];
    runner(cases)
        .run(&strategy, |text| {
            count.set(count.get() + 1);
            let err = if as_mesh {
                parse_msh(&text, path).err().map(|e| e.to_string())
            } else {
                match Scene::parse(&text, path) {
                    Err(e) => Some(e.to_string()),
                    Ok(s) => s.build(path).err().map(|e| e.to_string()),
                }
            };
            if let Some(m) = err {
                prop_assert!(m.contains(name), "{}", m);
            }
            Ok(())
        })
        .unwrap();
    count.get()
}

/// Fuzzes the scene reader and builder with mutations of a valid scene next to `square.msh`.
fn fuzz_scene(base: &str, cases: u32) -> usize {
    let count = Cell::new(0usize);
    let path = PathBuf::from(DIR).join("fuzz-scene.toml");
    runner(cases)
        .run(&mutations(), |ops| {
            count.set(count.get() + 1);
            let text = mutate(base, &ops);
            let err = match Scene::parse(&text, &path) {
                Err(e) => Some(e.to_string()),
                Ok(s) => {
                    // keep generated meshes small: skip scenes a mutation made huge
                    let huge = text.contains("cells") && text.len() > base.len() + 64;
                    if huge {
                        None
                    } else {
                        s.build(&path).err().map(|e| e.to_string())
                    }
                }
            };
            if let Some(m) = err {
                prop_assert!(m.contains("fuzz-scene.toml"), "{}", m);
            }
            Ok(())
        })
        .unwrap();
    count.get()
}

const SCENE: &str = r#"id = "fuzz"
title = "fuzz"
[mesh]
generator = "gmsh"
file = "square.msh"
materials = ["block"]
[[material]]
young = 1.0e6
poisson = 0.3
plastic = { cohesion = 1.0e3, friction_angle = 10.0, planes = 6 }
[[support]]
set = "bottom"
y = 0.0
[[support]]
set = "left"
x = 0.0
[[traction]]
set = "bottom"
pressure = 1.0
[[nodal_force]]
set = "corner"
value = [1.0, 0.0]
[[rigid_body]]
name = "punch"
y = -1.0e-3
[[contact]]
set = "bottom"
against = "punch"
point = [0.0, 0.0]
normal = [0.0, 1.0]
normal_stiffness = 1.0e9
friction = 0.2
[load]
factors = [1.0]
"#;

const RECTANGLE: &str = r#"id = "fuzz"
title = "fuzz"
[mesh]
generator = "rectangle"
pattern = "crossed"
x = { from = 0.0, segments = [{ to = 1.0, cells = 2, ratio = 2.0 }] }
y = { from = 0.0, segments = [{ to = 1.0, cells = 2 }] }
[[material]]
young = 1.0e6
poisson = 0.3
[[support]]
set = "bottom"
y = 0.0
[[traction]]
set = "top"
value = [0.0, -1.0]
[load]
factors = [1.0, 0.5]
"#;

fn square() -> String {
    std::fs::read_to_string(Path::new(DIR).join("square.msh")).unwrap()
}

#[test]
fn fuzz_quick() {
    // a short run of every fuzzer for `make test` feedback; the full run is `fuzz_100k`.
    let n = fuzz_msh(&square(), 500)
        + fuzz_random_text(200, true)
        + fuzz_random_text(200, false)
        + fuzz_scene(SCENE, 300);
    assert!(n >= 1200);
}

#[test]
fn fuzz_100k() {
    let t = std::time::Instant::now();
    let example = std::fs::read_to_string("examples/gmsh/footing.msh").unwrap();
    let counts = [
        ("mesh: mutations of square.msh", fuzz_msh(&square(), 45_000)),
        ("mesh: mutations of footing.msh", fuzz_msh(&example, 1_000)),
        ("mesh: random text", fuzz_random_text(12_000, true)),
        (
            "scene: mutations of a gmsh scene",
            fuzz_scene(SCENE, 22_000),
        ),
        (
            "scene: mutations of a rectangle scene",
            fuzz_scene(RECTANGLE, 10_000),
        ),
        ("scene: random text", fuzz_random_text(10_000, false)),
    ];
    let total: usize = counts.iter().map(|c| c.1).sum();
    for (what, n) in &counts {
        println!("{what}: {n} inputs");
    }
    println!(
        "fuzzed {total} inputs in {:.1} s, no panic",
        t.elapsed().as_secs_f64()
    );
    assert!(total >= 100_000, "{total}");
}

/// A load that overflows f64 (the contact patch block's 1e6 N/m plate force times 1e300) leaves the
/// equilibrium residual NaN: the increment is a numerical breakdown, never `Solved`.
#[test]
fn a_load_beyond_f64_is_a_breakdown() {
    use epcontact::lcp::LcpStatus;
    use epcontact::stepping::{Analysis, SolverSettings};
    let path = Path::new("reference/patch-block-contact/scene.toml");
    let (_, model) = Scene::read(path).unwrap().build(path).unwrap();
    let mut an = Analysis::new(model).unwrap();
    let rec = an.step(1e300, &SolverSettings::default());
    assert!(rec.equilibrium.is_nan(), "{rec:?}");
    assert_eq!(rec.status, LcpStatus::NumericalBreakdown);
    assert!(!rec.ok());
}

/// A reference folder without scenes is an error, not "0 passed": a wrong `--reference` must
/// not look like a passing suite.
#[test]
fn a_reference_folder_without_scenes_is_an_error() {
    let dir = std::env::temp_dir().join(format!("epcontact-empty-ref-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let err = epcontact::validate::validate(&dir, &dir.join("reports"), &[])
        .err()
        .expect("an empty reference folder must fail");
    assert!(err.contains("no scenes in"), "{err}");
    assert!(!dir.join("reports").exists(), "nothing may be written");
    std::fs::remove_dir_all(&dir).unwrap();
}
