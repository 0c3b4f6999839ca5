//! What a controller is given so that the machine moves where the calibrated model says
//! (docs/FORMATS.md, "Deploy to LinuxCNC", "Controllers that take poses"). Pure arithmetic
//! on [`Robot`](crate::model::Robot)s, no I/O: each controller target is a module that turns
//! a calibrated robot into the numbers that controller takes, and back where it has a config
//! to start from. `linuxcnc` is LinuxCNC's `genhexkins` (joints, home, limits and a
//! compensation table per leg); `poses` is every controller that runs its own nominal
//! kinematics and takes a pose. A new target (a vendor's correction table, another open
//! kinematics) goes beside them; reading and writing its files goes in `io`.

pub mod linuxcnc;
pub mod poses;
