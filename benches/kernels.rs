//! Criterion benchmarks of the solver's kernels (`cargo bench --bench kernels`), short runs:
//! assembly of K (from triplets, in full with its factorization, and reassembled on K's kept
//! sparsity and symbolic factorization as a Newton tangent is), its sparse Cholesky
//! factorization (symbolic + numeric, and numeric alone),
//! Lemke on LCPs of m = 200..500 (random SPD ones and the largest LCP of a real footing run in
//! that range; the pivot count is in the benchmark's name, so time / pivots is the cost per
//! pivot), the primal-dual active-set predictor + warm Lemke on the same LCPs, and the column
//! formation K^-1 Phi (a block solve of k columns).
//!
//! Models: `reference/hertz-tubes/scene.toml` (T3 crossed, about 22k free dofs) for K, and the
//! `prandtl-footing` scene (phi = 0, its T10 mesh, displacement control) for the real LCP.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use epcontact::assembly::{DofMap, Stiffness};
use epcontact::lcp::pdas::solve_pdas_lemke;
use epcontact::lcp::{solve_lemke, Lcp, LemkeSettings};
use epcontact::perf::runs::{build, level_scene, Study};
use epcontact::scene::Scene;
use epcontact::stepping::{Analysis, SolverSettings};
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rand::{Rng, SeedableRng};
use std::borrow::Cow;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn scene(id: &str) -> (Scene, std::path::PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reference")
        .join(id)
        .join("scene.toml");
    (Scene::read(&path).expect("scene"), path)
}

fn hertz_model() -> (epcontact::model::Model, DofMap) {
    let (s, path) = scene("hertz-tubes");
    let (model, _) = build(&s, &path, Study::Hertz).expect("model");
    let constrained: Vec<usize> = model.prescribed.iter().map(|p| p.0).collect();
    let map = DofMap::new(model.ndof, &constrained);
    (model, map)
}

fn triplets(model: &epcontact::model::Model, map: &DofMap) -> Vec<Triplet<usize, usize, f64>> {
    let mut trip = Vec::new();
    for p in &model.points {
        let ke = p.stiffness();
        for (a, &ga) in p.dofs.iter().enumerate() {
            let Some(fa) = map.free[ga] else { continue };
            for (b, &gb) in p.dofs.iter().enumerate() {
                if let Some(fb) = map.free[gb] {
                    trip.push(Triplet::new(fa, fb, ke[(a, b)]));
                }
            }
        }
    }
    trip
}

fn random_spd(m: usize, seed: u64) -> Lcp {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let a = Mat::from_fn(m, m, |_, _| rng.random_range(-1.0..1.0));
    let mut mm = &a * a.transpose();
    for i in 0..m {
        mm[(i, i)] += 0.1 * m as f64;
    }
    // Mostly violated: about one pivot per condition.
    let q = (0..m).map(|_| rng.random_range(-1.0..0.2)).collect();
    Lcp { m: mm, q }
}

/// The largest LCP with 200 <= m <= 500 of a `fast` footing run (level scale 0.71), or the
/// largest one below if none reaches 200.
fn footing_lcp() -> Lcp {
    let (base, path) = scene("prandtl-footing");
    let s = level_scene(&base, Study::Footing, 0.71);
    let (model, _) = build(&s, &path, Study::Footing).expect("model");
    let mut an = Analysis::new(model).expect("analysis");
    let settings = SolverSettings::default();
    let mut best: Option<Lcp> = None;
    for &f in &s.load.factors {
        let rec = an.step_with(
            f,
            &settings,
            Some(&mut |_, lcp, _| {
                let m = lcp.q.len();
                let better = m <= 500 && best.as_ref().is_none_or(|b| m > b.q.len());
                if better {
                    best = Some(lcp.clone());
                }
            }),
        );
        if !rec.ok() {
            break;
        }
    }
    best.expect("the footing run solved at least one LCP")
}

fn kernels(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let (model, map) = hertz_model();
    let n = map.nfree;
    let trip = triplets(&model, &map);
    let k = SparseColMat::try_new_from_triplets(n, n, &trip).expect("K");

    let mut g = c.benchmark_group("stiffness");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function(format!("assemble_triplets_hertz_{n}dofs"), |b| {
        b.iter(|| {
            let t = triplets(black_box(&model), &map);
            SparseColMat::try_new_from_triplets(n, n, &t).expect("K")
        })
    });
    g.bench_function(format!("cholesky_symbolic_numeric_{n}dofs"), |b| {
        b.iter(|| {
            let s = SymbolicLlt::try_new(k.symbolic(), Side::Lower).expect("symbolic");
            Llt::try_new_with_symbolic(s, k.as_ref(), Side::Lower).expect("numeric")
        })
    });
    let symbolic = SymbolicLlt::try_new(k.symbolic(), Side::Lower).expect("symbolic");
    g.bench_function(format!("cholesky_numeric_{n}dofs"), |b| {
        b.iter(|| Llt::try_new_with_symbolic(symbolic.clone(), k.as_ref(), Side::Lower))
    });
    g.bench_function(format!("stiffness_assemble_total_{n}dofs"), |b| {
        b.iter(|| Stiffness::assemble(&model.points, map.clone()).expect("K"))
    });
    let stiff = Stiffness::assemble(&model.points, map.clone()).expect("K");
    g.bench_function(format!("stiffness_reassemble_numeric_{n}dofs"), |b| {
        b.iter(|| {
            stiff
                .reassemble(&model.points, |_, p| Cow::Owned(p.stiffness()), true)
                .expect("K")
        })
    });
    for cols in [1usize, 50, 200] {
        let rhs = Mat::from_fn(n, cols, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
        g.bench_function(format!("columns_kinv_phi_{cols}cols_{n}dofs"), |b| {
            b.iter_batched_ref(
                || rhs.clone(),
                |x| stiff.solve_in_place(x),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();

    let settings = LemkeSettings::default();
    let mut g = c.benchmark_group("lemke");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let mut cases: Vec<(String, Lcp)> = [200usize, 350, 500]
        .iter()
        .map(|&m| (format!("random_spd_m{m}"), random_spd(m, m as u64)))
        .collect();
    let real = footing_lcp();
    cases.push((format!("footing_m{}", real.q.len()), real));
    for (name, lcp) in &cases {
        let cold = solve_lemke(lcp, &settings);
        let (warm, info) = solve_pdas_lemke(lcp, &settings, None, 50);
        let agree = cold
            .z
            .iter()
            .zip(&warm.z)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: cold Lemke {:?} in {} pivots; pdas {} iterations (converged {}) + warm Lemke {} pivots; max |z_cold - z_pdas| = {agree:.1e}",
            cold.status, cold.pivots, info.iterations, info.converged, warm.pivots
        );
        g.bench_function(format!("cold_{name}_{}pivots", cold.pivots), |b| {
            b.iter(|| solve_lemke(black_box(lcp), &settings))
        });
        g.bench_function(
            format!("pdas_then_warm_{name}_{}pivots", warm.pivots),
            |b| b.iter(|| solve_pdas_lemke(black_box(lcp), &settings, None, 50)),
        );
    }
    g.finish();
}

// No plots: criterion's plotters backend needs system fonts, which this machine does not have.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = kernels
}
criterion_main!(benches);
