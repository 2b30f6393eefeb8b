//! `skelanim model` on pictures it has never seen (made here): the JSON has the documented shape
//! and the mesh is sound; bad input exits with status 2 and one line on stderr.

use image::{Rgba, RgbaImage};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn skelanim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skelanim"))
        .args(args)
        .output()
        .unwrap()
}

fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn save(img: &RgbaImage, dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    if name.ends_with(".jpg") {
        image::DynamicImage::ImageRgba8(img.clone())
            .to_rgb8()
            .save(&p)
            .unwrap();
    } else {
        img.save(&p).unwrap();
    }
    p
}

/// Signed distance to a capsule, for drawing limbs.
fn capsule(p: (f32, f32), a: (f32, f32), b: (f32, f32), r: f32) -> f32 {
    let (abx, aby) = (b.0 - a.0, b.1 - a.1);
    let t = (((p.0 - a.0) * abx + (p.1 - a.1) * aby) / (abx * abx + aby * aby)).clamp(0.0, 1.0);
    ((p.0 - a.0 - abx * t).powi(2) + (p.1 - a.1 - aby * t).powi(2)).sqrt() - r
}

/// A dark, running stick creature on white: four limbs, a tail and a head.
fn creature_on_white(w: u32, h: u32) -> RgbaImage {
    RgbaImage::from_fn(w, h, |x, y| {
        let p = (x as f32 / w as f32, y as f32 / h as f32);
        let d = [
            capsule(p, (0.3, 0.45), (0.7, 0.45), 0.09),
            capsule(p, (0.75, 0.3), (0.75, 0.3), 0.1),
            capsule(p, (0.35, 0.5), (0.2, 0.85), 0.035),
            capsule(p, (0.42, 0.5), (0.45, 0.88), 0.035),
            capsule(p, (0.62, 0.5), (0.55, 0.88), 0.035),
            capsule(p, (0.67, 0.5), (0.8, 0.86), 0.035),
            capsule(p, (0.3, 0.42), (0.1, 0.2), 0.025),
        ]
        .into_iter()
        .fold(f32::MAX, f32::min);
        if d < 0.0 {
            Rgba([40, 60, 30, 255])
        } else {
            Rgba([255, 255, 255, 255])
        }
    })
}

/// An antialiased sprite with alpha: a ring (one hole) with two ears.
fn ring_sprite(size: u32) -> RgbaImage {
    RgbaImage::from_fn(size, size, |x, y| {
        let s = size as f32;
        let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
        let r = ((px - s * 0.5).powi(2) + (py - s * 0.55).powi(2)).sqrt();
        let ring = (r - s * 0.3).max(s * 0.14 - r);
        let ear = |cx: f32| ((px - cx).powi(2) + (py - s * 0.24).powi(2)).sqrt() - s * 0.1;
        let d = ring.min(ear(s * 0.3)).min(ear(s * 0.7));
        let a = (0.5 - d).clamp(0.0, 1.0);
        Rgba([200, 120, 40, (a * 255.0) as u8])
    })
}

fn model_json(image: &Path, density: f32, out: &Path) -> Value {
    let o = skelanim(&[
        "model",
        image.to_str().unwrap(),
        "--density",
        &density.to_string(),
        "--json",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(out).unwrap()).unwrap()
}

fn pts(v: &Value) -> Vec<[f64; 2]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}

/// Checks the mesh against the picture's own foreground (`fg` says which pixels are foreground).
fn assert_sound(m: &Value, fg: &dyn Fn(u32, u32) -> bool, loops: usize) {
    for key in [
        "width",
        "height",
        "vertices",
        "triangles",
        "boundary",
        "skeleton",
        "stats",
    ] {
        assert!(m.get(key).is_some(), "missing {key}");
    }
    for key in ["polylines", "endpoints", "branches"] {
        assert!(m["skeleton"].get(key).is_some(), "missing skeleton.{key}");
    }
    let (w, h) = (
        m["width"].as_u64().unwrap() as u32,
        m["height"].as_u64().unwrap() as u32,
    );
    let v = pts(&m["vertices"]);
    let tris: Vec<[usize; 3]> = m["triangles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| [0, 1, 2].map(|k| t[k].as_u64().unwrap() as usize))
        .collect();
    let mask_pixels = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| fg(x, y))
        .count() as f64;
    let mut area = 0.0;
    let (mut inside, mut good) = (0usize, 0usize);
    for t in &tris {
        let [a, b, c] = t.map(|i| v[i]);
        area += 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
        let (cx, cy) = ((a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0);
        if cx >= 0.0 && cy >= 0.0 && (cx as u32) < w && (cy as u32) < h && fg(cx as u32, cy as u32)
        {
            inside += 1;
        }
        let ang = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
            let (u, w) = ([q[0] - p[0], q[1] - p[1]], [r[0] - p[0], r[1] - p[1]]);
            ((u[0] * w[0] + u[1] * w[1]) / (u[0].hypot(u[1]) * w[0].hypot(w[1])))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        };
        if ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b)) >= 20.0 {
            good += 1;
        }
    }
    let n = tris.len() as f64;
    assert!(
        (area - mask_pixels).abs() / mask_pixels < 0.03,
        "area {area} vs mask {mask_pixels}"
    );
    assert!(
        inside as f64 / n >= 0.98,
        "centroids inside: {}",
        inside as f64 / n
    );
    assert!(good as f64 / n >= 0.99, "angles ≥ 20°: {}", good as f64 / n);
    // One closed loop per boundary: consecutive loop vertices are joined by a mesh edge.
    let boundary = m["boundary"].as_array().unwrap();
    assert_eq!(boundary.len(), loops);
    let edges: std::collections::HashSet<(usize, usize)> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    for l in boundary {
        let l: Vec<usize> = l
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i.as_u64().unwrap() as usize)
            .collect();
        assert!(l.len() >= 3);
        for k in 0..l.len() {
            let (a, b) = (l[k], l[(k + 1) % l.len()]);
            assert!(
                edges.contains(&(a.min(b), a.max(b))),
                "boundary step {a}->{b} is not a mesh edge"
            );
        }
    }
    let s = &m["stats"];
    assert_eq!(s["vertices"].as_u64().unwrap() as usize, v.len());
    assert!(s["build_ms"].as_f64().unwrap() > 0.0);
}

#[test]
fn silhouette_on_white_gives_a_sound_mesh_and_skeleton() {
    let d = dir();
    let img = creature_on_white(640, 480);
    let path = save(&img, d.path(), "creature.png");
    for density in [6.0, 12.0] {
        let m = model_json(&path, density, &d.path().join("m.json"));
        let fg = |x: u32, y: u32| img.get_pixel(x, y)[0] < 128;
        assert_sound(&m, &fg, 1);
        assert_eq!(m["stats"]["mask_source"], "keyed");
        // Four feet, a tail tip and the head.
        let ends = m["skeleton"]["endpoints"].as_array().unwrap().len();
        assert!((5..=7).contains(&ends), "{ends} endpoints");
        assert!(!m["skeleton"]["branches"].as_array().unwrap().is_empty());
    }
}

#[test]
fn jpeg_silhouette_is_keyed_despite_compression_noise() {
    let d = dir();
    let img = creature_on_white(400, 300);
    let path = save(&img, d.path(), "creature.jpg");
    let m = model_json(&path, 8.0, &d.path().join("m.json"));
    assert_sound(&m, &|x, y| img.get_pixel(x, y)[0] < 128, 1);
}

#[test]
fn gif_first_frame_and_bmp_open() {
    let d = dir();
    let img = creature_on_white(300, 240);
    for name in ["creature.gif", "creature.bmp"] {
        let path = save(&img, d.path(), name);
        let m = model_json(&path, 8.0, &d.path().join("m.json"));
        assert_sound(&m, &|x, y| img.get_pixel(x, y)[0] < 128, 1);
    }
}

#[test]
fn sprite_with_alpha_and_a_hole() {
    let d = dir();
    for size in [200, 512] {
        let img = ring_sprite(size);
        let path = save(&img, d.path(), "ring.png");
        let m = model_json(&path, 8.0, &d.path().join("m.json"));
        assert_sound(&m, &|x, y| img.get_pixel(x, y)[3] >= 128, 2);
        assert_eq!(m["stats"]["mask_source"], "alpha");
    }
}

#[test]
fn png_shows_the_mesh_over_the_picture() {
    let d = dir();
    let img = creature_on_white(320, 240);
    let path = save(&img, d.path(), "c.png");
    let out = d.path().join("out.png");
    let o = skelanim(&[
        "model",
        path.to_str().unwrap(),
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = image::open(&out).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (320, 240));
    // The creature's dark green fills the body; the silhouette overlay is red; the skeleton green.
    let count = |f: &dyn Fn(&Rgba<u8>) -> bool| png.pixels().filter(|p| f(p)).count();
    assert!(
        count(&|p| p[0] < 90 && p[1] < 100 && p[2] < 80) > 2000,
        "body not drawn"
    );
    assert!(
        count(&|p| p[0] > 180 && p[1] < 110 && p[2] < 90) > 200,
        "silhouette not drawn"
    );
    assert!(
        count(&|p| p[1] > 140 && p[0] < 80 && p[2] < 130) > 100,
        "skeleton not drawn"
    );
}

fn assert_bad_input(args: &[&str], needle: &str) {
    let o = skelanim(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "one line on stderr, got: {err}");
    assert!(err.contains(needle), "{err:?} should mention {needle:?}");
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();

    std::fs::write(p("text.png"), b"hello, not a picture").unwrap();
    assert_bad_input(&["model", &p("text.png")], "cannot read the image");

    let good = save(&creature_on_white(100, 80), d.path(), "good.png");
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(p("truncated.png"), &bytes[..bytes.len() / 2]).unwrap();
    assert_bad_input(&["model", &p("truncated.png")], "cannot read the image");

    assert_bad_input(&["model", &p("missing.png")], "cannot read");

    // A file past 64 MB (sparse: nothing is written) is refused before it is read, whatever it is.
    std::fs::File::create(p("huge.json"))
        .unwrap()
        .set_len(65 << 20)
        .unwrap();
    assert_bad_input(&["model", &p("huge.json")], "over 64 MB are refused");
    assert_bad_input(
        &["animate", &p("huge.json"), "--gif", &p("out.gif")],
        "over 64 MB are refused",
    );

    save(
        &RgbaImage::from_pixel(64, 64, Rgba([255, 255, 255, 255])),
        d.path(),
        "blank.png",
    );
    assert_bad_input(&["model", &p("blank.png")], "no character found");

    // A BMP header claiming 60000×60000 pixels: refused before any pixel is decoded.
    let mut bmp = Vec::new();
    bmp.extend_from_slice(b"BM");
    bmp.extend_from_slice(&(54u32 + 16).to_le_bytes());
    bmp.extend_from_slice(&[0; 4]);
    bmp.extend_from_slice(&54u32.to_le_bytes());
    bmp.extend_from_slice(&40u32.to_le_bytes());
    bmp.extend_from_slice(&60000i32.to_le_bytes());
    bmp.extend_from_slice(&60000i32.to_le_bytes());
    bmp.extend_from_slice(&1u16.to_le_bytes());
    bmp.extend_from_slice(&24u16.to_le_bytes());
    bmp.extend_from_slice(&[0; 24]);
    bmp.extend_from_slice(&[0; 16]);
    std::fs::write(p("huge.bmp"), &bmp).unwrap();
    assert_bad_input(&["model", &p("huge.bmp")], "over the limit");

    let g = good.to_str().unwrap();
    assert_bad_input(&["model", g, "--density", "NaN"], "density");
    assert_bad_input(&["model", g, "--density", "0"], "density");
    assert_bad_input(&["model", g, "--density", "1e9"], "density");
}

/// Shoulder, elbow and wrist along the bar below.
const ARM_RIG: &str = r#"{"joints": [[50,80],[210,80],[370,80]], "bones": [[0,1],[1,2]]}"#;

/// A horizontal bar 50 px thick on white, for `deform`.
fn bar() -> RgbaImage {
    RgbaImage::from_fn(420, 160, |x, y| {
        let d = capsule(
            (x as f32 + 0.5, y as f32 + 0.5),
            (50.0, 80.0),
            (370.0, 80.0),
            25.0,
        );
        if d < 0.0 {
            Rgba([30, 90, 200, 255])
        } else {
            Rgba([255, 255, 255, 255])
        }
    })
}

/// Runs `deform` on `img` with the arm rig and `pose`, plus `extra` arguments, and returns the
/// JSON it wrote.
fn deform_bar(dir: &Path, img: &Path, pose: &str, extra: &[&str]) -> Value {
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    std::fs::write(p("rig.json"), ARM_RIG).unwrap();
    std::fs::write(p("pose.json"), pose).unwrap();
    let (rig, pose, out) = (p("rig.json"), p("pose.json"), p("out.json"));
    let rest = [&["--pose", pose.as_str(), "--json", out.as_str()], extra].concat();
    run_rigged("deform", img, &rig, &rest);
    serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap()
}

/// Runs `command IMAGE --rig RIG` with `rest` after it and expects success.
fn run_rigged(command: &str, img: &Path, rig: &str, rest: &[&str]) {
    let args = [&[command, img.to_str().unwrap(), "--rig", rig], rest].concat();
    let o = skelanim(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn deform_bends_an_arm_and_writes_the_documented_json() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    // The forearm turned 90° about the elbow.
    let m = deform_bar(
        d.path(),
        &img,
        r#"{"joints": [[50,80],[210,80],[210,240]]}"#,
        &["--png", &p("out.png")],
    );
    let n = m["vertices"].as_array().unwrap().len();
    assert_eq!(m["rest_vertices"].as_array().unwrap().len(), n);
    assert_eq!(m["region"].as_array().unwrap().len(), n);
    let classes: Vec<&str> = m["class"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(classes.len(), n);
    for c in ["silhouette", "interior", "joint"] {
        assert!(classes.contains(&c), "no {c} vertex");
    }
    let s = &m["stats"];
    for key in [
        "rest_area",
        "area",
        "inverted_triangles",
        "stage2_iterations",
        "stage1_ms",
        "stage2_ms",
    ] {
        assert!(s.get(key).is_some(), "stats.{key} missing");
    }
    assert_eq!(s["inverted_triangles"], 0);
    assert!(s["stage2_iterations"].as_u64().unwrap() >= 1);
    assert!(s["energy"].as_f64().unwrap() < s["energy_stage1"].as_f64().unwrap());
    // A bend squeezes the inside of the elbow; the area stays close (the 2% promise is for
    // squash and stretch, tested below).
    let (a, r) = (
        s["area"].as_f64().unwrap(),
        s["rest_area"].as_f64().unwrap(),
    );
    assert!((a - r).abs() / r < 0.05, "area {a} vs {r}");
    // The forearm now points down: vertices of bone 1 lie below the bar's rest position.
    let regions = m["region"].as_array().unwrap();
    let v = pts(&m["vertices"]);
    let forearm_low = v
        .iter()
        .zip(regions)
        .filter(|(p, r)| r.as_u64() == Some(1) && p[1] > 150.0)
        .count();
    assert!(forearm_low > 20);
    assert!(image::open(p("out.png")).is_ok());
}

#[test]
fn deform_bends_the_elbow_to_135_degrees_both_ways_without_folds() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    for degrees in [135.0f64, -135.0] {
        let a = degrees.to_radians();
        let (x, y) = (210.0 + 160.0 * a.cos(), 80.0 + 160.0 * a.sin());
        let pose = format!(r#"{{"joints": [[50,80],[210,80],[{x},{y}]]}}"#);
        let m = deform_bar(d.path(), &img, &pose, &[]);
        let s = &m["stats"];
        assert_eq!(s["inverted_triangles"], 0, "{degrees}°");
        assert!(
            s["stage1_inverted_triangles"].as_u64().unwrap() > 0,
            "{degrees}°"
        );
        assert!(s["energy"].as_f64().unwrap() < s["energy_stage1"].as_f64().unwrap());
        let (area, rest) = (
            s["area"].as_f64().unwrap(),
            s["rest_area"].as_f64().unwrap(),
        );
        assert!(
            (area - rest).abs() / rest < 0.03,
            "{degrees}°: {area} vs {rest}"
        );
    }
}

#[test]
fn deform_stretch_keeps_area_and_stage1_only_skips_stage2() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    // Stage 1 only: (rig, pose joints for a squash and a stretch, expected area over rest area).
    // A bone from end to end of the bar keeps its area exactly; so does a bone between the
    // centres of its round ends, whose caps past its ends stretch along it and squash across it
    // with it (issue 28: they scaled by 1/s all round, and the bar's area by up to 1/s²).
    let cases = [
        ([25.0, 395.0], 0.5, 1.0),
        ([25.0, 395.0], 2.0, 1.0),
        ([50.0, 370.0], 0.5, 1.0),
        ([50.0, 370.0], 2.0, 1.0),
    ];
    for ([a, b], s, want) in cases {
        std::fs::write(
            p("rig.json"),
            format!(r#"{{"joints": [[{a},80],[{b},80]], "bones": [[0,1]]}}"#),
        )
        .unwrap();
        std::fs::write(
            p("pose.json"),
            format!(r#"{{"joints": [[{a},80],[{},80]]}}"#, a + (b - a) * s),
        )
        .unwrap();
        let o = skelanim(&[
            "deform",
            img.to_str().unwrap(),
            "--rig",
            &p("rig.json"),
            "--pose",
            &p("pose.json"),
            "--stage1-only",
            "--json",
            &p("o.json"),
        ]);
        let name = format!("bone {a}–{b} × {s}");
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let m: Value = serde_json::from_slice(&std::fs::read(p("o.json")).unwrap()).unwrap();
        let st = &m["stats"];
        let (area, rest) = (
            st["area"].as_f64().unwrap(),
            st["rest_area"].as_f64().unwrap(),
        );
        assert!(
            (area / rest - want).abs() < 0.02,
            "{name}: area {area} of {rest}, want {want}"
        );
        assert_eq!(st["stage2_iterations"], 0);
    }
}

#[test]
fn deform_bad_input_exits_2_with_one_line() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    let rig3 = ARM_RIG;
    let pose2 = r#"{"joints": [[50,80],[210,80]]}"#;
    // Writes the rig and pose as given and expects a refusal naming `needle`.
    let refused_with = |rig: &str, pose: &str, extra: &[&str], needle: &str| {
        let (r, p) = (d.path().join("rig.json"), d.path().join("pose.json"));
        std::fs::write(&r, rig).unwrap();
        std::fs::write(&p, pose).unwrap();
        let args = [
            "deform",
            img.to_str().unwrap(),
            "--rig",
            r.to_str().unwrap(),
            "--pose",
            p.to_str().unwrap(),
        ];
        assert_bad_input(&[&args[..], extra].concat(), needle);
    };
    let refused = |rig: &str, pose: &str, needle: &str| refused_with(rig, pose, &[], needle);
    refused(rig3, pose2, "the pose has 2 joints but the rig has 3");
    refused(rig3, r#"{"joints": [[50,80],"#, "pose.json");
    refused(
        rig3,
        r#"{"joints": [[50,80],[210,80],[1e999,80]]}"#,
        "pose.json",
    );
    refused(
        r#"{"joints": [[50,80],[210,80],[370,80]], "bones": [[0,1],[1,2],[2,0]]}"#,
        pose2,
        "cycle",
    );
    refused(
        r#"{"joints": [[50,80],[210,80]], "bones": [[0,5]]}"#,
        pose2,
        "only 2 joints",
    );
    refused(
        r#"{"joints": [[50,80],[50,80]], "bones": [[0,1]]}"#,
        pose2,
        "zero length",
    );
    // Edits that do not fit: a depth per bone, curves of two points or more, known gestures.
    let straight = r#""joints": [[50,80],[210,80],[370,80]]"#;
    refused(
        rig3,
        &format!(r#"{{{straight}, "depth": [1]}}"#),
        "\"depth\" has 1 values but the rig has 2 bones",
    );
    refused(
        rig3,
        &format!(r#"{{{straight}, "tune": [{{"curve": [[1,2]]}}]}}"#),
        "sketch curve 0 needs between 2",
    );
    refused(
        rig3,
        &format!(r#"{{{straight}, "tune": [{{"pinch": [1,2]}}]}}"#),
        "pose.json",
    );
    // Finite but absurd coordinates: refused at once, not solved until killed.
    refused(
        r#"{"joints": [[50,80],[1e30,80],[370,80]], "bones": [[0,1],[1,2]]}"#,
        r#"{"joints": [[50,80],[210,80],[370,80]]}"#,
        "joint 1 at (1000000000000000000000000000000, 80) is far outside the 420×160 picture",
    );
    refused(
        rig3,
        r#"{"joints": [[50,80],[1e30,-1e30],[370,80]]}"#,
        "far outside the 420×160 picture",
    );
    // Bad weights for Stage 2.
    let straight = r#"{"joints": [[50,80],[210,80],[370,80]]}"#;
    refused_with(rig3, straight, &["--weights", "0,0"], "weights");
    refused_with(rig3, straight, &["--weights", "1,x"], "not a number");
}

#[test]
fn deform_without_area_preservation_lets_a_stretch_change_the_area() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    // The forearm stretched to twice its length along the bar.
    let pose = r#"{"joints": [[50,80],[210,80],[530,80]]}"#;
    let area = |extra: &[&str]| {
        let m = deform_bar(d.path(), &img, pose, extra);
        let s = &m["stats"];
        s["area"].as_f64().unwrap() / s["rest_area"].as_f64().unwrap()
    };
    // Kept: all of it, the wrist's cap past the bone's end too (see the stretch test above).
    let want = 1.0;
    let kept = area(&[]);
    let free = area(&["--no-area-preservation"]);
    assert!((kept - want).abs() < 0.02, "kept {kept}, want {want}");
    assert!(free > 1.3, "free {free}");
    // Weights are accepted and normalised: all on edge lengths still keeps the area.
    let edges = area(&["--weights", "0,1"]);
    assert!(
        (edges - want).abs() < 0.03,
        "edges only {edges}, want {want}"
    );
}

#[test]
fn deform_applies_depth_sketch_curves_and_drags() {
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    // The rest pose, the upper arm's top edge (y = 55) pushed up to a bump peaking at y = 35 over
    // x = 130, and the vertex nearest the wrist's tip (395, 80) pulled to (415, 80); the upper arm
    // in front.
    let bump: Vec<String> = (0..=20)
        .map(|i| {
            let x = 90.0 + 4.0 * i as f64;
            let y = 55.0 - 20.0 * (std::f64::consts::PI * i as f64 / 20.0).sin();
            format!("[{x},{y}]")
        })
        .collect();
    let pose = format!(
        r#"{{"joints": [[50,80],[210,80],[370,80]], "depth": [3, 1],
            "tune": [{{"curve": [{}]}}, {{"drag": {{"from": [395, 80], "to": [415, 80]}}}}]}}"#,
        bump.join(",")
    );
    let m = deform_bar(d.path(), &img, &pose, &[]);
    assert_eq!(m["depth"], serde_json::json!([3.0, 1.0]));
    let (rest, now) = (pts(&m["rest_vertices"]), pts(&m["vertices"]));
    let curve_y = |x: f64| 55.0 - 20.0 * (std::f64::consts::PI * (x - 90.0) / 80.0).sin();
    let mut on_curve = 0;
    for (r, v) in rest.iter().zip(&now) {
        // Top-edge vertices under the bump's middle moved straight up onto it.
        if (r[1] - 55.0).abs() < 1.0 && (110.0..150.0).contains(&r[0]) {
            assert!((v[0] - r[0]).abs() < 1e-3, "{r:?} -> {v:?}");
            assert!((v[1] - curve_y(v[0])).abs() < 1.0, "{r:?} -> {v:?}");
            on_curve += 1;
        }
        // The bar's middle line and the forearm stay where they were.
        let middle_line = (r[1] - 80.0).abs() < 1.0;
        let forearm = r[0] > 220.0;
        if (middle_line || forearm) && r[0] < 380.0 {
            assert!((v[0] - r[0]).hypot(v[1] - r[1]) < 1e-3, "{r:?} -> {v:?}");
        }
    }
    assert!(on_curve >= 3, "{on_curve} vertices on the bump");
    let from_tip = |r: &[f64; 2]| (r[0] - 395.0).hypot(r[1] - 80.0);
    let tip = (0..rest.len())
        .min_by(|&a, &b| from_tip(&rest[a]).total_cmp(&from_tip(&rest[b])))
        .unwrap();
    assert!((now[tip][0] - 415.0).abs() < 1e-3 && (now[tip][1] - 80.0).abs() < 1e-3);
    assert_eq!(m["stats"]["overlapping_regions"], serde_json::json!([]));
}

#[test]
fn animate_writes_a_looping_gif_with_one_frame_per_frame_number() {
    use image::AnimationDecoder;
    let d = dir();
    let img = save(&bar(), d.path(), "bar.png");
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    std::fs::write(p("rig.json"), ARM_RIG).unwrap();
    std::fs::write(
        p("keys.json"),
        r#"{"keys": [{"frame": 0, "joints": [[50,80],[210,80],[370,80]]},
                     {"frame": 5, "joints": [[50,80],[210,80],[210,200]]},
                     {"frame": 9, "joints": [[50,80],[210,80],[370,80]]}]}"#,
    )
    .unwrap();
    let run = |extra: &[&str]| {
        let (rig, keys, gif) = (p("rig.json"), p("keys.json"), p("out.gif"));
        let rest = [&["--keys", keys.as_str(), "--gif", gif.as_str()], extra].concat();
        run_rigged("animate", &img, &rig, &rest);
        let f = std::fs::File::open(&gif).unwrap();
        let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f)).unwrap();
        decoder.into_frames().collect_frames().unwrap()
    };
    let frames = run(&[]);
    assert_eq!(frames.len(), 10);
    // The bar is drawn, and frame 5 (the bent key) differs from frame 0.
    let blue = |f: &image::Frame| {
        f.buffer()
            .pixels()
            .filter(|q| q[2] > 150 && q[0] < 80)
            .count()
    };
    assert!(blue(&frames[0]) > 1000);
    let changed = frames[0]
        .buffer()
        .pixels()
        .zip(frames[5].buffer().pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 1000);
    assert_eq!(run(&["--inbetweens", "3"]).len(), 9);

    // --json bakes the poses: one key per frame, the keys' own joints at their frames and the
    // wrist swinging round the elbow between them: at frame 2, 0.4 of the way, the forearm has
    // turned 36° and shortened from 160 to 144 px.
    let (rig, keys, baked) = (p("rig.json"), p("keys.json"), p("baked.json"));
    run_rigged("animate", &img, &rig, &["--keys", &keys, "--json", &baked]);
    let poses: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&baked).unwrap()).unwrap();
    let poses = poses["keys"].as_array().unwrap();
    assert_eq!(poses.len(), 10);
    let wrist = |f: usize| {
        let j = &poses[f]["joints"][2];
        (j[0].as_f64().unwrap(), j[1].as_f64().unwrap())
    };
    assert_eq!(poses[5]["frame"], 5);
    assert!((wrist(5).0 - 210.0).abs() < 1e-3 && (wrist(5).1 - 200.0).abs() < 1e-3);
    let (x, y) = wrist(2);
    let turned = 36f64.to_radians();
    let want = (210.0 + 144.0 * turned.cos(), 80.0 + 144.0 * turned.sin());
    assert!((x - want.0).hypot(y - want.1) < 0.5, "{x} {y}");

    // Keys out of order, and a key with the wrong joint count.
    let (rig, keys, gif) = (p("rig.json"), p("keys.json"), p("bad.gif"));
    let args = [
        "animate",
        img.to_str().unwrap(),
        "--rig",
        &rig,
        "--keys",
        &keys,
        "--gif",
        &gif,
    ];
    let still = "[[50,80],[210,80],[370,80]]";
    std::fs::write(
        &keys,
        format!(
            r#"{{"keys": [{{"frame": 3, "joints": {still}}}, {{"frame": 1, "joints": {still}}}]}}"#
        ),
    )
    .unwrap();
    assert_bad_input(&args, "increasing frame order");
    std::fs::write(&keys, r#"{"keys": [{"frame": 0, "joints": [[50,80]]}]}"#).unwrap();
    assert_bad_input(&args, "key 0");
    // Frame numbers at the ends of i64 once passed; so did a count of in-betweens that wrapped
    // round to a one-frame animation.
    std::fs::write(
        &keys,
        format!(
            r#"{{"keys": [{{"frame": -9223372036854775808, "joints": {still}}}, {{"frame": 9223372036854775807, "joints": {still}}}]}}"#
        ),
    )
    .unwrap();
    assert_bad_input(&args, "out of range");
    std::fs::write(
        &keys,
        format!(
            r#"{{"keys": [{{"frame": 0, "joints": {still}}}, {{"frame": 9999, "joints": {still}}}]}}"#
        ),
    )
    .unwrap();
    let many = [&args[..], &["--inbetweens", "18446744073709551615"]].concat();
    assert_bad_input(&many, "--inbetweens");
    let none = [
        "animate",
        img.to_str().unwrap(),
        "--rig",
        &rig,
        "--keys",
        &keys,
    ];
    assert_bad_input(&none, "say what to write");
    let colour = [&args[..], &["--background", "teal"]].concat();
    assert_bad_input(&colour, "--background");
}

/// The sample keyed at rest on frame 0 and with its right hand raised at frame 4, on a 6-frame
/// timeline at 10 fps played as `playback`.
fn hand_raised(playback: skelanim::doc::Playback) -> skelanim::doc::Document {
    use skelanim::rig::posing;
    let mut doc = skelanim::doc::Document::sample(skelanim::ModelParams::default()).unwrap();
    let rig = doc.rig().cloned().unwrap();
    doc.set_key().unwrap();
    doc.set_timeline(skelanim::doc::Timeline {
        fps: 10.0,
        length: 6,
        playback,
    })
    .unwrap();
    doc.go_to(4).unwrap();
    let raised = posing::drag_joint(&rig, &rig.joints, 8, [470.0, 140.0], false).unwrap();
    doc.set_joints(raised, "Move a joint").unwrap();
    doc
}

#[test]
fn animate_reads_a_project_and_writes_a_sheet_with_its_atlas_and_png_frames() {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    // The page's project: the sample with its right hand raised at frame 4, on a 6-frame timeline.
    let doc = hand_raised(skelanim::doc::Playback::Loop);
    std::fs::write(
        p("walk.skelanim.json"),
        serde_json::to_vec(&doc.project(true)).unwrap(),
    )
    .unwrap();
    let o = skelanim(&[
        "animate",
        &p("walk.skelanim.json"),
        "--sheet",
        &p("sheet.png"),
        "--frames",
        &p("frames"),
        "--gif",
        &p("walk.gif"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sheet = image::open(p("sheet.png")).unwrap().to_rgba8();
    let atlas: serde_json::Value =
        serde_json::from_slice(&std::fs::read(p("sheet.json")).unwrap()).unwrap();
    assert_eq!(atlas["meta"]["size"]["w"], sheet.width());
    assert_eq!(atlas["meta"]["size"]["h"], sheet.height());
    assert_eq!(atlas["meta"]["image"], "sheet.png");
    assert_eq!(atlas["frames"].as_object().unwrap().len(), 6);
    assert_eq!(atlas["frames"]["0"]["duration"], 100);
    let first = image::open(p("frames/frame_0000.png")).unwrap().to_rgba8();
    let raised = image::open(p("frames/frame_0004.png")).unwrap().to_rgba8();
    // Transparent around the character, and the arm has moved by frame 4.
    assert_eq!(first.get_pixel(0, 0)[3], 0);
    let moved = first
        .pixels()
        .zip(raised.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(moved > 500, "{moved}");
    assert!(std::path::Path::new(&p("frames/frame_0005.png")).exists());
    // A project needs no --rig or --keys, and refuses them.
    assert_bad_input(
        &[
            "animate",
            &p("walk.skelanim.json"),
            "--rig",
            &p("x.json"),
            "--gif",
            &p("x.gif"),
        ],
        "own rig",
    );
    std::fs::write(
        p("future.skelanim.json"),
        br#"{"format":"skelanim-project","version":9}"#,
    )
    .unwrap();
    assert_bad_input(
        &["animate", &p("future.skelanim.json"), "--gif", &p("x.gif")],
        "newer skelanim",
    );
}

#[test]
fn the_readme_example_animates_the_sample_with_its_rig() {
    use image::AnimationDecoder;
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let o = skelanim(&["sample", &p("sample.png")]);
    assert!(o.status.success());
    let png = image::open(p("sample.png")).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (512, 512));
    assert_eq!(png.get_pixel(0, 0)[3], 0);
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/");
    let (rig, keys) = (
        format!("{assets}sample_rig.json"),
        format!("{assets}sample_keys.json"),
    );
    let o = skelanim(&[
        "animate",
        &p("sample.png"),
        "--rig",
        &rig,
        "--keys",
        &keys,
        "--gif",
        &p("wave.gif"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = std::fs::File::open(p("wave.gif")).unwrap();
    let frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 17);
    assert_bad_input(&["sample", &p("x.png"), "--size", "5"], "--size");
}

/// An 8-frame GIF of three coloured discs: the first still, the second still, the third swinging
/// down (an elbow bending), on a light background. Returns its bytes and the third disc's path.
fn bending_gif() -> (Vec<u8>, Vec<(f32, f32)>) {
    use image::codecs::gif::GifEncoder;
    let path: Vec<(f32, f32)> = (0..8)
        .map(|t| {
            let a = t as f32 * 0.12;
            (110.0 + 70.0 * a.cos(), 60.0 + 70.0 * a.sin())
        })
        .collect();
    let mut out = Vec::new();
    {
        let mut e = GifEncoder::new(&mut out);
        for &(cx, cy) in &path {
            let discs = [
                ((40.0, 60.0), [220u8, 40, 40]),
                ((110.0, 60.0), [40, 200, 60]),
                ((cx, cy), [40, 60, 220]),
            ];
            let img = RgbaImage::from_fn(240, 150, |x, y| {
                for ((dx, dy), c) in discs {
                    let d = (x as f32 - dx).hypot(y as f32 - dy);
                    if d < 5.0 {
                        return Rgba([c[0], c[1], c[2], 255]);
                    }
                    if d < 7.0 {
                        return Rgba([20, 20, 20, 255]);
                    }
                }
                Rgba([240, 240, 210, 255])
            });
            e.encode_frame(image::Frame::new(img)).unwrap();
        }
    }
    (out, path)
}

#[test]
// One user story from end to end, step by step: split, it would read less plainly.
#[allow(clippy::too_many_lines)]
fn track_follows_marked_joints_and_retarget_puts_the_motion_on_another_character() {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let (gif, path) = bending_gif();
    std::fs::write(p("wave.gif"), gif).unwrap();
    std::fs::write(
        p("init.json"),
        r#"{"rects": [{"x":40,"y":60,"w":15,"h":15},{"x":110,"y":60,"w":15,"h":15},{"x":180,"y":60,"w":15,"h":15}], "bones": [[0,1],[1,2]]}"#,
    )
    .unwrap();
    for mode in ["paper", "robust"] {
        let o = skelanim(&[
            "track",
            &p("wave.gif"),
            "--init",
            &p("init.json"),
            "--mode",
            mode,
            "--json",
            &p("track.json"),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let track: Value =
            serde_json::from_slice(&std::fs::read(p("track.json")).unwrap()).unwrap();
        let frames = track["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 8);
        for (f, &(x, y)) in frames.iter().zip(&path) {
            let j = &f["joints"][2];
            let (tx, ty) = (j[0].as_f64().unwrap() as f32, j[1].as_f64().unwrap() as f32);
            // The paper's method matches whole pixels against the last frame and drifts a little.
            let within = if mode == "paper" { 4.0 } else { 1.5 };
            assert!(
                (tx - x).hypot(ty - y) < within,
                "{mode}: ({tx}, {ty}) for ({x}, {y})"
            );
            assert_eq!(f["confidence"].as_array().unwrap().len(), 3);
        }
    }
    // A correction: frame 4's hand put 2 px to the right; the frames before stay, the corrected
    // one is as given and the rest are tracked again from it.
    let (hx, hy) = path[4];
    std::fs::write(
        p("correct.json"),
        format!(
            r#"{{"frame": 4, "joints": [[40,60],[110,60],[{},{hy}]]}}"#,
            hx + 2.0
        ),
    )
    .unwrap();
    let o = skelanim(&[
        "track",
        &p("wave.gif"),
        "--init",
        &p("init.json"),
        "--correct",
        &p("correct.json"),
        "--track",
        &p("track.json"),
        "--json",
        &p("corrected.json"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read =
        |name: &str| -> Value { serde_json::from_slice(&std::fs::read(p(name)).unwrap()).unwrap() };
    let (before, after) = (read("track.json"), read("corrected.json"));
    assert_eq!(after["frames"].as_array().unwrap().len(), 8);
    assert_eq!(before["frames"][3], after["frames"][3]);
    let hand = &after["frames"][4]["joints"][2];
    assert!((hand[0].as_f64().unwrap() as f32 - (hx + 2.0)).abs() < 1e-3);
    std::fs::write(
        p("late.json"),
        r#"{"frame": 99, "joints": [[1,1],[2,2],[3,3]]}"#,
    )
    .unwrap();
    assert_bad_input(
        &[
            "track",
            &p("wave.gif"),
            "--init",
            &p("init.json"),
            "--correct",
            &p("late.json"),
            "--track",
            &p("track.json"),
            "--json",
            &p("x.json"),
        ],
        "frame 99",
    );

    // Bones that close a loop, and a sequence of one frame, are refused.
    std::fs::write(
        p("loop.json"),
        r#"{"rects": [{"x":40,"y":60,"w":15,"h":15},{"x":110,"y":60,"w":15,"h":15},{"x":180,"y":60,"w":15,"h":15}], "bones": [[0,1],[1,2],[2,0]]}"#,
    )
    .unwrap();
    let first = image::open(p("wave.gif")).unwrap().to_rgba8();
    std::fs::create_dir_all(p("one")).unwrap();
    first.save(p("one/frame.png")).unwrap();
    std::fs::write(
        p("short.json"),
        r#"{"frame": 4, "joints": [[40,60],[110,60]]}"#,
    )
    .unwrap();
    // Each mode refuses each with its one line.
    for mode in ["robust", "paper", "figure"] {
        let track_args = |gif: &str, init: &str| {
            vec![
                "track".to_string(),
                p(gif),
                "--init".into(),
                p(init),
                "--json".into(),
                p("x.json"),
                "--mode".into(),
                mode.into(),
            ]
        };
        let args = track_args("wave.gif", "loop.json");
        assert_bad_input(&args.iter().map(String::as_str).collect::<Vec<_>>(), "loop");
        let args = track_args("one", "init.json");
        assert_bad_input(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            "has 1 frame",
        );
        // A correction with a joint too few.
        let mut args = track_args("wave.gif", "init.json");
        args.extend(["--correct".into(), p("short.json")]);
        args.extend(["--track".into(), p("track.json")]);
        assert_bad_input(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            "needs 3 joints",
        );
    }
    // A robust setting takes effect (without the drift correction the matches stay on whole
    // pixels); a wrong one, and any setting of the paper's mode, are refused.
    let with = |mode: &str, setting: &str| {
        vec![
            "track".to_string(),
            p("wave.gif"),
            "--init".into(),
            p("init.json"),
            "--json".into(),
            p("set.json"),
            "--mode".into(),
            mode.into(),
            "--set".into(),
            setting.into(),
        ]
    };
    let args = with("robust", "anchor_rounds=0");
    let o = skelanim(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (set, robust) = (read("set.json"), read("track.json"));
    assert_ne!(set["frames"][5], robust["frames"][5]);
    let whole = |v: &Value| v.as_f64().is_some_and(|x| x.fract() == 0.0);
    assert!(set["frames"][5]["joints"][2]
        .as_array()
        .unwrap()
        .iter()
        .all(whole));
    let args = with("robust", "anchor_round=0");
    assert_bad_input(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        "not NAME=VALUE",
    );
    let args = with("paper", "anchor_rounds=0");
    assert_bad_input(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        "takes no --set",
    );

    // The motion on the bar: its forearm bends as the third disc did.
    let img = save(&bar(), d.path(), "bar.png");
    std::fs::write(p("rig.json"), ARM_RIG).unwrap();
    let o = skelanim(&[
        "retarget",
        "--track",
        &p("track.json"),
        "--init",
        &p("init.json"),
        "--target",
        img.to_str().unwrap(),
        "--rig",
        &p("rig.json"),
        "--gif",
        &p("bar.gif"),
        "--json",
        &p("keys.json"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let keys: Value = serde_json::from_slice(&std::fs::read(p("keys.json")).unwrap()).unwrap();
    let keys = keys["keys"].as_array().unwrap();
    assert_eq!(keys.len(), 8);
    let hand = &keys[7]["joints"][2];
    // Turned by the disc's 0.84 rad about the elbow at (210, 80), 160 px out.
    let (hx, hy) = (hand[0].as_f64().unwrap(), hand[1].as_f64().unwrap());
    let want = (210.0 + 160.0 * 0.84f64.cos(), 80.0 + 160.0 * 0.84f64.sin());
    assert!(
        (hx - want.0).hypot(hy - want.1) < 6.0,
        "({hx}, {hy}) for {want:?}"
    );
    assert!(std::fs::metadata(p("bar.gif")).unwrap().len() > 1000);

    // A rig of another shape with no part in common (a star, not a chain: neither has a chain
    // that plays a role), a broken GIF and a bad mode are refused with one line.
    std::fs::write(
        p("other.json"),
        r#"{"joints": [[50,80],[210,80],[370,80],[210,160]], "bones": [[0,1],[0,2],[0,3]]}"#,
    )
    .unwrap();
    let args = [
        "retarget",
        "--track",
        &p("track.json"),
        "--init",
        &p("init.json"),
        "--target",
        img.to_str().unwrap(),
        "--rig",
        &p("other.json"),
        "--gif",
        &p("x.gif"),
    ];
    assert_bad_input(&args, "no part in common");
    std::fs::write(p("broken.gif"), b"GIF89a\x01\x00").unwrap();
    assert_bad_input(
        &[
            "track",
            &p("broken.gif"),
            "--init",
            &p("init.json"),
            "--json",
            &p("t.json"),
        ],
        "broken.gif",
    );
    assert_bad_input(
        &[
            "track",
            &p("wave.gif"),
            "--init",
            &p("init.json"),
            "--mode",
            "csrt",
            "--json",
            &p("t.json"),
        ],
        "--mode",
    );
}

/// The sample's rig (assets/sample_rig.json) and its path.
fn sample_rig() -> (String, Value) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/sample_rig.json").to_string();
    let rig = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    (path, rig)
}

/// The sample running: the stored run motion, a key every other frame after six frames out of
/// rest, as `scripts/track-heldout.py` plays it.
fn run_keys(rig: &Value) -> Vec<Value> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/motions/run.json");
    let run: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let mut keys = vec![serde_json::json!({"frame": 0, "joints": rig["joints"]})];
    for (k, f) in run["frames"].as_array().unwrap().iter().enumerate() {
        keys.push(serde_json::json!({"frame": 6 + 2 * k, "joints": f["joints"]}));
    }
    keys
}

/// The sample squatting, as `scripts/track-heldout.py` makes it (CLIP=squats): rest, a squat
/// with the arms raised forward, rest, a squat leaning to one side with the arms out, rest, 7
/// frames a key. Knees and ankles bend by 35° and 55°, and all but the feet drop 22 px.
fn squat_keys(rig: &Value) -> Vec<Value> {
    let bones: Vec<[usize; 2]> = serde_json::from_value(rig["bones"].clone()).unwrap();
    let rest: Vec<[f64; 2]> = serde_json::from_value(rig["joints"].clone()).unwrap();
    // `child` and everything hanging from it turned about `pivot` by `degrees`.
    let turned = |joints: &[[f64; 2]], pivot: usize, child: usize, degrees: f64| {
        let mut moving = vec![child];
        let mut k = 0;
        while k < moving.len() {
            let j = moving[k];
            moving.extend(bones.iter().filter(|b| b[0] == j).map(|b| b[1]));
            k += 1;
        }
        let (s, c) = degrees.to_radians().sin_cos();
        let [ox, oy] = joints[pivot];
        let mut out = joints.to_vec();
        for j in moving {
            let [x, y] = joints[j];
            out[j] = [
                ox + c * (x - ox) - s * (y - oy),
                oy + s * (x - ox) + c * (y - oy),
            ];
        }
        out
    };
    let squat = |lean: f64, arms: f64| {
        let mut p = rest.clone();
        for (pivot, child, degrees) in [
            (9, 10, 35.0),
            (10, 11, -55.0),
            (12, 13, -35.0),
            (13, 14, 55.0),
            (2, 1, lean),
            (3, 4, arms),
            (4, 5, 20.0),
            (6, 7, -arms),
            (7, 8, -20.0),
        ] {
            p = turned(&p, pivot, child, degrees);
        }
        for (j, q) in p.iter_mut().enumerate() {
            if j != 11 && j != 14 {
                q[1] += 22.0;
            }
        }
        p
    };
    let poses = [
        rest.clone(),
        squat(0.0, 70.0),
        rest.clone(),
        squat(8.0, 100.0),
        rest.clone(),
    ];
    (0..)
        .zip(poses)
        .map(|(k, p)| serde_json::json!({"frame": 7 * k, "joints": p}))
        .collect()
}

/// The sample posed by `keys` over `background`, rendered by `animate` and tracked from `side`
/// px squares on its rig's joints: the mean and 95th-percentile error (px) against the poses it
/// was rendered from, over every frame after the first.
fn tracked(keys: Vec<Value>, background: &str, side: u32) -> (f32, f32) {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let read =
        |path: &str| -> Value { serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap() };
    let (rig_path, rig) = sample_rig();
    std::fs::write(
        p("keys.json"),
        serde_json::json!({ "keys": keys }).to_string(),
    )
    .unwrap();
    let rects: Vec<Value> = rig["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| serde_json::json!({"x": j[0], "y": j[1], "w": side, "h": side}))
        .collect();
    let init = serde_json::json!({"rects": rects, "bones": rig["bones"]});
    std::fs::write(p("init.json"), init.to_string()).unwrap();
    for args in [
        vec!["sample", &p("sample.png")],
        vec![
            "animate",
            &p("sample.png"),
            "--rig",
            &rig_path,
            "--keys",
            &p("keys.json"),
            "--background",
            background,
            "--gif",
            &p("clip.gif"),
            "--json",
            &p("truth.json"),
        ],
        vec![
            "track",
            &p("clip.gif"),
            "--init",
            &p("init.json"),
            "--json",
            &p("track.json"),
        ],
    ] {
        let o = skelanim(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (truth, track) = (read(&p("truth.json")), read(&p("track.json")));
    let point = |v: &Value| (v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32);
    let mut errors: Vec<f32> = Vec::new();
    let frames = track["frames"].as_array().unwrap();
    for (f, t) in frames.iter().zip(truth["keys"].as_array().unwrap()).skip(1) {
        for (a, b) in f["joints"]
            .as_array()
            .unwrap()
            .iter()
            .zip(t["joints"].as_array().unwrap())
        {
            let ((ax, ay), (bx, by)) = (point(a), point(b));
            // A joint outside the picture cannot be seen.
            if (0.0..512.0).contains(&bx) && (0.0..512.0).contains(&by) {
                errors.push((ax - bx).hypot(ay - by));
            }
        }
    }
    errors.sort_by(f32::total_cmp);
    let mean = errors.iter().sum::<f32>() / errors.len() as f32;
    (mean, errors[errors.len() * 95 / 100])
}

#[test]
fn the_sample_running_is_tracked_within_the_target_over_two_backdrops() {
    // The hands swing over the thighs and the hips under them: the clip the robust mode last
    // missed (3.3 / 9.9 px, and 10.4 / 47 px over the second backdrop, where a hand sliding over
    // a hip took the leg away).
    let (_, rig) = sample_rig();
    for (background, side) in [("f0e8d8", 15), ("d8e8d0", 17)] {
        let (mean, p95) = tracked(run_keys(&rig), background, side);
        assert!(
            mean <= 3.0 && p95 <= 8.0,
            "over {background}: mean {mean:.2} px, 95th percentile {p95:.2} px"
        );
    }
}

#[test]
fn the_sample_squatting_is_tracked_within_the_target_with_19_px_squares() {
    // At the deepest squat each shin is seen a third shorter: sought one after the other, its
    // strip laid too long into the shoe lined up 20° out and the end read along it stayed long
    // (2.55 / 10.63 px here before the angle and length were sought together).
    let (_, rig) = sample_rig();
    let (mean, p95) = tracked(squat_keys(&rig), "f0dcdc", 19);
    assert!(
        mean <= 3.0 && p95 <= 8.0,
        "mean {mean:.2} px, 95th percentile {p95:.2} px"
    );
}

/// A phone photo of a pencil drawing: a round-limbed figure outlined on a sheet lit unevenly,
/// with a dark table around it, stored as a JPEG.
fn pencil_drawing_photo(dir: &Path) -> PathBuf {
    let img = RgbaImage::from_fn(900, 700, |x, y| {
        let (xf, yf) = (x as f32, y as f32);
        if !((150.0..750.0).contains(&xf) && (40.0..680.0).contains(&yf)) {
            return Rgba([95, 70, 45, 255]);
        }
        let paper = 246.0 - 60.0 * (xf - 150.0) / 600.0;
        let p = (xf, yf);
        let d = [
            capsule(p, (450.0, 150.0), (450.0, 150.0), 45.0),
            capsule(p, (450.0, 230.0), (450.0, 400.0), 55.0),
            capsule(p, (420.0, 250.0), (300.0, 340.0), 18.0),
            capsule(p, (480.0, 250.0), (600.0, 340.0), 18.0),
            capsule(p, (430.0, 420.0), (390.0, 620.0), 20.0),
            capsule(p, (470.0, 420.0), (510.0, 620.0), 20.0),
        ]
        .into_iter()
        .fold(f32::MAX, f32::min);
        let v = if d.abs() < 2.0 { paper * 0.4 } else { paper };
        Rgba([v as u8, v as u8, (v - 6.0) as u8, 255])
    });
    save(&img, dir, "drawing.jpg")
}

#[test]
// One user story from end to end, step by step: split, it would read less plainly.
#[allow(clippy::too_many_lines)]
fn drawing_goes_from_a_photo_to_a_walking_gif_in_one_command() {
    use image::AnimationDecoder;
    let d = dir();
    let photo = pencil_drawing_photo(d.path());
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let o = skelanim(&[
        "drawing",
        photo.to_str().unwrap(),
        "--motion",
        "walk",
        "--gif",
        &p("walk.gif"),
        "--json",
        &p("walk.json"),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("background paper"), "{out}");
    // Issue 28 asks for no folded triangle after Stage 2.
    let folded: usize = out
        .split("at most ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(usize::MAX);
    assert_eq!(folded, 0, "{out}");
    let f = std::fs::File::open(p("walk.gif")).unwrap();
    let frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 24);
    // The keys and the rig they are for, with its roles: the legs move between frames.
    let keys: Value =
        serde_json::from_str(&std::fs::read_to_string(p("walk.json")).unwrap()).unwrap();
    let rig: Value =
        serde_json::from_str(&std::fs::read_to_string(p("walk.rig.json")).unwrap()).unwrap();
    let roles = rig["roles"].as_object().unwrap();
    // (The curve skeleton of this figure ends at the shoulders: its head rides on the spine.)
    for role in ["spine", "arm_left", "arm_right", "leg_left", "leg_right"] {
        assert!(roles.contains_key(role), "{role} in {roles:?}");
    }
    let foot = roles["leg_left"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_u64()
        .unwrap() as usize;
    let xs: Vec<f64> = keys["keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["joints"][foot][0].as_f64().unwrap())
        .collect();
    let swing =
        xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    assert!(swing > 10.0, "the left foot swings {swing} px");
    // Bad input: one line, exit 2.
    assert_bad_input(
        &[
            "drawing",
            photo.to_str().unwrap(),
            "--motion",
            "moonwalk",
            "--gif",
            &p("x.gif"),
        ],
        "no motion called",
    );
    let blank = save(
        &RgbaImage::from_pixel(300, 300, Rgba([245, 245, 240, 255])),
        d.path(),
        "blank.png",
    );
    assert_bad_input(
        &[
            "drawing",
            blank.to_str().unwrap(),
            "--motion",
            "walk",
            "--gif",
            &p("x.gif"),
        ],
        "no character found",
    );
    assert_bad_input(
        &["drawing", photo.to_str().unwrap(), "--motion", "walk"],
        "say what to write",
    );
    // A rig whose roles name a joint it lacks; a rig with no part the motion has; a mask of
    // another size.
    let rig = |json: &str, name: &str| {
        let path = d.path().join(name);
        std::fs::write(&path, json).unwrap();
        path.to_str().unwrap().to_string()
    };
    let two = "[[100, 100], [100, 200]]";
    for (json, needle) in [
        (
            format!(r#"{{"joints": {two}, "bones": [[0, 1]], "roles": {{"tail": [0, 9]}}}}"#),
            "names joint 9",
        ),
        (
            format!(r#"{{"joints": {two}, "bones": [[0, 1]]}}"#),
            "no part in common",
        ),
    ] {
        let r = rig(&json, "rig.json");
        assert_bad_input(
            &[
                "drawing",
                photo.to_str().unwrap(),
                "--motion",
                "walk",
                "--rig",
                &r,
                "--gif",
                &p("x.gif"),
            ],
            needle,
        );
    }
    assert_bad_input(
        &[
            "drawing",
            photo.to_str().unwrap(),
            "--motion",
            "walk",
            "--follow",
            "sideways",
            "--gif",
            &p("x.gif"),
        ],
        "must be turns or directions",
    );
    // Following the motion's directions also makes a walk of it.
    let o = skelanim(&[
        "drawing",
        photo.to_str().unwrap(),
        "--motion",
        "walk",
        "--follow",
        "directions",
        "--gif",
        &p("d.gif"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(p("d.gif")).unwrap().len() > 1000);
    let small = save(
        &RgbaImage::from_pixel(10, 10, Rgba([255; 4])),
        d.path(),
        "small-mask.png",
    );
    assert_bad_input(
        &[
            "drawing",
            photo.to_str().unwrap(),
            "--motion",
            "walk",
            "--mask",
            small.to_str().unwrap(),
            "--gif",
            &p("x.gif"),
        ],
        "must be the same size",
    );
}

#[test]
fn a_mask_picture_says_where_the_character_is() {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    // A picture whose background cannot be keyed (noise everywhere) and a mask of a disc in it.
    let picture = RgbaImage::from_fn(200, 160, |x, y| {
        let v = ((x * 7919 + y * 104_729) % 251) as u8;
        Rgba([v, 255 - v, v / 2, 255])
    });
    let mask = RgbaImage::from_fn(200, 160, |x, y| {
        let inside = (x as f32 - 100.0).hypot(y as f32 - 80.0) < 50.0;
        Rgba(if inside { [255; 4] } else { [0, 0, 0, 255] })
    });
    let img = save(&picture, d.path(), "noise.png");
    let m = save(&mask, d.path(), "mask.png");
    let o = skelanim(&[
        "model",
        img.to_str().unwrap(),
        "--mask",
        m.to_str().unwrap(),
        "--json",
        &p("m.json"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let model: Value = serde_json::from_slice(&std::fs::read(p("m.json")).unwrap()).unwrap();
    assert_eq!(model["stats"]["mask_source"], "given");
    let area = model["stats"]["mesh_area"].as_f64().unwrap();
    let disc = std::f64::consts::PI * 50.0 * 50.0;
    assert!((area / disc - 1.0).abs() < 0.05, "{area} against {disc}");
    let wrong = save(&RgbaImage::new(100, 100), d.path(), "small.png");
    assert_bad_input(
        &[
            "model",
            img.to_str().unwrap(),
            "--mask",
            wrong.to_str().unwrap(),
        ],
        "same size",
    );
    let empty = save(
        &RgbaImage::from_pixel(200, 160, Rgba([0, 0, 0, 255])),
        d.path(),
        "black.png",
    );
    assert_bad_input(
        &[
            "model",
            img.to_str().unwrap(),
            "--mask",
            empty.to_str().unwrap(),
        ],
        "no character found",
    );
}

#[test]
fn animate_plays_as_the_project_says_writes_an_apng_and_takes_the_page_s_export_options() {
    let d = dir();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    // The sample, its hand raised at frame 4 of 6, to play once, its sheet padded by 3.
    let mut doc = hand_raised(skelanim::doc::Playback::Once);
    let mut settings = doc.export_settings().clone();
    settings.sheet.padding = 3;
    doc.set_export_settings(settings).unwrap();
    std::fs::write(
        p("once.skelanim.json"),
        serde_json::to_vec(&doc.project(true)).unwrap(),
    )
    .unwrap();
    let project = p("once.skelanim.json");
    let o = skelanim(&[
        "animate",
        &project,
        "--gif",
        &p("once.gif"),
        "--apng",
        &p("once.png"),
        "--sheet",
        &p("sheet.png"),
        "--size",
        "200x100",
        "--option",
        "sheet.pow2=true",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Once: no looping extension, six frames of 10 cs, at the size asked for.
    let gif = std::fs::read(p("once.gif")).unwrap();
    assert!(!gif.windows(11).any(|w| w == b"NETSCAPE2.0"));
    let decoder = gif::DecodeOptions::new().read_info(&gif[..]).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (200, 100));
    let mut decoder = decoder;
    let mut delays = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        delays.push(f.delay);
    }
    assert_eq!(delays, [10; 6]);
    // The APNG: six frames, one play, 1/10 s each.
    let apng = std::fs::read(p("once.png")).unwrap();
    let reader = png::Decoder::new(std::io::Cursor::new(&apng))
        .read_info()
        .unwrap();
    let actl = reader.info().animation_control.unwrap();
    assert_eq!((actl.num_frames, actl.num_plays), (6, 1));
    let fctl = reader.info().frame_control.unwrap();
    assert_eq!((fctl.delay_num, fctl.delay_den), (1, 10));
    // The sheet: the project's padding, the flag's power of two.
    let atlas: serde_json::Value =
        serde_json::from_slice(&std::fs::read(p("sheet.json")).unwrap()).unwrap();
    assert_eq!(atlas["meta"]["grid"]["margin"], 3);
    assert_eq!(atlas["meta"]["grid"]["frameWidth"], 200);
    let w = atlas["meta"]["size"]["w"].as_u64().unwrap();
    assert!(w.is_power_of_two());
    assert_eq!(atlas["frames"]["5"]["duration"], 100);
    // --playback overrides the project: there and back is 10 frames.
    let o = skelanim(&[
        "animate",
        &project,
        "--gif",
        &p("pp.gif"),
        "--playback",
        "pingpong",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let gif = std::fs::read(p("pp.gif")).unwrap();
    let mut decoder = gif::DecodeOptions::new().read_info(&gif[..]).unwrap();
    let mut n = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    assert_eq!(n, 10);
    // Bad settings: one line and exit status 2, nothing written.
    let out = p("bad.gif");
    for (flag, value, needle) in [
        ("--fps", "0", "--fps must be between 1 and 60"),
        ("--fps", "1000", "--fps must be between 1 and 60"),
        ("--size", "0x5", "1 to 4096"),
        ("--size", "wide", "--size is WIDTHxHEIGHT"),
        (
            "--playback",
            "sideways",
            "--playback is loop, pingpong or once",
        ),
        ("--option", "gif.dither=1", "no export option"),
        ("--option", "sheet.padding=500", "padding is 0 to 64"),
        ("--background", "teal", "--background"),
    ] {
        assert_bad_input(&["animate", &project, "--gif", &out, flag, value], needle);
    }
    assert!(!std::path::Path::new(&out).exists());
    // 10,000 frames at 512² would need 10 GB: refused before anything is drawn.
    doc.set_timeline(skelanim::doc::Timeline {
        fps: 10.0,
        length: 10_000,
        playback: skelanim::doc::Playback::Once,
    })
    .unwrap();
    std::fs::write(&project, serde_json::to_vec(&doc.project(true)).unwrap()).unwrap();
    assert_bad_input(&["animate", &project, "--gif", &out], "would need 10.5 GB");
    assert!(!std::path::Path::new(&out).exists());
}

#[test]
fn a_bvh_take_goes_onto_a_drawing_from_the_side_and_the_front_and_bad_files_exit_2() {
    let d = dir();
    let photo = pencil_drawing_photo(d.path());
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let fixture = |name: &str| {
        format!(
            "{}/tests/fixtures/bvh/{name}.bvh",
            env!("CARGO_MANIFEST_DIR")
        )
    };
    for (take, view) in [("mixamo_walk", "side"), ("cmu_jacks", "front")] {
        let o = skelanim(&[
            "drawing",
            photo.to_str().unwrap(),
            "--motion",
            &fixture(take),
            "--fps",
            "12",
            "--json",
            &p("keys.json"),
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // Two seconds at 12 fps.
        assert!(out.starts_with("25 frames of"), "{out}");
        assert!(out.contains(&format!("seen from the {view}")), "{out}");
        let keys: Value =
            serde_json::from_str(&std::fs::read_to_string(p("keys.json")).unwrap()).unwrap();
        assert_eq!(keys["keys"].as_array().unwrap().len(), 25);
    }
    // Seen from the front on request, travelling, trimmed, a joint named by hand.
    let o = skelanim(&[
        "drawing",
        photo.to_str().unwrap(),
        "--motion",
        &fixture("rokoko_walk"),
        "--view",
        "front",
        "--travel",
        "--start",
        "0.5",
        "--end",
        "1.5",
        "--map",
        "head=Head",
        "--fps",
        "10",
        "--json",
        &p("keys.json"),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("1.0 s of the 2.0 s take seen from the front, 11 frames"),
        "{out}"
    );
    // Bad input: one line, exit 2, for each.
    let whole = std::fs::read_to_string(fixture("mixamo_walk")).unwrap();
    let file = |name: &str, text: &str| {
        let path = d.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let cut = file("cut.bvh", &whole[..whole.find("MOTION").unwrap() + 40]);
    let nan = file("nan.bvh", &whole.replacen("\n0 95 0 ", "\n0 NaN 0 ", 1));
    let spine = file(
        "spine.bvh",
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nJOINT Chest\n{\nOFFSET 0 10 0\nCHANNELS 1 Zrotation\nEnd Site\n{\nOFFSET 0 10 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0\n",
    );
    let walk = fixture("mixamo_walk");
    for (args, needle) in [
        (vec![cut.as_str()], "broken"),
        (vec![nan.as_str()], "expected a number"),
        (vec![spine.as_str()], "no arm or leg"),
        (
            vec![walk.as_str(), "--map", "head=Skull"],
            "no joint called \"Skull\"",
        ),
        (vec![walk.as_str(), "--map", "tail=Tail"], "END one of"),
        (
            vec![walk.as_str(), "--start", "3", "--end", "1"],
            "must come before the end",
        ),
        (vec![&p("missing.bvh")], "missing.bvh"),
    ] {
        let mut full = vec![
            "drawing",
            photo.to_str().unwrap(),
            "--json",
            "/dev/null",
            "--motion",
        ];
        full.extend(args);
        assert_bad_input(&full, needle);
    }
    // animate takes a BVH instead of keys, onto a given rig.
    let rig = p("walk.rig.json");
    let o = skelanim(&[
        "drawing",
        photo.to_str().unwrap(),
        "--motion",
        "walk",
        "--json",
        &p("walk.json"),
    ]);
    assert!(o.status.success());
    let o = skelanim(&[
        "animate",
        photo.to_str().unwrap(),
        "--rig",
        &rig,
        "--motion",
        &walk,
        "--fps",
        "8",
        "--json",
        &p("baked.json"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let baked: Value =
        serde_json::from_str(&std::fs::read_to_string(p("baked.json")).unwrap()).unwrap();
    assert_eq!(baked["keys"].as_array().unwrap().len(), 17);
}
