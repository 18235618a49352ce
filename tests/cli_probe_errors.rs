//! Drives the `polyomino` binary with broken probe files (garbage,
//! truncations, headers that claim huge or inconsistent sizes) and checks
//! the error contract of issue 8: exit code 1, never a panic, and a one-line
//! message naming the file and the cause. The other bad inputs are in
//! `cli_errors.rs` and `cli_render_errors.rs`.

mod cli;

use cli::*;

#[test]
fn sample_garbage_and_truncated_probes_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_small_exr(&d.join("good.exr"));
    let exr_bytes = std::fs::read(d.join("good.exr")).unwrap();
    let hdr_bytes = std::fs::read(committed_probe("courtyard-512.hdr")).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("garbage.exr", b"\x76\x2f\x31\x01 then garbage".to_vec()),
        ("garbage.hdr", b"#?RADIANCE\nthen garbage\n".to_vec()),
        (
            "noise.exr",
            (0..4096u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 24) as u8)
                .collect(),
        ),
        (
            "header-only.exr",
            exr_bytes[..exr_bytes.len().min(200)].to_vec(),
        ),
        (
            "truncated.exr",
            exr_bytes[..exr_bytes.len() * 2 / 3].to_vec(),
        ),
        ("truncated.hdr", hdr_bytes[..hdr_bytes.len() / 2].to_vec()),
        (
            "header-only.hdr",
            hdr_bytes[..hdr_bytes.len().min(80)].to_vec(),
        ),
        ("zero.exr", Vec::new()),
        ("zero.hdr", Vec::new()),
    ];
    for (name, bytes) in &cases {
        write(d, name, bytes);
        let out = polyomino(d, &["sample", name, "-n", "16"]);
        assert_bad_input(&out, &[name]);
    }
    // A Radiance file cut short says so (it said "failed to fill whole
    // buffer").
    let out = polyomino(d, &["sample", "truncated.hdr", "-n", "16"]);
    assert_bad_input(&out, &["truncated.hdr", "truncated"]);
    // Control: the untruncated file is accepted.
    let out = polyomino(d, &["sample", "good.exr", "-n", "16"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
}

#[test]
fn hdr_header_claiming_a_huge_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 50000 +X 100000\n".to_vec();
    bytes.extend_from_slice(&[2, 2, 0, 1, 255, 255]);
    write(dir.path(), "huge.hdr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "huge.hdr", "-n", "4"]);
    assert_bad_input(&out, &["huge.hdr"]);
}

/// A corrupted (or hostile) EXR header that claims 100000×50000 pixels makes
/// the exr crate allocate all channels up front (10 GB): under a 2 GiB limit
/// the process aborts (SIGABRT, "memory allocation of 10000000000 bytes
/// failed"); without one it grows until killed. The loader should read the
/// header first and refuse sizes beyond a pixel budget.
#[test]
fn exr_header_claiming_a_huge_image_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("small.exr"));
    let mut bytes = std::fs::read(dir.path().join("small.exr")).unwrap();
    patch_exr_size(&mut bytes, 100_000, 50_000);
    write(dir.path(), "huge.exr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "huge.exr", "-n", "4"]);
    assert_bad_input(&out, &["huge.exr"]);
}

#[test]
fn exr_header_with_inconsistent_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_small_exr(&dir.path().join("small.exr"));
    let mut bytes = std::fs::read(dir.path().join("small.exr")).unwrap();
    patch_exr_size(&mut bytes, 1, 1);
    write(dir.path(), "shrunk.exr", &bytes);
    let out = polyomino_limited(dir.path(), &["sample", "shrunk.exr", "-n", "4"]);
    assert_bad_input(&out, &["shrunk.exr"]);
}

/// Radiance files that begin `#?RGBE` instead of `#?RADIANCE` (written by
/// some tools, and read by stb_image and others) load as the same image; a
/// `#?` line that is neither is refused with a message naming it.
#[test]
fn an_rgbe_signature_reads_like_radiance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let radiance = std::fs::read(committed_probe("courtyard-512.hdr")).unwrap();
    let body = &radiance[radiance.iter().position(|&b| b == b'\n').unwrap()..];
    let rgbe: Vec<u8> = b"#?RGBE".iter().chain(body).copied().collect();
    write(d, "a.hdr", &radiance);
    write(d, "b.hdr", &rgbe);
    let csv = |name: &str| {
        let out = polyomino(d, &["sample", name, "-n", "64", "--csv", "s.csv"]);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", stderr_of(&out));
        std::fs::read(d.join("s.csv")).unwrap()
    };
    assert_eq!(csv("a.hdr"), csv("b.hdr"));
    // A signature line with a carriage return or more after it is read as
    // before (the image crate reads the signature and skips its line).
    let crlf: Vec<u8> = b"#?RADIANCE\r".iter().chain(body).copied().collect();
    write(d, "crlf.hdr", &crlf);
    assert_eq!(csv("a.hdr"), csv("crlf.hdr"));
    // A `#?RGBE` header past the pixel limit is refused as such, before
    // the file is read.
    write(
        d,
        "huge.hdr",
        b"#?RGBE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 200000\n\x80",
    );
    let out = polyomino(d, &["sample", "huge.hdr", "-n", "4"]);
    assert_bad_input(&out, &["huge.hdr", "200000×100000", "limit"]);
    let other: Vec<u8> = b"#?PFM".iter().chain(body).copied().collect();
    write(d, "c.hdr", &other);
    let out = polyomino(d, &["sample", "c.hdr", "-n", "4"]);
    assert_bad_input(&out, &["c.hdr", "#?PFM"]);
}

/// Every prefix of a valid EXR and HDR is refused with a message, never a
/// panic or an abort.
#[test]
fn every_truncation_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_small_exr(&d.join("good.exr"));
    let exr_bytes = std::fs::read(d.join("good.exr")).unwrap();
    let hdr_bytes = std::fs::read(committed_probe("courtyard-512.hdr")).unwrap();
    for (name, bytes) in [("cut.exr", &exr_bytes), ("cut.hdr", &hdr_bytes)] {
        for k in 1..24 {
            let len = bytes.len() * k / 24;
            write(d, name, &bytes[..len]);
            let out = polyomino_limited(d, &["sample", name, "-n", "4"]);
            let err = stderr_of(&out);
            assert_eq!(out.status.code(), Some(1), "{name} cut at {len}: {err}");
            assert!(err.contains(name), "{name} cut at {len}: {err}");
        }
    }
}

/// An EXR whose compression exr cannot decode (HTJ2K) is a bad input whose
/// message names the file and the compression.
#[test]
fn sample_an_htj2k_probe_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_exr_claiming_compression(&d.join("htj2k.exr"), 10);
    let out = polyomino(d, &["sample", "htj2k.exr", "-n", "4"]);
    assert_bad_input(&out, &["htj2k.exr", "j2k"]);
}

/// A probe path that is not a regular file (a pipe, a device, a
/// directory) is refused as such: the loader reads a file's first bytes
/// and opens it again, so a valid probe piped through `/dev/stdin` was
/// reported as a corrupt file (session 38's CLI review).
#[test]
fn a_probe_that_is_not_a_regular_file_is_refused_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let out = polyomino(dir.path(), &["sample", "/dev/zero", "-n", "4"]);
    assert_bad_input(&out, &["/dev/zero", "not a regular file"]);
    let out = polyomino(dir.path(), &["sample", ".", "-n", "4"]);
    assert_bad_input(&out, &["not a regular file"]);
}
