//! # epcontact
//!
//! A verification-and-validation suite for 2D plane-strain elastoplastic contact analysis, built
//! around a solver in which plasticity (piecewise-linear yield surfaces) and frictional contact
//! are complementarity conditions: each load increment is one linear complementarity problem,
//! reduced by the Schur complement and solved by Lemke's algorithm, with no Newton iterations
//! (the seed paper, *On the mathematical modeling for elastoplastic contact problem and its
//! solution by quadratic programming*, Elsevier Science, 2001, eq. 42-62; "the paper" in the
//! docs).
//!
//! The flow: scene -> [`mesh::Mesh`] + materials + contacts + loads -> [`model::Model`] ->
//! for each increment: points emit conditions ([`point`], [`contact`]) -> [`assembly`] (K once,
//! C, Phi, U, d, q) -> [`reduction`] -> [`lcp`] (Lemke, certificate) -> state update
//! ([`stepping`]) -> quantities -> comparison with `reference/<scene>` -> `reports/`.
//! [`newton`] solves the same increments by conventional Newton-Raphson (return mapping per
//! point, consistent tangent), for the performance study ([`perf`]).

// `!(x > 0.0)` is used on purpose in input checks: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod assembly;
pub mod benchmark;
pub mod contact;
pub mod element;
pub mod lcp;
pub mod material;
pub mod mesh;
pub mod model;
pub mod newton;
pub mod output;
pub mod perf;
pub mod point;
pub mod reduction;
pub mod reference;
pub mod report;
pub mod run;
pub mod scene;
pub mod stepping;
pub mod stress;
pub mod validate;
