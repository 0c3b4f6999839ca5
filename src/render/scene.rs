//! Plain per-frame data the renderer draws: camera matrices, instances and lines.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Quat, Vec3, Vec4};

/// The meshes instances can take; each is drawn with one instanced call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// Unit sphere at the origin.
    Sphere,
    /// A coarse unit sphere for markers a few pixels across.
    Marker,
    /// Unit-radius cylinder from z = 0 to z = 1, with caps.
    Cylinder,
    /// Unit-radius cone from its base at z = 0 to its tip at z = 1.
    Cone,
    /// Octahedron of unit radius: a cheap marker for large point clouds.
    Point,
}

impl Shape {
    pub const ALL: [Shape; 5] = [
        Shape::Sphere,
        Shape::Marker,
        Shape::Cylinder,
        Shape::Cone,
        Shape::Point,
    ];
}

/// One drawn copy of a mesh. 80 bytes, read as five vertex attributes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Instance {
    /// Columns of the `world_from_object` matrix.
    pub world_from_object: [[f32; 4]; 4],
    /// Linear RGBA.
    pub color: [f32; 4],
}

impl Instance {
    pub fn new(world_from_object: Mat4, color: [f32; 4]) -> Self {
        Self {
            world_from_object: world_from_object.to_cols_array_2d(),
            color,
        }
    }

    pub fn sphere(center: Vec3, radius: f32, color: [f32; 4]) -> Self {
        Self::new(
            Mat4::from_scale_rotation_translation(Vec3::splat(radius), Quat::IDENTITY, center),
            color,
        )
    }

    /// A cylinder (or cone) of `radius` from `a` to `b`; `None` when they coincide.
    pub fn along(a: Vec3, b: Vec3, radius: f32, color: [f32; 4]) -> Option<Self> {
        let d = b - a;
        let len = d.length();
        if !(len > 1e-9 && len.is_finite()) {
            return None;
        }
        let rot = Quat::from_rotation_arc(Vec3::Z, d / len);
        Some(Self::new(
            Mat4::from_scale_rotation_translation(Vec3::new(radius, radius, len), rot, a),
            color,
        ))
    }

    pub fn translation(&self) -> Vec3 {
        Vec4::from(self.world_from_object[3]).truncate()
    }
}

/// A line-list vertex: position (w unused) and linear RGBA. 32 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    pub position: [f32; 4],
    pub color: [f32; 4],
}

impl LineVertex {
    pub fn new(p: Vec3, color: [f32; 4]) -> Self {
        Self {
            position: [p.x, p.y, p.z, 1.0],
            color,
        }
    }
}

/// Where a frame is seen from: the camera part of a [`Scene`], given apart from it when the
/// content is shared between frames (`Renderer::render_shared`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameCamera {
    pub clip_from_world: Mat4,
    pub eye_position: Vec3,
    /// Direction the light travels, in world coordinates.
    pub light_direction: Vec3,
}

impl FrameCamera {
    /// The camera a scene carries.
    pub fn of(scene: &Scene) -> Self {
        Self {
            clip_from_world: scene.clip_from_world,
            eye_position: scene.eye_position,
            light_direction: scene.light_direction,
        }
    }
}

/// Everything one frame of the 3D view shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Maps world (the robot's base frame, mm) to clip space.
    pub clip_from_world: Mat4,
    pub eye_position: Vec3,
    /// Direction the light travels, in world coordinates.
    pub light_direction: Vec3,
    /// Linear RGBA the view is cleared to.
    pub background: [f32; 4],
    pub spheres: Vec<Instance>,
    pub markers: Vec<Instance>,
    pub cylinders: Vec<Instance>,
    pub cones: Vec<Instance>,
    pub points: Vec<Instance>,
    /// Cylinders drawn after everything else without writing depth, so what lies behind
    /// them (measured frames under a plate) stays visible through them.
    pub translucent_cylinders: Vec<Instance>,
    /// Pairs of vertices.
    pub lines: Vec<LineVertex>,
}

impl Scene {
    pub fn instances(&self, shape: Shape) -> &[Instance] {
        match shape {
            Shape::Sphere => &self.spheres,
            Shape::Marker => &self.markers,
            Shape::Cylinder => &self.cylinders,
            Shape::Cone => &self.cones,
            Shape::Point => &self.points,
        }
    }

    /// An arrow from `a` to `b`: a shaft and a head whose size follows `radius`.
    pub fn arrow(&mut self, a: Vec3, b: Vec3, radius: f32, color: [f32; 4]) {
        let d = b - a;
        let len = d.length();
        if !(len > 1e-9 && len.is_finite()) {
            return;
        }
        let head = (radius * 4.0).min(len * 0.5);
        let neck = b - d / len * head;
        self.cylinders
            .extend(Instance::along(a, neck, radius, color));
        self.cones
            .extend(Instance::along(neck, b, radius * 2.4, color));
    }

    /// A coordinate triad (x red, y green, z blue) of the frame `world_from_frame`.
    pub fn triad(&mut self, world_from_frame: Mat4, length: f32, radius: f32, alpha: f32) {
        let o = world_from_frame.transform_point3(Vec3::ZERO);
        let axes = [
            (Vec3::X, [0.85, 0.12, 0.10, alpha]),
            (Vec3::Y, [0.15, 0.65, 0.15, alpha]),
            (Vec3::Z, [0.15, 0.30, 0.90, alpha]),
        ];
        for (axis, color) in axes {
            let tip = world_from_frame.transform_point3(axis * length);
            self.arrow(o, tip, radius, color);
        }
    }

    /// A triad of lines: cheap, and it does not compete with arrows for attention.
    pub fn line_triad(&mut self, world_from_frame: Mat4, length: f32) {
        let o = world_from_frame.transform_point3(Vec3::ZERO);
        for (axis, color) in [
            (Vec3::X, [0.95, 0.25, 0.2, 1.0]),
            (Vec3::Y, [0.3, 0.85, 0.3, 1.0]),
            (Vec3::Z, [0.35, 0.55, 1.0, 1.0]),
        ] {
            self.line(o, world_from_frame.transform_point3(axis * length), color);
        }
    }

    pub fn line(&mut self, a: Vec3, b: Vec3, color: [f32; 4]) {
        self.lines.push(LineVertex::new(a, color));
        self.lines.push(LineVertex::new(b, color));
    }

    /// Total number of instances of every shape.
    pub fn instance_count(&self) -> usize {
        Shape::ALL
            .iter()
            .map(|s| self.instances(*s).len())
            .sum::<usize>()
            + self.translucent_cylinders.len()
    }
}
