//! Physics: FE beam, vehicles, road profiles, the coupled Wilson-θ solver and
//! crossings (MODEL.md §1–7). Knows nothing of wavelets.

// Index loops mirror the matrix notation of MODEL.md and keep the hot loops fused.
#![allow(clippy::needless_range_loop)]

pub mod apparent_profile;
pub mod beam;
pub mod bridge;
pub mod contact;
pub mod contact_point;
pub mod crossing;
pub mod damage;
pub mod fleet;
pub mod grid;
pub mod lanes;
pub mod limits;
pub mod locked;
pub mod position;
pub mod road;
pub mod supports;
pub mod traffic;
pub mod vehicle;
pub mod wilson;
