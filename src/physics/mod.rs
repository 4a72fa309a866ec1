//! Physics: FE beam, vehicles, road profiles, coupled Wilson-θ solver, crossings.
