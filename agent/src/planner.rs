//! Path planning on the scenario's free space: the occupancy grid and its
//! A* planner live in [`world_mirror::grid`] (shared with the mission
//! gateway's reachability check); this module keeps the agent's paths to
//! them (`crate::planner::Grid`, …).

pub use world_mirror::grid::*;
