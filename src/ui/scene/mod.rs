//! Builds the renderer's [`Scene`] from the model: the one place where the core's nalgebra
//! f64 becomes glam f32. Knows the look of things (colours, sizes), not how they are drawn.
//! One file a picture: `workbench` the robot with its measured poses (the 3D view),
//! `overlays` what the analyses and the live measurement add to it, `machine` the import
//! wizard's view of the CMM's features in machine coordinates; `convert` what they share.

mod convert;
mod machine;
mod overlays;
#[cfg(test)]
mod tests;
mod workbench;

pub use convert::{empty_scene, v3, world_from_pose};

pub use machine::{McsSceneInput, TableGrid, build_mcs_scene, mcs_bounds, table_grid};
pub use overlays::{add_cloud, add_ghost_platforms, add_map_tiles, add_pivot, add_touched_points};
pub use workbench::{
    DETAIL_LIMIT, SceneInput, build_scene, grid_mm, measured_bounds, scene_bounds,
};
