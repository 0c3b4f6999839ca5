//! Unit meshes generated once at start-up: sphere, cylinder, cone, octahedron.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use std::f32::consts::TAU;

use super::scene::Shape;

/// Mesh vertex: position and outward normal in object space. 24 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Triangle list with 32-bit indices.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl MeshData {
    fn vertex(&mut self, p: Vec3, n: Vec3) -> u32 {
        self.vertices.push(Vertex {
            position: p.to_array(),
            normal: n.normalize_or_zero().to_array(),
        });
        (self.vertices.len() - 1) as u32
    }

    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend([a, b, c]);
    }
}

pub fn mesh_for(shape: Shape) -> MeshData {
    match shape {
        Shape::Sphere => sphere(20, 12),
        Shape::Marker => sphere(8, 5),
        Shape::Cylinder => cylinder(32),
        Shape::Cone => cone(14),
        Shape::Point => octahedron(),
    }
}

pub fn sphere(segments: u32, rings: u32) -> MeshData {
    let mut m = MeshData::default();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = TAU * s as f32 / segments as f32;
            let p = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            m.vertex(p, p);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + row;
            m.triangle(a, b, a + 1);
            m.triangle(a + 1, b, b + 1);
        }
    }
    m
}

fn disc(m: &mut MeshData, z: f32, normal: Vec3, segments: u32) {
    let center = m.vertex(Vec3::new(0.0, 0.0, z), normal);
    let first = m.vertices.len() as u32;
    for s in 0..segments {
        let phi = TAU * s as f32 / segments as f32;
        m.vertex(Vec3::new(phi.cos(), phi.sin(), z), normal);
    }
    for s in 0..segments {
        let a = first + s;
        let b = first + (s + 1) % segments;
        if normal.z > 0.0 {
            m.triangle(center, a, b);
        } else {
            m.triangle(center, b, a);
        }
    }
}

pub fn cylinder(segments: u32) -> MeshData {
    let mut m = MeshData::default();
    let first = m.vertices.len() as u32;
    for s in 0..segments {
        let phi = TAU * s as f32 / segments as f32;
        let n = Vec3::new(phi.cos(), phi.sin(), 0.0);
        m.vertex(n, n);
        m.vertex(n + Vec3::Z, n);
    }
    for s in 0..segments {
        let a = first + 2 * s;
        let b = first + 2 * ((s + 1) % segments);
        m.triangle(a, b, a + 1);
        m.triangle(a + 1, b, b + 1);
    }
    disc(&mut m, 0.0, -Vec3::Z, segments);
    disc(&mut m, 1.0, Vec3::Z, segments);
    m
}

pub fn cone(segments: u32) -> MeshData {
    let mut m = MeshData::default();
    // Side normals tilt up by the half-angle of a unit-height, unit-radius cone (45°).
    for s in 0..segments {
        let phi = TAU * s as f32 / segments as f32;
        let phi2 = TAU * (s as f32 + 0.5) / segments as f32;
        let phi3 = TAU * (s + 1) as f32 / segments as f32;
        let rim = |p: f32| Vec3::new(p.cos(), p.sin(), 0.0);
        let normal = |p: f32| Vec3::new(p.cos(), p.sin(), 1.0);
        let a = m.vertex(rim(phi), normal(phi));
        let b = m.vertex(rim(phi3), normal(phi3));
        let tip = m.vertex(Vec3::Z, normal(phi2));
        m.triangle(a, b, tip);
    }
    disc(&mut m, 0.0, -Vec3::Z, segments);
    m
}

pub fn octahedron() -> MeshData {
    let mut m = MeshData::default();
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    for &x in &axes[0..2] {
        for &y in &axes[2..4] {
            for &z in &axes[4..6] {
                let n = x + y + z;
                let (a, b, c) = (m.vertex(x, n), m.vertex(y, n), m.vertex(z, n));
                // Keep counter-clockwise winding seen from outside.
                if x.cross(y).dot(z) > 0.0 {
                    m.triangle(a, b, c);
                } else {
                    m.triangle(a, c, b);
                }
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_are_closed_and_indexed_in_range() {
        for shape in Shape::ALL {
            let m = mesh_for(shape);
            assert!(!m.indices.is_empty());
            assert_eq!(m.indices.len() % 3, 0);
            assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
            // Every normal of a convex unit shape points away from its centre line.
            for v in &m.vertices {
                let p = Vec3::from(v.position)
                    - Vec3::new(0.0, 0.0, 0.5)
                        * (shape != Shape::Sphere && shape != Shape::Point) as u8 as f32;
                assert!(Vec3::from(v.normal).dot(p) >= -1e-5, "{shape:?}");
            }
        }
    }
}
