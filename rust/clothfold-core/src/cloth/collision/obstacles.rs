//! Obstacles: parry shapes held as rapier colliders on kinematic bodies that follow poses given
//! per output frame, with a broad phase per frame and friction against the shapes' own motion.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::parry::bounding_volume::BoundingVolume;
use rapier3d_f64::parry::query::PointQueryWithLocation;
use rapier3d_f64::parry::shape::TriMeshFlags;
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, ColliderSet, RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
    SharedShape,
};

use crate::cloth::collision::contact::friction_correction;
use crate::error::{Error, Result};

/// The geometry of an obstacle, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A capsule along the local z axis: `length` between the sphere centres (as URDF).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Distance between the two sphere centres (m).
        length: f64,
    },
    /// A box with half extents.
    Cuboid {
        /// Half extents along x, y, z (m).
        half_extents: [f64; 3],
    },
    /// A sphere.
    Ball {
        /// Radius (m).
        radius: f64,
    },
    /// The convex hull of points.
    ConvexHull {
        /// The points (m).
        points: Vec<[f64; 3]>,
    },
    /// A triangle mesh; a closed, consistently oriented mesh is solid, any other a thin surface.
    TriMesh {
        /// Vertices (m).
        vertices: Vec<[f64; 3]>,
        /// Triangles as vertex indices.
        triangles: Vec<[u32; 3]>,
    },
}

/// One moving (or fixed) obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Its geometry.
    pub shape: Shape,
    /// World poses per output frame as `[x, y, z, qx, qy, qz, qw]`; past the end the last holds.
    pub poses: Vec<[f64; 7]>,
    /// Coulomb friction coefficient of the cloth against it (static and kinetic alike).
    pub friction: f64,
}

fn positive(argument: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            argument,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

fn shared_shape(shape: &Shape, arg: &str) -> Result<SharedShape> {
    Ok(match shape {
        Shape::Capsule { radius, length } => {
            positive(&format!("{arg}.radius"), *radius)?;
            positive(&format!("{arg}.length"), *length)?;
            SharedShape::capsule_z(0.5 * length, *radius)
        }
        Shape::Cuboid { half_extents: h } => {
            for v in h {
                positive(&format!("{arg}.half_extents"), *v)?;
            }
            SharedShape::cuboid(h[0], h[1], h[2])
        }
        Shape::Ball { radius } => {
            positive(&format!("{arg}.radius"), *radius)?;
            SharedShape::ball(*radius)
        }
        Shape::ConvexHull { points } => {
            let flat: Vec<f64> = points.iter().flatten().copied().collect();
            crate::validate::finite(&format!("{arg}.points"), &flat)?;
            let pts: Vec<Point3<f64>> = points.iter().map(|p| Point3::from(*p)).collect();
            SharedShape::convex_hull(&pts).ok_or_else(|| {
                Error::degenerate(&format!("{arg}.points"), "the points span no volume")
            })?
        }
        Shape::TriMesh {
            vertices,
            triangles,
        } => {
            let flat: Vec<f64> = vertices.iter().flatten().copied().collect();
            crate::validate::finite(&format!("{arg}.vertices"), &flat)?;
            if let Some(t) = triangles
                .iter()
                .find(|t| t.iter().any(|&i| i as usize >= vertices.len()))
            {
                return Err(Error::invalid(
                    &format!("{arg}.triangles"),
                    format!("triangle {t:?} refers past the {} vertices", vertices.len()),
                ));
            }
            let pts: Vec<Point3<f64>> = vertices.iter().map(|p| Point3::from(*p)).collect();
            SharedShape::trimesh_with_flags(pts.clone(), triangles.clone(), TriMeshFlags::ORIENTED)
                .or_else(|_| SharedShape::trimesh(pts, triangles.clone()))
                .map_err(|e| Error::degenerate(&format!("{arg}.triangles"), e.to_string()))?
        }
    })
}

fn to_isometry(p: &[f64; 7]) -> Isometry3<f64> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(p[6], p[3], p[4], p[5]));
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), q)
}

/// The scene's obstacles as rapier colliders on kinematic bodies, with their per-frame poses.
pub struct Obstacles {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    handles: Vec<(RigidBodyHandle, ColliderHandle)>,
    poses: Vec<Vec<Isometry3<f64>>>,
    friction: Vec<f64>,
    previous: Vec<Isometry3<f64>>,
    candidates: Vec<Vec<u32>>,
}

impl Obstacles {
    /// Checks the obstacles and builds their colliders.
    pub fn new(obstacles: &[Obstacle]) -> Result<Obstacles> {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut handles = Vec::new();
        let mut poses = Vec::new();
        let mut friction = Vec::new();
        for (k, o) in obstacles.iter().enumerate() {
            let arg = format!("obstacles[{k}]");
            let shape = shared_shape(&o.shape, &arg)?;
            if o.poses.is_empty() {
                return Err(Error::shape(
                    &format!("{arg}.poses"),
                    "(T, 7) with T >= 1",
                    "(0, 7)",
                ));
            }
            let flat: Vec<f64> = o.poses.iter().flatten().copied().collect();
            crate::validate::finite(&format!("{arg}.poses"), &flat)?;
            if o.poses.iter().any(|p| {
                ((p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt() - 1.0).abs() > 1e-6
            }) {
                return Err(Error::invalid(
                    &format!("{arg}.poses"),
                    "quaternions (columns 3-6) must have unit norm",
                ));
            }
            if !(o.friction.is_finite() && o.friction >= 0.0) {
                return Err(Error::invalid(
                    &format!("{arg}.friction"),
                    format!("must be finite and >= 0, got {}", o.friction),
                ));
            }
            let track: Vec<Isometry3<f64>> = o.poses.iter().map(to_isometry).collect();
            let body = bodies.insert(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(track[0])
                    .build(),
            );
            let collider = colliders.insert_with_parent(
                ColliderBuilder::new(shape).friction(o.friction).build(),
                body,
                &mut bodies,
            );
            if let Some(c) = colliders.get_mut(collider) {
                c.set_position(track[0]);
            }
            handles.push((body, collider));
            poses.push(track);
            friction.push(o.friction);
        }
        let previous = poses.iter().map(|p| p[0]).collect();
        let candidates = vec![Vec::new(); handles.len()];
        Ok(Obstacles {
            bodies,
            colliders,
            handles,
            poses,
            friction,
            previous,
            candidates,
        })
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.handles.is_empty()
    }

    /// Obstacle `k`'s pose at fractional output frame `s`: translation linear, rotation slerp.
    pub fn pose_at(&self, k: usize, s: f64) -> Isometry3<f64> {
        let track = &self.poses[k];
        let last = track.len() - 1;
        if s <= 0.0 || last == 0 {
            return track[0];
        }
        let i = s.floor() as usize;
        if i >= last {
            return track[last];
        }
        track[i].lerp_slerp(&track[i + 1], s - i as f64)
    }

    /// The broad phase for the output frame from `s0` to `s1`: the particles `x` whose bounding
    /// box, grown by `margin`, meets the obstacle's swept bounding box become its candidates.
    pub fn find_candidates(&mut self, x: &[nalgebra::Vector3<f64>], s0: f64, s1: f64, margin: f64) {
        for k in 0..self.handles.len() {
            let shape = self.colliders[self.handles[k].1].shape();
            let mut aabb = shape.compute_swept_aabb(&self.pose_at(k, s0), &self.pose_at(k, s1));
            let mid = shape.compute_aabb(&self.pose_at(k, 0.5 * (s0 + s1)));
            aabb.merge(&mid);
            let (lo, hi) = (
                aabb.mins.coords.add_scalar(-margin),
                aabb.maxs.coords.add_scalar(margin),
            );
            let list = &mut self.candidates[k];
            list.clear();
            for (i, p) in x.iter().enumerate() {
                if (0..3).all(|d| p[d] >= lo[d] && p[d] <= hi[d]) {
                    list.push(i as u32);
                }
            }
        }
    }

    /// Moves the kinematic bodies and their colliders to fractional frame `s` (the end of the
    /// coming substep), remembering where they were.
    pub fn move_to(&mut self, s: f64) {
        for k in 0..self.handles.len() {
            let (body, collider) = self.handles[k];
            let pose = self.pose_at(k, s);
            self.previous[k] = *self.colliders[collider].position();
            if let Some(b) = self.bodies.get_mut(body) {
                b.set_next_kinematic_position(pose);
            }
            if let Some(c) = self.colliders.get_mut(collider) {
                c.set_position(pose);
            }
        }
    }

    /// Pushes the candidate particles out of the shapes to `radius` from their surface, with
    /// Coulomb friction against the surface's motion over the substep; returns the contacts.
    pub fn project(
        &self,
        radius: f64,
        inv_mass: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> usize {
        let mut contacts = 0;
        for (k, &(_, handle)) in self.handles.iter().enumerate() {
            let collider = &self.colliders[handle];
            let (pose, shape) = (collider.position(), collider.shape());
            let mu = self.friction[k];
            for &i in &self.candidates[k] {
                let i = i as usize;
                if inv_mass[i] == 0.0 {
                    continue;
                }
                let point = Point3::from(p[i]);
                let proj = match shape.as_trimesh() {
                    // Only the located projection consults a triangle mesh's pseudo-normals,
                    // which tell inside from outside for a closed, oriented mesh.
                    Some(mesh) => {
                        let local = pose.inverse_transform_point(&point);
                        let (mut proj, _) =
                            mesh.project_local_point_and_get_location(&local, false);
                        proj.point = pose * proj.point;
                        proj
                    }
                    None => shape.project_point(pose, &point, false),
                };
                let to = point - proj.point;
                let dist = to.norm();
                let normal = if proj.is_inside {
                    if dist == 0.0 {
                        continue;
                    } else {
                        -to / dist
                    }
                } else if dist < radius && dist > 0.0 {
                    to / dist
                } else {
                    continue;
                };
                let depth = if proj.is_inside {
                    dist + radius
                } else {
                    radius - dist
                };
                p[i] += normal * depth;
                contacts += 1;
                let local = pose.inverse_transform_point(&Point3::from(p[i]));
                let surface_motion = (pose * local) - (self.previous[k] * local);
                let moved = p[i] - x_prev[i] - surface_motion;
                let slip = moved - normal * moved.dot(&normal);
                p[i] += friction_correction(slip, depth, mu, mu);
            }
        }
        contacts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(shape: Shape) -> Obstacle {
        Obstacle {
            shape,
            poses: vec![[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]],
            friction: 0.5,
        }
    }

    #[test]
    fn particles_are_pushed_out_of_every_shape() {
        let cube: Vec<[f64; 3]> = (0..8)
            .map(|b| {
                [
                    (b & 1) as f64 - 0.5,
                    ((b >> 1) & 1) as f64 - 0.5,
                    ((b >> 2) & 1) as f64 - 0.5,
                ]
            })
            .collect();
        let shapes = [
            Shape::Capsule {
                radius: 0.2,
                length: 1.0,
            },
            Shape::Cuboid {
                half_extents: [0.5, 0.5, 0.5],
            },
            Shape::Ball { radius: 0.5 },
            Shape::ConvexHull { points: cube },
        ];
        for s in shapes {
            let mut obs = Obstacles::new(&[fixed(s.clone())]).unwrap();
            let x = vec![Vector3::new(0.05, 0.02, 0.1)];
            obs.find_candidates(&x, 0.0, 1.0, 0.01);
            obs.move_to(1.0);
            let mut p = x.clone();
            assert_eq!(obs.project(0.01, &[1.0], &mut p, &x), 1, "{s:?}");
            let collider = &obs.colliders[obs.handles[0].1];
            let d =
                collider
                    .shape()
                    .distance_to_point(collider.position(), &Point3::from(p[0]), true);
            assert!((d - 0.01).abs() < 1e-9, "{s:?}: {d}");
        }
    }

    #[test]
    fn poses_interpolate_and_bad_input_is_named() {
        let mut o = fixed(Shape::Ball { radius: 0.1 });
        o.poses.push([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let obs = Obstacles::new(&[o.clone()]).unwrap();
        assert!((obs.pose_at(0, 0.25).translation.vector.x - 0.25).abs() < 1e-12);
        let bad = Obstacle {
            poses: vec![[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]],
            ..o.clone()
        };
        assert_eq!(
            Obstacles::new(&[bad]).err().unwrap().argument(),
            "obstacles[0].poses"
        );
        let bad = fixed(Shape::Ball { radius: -1.0 });
        assert_eq!(
            Obstacles::new(&[bad]).err().unwrap().argument(),
            "obstacles[0].radius"
        );
    }
}
