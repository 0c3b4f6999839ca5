//! Tests of the 3D renderer: naga validation of every shader (no GPU), and headless
//! renderings on a software Vulkan device (Mesa's lavapipe) that check what is drawn where:
//! the stroke warning colour, error vectors, the background and anti-aliasing, a large
//! instanced point cloud, the demo scene against a committed reference image, and the
//! window's blit of that image into linear and sRGB targets.
//!
//! Adapter policy ([`gpu_or_skip`], the one rule of `common::skip`): without a GPU adapter
//! the rendering tests print `SKIPPED …` and pass, except under CI, where a missing adapter
//! fails them. Set `HEXCAL_UPDATE_REFERENCE=1` to rewrite the reference
//! image after an intended change of the look. On a failed check the rendered image is
//! written to `target/render-test-output/`.
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use crate::common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::common::fixtures::sspm;
use glam::{Mat4, Vec3};
use hexcal::model::{Pose, Robot};
use hexcal::render::camera::ViewPreset;
use hexcal::render::headless::{Headless, RgbaImage};
use hexcal::render::{COLOR_FORMAT, Instance, OrbitCamera, Renderer, SHADERS, Scene};
use hexcal::ui::colors::{BACKGROUND_SRGB, WARNING_SRGB, srgb};
use hexcal::ui::format::nice_ceiling;
use hexcal::ui::scene::{SceneInput, build_scene, scene_bounds, v3};
use hexcal::ui::state::Workbench;
use hexcal::ui::state::view::{ErrorShow, OverlayPose};

// ---- shaders (no GPU) -----------------------------------------------------------------

/// Entry points the pipelines in `render/gpu.rs` ask for, by shader file.
const ENTRY_POINTS: [(&str, &[&str]); 3] = [
    ("mesh.wgsl", &["vs_main", "fs_main"]),
    ("line.wgsl", &["vs_main", "fs_main"]),
    (
        "blit.wgsl",
        &["vs_main", "fs_to_srgb_target", "fs_to_linear_target"],
    ),
];

#[test]
fn every_shader_parses_and_validates_with_naga() {
    use naga::valid::{Capabilities, ValidationFlags, Validator};
    for (name, source) in SHADERS {
        let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| {
            panic!(
                "{name} does not parse:\n{}",
                e.emit_to_string_with_path(source, name)
            )
        });
        Validator::new(ValidationFlags::all(), Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| {
                panic!(
                    "{name} does not validate:\n{}",
                    e.emit_to_string_with_path(source, name)
                )
            });
        let expected = ENTRY_POINTS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, e)| *e)
            .unwrap_or_else(|| panic!("{name}: add its entry points to ENTRY_POINTS"));
        for entry in expected {
            assert!(
                module.entry_points.iter().any(|e| e.name == *entry),
                "{name} has no entry point `{entry}` (it has {:?})",
                module
                    .entry_points
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn every_shader_file_on_disk_is_listed_in_shaders() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut on_disk = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            on_disk.push(path);
        }
    }
    assert!(!on_disk.is_empty(), "no .wgsl files in {}", dir.display());
    for path in &on_disk {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        let listed = SHADERS.iter().find(|(n, _)| *n == name);
        let Some((_, source)) = listed else {
            panic!(
                "{} is not in hexcal::render::SHADERS, so naga never validates it",
                path.display()
            );
        };
        let text = std::fs::read_to_string(path).expect("a readable shader");
        assert_eq!(
            *source,
            text,
            "SHADERS[{name}] is not the text of {}",
            path.display()
        );
    }
    assert_eq!(
        on_disk.len(),
        SHADERS.len(),
        "SHADERS lists a shader that is not in shaders/"
    );
}

// ---- helpers --------------------------------------------------------------------------

/// The adapter policy of every GPU test (`common::skip`): the device, or `None` when there
/// is none (a failure under CI).
fn gpu_or_skip<T, E: std::fmt::Display>(made: Result<T, E>) -> Option<T> {
    common::skip::or_skip("the rendering tests (no GPU adapter)", made)
}

fn headless() -> Option<Headless> {
    gpu_or_skip(Headless::new())
}

fn output_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("render-test-output")
}

fn to_image(img: &RgbaImage) -> image::RgbaImage {
    image::RgbaImage::from_raw(img.width, img.height, img.pixels.clone())
        .expect("width × height × 4 bytes")
}

/// Writes `img` to `target/render-test-output/<name>.png` and returns the path.
fn save_output(name: &str, img: &RgbaImage) -> PathBuf {
    let dir = output_dir();
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{name}.png"));
    if let Err(e) = to_image(img).save(&path) {
        eprintln!("could not write {}: {e}", path.display());
    }
    path
}

/// Collects failed checks so that the image is saved once before the test fails.
struct Checks {
    name: &'static str,
    failures: Vec<String>,
}

impl Checks {
    fn new(name: &'static str) -> Self {
        Self {
            name,
            failures: Vec::new(),
        }
    }

    fn check(&mut self, ok: bool, message: impl FnOnce() -> String) {
        if !ok {
            self.failures.push(message());
        }
    }

    fn finish(self, images: &[(&str, &RgbaImage)]) {
        if self.failures.is_empty() {
            return;
        }
        let saved: Vec<String> = images
            .iter()
            .map(|(suffix, img)| {
                save_output(&format!("{}{suffix}", self.name), img)
                    .display()
                    .to_string()
            })
            .collect();
        panic!(
            "{}: {} check(s) failed:\n  {}\nimages written to: {}",
            self.name,
            self.failures.len(),
            self.failures.join("\n  "),
            saved.join(", ")
        );
    }
}

/// Pixel coordinates of a world point: NDC x right and y up to pixels from the top left.
fn project(clip_from_world: Mat4, p: Vec3, width: u32, height: u32) -> (u32, u32) {
    let ndc = clip_from_world.project_point3(p);
    let x = (ndc.x + 1.0) * 0.5 * width as f32;
    let y = (1.0 - ndc.y) * 0.5 * height as f32;
    assert!(
        (0.0..width as f32).contains(&x) && (0.0..height as f32).contains(&y),
        "{p} projects to ({x}, {y}), outside the {width}×{height} image"
    );
    (x as u32, y as u32)
}

/// The pixels within `radius` (a square) of `(x, y)`, clipped to the image.
fn neighbourhood(img: &RgbaImage, (x, y): (u32, u32), radius: u32) -> Vec<[u8; 4]> {
    let xs = x.saturating_sub(radius)..=(x + radius).min(img.width - 1);
    let ys = y.saturating_sub(radius)..=(y + radius).min(img.height - 1);
    ys.flat_map(|yy| xs.clone().map(move |xx| (xx, yy)))
        .map(|(xx, yy)| img.pixel(xx, yy))
        .collect()
}

fn red_dominant(p: [u8; 4]) -> bool {
    let [r, g, b, _] = p.map(u32::from);
    r > 2 * g && r > 2 * b
}

/// Largest channel difference to the background colour.
fn distance_to_background(p: [u8; 4]) -> u8 {
    (0..3)
        .map(|i| p[i].abs_diff(BACKGROUND_SRGB[i]))
        .max()
        .unwrap_or(0)
}

fn background() -> [f32; 4] {
    let [r, g, b] = BACKGROUND_SRGB;
    srgb(r, g, b, 1.0)
}

/// A scene with only the camera, light and background of `camera` set (the light as
/// `build_scene` sets it: along the view, tilted down).
fn empty_scene(camera: &OrbitCamera, aspect: f32) -> Scene {
    Scene {
        clip_from_world: camera.clip_from_world(aspect),
        eye_position: camera.eye(),
        light_direction: (camera.target() - camera.eye()).normalize() + Vec3::new(0.3, -0.2, -0.8),
        background: background(),
        ..Default::default()
    }
}

fn robot_input<'a>(
    robot: &'a Robot,
    pose: Pose,
    overlay: &'a [OverlayPose],
    camera: &'a OrbitCamera,
    aspect: f32,
) -> SceneInput<'a> {
    SceneInput {
        robot,
        pose,
        ghost: None,
        overlay,
        show: ErrorShow::Both,
        magnification: 100.0,
        scale_max_mm: 1.0,
        selected: None,
        hovered: None,
        camera,
        aspect,
    }
}

// ---- (a) stroke warning -----------------------------------------------------------------

#[test]
fn a_leg_beyond_its_stroke_is_drawn_in_the_warning_colour() {
    let Some(mut gpu) = headless() else { return };
    let (w, h) = (640, 480);
    let aspect = w as f32 / h as f32;
    let robot = sspm();
    let home = robot.home;
    // Shifted −15 mm in x and raised: legs 1 and 6 (indices 0, 5) go past 130 mm, the
    // others stay inside the stroke.
    let over = Pose::new(-15.0, 0.0, 120.0, 0.0, 0.0, 0.0);
    let outside = robot.legs_outside_stroke(&robot.inverse_kinematics(&over));
    assert_eq!(
        outside,
        vec![0, 5],
        "the test pose no longer overloads legs 1 and 6"
    );
    assert!(
        robot
            .legs_outside_stroke(&robot.inverse_kinematics(&home))
            .is_empty()
    );

    let (center, radius) = scene_bounds(&robot, &over, &[]);
    let mut camera = OrbitCamera::iso(center, 1.0);
    camera.fit(center, radius, aspect);
    let clip = camera.clip_from_world(aspect);
    let midpoint = |pose: &Pose, leg: usize| {
        let b = v3(&robot.base_joints[leg]);
        b + v3(&robot.leg_vectors(pose)[leg]) * 0.5
    };

    let over_img = gpu
        .render(
            &build_scene(&robot_input(&robot, over, &[], &camera, aspect)),
            w,
            h,
        )
        .expect("renders");
    let home_img = gpu
        .render(
            &build_scene(&robot_input(&robot, home, &[], &camera, aspect)),
            w,
            h,
        )
        .expect("renders");

    let mut checks = Checks::new("stroke_warning");
    // Leg 6 (index 5) faces the iso camera; leg 5 (index 4) is inside the stroke.
    let warn = project(clip, midpoint(&over, 5), w, h);
    for p in neighbourhood(&over_img, warn, 1) {
        checks.check(red_dominant(p), || {
            format!(
                "leg 6 beyond its stroke at pixel {warn:?}: {p:?} is not red-dominant \
                 (warning colour {WARNING_SRGB:?})"
            )
        });
    }
    let centre = over_img.pixel(warn.0, warn.1);
    checks.check(centre[0] > 120, || {
        format!("the lit warning leg is too dark: {centre:?} (warning colour {WARNING_SRGB:?})")
    });
    let calm = project(clip, midpoint(&over, 4), w, h);
    for p in neighbourhood(&over_img, calm, 1) {
        checks.check(p[2] > p[0] && !red_dominant(p), || {
            format!("leg 5 inside its stroke at pixel {calm:?}: {p:?} is not blue-ish")
        });
    }
    let at_home = project(clip, midpoint(&home, 5), w, h);
    for p in neighbourhood(&home_img, at_home, 1) {
        checks.check(p[2] > p[0] && !red_dominant(p), || {
            format!("leg 6 at home at pixel {at_home:?}: {p:?} is not blue-ish")
        });
    }
    checks.finish(&[("_over", &over_img), ("_home", &home_img)]);
}

// ---- (b) error vectors ------------------------------------------------------------------

#[test]
fn magnified_error_vectors_point_from_prediction_to_measurement() {
    let Some(mut gpu) = headless() else { return };
    let (w, h) = (480, 320);
    let aspect = w as f32 / h as f32;
    let robot = sspm();
    // A measured frame above the platform; the nominal model predicts it 0.2 mm further
    // along +x, the calibrated one 0.2 mm lower. At ×100 the arrows are 20 mm long: one from
    // 20 mm to the right of the measured point, one from 20 mm below it.
    let measured = Pose::new(0.0, 0.0, 160.0, 0.0, 0.0, 0.0);
    let mut before = measured;
    before.position.x += 0.2;
    let mut after = measured;
    after.position.z -= 0.2;
    let overlay = [OverlayPose {
        measured,
        before: Some(before),
        after: Some(after),
        point: false,
        outlier: false,
    }];
    let pm = v3(&measured.position);
    let before_mid = pm + Vec3::new(10.0, 0.0, 0.0);
    let after_mid = pm + Vec3::new(0.0, 0.0, -10.0);

    // Looking along +y at the measured point from close by, so the thin arrows are a few
    // pixels wide; the robot is out of view below.
    let mut camera = OrbitCamera::iso(pm + Vec3::new(5.0, 0.0, -5.0), 110.0);
    camera.preset(ViewPreset::Front);
    let clip = camera.clip_from_world(aspect);
    let scene_with = |show| {
        let mut input = robot_input(&robot, robot.home, &overlay, &camera, aspect);
        input.show = show;
        input.scale_max_mm = 0.2;
        build_scene(&input)
    };
    let both = gpu
        .render(&scene_with(ErrorShow::Both), w, h)
        .expect("renders");
    let before_only = gpu
        .render(&scene_with(ErrorShow::Before), w, h)
        .expect("renders");

    let mut checks = Checks::new("error_vectors");
    for (what, mid) in [("before", before_mid), ("after", after_mid)] {
        let px = project(clip, mid, w, h);
        let p = both.pixel(px.0, px.1);
        checks.check(distance_to_background(p) > 40, || {
            format!("the {what} arrow's middle at pixel {px:?} is background: {p:?}")
        });
        // Both errors are at the top of the scale: yellow.
        let [r, g, b, _] = p.map(u32::from);
        checks.check(r > 2 * b.max(10) && g > 2 * b.max(10), || {
            format!("the {what} arrow at pixel {px:?} is not yellow (top of scale): {p:?}")
        });
    }
    // Well off both arrows: above the right-hand one, and past the tail of the lower one.
    for off in [
        pm + Vec3::new(10.0, 0.0, 12.0),
        pm + Vec3::new(-12.0, 0.0, -25.0),
    ] {
        let px = project(clip, off, w, h);
        let p = both.pixel(px.0, px.1);
        checks.check(distance_to_background(p) <= 2, || {
            format!("pixel {px:?} well off the arrows is not background: {p:?}")
        });
    }
    // With only the nominal model's errors on show the lower arrow is gone.
    let px = project(clip, after_mid, w, h);
    let p = before_only.pixel(px.0, px.1);
    checks.check(distance_to_background(p) <= 2, || {
        format!("the after arrow is drawn with ErrorShow::Before: pixel {px:?} is {p:?}")
    });
    let px = project(clip, before_mid, w, h);
    let p = before_only.pixel(px.0, px.1);
    checks.check(distance_to_background(p) > 40, || {
        format!("the before arrow is missing with ErrorShow::Before: pixel {px:?} is {p:?}")
    });
    checks.finish(&[("_both", &both), ("_before_only", &before_only)]);
}

// ---- (c) background, sRGB and MSAA --------------------------------------------------------

#[test]
fn background_is_exact_and_sphere_edges_are_anti_aliased() {
    let Some(mut gpu) = headless() else { return };
    let (w, h) = (320, 240);
    let aspect = w as f32 / h as f32;
    let camera = OrbitCamera::iso(Vec3::ZERO, 100.0);
    let mut scene = empty_scene(&camera, aspect);
    let r = 12.0;
    scene
        .spheres
        .push(Instance::sphere(Vec3::ZERO, r, [1.0, 1.0, 1.0, 1.0]));
    let img = gpu.render(&scene, w, h).expect("renders");
    let mut checks = Checks::new("background_msaa");
    checks.check(gpu.draw_calls() == 1, || {
        format!("one sphere took {} draw calls", gpu.draw_calls())
    });

    // The clear colour is given in linear light and stored sRGB-encoded: the bytes come
    // back as the sRGB constant (a gamma error would shift them by tens).
    for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (5, h / 2)] {
        let p = img.pixel(x, y);
        checks.check(distance_to_background(p) <= 1 && p[3] == 255, || {
            format!("background pixel ({x}, {y}) is {p:?}, expected {BACKGROUND_SRGB:?}")
        });
    }
    let (cx, cy) = project(camera.clip_from_world(aspect), Vec3::ZERO, w, h);
    let centre = img.pixel(cx, cy);
    checks.check(centre[..3].iter().all(|&c| c > 200), || {
        format!("the white sphere's centre facing the camera is {centre:?}")
    });

    // Radius on screen: a sphere at distance d subtends asin(r/d) about the view axis.
    let px_per_tan = h as f32 * 0.5 / (camera.fov_y * 0.5).tan();
    let screen_r = px_per_tan * (r / camera.distance).asin().tan();
    // Inside the silhouette every sample is lit by at least the ambient 0.28 (sRGB ≈ 144);
    // so a pixel darker than that but brighter than the background is partly covered.
    let mut mixed = 0;
    let mut mixed_off_edge = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let p = img.pixel(x, y);
            let lum = p[..3].iter().map(|&c| u32::from(c)).max().unwrap_or(0);
            let bg = u32::from(*BACKGROUND_SRGB.iter().max().unwrap_or(&0));
            if lum > bg + 8 && lum < 135 {
                mixed += 1;
                let dx = x as f32 + 0.5 - (cx as f32 + 0.5);
                let dy = y as f32 + 0.5 - (cy as f32 + 0.5);
                let d = (dx * dx + dy * dy).sqrt();
                if (d - screen_r).abs() > 2.5 {
                    mixed_off_edge.push((x, y, p, d));
                }
            }
        }
    }
    // A circle of radius R has about 2πR edge pixels; many of them are partly covered (the
    // darkest rim pixels blend to values too close to the background to count here).
    let circumference = std::f32::consts::TAU * screen_r;
    checks.check(mixed as f32 > 0.3 * circumference, || {
        format!(
            "only {mixed} intermediate pixels on a silhouette of about {circumference:.0} \
             pixels: is multisampling resolved?"
        )
    });
    checks.check(mixed_off_edge.is_empty(), || {
        format!(
            "intermediate pixels away from the silhouette (radius {screen_r:.1} px): {:?}",
            &mixed_off_edge[..mixed_off_edge.len().min(5)]
        )
    });
    checks.finish(&[("", &img)]);
}

// ---- (d) many points ----------------------------------------------------------------------

#[test]
fn a_hundred_thousand_points_render_in_one_instanced_draw_call() {
    let Some(mut gpu) = headless() else { return };
    let (w, h) = (480, 320);
    let aspect = w as f32 / h as f32;
    let camera = OrbitCamera::iso(Vec3::ZERO, 260.0);
    let mut scene = empty_scene(&camera, aspect);
    // A 50 × 50 × 40 lattice, 2 mm apart, coloured by height.
    let n = [50, 50, 40];
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let p = Vec3::new(i as f32, j as f32, k as f32) * 2.0 - Vec3::new(50.0, 50.0, 40.0);
                let t = k as f32 / n[2] as f32;
                scene
                    .points
                    .push(Instance::sphere(p, 0.4, [t, 0.5, 1.0 - t, 1.0]));
            }
        }
    }
    assert_eq!(scene.points.len(), 100_000);
    let started = Instant::now();
    let img = gpu.render(&scene, w, h).expect("renders");
    let elapsed = started.elapsed();
    eprintln!(
        "100,000 points on {}: {:.0} ms",
        gpu.adapter,
        elapsed.as_secs_f64() * 1e3
    );
    let mut checks = Checks::new("points");
    checks.check(gpu.draw_calls() == 1, || {
        format!("100,000 points took {} draw calls", gpu.draw_calls())
    });
    let (cx, cy) = project(camera.clip_from_world(aspect), Vec3::ZERO, w, h);
    let covered = neighbourhood(&img, (cx, cy), 10)
        .into_iter()
        .filter(|p| distance_to_background(*p) > 20)
        .count();
    checks.check(covered > 300, || {
        format!("only {covered} of 441 pixels around the cloud's centre show points")
    });
    checks.check(distance_to_background(img.pixel(0, 0)) <= 1, || {
        format!("the corner is not background: {:?}", img.pixel(0, 0))
    });
    checks.finish(&[("", &img)]);
}

// ---- (e) the demo scene against its reference -----------------------------------------------

const REFERENCE: &str = "tests/reference/demo_scene.png";
/// Mean absolute difference per channel allowed against the reference.
const MEAN_TOLERANCE: f64 = 3.0;
/// Share of pixels allowed to differ by more than [`PIXEL_TOLERANCE`] in some channel.
const OUTLIER_SHARE: f64 = 0.01;
const PIXEL_TOLERANCE: u8 = 40;
/// Side of the squares in which the mean difference per channel is also bounded: a local
/// change hides in the whole image's numbers (a leg left out, or drawn red, moves the mean
/// by 0.1–0.8 and 0.2–0.7 % of the pixels) but not in its tiles (19–54). Measured on
/// lavapipe, shifting the whole image by a quarter of a pixel gives 7.7, by half a pixel 15.
/// The error arrows are too thin at this size to be checked here (doubling them moves the
/// worst tile by 7); `magnified_error_vectors_point_from_prediction_to_measurement` does.
const TILE: u32 = 16;
const TILE_TOLERANCE: f64 = 15.0;

/// The demo as the window first shows it: nominal robot at home, the demo measurements'
/// frames and nominal-model errors, the camera fitted to both.
fn demo_scene(aspect: f32) -> Scene {
    let wb = Workbench::demo();
    let robot = wb.robot().unwrap();
    let pose = robot.home;
    let overlay = wb.overlay();
    assert!(!overlay.is_empty(), "the demo has measurements");
    let (center, radius) = scene_bounds(robot, &pose, &overlay);
    let mut camera = OrbitCamera::iso(center, 1.0);
    camera.fit(center, radius, aspect);
    let largest = overlay
        .iter()
        .filter_map(|o| o.before.map(|b| (o.measured.position - b.position).norm()))
        .fold(0.0f64, f64::max);
    build_scene(&SceneInput {
        robot,
        pose,
        ghost: None,
        overlay: &overlay,
        show: wb.view.show,
        magnification: wb.view.magnification,
        scale_max_mm: nice_ceiling(largest.max(1e-6)) as f32,
        selected: None,
        hovered: None,
        camera: &camera,
        aspect,
    })
}

/// How a rendering differs from its reference.
struct Comparison {
    /// Mean absolute difference per colour channel.
    mean: f64,
    /// Share of pixels off by more than [`PIXEL_TOLERANCE`] in some channel.
    outliers: f64,
    /// The [`TILE`]-pixel square with the largest mean difference: its corner and mean.
    worst_tile: ((u32, u32), f64),
    /// Absolute differences ×4, opaque.
    diff: RgbaImage,
}

fn compare(actual: &RgbaImage, reference: &image::RgbaImage) -> Comparison {
    let (w, h) = (actual.width, actual.height);
    let tiles_x = w.div_ceil(TILE);
    let mut tile_sums = vec![(0u64, 0u64); (tiles_x * h.div_ceil(TILE)) as usize];
    let mut sum = 0u64;
    let mut outliers = 0usize;
    let mut diff = Vec::with_capacity(actual.pixels.len());
    for (i, (a, r)) in actual
        .pixels
        .chunks_exact(4)
        .zip(reference.as_raw().chunks_exact(4))
        .enumerate()
    {
        let d: [u8; 4] = std::array::from_fn(|c| a[c].abs_diff(r[c]));
        let pixel_sum: u64 = d.iter().map(|&x| u64::from(x)).sum();
        sum += pixel_sum;
        let (x, y) = (i as u32 % w, i as u32 / w);
        let tile = &mut tile_sums[((y / TILE) * tiles_x + x / TILE) as usize];
        tile.0 += pixel_sum;
        tile.1 += 1;
        if d.iter().any(|&x| x > PIXEL_TOLERANCE) {
            outliers += 1;
        }
        diff.extend(d[..3].iter().map(|&x| x.saturating_mul(4)));
        diff.push(255);
    }
    // Alpha is part of the sums (it should never differ) but not of the channel count.
    let channels = |n: u64| n as f64 * 3.0;
    let worst_tile = tile_sums
        .iter()
        .enumerate()
        .map(|(t, &(s, n))| {
            let t = t as u32;
            (
                (t % tiles_x * TILE, t / tiles_x * TILE),
                s as f64 / channels(n),
            )
        })
        .fold(((0, 0), 0.0), |best, t| if t.1 > best.1 { t } else { best });
    let pixels = u64::from(w * h);
    Comparison {
        mean: sum as f64 / channels(pixels),
        outliers: outliers as f64 / pixels as f64,
        worst_tile,
        diff: RgbaImage {
            width: w,
            height: h,
            pixels: diff,
        },
    }
}

#[test]
fn the_demo_scene_matches_its_reference_image() {
    let Some(mut gpu) = headless() else { return };
    let (w, h) = (480, 320);
    let scene = demo_scene(w as f32 / h as f32);
    let started = Instant::now();
    let img = gpu.render(&scene, w, h).expect("renders");
    eprintln!(
        "demo scene ({} instances, {} line vertices, {} draw calls) on {}: {:.0} ms",
        scene.instance_count(),
        scene.lines.len(),
        gpu.draw_calls(),
        gpu.adapter,
        started.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(
        gpu.draw_calls(),
        6,
        "spheres, markers, cylinders, cones, translucent plate and lines"
    );

    // The same scene again after a different one gives the same bytes: nothing stale is
    // left in the growable buffers or targets.
    let camera = OrbitCamera::iso(Vec3::ZERO, 50.0);
    let mut other = empty_scene(&camera, 1.0);
    other.cylinders.extend(Instance::along(
        Vec3::ZERO,
        Vec3::Z * 20.0,
        5.0,
        [1.0, 0.0, 0.0, 1.0],
    ));
    gpu.render(&other, 200, 200).expect("renders");
    let again = gpu.render(&scene, w, h).expect("renders");
    if again != img {
        let a = save_output("demo_scene_first", &img);
        let b = save_output("demo_scene_second", &again);
        panic!(
            "rendering the demo scene twice gave different images: {} and {}",
            a.display(),
            b.display()
        );
    }

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(REFERENCE);
    let update = std::env::var_os("HEXCAL_UPDATE_REFERENCE").is_some_and(|v| v == "1");
    if update || !path.exists() {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).expect("creates tests/reference/");
        }
        to_image(&img)
            .save(&path)
            .unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        panic!(
            "{} did not exist{}: created it from this rendering (on {}). Look at it, commit \
             it, and run the test again.",
            path.display(),
            if update {
                " or HEXCAL_UPDATE_REFERENCE=1 is set"
            } else {
                ""
            },
            gpu.adapter
        );
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
        .to_rgba8();
    if reference.dimensions() != (w, h) {
        let out = save_output("demo_scene_actual", &img);
        panic!(
            "{} is {:?}, the rendering {w}×{h}; the actual image is {}",
            path.display(),
            reference.dimensions(),
            out.display()
        );
    }
    let Comparison {
        mean,
        outliers,
        worst_tile: (tile, tile_mean),
        diff,
    } = compare(&img, &reference);
    eprintln!(
        "demo scene vs reference: mean difference {mean:.3} per channel, {:.3} % of pixels \
         off by more than {PIXEL_TOLERANCE}, worst {TILE}-pixel tile at {tile:?} {tile_mean:.2}",
        outliers * 100.0
    );
    if mean >= MEAN_TOLERANCE || outliers >= OUTLIER_SHARE || tile_mean >= TILE_TOLERANCE {
        let out = save_output("demo_scene_actual", &img);
        let d = save_output("demo_scene_diff", &diff);
        panic!(
            "the demo scene differs from {}: mean difference {mean:.2} per channel (limit \
             {MEAN_TOLERANCE}), {:.2} % of pixels off by more than {PIXEL_TOLERANCE} (limit \
             {:.0} %), mean difference {tile_mean:.1} in the {TILE}×{TILE} tile at {tile:?} \
             (limit {TILE_TOLERANCE}). Actual image: {}, differences ×4: {}. If the change is \
             intended, rerun with HEXCAL_UPDATE_REFERENCE=1 and commit the new reference.",
            path.display(),
            outliers * 100.0,
            OUTLIER_SHARE * 100.0,
            out.display(),
            d.display()
        );
    }
}

// ---- the window's blit --------------------------------------------------------------------

/// A device of our own, made as [`Headless::new`] makes its one, for driving [`Renderer`]
/// with a window-like output format.
fn device() -> Result<(wgpu::Device, wgpu::Queue), String> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::LowPower,
        ..Default::default()
    }))
    .map_err(|e| format!("no GPU adapter found: {e}"))?;
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("hexcal render test"),
        required_features: wgpu::Features::empty(),
        required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
        ..Default::default()
    }))
    .map_err(|e| format!("the GPU device could not be created: {e}"))
}

/// The bytes of a 4-byte-per-texel texture, rows top to bottom.
fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    (width, height): (u32, u32),
) -> Vec<u8> {
    hexcal::render::headless::read_texture(device, queue, texture, width, height)
        .expect("reads the texture back")
}

#[test]
fn the_window_blit_shows_the_same_image_on_linear_and_srgb_targets() {
    let Some((device, queue)) = gpu_or_skip(device()) else {
        return;
    };
    let (w, h) = (240, 160);
    let scene = demo_scene(w as f32 / h as f32);
    for format in [
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureFormat::Rgba8UnormSrgb,
    ] {
        // What egui-wgpu does: a renderer for the window's format, drawn in `prepare`,
        // blitted into the window's pass in `paint`.
        let mut renderer = Renderer::new(&device, Some(format), true);
        let window = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("hexcal test window"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = window.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&Default::default());
        renderer.render(&device, &queue, &mut encoder, &scene, [w, h]);
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("hexcal test window"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            renderer.blit(&mut pass);
        }
        queue.submit([encoder.finish()]);
        let resolved = renderer.resolved_texture().expect("a rendered frame");
        assert_eq!(resolved.format(), COLOR_FORMAT);
        let image = read_texture(&device, &queue, resolved, (w, h));
        let shown = read_texture(&device, &queue, &window, (w, h));
        // The window's bytes are the image's sRGB bytes on either kind of target (a missing
        // or doubled encoding would darken or wash out the view by tens of levels).
        let worst = image
            .iter()
            .zip(&shown)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        if worst > 1 {
            let as_image = |pixels: Vec<u8>| RgbaImage {
                width: w,
                height: h,
                pixels,
            };
            let a = save_output(&format!("blit_{format:?}_image"), &as_image(image));
            let b = save_output(&format!("blit_{format:?}_window"), &as_image(shown));
            panic!(
                "blitting into a {format:?} window changes bytes by up to {worst}: {} vs {}",
                a.display(),
                b.display()
            );
        }
    }
}

// ---- redrawing only what changed -----------------------------------------------------------

#[test]
fn shared_content_is_drawn_as_a_whole_scene_is_and_only_when_something_changed() {
    use hexcal::render::FrameCamera;
    use std::sync::Arc;
    let camera = OrbitCamera::iso(Vec3::ZERO, 100.0);
    let mut scene = empty_scene(&camera, 1.0);
    scene
        .spheres
        .push(Instance::sphere(Vec3::ZERO, 12.0, [1.0, 0.5, 0.2, 1.0]));
    let Some(mut whole) = gpu_or_skip(Headless::with_msaa(false)) else {
        return;
    };
    let Some(mut shared) = gpu_or_skip(Headless::with_msaa(false)) else {
        return;
    };
    let content = Arc::new(scene.clone());
    let view = FrameCamera::of(&scene);
    let a = whole.render(&scene, 64, 64).expect("renders");
    let b = shared
        .render_shared(&content, &view, 64, 64)
        .expect("renders");
    assert_eq!(a, b, "the shared path draws what the whole scene draws");
    shared
        .render_shared(&content, &view, 64, 64)
        .expect("renders");
    assert_eq!(shared.frames_drawn(), 1, "nothing changed, nothing drawn");
    // Orbit: same content, new camera.
    let mut orbited = camera;
    orbited.orbit(glam::Vec2::new(0.3, 0.0));
    let moved = FrameCamera::of(&empty_scene(&orbited, 1.0));
    let c = shared
        .render_shared(&content, &moved, 64, 64)
        .expect("renders");
    assert_eq!(shared.frames_drawn(), 2, "a new camera is drawn");
    let mut orbited_scene = scene.clone();
    orbited_scene.clip_from_world = moved.clip_from_world;
    orbited_scene.eye_position = moved.eye_position;
    orbited_scene.light_direction = moved.light_direction;
    assert_eq!(c, whole.render(&orbited_scene, 64, 64).expect("renders"));
    // New content (another Arc), same camera.
    let mut bigger = scene.clone();
    bigger.spheres[0] = Instance::sphere(Vec3::ZERO, 20.0, [1.0, 0.5, 0.2, 1.0]);
    let d = shared
        .render_shared(&Arc::new(bigger), &moved, 64, 64)
        .expect("renders");
    assert_eq!(shared.frames_drawn(), 3, "new content is drawn");
    assert_ne!(c, d);
}

#[test]
fn an_unchanged_scene_is_not_drawn_again_and_msaa_can_be_off() {
    let camera = OrbitCamera::iso(Vec3::ZERO, 100.0);
    let mut scene = empty_scene(&camera, 1.0);
    scene
        .spheres
        .push(Instance::sphere(Vec3::ZERO, 12.0, [1.0, 1.0, 1.0, 1.0]));
    for msaa in [true, false] {
        let Some(mut gpu) = gpu_or_skip(Headless::with_msaa(msaa)) else {
            return;
        };
        let first = gpu.render(&scene, 64, 64).expect("renders");
        let again = gpu.render(&scene, 64, 64).expect("renders");
        assert_eq!(
            gpu.frames_drawn(),
            1,
            "msaa {msaa}: the same scene was drawn twice"
        );
        assert_eq!(first, again, "msaa {msaa}: the kept image differs");
        let mut moved = scene.clone();
        moved.spheres[0] = Instance::sphere(Vec3::new(5.0, 0.0, 0.0), 12.0, [1.0; 4]);
        gpu.render(&moved, 64, 64).expect("renders");
        assert_eq!(
            gpu.frames_drawn(),
            2,
            "msaa {msaa}: a changed scene was not drawn"
        );
        gpu.render(&moved, 80, 64).expect("renders");
        assert_eq!(gpu.frames_drawn(), 3, "msaa {msaa}: a resize was not drawn");
        // Without multisampling a sphere's edge has no in-between coverage values, with
        // it some; both draw the same silhouette.
        let edge_values = first
            .pixels
            .chunks(4)
            .filter(|p| p[0] > 60 && p[0] < 200)
            .count();
        if msaa {
            assert!(edge_values > 10, "{edge_values} anti-aliased edge pixels");
        }
    }
}
