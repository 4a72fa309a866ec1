//! Probability of detection (POD) after MIL-HDBK-1823A: the pure numerics of
//! its two models, fitted to (ln a, response) pairs with no I/O.
//!
//! [`fit`] holds the handbook's â-vs-a regression (ln â linear in ln a,
//! left-censored at a recording floor) and its hit/miss GLM (logit or probit
//! in ln a), the POD curve either implies, a_p (a90 and friends) with Wald
//! bounds by the delta method, and the likelihood-ratio bound on a_p that the
//! handbook recommends for hit/miss data.
pub mod analysis;
pub mod fit;
pub mod write;
