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
    let cases: [(&[&str], &str); 4] = [
        (
            &["tiling", "--patch", "99999", "--png", png],
            "not a seed patch",
        ),
        (
            &["tiling", "--patch", "0", "--level", "32", "--png", png],
            "maximum subdivision level is 31",
        ),
        (
            &["tiling", "--patch", "0", "--level", "9", "--png", png],
            "too deep to draw",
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
        ),
    ];
    for (args, needle) in cases {
        let out = polyomino(args);
        assert!(!out.status.success(), "{args:?} succeeded");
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
