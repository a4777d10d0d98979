//! Rigid structures: polygons in the x–z (or r–z) plane that touch soil and
//! water through frictional sliding contact (method.md §3), each fixed, moved at
//! a prescribed velocity, or driven by a target load (servo of Eq. 52–53 or
//! Newton's law).

pub mod body;
pub mod body_contact;
pub mod buried_faces;
pub mod contact;
mod from_scene;
pub mod polygon;

pub use body::{Body, Motion};
pub use from_scene::{bodies_of, body_polygon};
pub use polygon::{polygon_area, spudcan_profile, Polygon};
