//! `polyomino tiling` end to end: it writes a PNG of the right size whose
//! pixels show both schemes and the reference-point marks, and refuses bad
//! arguments with errors that name the cause.

use std::process::Command;

fn polyomino(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_polyomino"))
        .args(args)
        .output()
        .expect("run polyomino")
}

#[test]
fn draws_levels_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("levels.png");
    let status = polyomino(&[
        "tiling",
        "--patch",
        "3",
        "--level",
        "0..=2",
        "--size",
        "200",
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    // 3 panels of 200 px (200 = 40·5 = 20·10 = 10·20 px per cell) and 4 gaps.
    assert_eq!(
        (img.width(), img.height()),
        (3 * 200 + 4 * 16, 200 + 2 * 16)
    );
    let has = |rgb: [u8; 3]| img.pixels().any(|p| p.0 == rgb);
    assert!(has([246, 206, 86]), "scheme 0 fill");
    assert!(has([110, 165, 225]), "scheme 1 fill");
    assert!(has([215, 30, 40]), "reference point marks");
    assert!(has([30, 30, 40]), "piece boundaries");
}

/// At the smallest size a level allows (1 pixel per cell) every cell
/// touches a piece boundary, and the boundaries and marks covered the whole
/// panel; below 3 pixels per cell only the fills are drawn.
#[test]
fn the_smallest_size_shows_the_fills() {
    let dir = tempfile::tempdir().unwrap();
    for (size, marks) in [(80, false), (160, false), (320, true)] {
        let out = dir.path().join(format!("small{size}.png"));
        let status = polyomino(&[
            "tiling",
            "--patch",
            "0",
            "--level",
            "3",
            "--size",
            &size.to_string(),
            "--png",
            out.to_str().unwrap(),
        ]);
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        let img = image::open(&out).unwrap().to_rgb8();
        let count = |rgb: [u8; 3]| img.pixels().filter(|p| p.0 == rgb).count();
        // Fills are every colour but the white margins, the lines and the
        // discs (each scheme's colour comes in two shades).
        let fills = img
            .pixels()
            .filter(|p| ![[255, 255, 255], [30, 30, 40], [215, 30, 40]].contains(&p.0))
            .count();
        // The panel is size² pixels: at 1 or 2 pixels a cell all of it is fill.
        if marks {
            assert!(fills > size * size / 3, "{size}: {fills} fill pixels");
            assert!(count([30, 30, 40]) > 0 && count([215, 30, 40]) > 0);
        } else {
            assert_eq!(fills, size * size, "{size}: {fills} fill pixels");
        }
    }
}

#[test]
fn colours_by_index() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("index.png");
    let status = polyomino(&[
        "tiling",
        "--patch",
        "0",
        "--level",
        "2",
        "--color",
        "index",
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    let distinct: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    // Many indices at level 2, so many fill colours.
    assert!(distinct.len() > 50, "{} colours", distinct.len());
}

#[test]
fn bad_arguments_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    // Usage errors (exit 2), then a bad input (exit 1).
    let cases: [(&[&str], &str, i32); 4] = [
        (
            &["tiling", "--patch", "99999", "--png", png],
            "not a seed patch",
            2,
        ),
        (
            &["tiling", "--patch", "0", "--level", "32", "--png", png],
            "maximum subdivision level is 31",
            2,
        ),
        (
            &["tiling", "--patch", "0", "--level", "9", "--png", png],
            "too deep to draw",
            2,
        ),
        (
            &[
                "tiling",
                "--patch",
                "0",
                "--png",
                "/nonexistent-dir/sub/x.png",
            ],
            "/nonexistent-dir/sub/x.png does not exist",
            1,
        ),
    ];
    for (args, needle, code) in cases {
        let out = polyomino(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn draws_the_two_production_rules() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rules.png");
    let status = polyomino(&[
        "tiling",
        "--rules",
        "--size",
        "120",
        "--png",
        out.to_str().unwrap(),
    ]);
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    // Two panels of 4×6 cells at 20 px per cell, 3 gaps.
    assert_eq!((img.width(), img.height()), (2 * 80 + 3 * 16, 120 + 2 * 16));
    // Both rules give children of both schemes.
    let has = |rgb: [u8; 3]| img.pixels().any(|p| p.0 == rgb);
    assert!(has([246, 206, 86]) || has([205, 172, 72]));
    assert!(has([110, 165, 225]) || has([92, 138, 188]));
    // --rules and --patch are exclusive; neither is an error.
    assert!(
        !polyomino(&["tiling", "--rules", "--patch", "1", "--png", "x.png"])
            .status
            .success()
    );
    assert!(!polyomino(&["tiling", "--png", "x.png"]).status.success());
}
