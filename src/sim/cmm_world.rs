//! The simulated CMM behind `hexcal simulate --serve-ippdme`: the true plates of the
//! simulator's true robot in machine coordinates, probed as a CMM probes them, so that a
//! live measurement over I++ DME ([`crate::ippdme::server`]) sees the same truth a file
//! experiment sees.
//!
//! Each plate is a disc of [`PLATE_THICKNESS_MM`] behind its probed face (the face is the
//! plate frame's z = 0, its normal +z: the base's toward the platform, the platform's away
//! from the base), large enough for the set-up's points and holes, with the centre hole and
//! the marker hole (on +y) going through it. The base plate stands at the set-up's
//! `mcs_from_base`; the platform plate at `mcs_from_base · base_from_platform`, where
//! `base_from_platform` is where the true robot goes for the legs that the robot state
//! says are commanded, read at every `PtMeas` (home legs while there is none). The true
//! robot turns commanded legs into a pose as [`Simulator::reach`] does, with a new clearance
//! draw each time the legs change. A probing follows the spec (6.3.2.13): from the approach
//! point along `−IJK` to the end of the search, the first surface met (face, rim, outer
//! edge or hole wall) is touched; the tip is a point, so the touched point is the surface
//! point itself, as a spec server reports it after correcting the tip radius. The reported
//! point carries the simulator's CMM noise (Gaussian per axis, seeded).
//!
//! No file is read here: the commanded legs come from a [`LegSource`] that the front end
//! gives (the command line reads the robot-state file).

use nalgebra::{Matrix4, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::Simulator;
use crate::cmm::probing::ProbeSetup;
use crate::ippdme::server::{Machine, MachineError, Probing};
use crate::model::{LEGS, Pose};

/// How thick each plate is behind its probed face (mm).
pub const PLATE_THICKNESS_MM: f64 = 20.0;

/// How far each plate reaches beyond its outermost probed point or hole (mm).
pub const PLATE_MARGIN_MM: f64 = 15.0;

/// Where a segment first meets a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Touch {
    /// The first surface point on the way, and its distance from the start.
    Surface { point: Vector3<f64>, distance: f64 },
    /// The start lies inside the material.
    StartsInside,
    /// Nothing on the way.
    Nothing,
}

/// A plate in its own frame: the disc `|xy| ≤ radius`, `−thickness ≤ z ≤ 0`, less its
/// through holes.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateSolid {
    pub radius_mm: f64,
    pub thickness_mm: f64,
    /// Each hole's centre (plate xy) and radius.
    pub holes: Vec<(Vector2<f64>, f64)>,
}

impl PlateSolid {
    /// A plate with probed points on a circle of `points_radius` and holes of
    /// `hole_diameter` at the origin and at `(0, marker)`.
    pub fn new(points_radius: f64, marker: f64, hole_diameter: f64) -> PlateSolid {
        let hole = 0.5 * hole_diameter;
        PlateSolid {
            radius_mm: points_radius.max(marker + hole) + PLATE_MARGIN_MM,
            thickness_mm: PLATE_THICKNESS_MM,
            holes: vec![(Vector2::zeros(), hole), (Vector2::new(0.0, marker), hole)],
        }
    }

    /// Whether a point (plate frame) lies in the material.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let xy = p.xy();
        xy.norm() <= self.radius_mm
            && (-self.thickness_mm..=0.0).contains(&p.z)
            && self.holes.iter().all(|(c, r)| (xy - c).norm() >= *r)
    }

    /// Where the segment `from → to` (plate frame) first enters the material. The material
    /// is the same between consecutive crossings of its bounding surfaces, so testing the
    /// middle of each stretch finds the first one inside, exactly at its crossing.
    pub fn first_touch(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> Touch {
        let d = to - from;
        let length = d.norm();
        if !(length.is_finite() && length > 0.0) {
            return if self.contains(from) {
                Touch::StartsInside
            } else {
                Touch::Nothing
            };
        }
        // Crossings as fractions s ∈ (0, 1) of the segment.
        let mut s = vec![0.0, 1.0];
        if d.z != 0.0 {
            for z in [0.0, -self.thickness_mm] {
                s.push((z - from.z) / d.z);
            }
        }
        let (p, v) = (from.xy(), d.xy());
        let a = v.norm_squared();
        if a > 0.0 {
            let mut cylinder = |c: Vector2<f64>, r: f64| {
                let q = p - c;
                let b = 2.0 * q.dot(&v);
                let k = q.norm_squared() - r * r;
                let disc = b * b - 4.0 * a * k;
                if disc >= 0.0 {
                    let root = disc.sqrt();
                    s.push((-b - root) / (2.0 * a));
                    s.push((-b + root) / (2.0 * a));
                }
            };
            cylinder(Vector2::zeros(), self.radius_mm);
            for (c, r) in &self.holes {
                cylinder(*c, *r);
            }
        }
        s.retain(|x| x.is_finite() && (0.0..=1.0).contains(x));
        s.sort_by(f64::total_cmp);
        s.dedup();
        for w in s.windows(2) {
            let mid = from + d * (0.5 * (w[0] + w[1]));
            if self.contains(&mid) {
                if w[0] == 0.0 {
                    return Touch::StartsInside;
                }
                return Touch::Surface {
                    point: from + d * w[0],
                    distance: w[0] * length,
                };
            }
        }
        Touch::Nothing
    }

    /// [`first_touch`](Self::first_touch) of a segment in machine coordinates, the plate
    /// standing at `mcs_from_plate`.
    pub fn first_touch_in(
        &self,
        mcs_from_plate: &Matrix4<f64>,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Touch {
        let r = mcs_from_plate.fixed_view::<3, 3>(0, 0).into_owned();
        let t = mcs_from_plate.fixed_view::<3, 1>(0, 3).into_owned();
        let local = |p: &Vector3<f64>| r.transpose() * (p - t);
        match self.first_touch(&local(from), &local(to)) {
            Touch::Surface { point, distance } => Touch::Surface {
                point: r * point + t,
                distance,
            },
            other => other,
        }
    }
}

/// The commanded legs, read at each `PtMeas`: `Ok(None)` while there are none yet (the
/// robot stands at home), `Err` ([`WorldError::Legs`], the source's own message naming it)
/// when they cannot be read.
pub trait LegSource: Send {
    fn commanded_legs(&mut self) -> Result<Option<[f64; LEGS]>, WorldError>;
}

/// Any closure is a source; its error (a file's, say: the front end's type, which this layer
/// cannot name) is kept as its message.
impl<F, E> LegSource for F
where
    F: FnMut() -> Result<Option<[f64; LEGS]>, E> + Send,
    E: std::fmt::Display,
{
    fn commanded_legs(&mut self) -> Result<Option<[f64; LEGS]>, WorldError> {
        self().map_err(|e| WorldError::Legs(e.to_string()))
    }
}

/// Why the platform is nowhere.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The leg source's message: it comes from a front end (a file read), which names it.
    #[error("{0}")]
    Legs(String),
    #[error(
        "the true robot's forward kinematics did not converge for the commanded legs [{legs}] mm"
    )]
    ForwardKinematics { legs: String },
}

/// The machine's volume, an axis-aligned box in machine coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Volume {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Default for Volume {
    /// A large CMM: 10 m along each axis around the machine origin.
    fn default() -> Self {
        Volume {
            min: Vector3::repeat(-5000.0),
            max: Vector3::repeat(5000.0),
        }
    }
}

impl Volume {
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }
}

/// The simulated CMM and the robot on it (a [`Machine`] for the I++ DME server).
pub struct CmmWorld {
    simulator: Simulator,
    mcs_from_base: Matrix4<f64>,
    base: PlateSolid,
    platform: PlateSolid,
    legs: Box<dyn LegSource>,
    /// The last commanded legs and where the true robot went for them: the same legs are
    /// the same move, with the same clearance draw.
    reached: Option<([f64; LEGS], Pose)>,
    noise: Option<Normal<f64>>,
    rng: ChaCha8Rng,
    position: Vector3<f64>,
    home: Vector3<f64>,
    volume: Volume,
}

fn homogeneous(pose: &Pose) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&pose.rotation());
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&pose.position);
    m
}

impl CmmWorld {
    /// The simulator's true robot and CMM noise on the set-up's plates; `seed` draws the
    /// CMM noise (a stream apart from the simulator's).
    pub fn new(
        simulator: Simulator,
        setup: &ProbeSetup,
        legs: impl LegSource + 'static,
        seed: u64,
    ) -> CmmWorld {
        let sigma = simulator.options.position_noise_mm;
        CmmWorld {
            mcs_from_base: setup.mcs_from_base(),
            base: PlateSolid::new(
                setup.base_points_radius_mm,
                setup.base_marker_mm,
                setup.hole_diameter_mm,
            ),
            platform: PlateSolid::new(
                setup.platform_points_radius_mm,
                setup.platform_marker_mm,
                setup.hole_diameter_mm,
            ),
            simulator,
            legs: Box::new(legs),
            reached: None,
            noise: (sigma > 0.0)
                .then(|| Normal::new(0.0, sigma).ok())
                .flatten(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x9E37_79B9_7F4A_7C15),
            position: Vector3::zeros(),
            home: Vector3::zeros(),
            volume: Volume::default(),
        }
    }

    pub fn with_volume(mut self, volume: Volume) -> CmmWorld {
        self.volume = volume;
        self
    }

    pub fn simulator(&self) -> &Simulator {
        &self.simulator
    }

    pub fn base_plate(&self) -> &PlateSolid {
        &self.base
    }

    pub fn platform_plate(&self) -> &PlateSolid {
        &self.platform
    }

    pub fn mcs_from_base(&self) -> Matrix4<f64> {
        self.mcs_from_base
    }

    /// The legs the nominal controller commands for home: where the robot stands before
    /// any move.
    pub fn home_legs(&self) -> [f64; LEGS] {
        let nominal = &self.simulator.nominal;
        nominal.commanded_legs(&nominal.home)
    }

    /// `base_from_platform` of the true robot at the commanded legs now.
    pub fn platform_pose(&mut self) -> Result<Pose, WorldError> {
        let commanded = match self.legs.commanded_legs()? {
            Some(l) => l,
            None => self.home_legs(),
        };
        if let Some((legs, pose)) = &self.reached
            && *legs == commanded
        {
            return Ok(*pose);
        }
        let clearance = self.simulator.draw_clearance();
        // Started where the nominal model puts these legs, the true robot stays on the
        // nominal assembly mode.
        let nominal = &self.simulator.nominal;
        let fk = nominal.forward_kinematics_commanded(&commanded);
        let near = if fk.converged {
            fk.pose
        } else {
            self.simulator.truth.home
        };
        let pose = self
            .simulator
            .reach(&commanded, &clearance, &near)
            .ok_or_else(|| WorldError::ForwardKinematics {
                legs: commanded
                    .iter()
                    .map(|l| format!("{l}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        self.reached = Some((commanded, pose));
        Ok(pose)
    }

    /// `mcs_from_platform` of the true robot now.
    pub fn mcs_from_platform(&mut self) -> Result<Matrix4<f64>, WorldError> {
        let pose = self.platform_pose()?;
        Ok(self.mcs_from_base * homogeneous(&pose))
    }

    /// The first plate surface on the segment `from → to` (machine coordinates), without
    /// noise.
    pub fn touch(&mut self, from: &Vector3<f64>, to: &Vector3<f64>) -> Result<Touch, WorldError> {
        let platform = self.mcs_from_platform()?;
        let touches = [
            self.base.first_touch_in(&self.mcs_from_base, from, to),
            self.platform.first_touch_in(&platform, from, to),
        ];
        if touches.contains(&Touch::StartsInside) {
            return Ok(Touch::StartsInside);
        }
        Ok(touches
            .into_iter()
            .filter(|t| matches!(t, Touch::Surface { .. }))
            .min_by(|a, b| match (a, b) {
                (Touch::Surface { distance: x, .. }, Touch::Surface { distance: y, .. }) => {
                    x.total_cmp(y)
                }
                _ => std::cmp::Ordering::Equal,
            })
            .unwrap_or(Touch::Nothing))
    }

    fn noise(&mut self) -> Vector3<f64> {
        match &self.noise {
            Some(n) => Vector3::from_fn(|_, _| n.sample(&mut self.rng)),
            None => Vector3::zeros(),
        }
    }

    fn check_volume(&self, p: &Vector3<f64>) -> Result<(), MachineError> {
        if self.volume.contains(p) {
            Ok(())
        } else {
            Err(MachineError::OutOfVolume { point: *p })
        }
    }
}

impl Machine for CmmWorld {
    fn position(&self) -> Vector3<f64> {
        self.position
    }

    fn home(&mut self) -> Result<(), MachineError> {
        self.position = self.home;
        Ok(())
    }

    /// Moves without a collision check: the measuring program's safe points are its own.
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError> {
        self.check_volume(target)?;
        self.position = *target;
        Ok(())
    }

    fn probe(&mut self, probing: &Probing) -> Result<Vector3<f64>, MachineError> {
        let start = probing.approach_point();
        let end = probing.search_end();
        self.check_volume(&start)?;
        let touch = self
            .touch(&start, &end)
            .map_err(|e| MachineError::Failed(e.to_string()))?;
        match touch {
            Touch::Surface { point, .. } => {
                self.position = probing.retracted(&point);
                Ok(point + self.noise())
            }
            Touch::StartsInside => Err(MachineError::IllegalTouch),
            Touch::Nothing => {
                // Back to the approach point, as after a retract.
                self.position = start;
                Err(MachineError::SurfaceNotFound)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmm::probing::{Plate, plate_targets};
    use crate::sim::SimOptions;

    fn world(options: SimOptions, legs: impl LegSource + 'static) -> CmmWorld {
        let sim = Simulator::new(&crate::sspm_robot(), options, 3).unwrap();
        CmmWorld::new(sim, &ProbeSetup::default(), legs, 3)
    }

    fn at_home() -> Result<Option<[f64; LEGS]>, WorldError> {
        Ok(None)
    }

    fn probing(target: Vector3<f64>, ijk: Vector3<f64>) -> Probing {
        Probing {
            target,
            ijk,
            approach_mm: 3.0,
            search_mm: 3.0,
            retract_mm: 3.0,
        }
    }

    #[test]
    fn a_ray_onto_the_face_touches_it_at_the_target() {
        let plate = PlateSolid::new(70.0, 50.0, 10.0);
        assert_eq!(plate.radius_mm, 85.0);
        let t = plate.first_touch(
            &Vector3::new(70.0, 0.0, 3.0),
            &Vector3::new(70.0, 0.0, -3.0),
        );
        let Touch::Surface { point, distance } = t else {
            panic!("{t:?}")
        };
        assert!((point - Vector3::new(70.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((distance - 3.0).abs() < 1e-12);
        // Slanted: still the face, where the ray crosses z = 0.
        let t = plate.first_touch(
            &Vector3::new(20.0, 20.0, 4.0),
            &Vector3::new(24.0, 20.0, -4.0),
        );
        assert!(
            matches!(t, Touch::Surface { point, .. } if (point - Vector3::new(22.0, 20.0, 0.0)).norm() < 1e-12)
        );
    }

    #[test]
    fn a_ray_into_a_hole_touches_its_wall() {
        let plate = PlateSolid::new(70.0, 50.0, 10.0);
        // Down the centre hole's axis: nothing (it goes through).
        assert_eq!(
            plate.first_touch(&Vector3::new(0.0, 0.0, 3.0), &Vector3::new(0.0, 0.0, -30.0)),
            Touch::Nothing
        );
        // Across the marker hole 2 mm below the face, toward +x: its wall at x = 5.
        let t = plate.first_touch(
            &Vector3::new(2.0, 50.0, -2.0),
            &Vector3::new(8.0, 50.0, -2.0),
        );
        assert!(
            matches!(t, Touch::Surface { point, distance } if (point - Vector3::new(5.0, 50.0, -2.0)).norm() < 1e-12 && (distance - 3.0).abs() < 1e-12),
            "{t:?}"
        );
        // Starting in the wall's material.
        assert_eq!(
            plate.first_touch(
                &Vector3::new(6.0, 50.0, -2.0),
                &Vector3::new(9.0, 50.0, -2.0)
            ),
            Touch::StartsInside
        );
    }

    #[test]
    fn a_ray_past_the_plate_misses() {
        let plate = PlateSolid::new(70.0, 50.0, 10.0);
        assert_eq!(
            plate.first_touch(
                &Vector3::new(90.0, 0.0, 3.0),
                &Vector3::new(90.0, 0.0, -3.0)
            ),
            Touch::Nothing
        );
        // Above the face, not reaching it.
        assert_eq!(
            plate.first_touch(
                &Vector3::new(10.0, 10.0, 9.0),
                &Vector3::new(10.0, 10.0, 1.0)
            ),
            Touch::Nothing
        );
        // The plate's edge from the side.
        let t = plate.first_touch(
            &Vector3::new(90.0, 0.0, -5.0),
            &Vector3::new(80.0, 0.0, -5.0),
        );
        assert!(matches!(t, Touch::Surface { point, .. } if (point.x - 85.0).abs() < 1e-12));
    }

    #[test]
    fn probing_the_programs_targets_touches_each_feature_where_the_truth_is() {
        let mut w = world(SimOptions::default().noise_free(), at_home);
        let setup = ProbeSetup::default();
        // The base: exactly the nominal targets.
        let program = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
        for t in program.features.iter().flatten() {
            let p = w.probe(&probing(t.point, t.ijk)).unwrap();
            assert!(
                (p - t.point).norm() < 1e-9,
                "{:?}: {p} vs {}",
                t.role,
                t.point
            );
        }
        // The platform: where the true robot's forward kinematics of the home legs puts it.
        let truth = w.mcs_from_platform().unwrap();
        let program = plate_targets(Plate::Platform, &truth, &setup);
        for t in program.features.iter().flatten() {
            let p = w.probe(&probing(t.point, t.ijk)).unwrap();
            assert!((p - t.point).norm() < 1e-9, "{:?}", t.role);
        }
        // It stands the retract distance off the last touched point.
        let last = program.features[2].last().unwrap();
        assert!((w.position() - (last.point + last.ijk * 3.0)).norm() < 1e-9);
        // The nominal prediction is a few tenths off the truth: still within the search.
        let nominal = &w.simulator().nominal;
        let predicted = setup.mcs_from_base() * homogeneous(&nominal.home);
        let program = plate_targets(Plate::Platform, &predicted, &setup);
        for t in program.features.iter().flatten() {
            let p = w.probe(&probing(t.point, t.ijk)).unwrap();
            assert!((p - t.point).norm() < 1.0, "{:?}", t.role);
        }
    }

    #[test]
    fn the_platform_follows_the_legs_and_a_miss_is_surface_not_found() {
        use std::sync::{Arc, Mutex};
        let legs: Arc<Mutex<Result<Option<[f64; LEGS]>, WorldError>>> =
            Arc::new(Mutex::new(Ok(None)));
        let source = Arc::clone(&legs);
        let mut w = world(SimOptions::default(), move || {
            source.lock().unwrap().clone()
        });
        let home = w.platform_pose().unwrap();
        // The same legs: the same move, no new clearance draw.
        assert_eq!(w.platform_pose().unwrap(), home);
        let nominal = w.simulator().nominal.clone();
        let target = Pose::new(3.0, -2.0, 105.0, 0.02, -0.01, 0.05);
        *legs.lock().unwrap() = Ok(Some(nominal.commanded_legs(&target)));
        let moved = w.platform_pose().unwrap();
        assert!((moved.position - target.position).norm() < 1.0);
        assert!((moved.position - home.position).norm() > 4.0);
        // Into empty space, far from both plates.
        let far = probing(Vector3::new(0.0, 0.0, 1000.0), Vector3::z());
        assert_eq!(w.probe(&far), Err(MachineError::SurfaceNotFound));
        // Legs that cannot be read: the message, not a panic.
        *legs.lock().unwrap() = Err(WorldError::Legs(
            "state.txt: line 1: expected 6 leg lengths".into(),
        ));
        let setup = ProbeSetup::default();
        let t = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup).features[0][0];
        let on_base = probing(t.point, t.ijk);
        match w.probe(&on_base) {
            Err(MachineError::Failed(m)) => assert!(m.contains("state.txt"), "{m}"),
            other => panic!("{other:?}"),
        }
        // Out of the volume.
        assert!(matches!(
            w.move_to(&Vector3::new(1e7, 0.0, 0.0)),
            Err(MachineError::OutOfVolume { .. })
        ));
    }

    #[test]
    fn noise_is_the_cmms_and_seeded() {
        let setup = ProbeSetup::default();
        let program = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
        let t = program.features[0][1];
        let run = || {
            let mut w = world(SimOptions::default(), at_home);
            (0..200)
                .map(|_| w.probe(&probing(t.point, t.ijk)).unwrap() - t.point)
                .collect::<Vec<_>>()
        };
        let a = run();
        assert_eq!(a, run());
        let n = (a.len() * 3) as f64;
        let rms = (a.iter().map(|d| d.norm_squared()).sum::<f64>() / n).sqrt();
        let sigma = SimOptions::default().position_noise_mm;
        assert!((rms - sigma).abs() < 0.2 * sigma, "{rms} vs {sigma}");
    }
}
