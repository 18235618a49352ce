//! Wavefront OBJ files with their MTL materials, read through tobj and
//! turned into the renderer's [`Material`]s. Owns what tobj does not: the
//! MTL colour statements it would crash on (`Kd 0.8`, one value for all
//! three channels, which the MTL specification allows, is expanded; an
//! empty or two-value one is an error that names its line), the reading of
//! the illumination model (`illum 0` and `1` have no highlight, so their
//! Ks is dropped), the default diffuse colour of a material without `Kd`,
//! and one warning per material for what the renderer cannot show (texture
//! maps, transparency, ray-traced reflection and refraction models, an
//! exponent past [`MAX_EXPONENT`]).

use crate::render::material::{MAX_EXPONENT, Material};
use glam::Vec3;
use std::cell::RefCell;
use std::path::Path;

/// An OBJ's models and its MTL materials, or why they could not be read.
#[derive(Debug)]
pub struct ObjFile {
    pub models: Vec<tobj::Model>,
    /// The materials of every `mtllib`, in order; `Err` names the library
    /// that failed and why.
    pub materials: Result<Vec<tobj::Material>, String>,
    /// The names its `mtllib` statements give.
    pub libraries: Vec<String>,
}

/// Reads the OBJ at `path` (triangulated, single index), with the MTL
/// libraries it names read relative to its directory.
pub fn load_obj(path: &Path) -> Result<ObjFile, String> {
    let obj = std::fs::read(path).map_err(|e| e.to_string())?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_obj(&obj, |name| {
        let file = dir.join(name);
        read_mtl_file(&file).map_err(|e| format!("{}: {e}", file.display()))
    })
}

/// The largest MTL file read: material libraries are a few kilobytes, and
/// `mtllib /dev/zero` grew to 16.7 GB before it failed.
pub const MAX_MTL_BYTES: u64 = 64 << 20;

/// An MTL file's bytes, if it is a regular file of at most
/// [`MAX_MTL_BYTES`] (a FIFO would block the load, a device never end).
fn read_mtl_file(file: &Path) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(file).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".to_string());
    }
    if meta.len() > MAX_MTL_BYTES {
        return Err(format!(
            "{} bytes, more than an MTL file's limit of {MAX_MTL_BYTES}",
            meta.len()
        ));
    }
    std::fs::read(file).map_err(|e| e.to_string())
}

/// Parses an OBJ held in memory; `read_mtl` gives the bytes of the MTL
/// library a `mtllib` statement names (or why it cannot). The fuzz target
/// drives this with arbitrary bytes: it returns errors, never panics.
pub fn parse_obj(
    obj: &[u8],
    read_mtl: impl Fn(&Path) -> Result<Vec<u8>, String>,
) -> Result<ObjFile, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    if let Ok(text) = std::str::from_utf8(obj) {
        check_face_indices(text)?;
    }
    let libraries = RefCell::new(Vec::new());
    let failure = RefCell::new(None);
    let loader = |name: &Path| {
        let label = name.display().to_string();
        if !label.is_empty() {
            libraries.borrow_mut().push(label.clone());
        }
        let text = read_mtl(name).and_then(|bytes| {
            let text = String::from_utf8(bytes).map_err(|_| format!("{label}: not UTF-8 text"))?;
            normalise_colours(&text).map_err(|e| format!("{label}: {e}"))
        });
        match text {
            Ok(text) => tobj::load_mtl_buf(&mut text.as_bytes()).inspect_err(|e| {
                failure
                    .borrow_mut()
                    .get_or_insert_with(|| format!("{label}: {e}"));
            }),
            Err(reason) => {
                failure.borrow_mut().get_or_insert(reason);
                Err(tobj::LoadError::MaterialParseError)
            }
        }
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut &obj[..], &options, loader).map_err(|e| e.to_string())?;
    let materials = match materials {
        Ok(materials) => Ok(materials),
        Err(e) => Err(failure.into_inner().unwrap_or_else(|| e.to_string())),
    };
    Ok(ObjFile {
        models,
        materials,
        libraries: libraries.into_inner(),
    })
}

/// Refuses a face or line index that names no vertex, texture coordinate
/// or normal: a negative one past the elements before it, a positive one
/// past those in the file (tobj resolves those when the object ends, so a
/// face may come before its vertices), or 0. Past them tobj's index
/// arithmetic overflows (`3 · index`): a panic where overflow is checked,
/// and a wrapped index, which can land inside the arrays, where it is not.
/// (Text tobj cannot parse is left to its own error.)
fn check_face_indices(text: &str) -> Result<(), String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let kind_of = |word: Option<&str>| match word {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut in_file = [0u64; 3];
    for line in text.lines() {
        if let Some(kind) = kind_of(line.split_whitespace().next()) {
            in_file[kind] += 1;
        }
    }
    let mut before = [0u64; 3];
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(kind) = kind_of(first) {
            before[kind] += 1;
            continue;
        }
        if !matches!(first, Some("f" | "l")) {
            continue;
        }
        for word in words {
            for (kind, part) in word.split('/').enumerate().take(3) {
                let Ok(index) = part.parse::<i64>() else {
                    continue;
                };
                let problem = match index {
                    0 => Some("indices start at 1".to_string()),
                    i if i < 0 && i.unsigned_abs() > before[kind] => {
                        Some(format!("{} before it", before[kind]))
                    }
                    i if i > 0 && i.unsigned_abs() > in_file[kind] => {
                        Some(format!("{} in the file", in_file[kind]))
                    }
                    _ => None,
                };
                if let Some(problem) = problem {
                    return Err(format!(
                        "line {}: index {index} refers to no {} ({problem})",
                        number + 1,
                        KINDS[kind]
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The colour statements tobj reads as exactly three numbers.
const COLOUR_KEYS: [&str; 4] = ["Ka", "Kd", "Ks", "Ke"];

/// The MTL text with each one-value colour statement (`Kd 0.8`) written out
/// as three (`Kd 0.8 0.8 0.8`), as the specification reads it. tobj panics
/// on fewer than three values, so an empty or two-value statement, and the
/// spectral and CIE XYZ forms, are refused here with their line number.
fn normalise_colours(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len() + 64);
    for (number, line) in text.lines().enumerate() {
        // A comment is not a value (`Kd 0.8 # grey` is one value).
        let statement = line.split('#').next().unwrap_or_default();
        let mut words = statement.split_whitespace();
        match words.next() {
            Some(key) if COLOUR_KEYS.contains(&key) => {
                let values: Vec<&str> = words.collect();
                match values.as_slice() {
                    [form, ..] if *form == "spectral" || *form == "xyz" => {
                        return Err(format!(
                            "line {}: `{key} {form}` colours are not supported, only RGB",
                            number + 1
                        ));
                    }
                    [v] => {
                        out.push_str(&format!("{key} {v} {v} {v}"));
                    }
                    [_, _, _, ..] => out.push_str(statement),
                    _ => {
                        return Err(format!(
                            "line {}: `{key}` takes 1 or 3 numbers, found {}",
                            number + 1,
                            values.len()
                        ));
                    }
                }
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    Ok(out)
}

/// The diffuse colour of an MTL material without `Kd`: none when it has a
/// highlight or emission of its own (a metal, a lamp), else the grey of
/// [`Material::DEFAULT_GREY`].
fn default_diffuse(m: &tobj::Material) -> Vec3 {
    if m.specular.is_some() || m.emissive.is_some() {
        Vec3::ZERO
    } else {
        Material::DEFAULT_GREY.diffuse
    }
}

/// The renderer's material for an MTL material, and what of it the
/// renderer ignores or changes (empty when it shows it all).
pub fn material(m: &tobj::Material) -> (Material, Vec<String>) {
    let mut notes = Vec::new();
    let kd = m.diffuse.map_or_else(|| default_diffuse(m), Vec3::from);
    let mut ks = m.specular.map_or(Vec3::ZERO, Vec3::from);
    match m.illumination_model {
        // "Color on, ambient off" and "diffuse only": no highlight.
        Some(0 | 1) => ks = Vec3::ZERO,
        None | Some(2) => {}
        Some(model) => notes.push(format!(
            "illum {model} (reflection, refraction or glass) is rendered as illum 2, diffuse plus glossy"
        )),
    }
    let mut ns = m.shininess.unwrap_or(0.0);
    if ns.is_nan() || ns < 0.0 {
        notes.push(format!("Ns {ns} is not an exponent; 0 is used"));
        ns = 0.0;
    } else if ns > MAX_EXPONENT {
        notes.push(format!("Ns {ns} is clamped to {MAX_EXPONENT}"));
        ns = MAX_EXPONENT;
    }
    let transparency = m.dissolve.map(|d| 1.0 - d).or_else(|| {
        m.unknown_param
            .get("Tr")
            .and_then(|t| t.parse::<f32>().ok())
    });
    if transparency.is_some_and(|t| t > 0.0) {
        notes.push("transparency (d, Tr) is ignored: the surface is opaque".to_string());
    }
    let mut maps: Vec<&str> = [
        ("map_Ka", &m.ambient_texture),
        ("map_Kd", &m.diffuse_texture),
        ("map_Ks", &m.specular_texture),
        ("bump", &m.normal_texture),
        ("map_Ns", &m.shininess_texture),
        ("map_d", &m.dissolve_texture),
    ]
    .into_iter()
    .filter(|(_, texture)| texture.is_some())
    .map(|(key, _)| key)
    .collect();
    let mut other: Vec<&str> = m
        .unknown_param
        .keys()
        .map(String::as_str)
        .filter(|key| {
            key.starts_with("map_") || ["disp", "decal", "refl", "norm", "bump"].contains(key)
        })
        .collect();
    other.sort_unstable();
    let is_map = |key: &str| other.contains(&key);
    // The rest of what tobj did not read (`Tr` is read above).
    let mut unread: Vec<&str> = m
        .unknown_param
        .keys()
        .map(String::as_str)
        .filter(|&key| key != "Tr" && !is_map(key))
        .collect();
    unread.sort_unstable();
    maps.extend(other.iter().copied());
    if !maps.is_empty() {
        notes.push(format!(
            "texture maps are ignored ({}): its constant colours are used",
            maps.join(", ")
        ));
    }
    if !unread.is_empty() {
        notes.push(format!(
            "statements the renderer does not read are ignored: {}",
            unread.join(", ")
        ));
    }
    let ke = m.emissive.map_or(Vec3::ZERO, Vec3::from);
    (Material::new(kd, ks, ns, ke), notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(obj: &str, mtl: &str) -> Result<ObjFile, String> {
        let mtl = mtl.as_bytes().to_vec();
        parse_obj(obj.as_bytes(), move |_| Ok(mtl.clone()))
    }

    const QUAD: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl a\nf 1 2 3 4\n";

    fn only_material(mtl: &str) -> tobj::Material {
        let file = parse(QUAD, mtl).expect("the OBJ parses");
        let mut materials = file.materials.expect("the MTL loads");
        assert_eq!(materials.len(), 1);
        materials.remove(0)
    }

    /// The MTL specification's one-value colours (`Kd 0.8` means grey 0.8)
    /// load as three equal channels; tobj alone panicked on them.
    #[test]
    fn a_one_value_colour_is_all_three_channels() {
        let m = only_material("newmtl a\nKd 0.8\nKs 0.1\nKe 2\nKa 0\n");
        assert_eq!(m.diffuse, Some([0.8; 3]));
        assert_eq!(m.specular, Some([0.1; 3]));
        assert_eq!(m.emissive, Some([2.0; 3]));
        assert_eq!(m.ambient, Some([0.0; 3]));
        let m = only_material("newmtl a\r\n  Kd   0.25 0.5 0.75  \r\n");
        assert_eq!(m.diffuse, Some([0.25, 0.5, 0.75]));
    }

    /// A comment after a colour's values is not one of them: `Kd 0.8 #
    /// grey` is grey 0.8 (it was read as three values, `0.8 # grey`, which
    /// tobj refused, and the whole library fell back to the default).
    #[test]
    fn a_comment_after_a_colour_is_not_a_value() {
        let m = only_material("newmtl a\nKd 0.8 # grey\nKs 0.1 0.2 0.3 # three\nKe 2#lamp\n");
        assert_eq!(m.diffuse, Some([0.8; 3]));
        assert_eq!(m.specular, Some([0.1, 0.2, 0.3]));
        assert_eq!(m.emissive, Some([2.0; 3]));
        let file = parse(QUAD, "newmtl a\nKd # none\n").unwrap();
        let err = file.materials.unwrap_err();
        assert!(
            err.starts_with("m.mtl: line 2: `Kd` takes 1 or 3 numbers, found 0"),
            "{err}"
        );
    }

    /// Statements the renderer does not read are noted, so that a
    /// misspelt key (`kd` for `Kd`) does not silently leave the default.
    #[test]
    fn unread_statements_are_noted() {
        let (m, notes) = material(&only_material("newmtl a\nkd 0.8 0.2 0.1\nPm 1\nKs 0.5\n"));
        assert_eq!(m.diffuse, Vec3::ZERO, "no Kd, and a highlight: no diffuse");
        assert_eq!(
            notes,
            ["statements the renderer does not read are ignored: Pm, kd"],
            "{notes:?}"
        );
    }

    /// Colours tobj cannot read are errors that name the library and line.
    #[test]
    fn an_unreadable_colour_names_its_line() {
        for (mtl, expect) in [
            (
                "newmtl a\nKd\n",
                "m.mtl: line 2: `Kd` takes 1 or 3 numbers, found 0",
            ),
            (
                "newmtl a\n\nKs 1 1\n",
                "m.mtl: line 3: `Ks` takes 1 or 3 numbers, found 2",
            ),
            (
                "newmtl a\nKd spectral x.rfl\n",
                "m.mtl: line 2: `Kd spectral` colours",
            ),
            ("newmtl a\nKe xyz 1\n", "m.mtl: line 2: `Ke xyz` colours"),
        ] {
            let file = parse(QUAD, mtl).expect("the OBJ itself parses");
            let err = file.materials.expect_err(mtl);
            assert!(err.starts_with(expect), "{mtl:?}: {err}");
            assert_eq!(file.libraries, ["m.mtl"]);
        }
        let file = parse(QUAD, "newmtl a\nKd x 1 1\n").unwrap();
        assert!(file.materials.unwrap_err().starts_with("m.mtl: "));
    }

    /// A face index must name an element that exists: counting back from
    /// the elements so far, or forward to those in the file. Past them,
    /// tobj's index arithmetic overflowed (a panic where that is checked).
    #[test]
    fn a_face_index_past_its_elements_names_its_line() {
        let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
        for (face, expect) in [
            (
                "f 1/-16666666607 2 3",
                "line 6: index -16666666607 refers to no texture coordinate (1 before it)",
            ),
            (
                "f 1 2 -4",
                "line 6: index -4 refers to no vertex (3 before it)",
            ),
            (
                "f 1//2 2//1 3//1",
                "line 6: index 2 refers to no normal (1 in the file)",
            ),
            (
                "l 1 9223372036854775807",
                "line 6: index 9223372036854775807 refers to no vertex (3 in the file)",
            ),
            (
                "f 1/1/1 2/0/1 3",
                "line 6: index 0 refers to no texture coordinate (indices start at 1)",
            ),
        ] {
            let err = parse_obj(format!("{head}{face}\n").as_bytes(), |_| Err("none".into()))
                .unwrap_err();
            assert_eq!(err, expect, "{face}");
        }
        // In range, backwards and forwards (a face may come before the
        // vertices it names, as tobj reads them), with spaces and CRLF.
        for face in [
            "f -3/-1/-1 -2/1 -1//1",
            "f 1 2 3 4\r\nv 1 1 0",
            "  f   1  2   3  ",
        ] {
            let file = parse_obj(format!("{head}{face}\n").as_bytes(), |_| Err("none".into()));
            assert!(file.is_ok(), "{face}: {:?}", file.err());
        }
    }

    /// An `mtllib` naming a device or a FIFO is refused, not read without
    /// end or waited on.
    #[test]
    fn an_mtl_that_is_not_a_regular_file_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("q.obj");
        std::fs::write(&obj, QUAD.replace("m.mtl", "/dev/zero")).unwrap();
        let err = load_obj(&obj).unwrap().materials.unwrap_err();
        assert_eq!(err, "/dev/zero: not a regular file");
    }

    #[test]
    fn a_missing_library_is_named_with_its_cause() {
        let file = parse_obj(QUAD.as_bytes(), |name| {
            Err(format!("{}: no such file", name.display()))
        })
        .unwrap();
        assert_eq!(file.materials.unwrap_err(), "m.mtl: no such file");
        let file = parse_obj(QUAD.as_bytes(), |_| Ok(vec![0xff, 0xfe])).unwrap();
        assert_eq!(file.materials.unwrap_err(), "m.mtl: not UTF-8 text");
    }

    /// `illum 0` and `1` have no highlight; 2 keeps it; the others are
    /// rendered as 2 with a note.
    #[test]
    fn the_illumination_model_turns_the_highlight_off() {
        let with = |illum: &str| {
            material(&only_material(&format!(
                "newmtl a\nKd 0.5\nKs 0.3\nNs 50\n{illum}\n"
            )))
        };
        for illum in ["illum 0", "illum 1"] {
            let (m, notes) = with(illum);
            assert_eq!(
                (m.specular, m.diffuse),
                (Vec3::ZERO, Vec3::splat(0.5)),
                "{illum}"
            );
            assert!(notes.is_empty(), "{notes:?}");
        }
        for illum in ["illum 2", ""] {
            let (m, notes) = with(illum);
            assert_eq!(m.specular, Vec3::splat(0.3), "{illum}");
            assert!(notes.is_empty(), "{notes:?}");
        }
        let (m, notes) = with("illum 7");
        assert_eq!(m.specular, Vec3::splat(0.3));
        assert_eq!(notes.len(), 1);
        assert!(notes[0].starts_with("illum 7 "), "{notes:?}");
    }

    /// Without `Kd`, a metal (Ks only) or a lamp (Ke only) reflects no
    /// diffuse light; a material with neither is the default grey.
    #[test]
    fn a_material_without_kd_is_diffuse_only_when_it_has_nothing_else() {
        let (metal, _) = material(&only_material("newmtl a\nKs 0.9\nNs 800\n"));
        assert_eq!(metal.diffuse, Vec3::ZERO);
        assert_eq!(metal.specular, Vec3::splat(0.9));
        let (lamp, _) = material(&only_material("newmtl a\nKe 5\n"));
        assert_eq!(
            (lamp.diffuse, lamp.emission),
            (Vec3::ZERO, Vec3::splat(5.0))
        );
        let (bare, notes) = material(&only_material("newmtl a\nNs 10\n"));
        assert_eq!(bare.diffuse, Material::DEFAULT_GREY.diffuse);
        assert!(notes.is_empty());
    }

    /// What the renderer cannot show is noted, each kind once.
    #[test]
    fn ignored_statements_are_noted() {
        let (_, notes) = material(&only_material(
            "newmtl a\nKd 0.5\nmap_Kd wood.png\nbump n.png\nmap_Pr r.png\nd 0.2\nNs 1e6\n",
        ));
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(
            notes.contains(&format!("Ns 1000000 is clamped to {MAX_EXPONENT}")),
            "{notes:?}"
        );
        assert!(
            notes.iter().any(|n| n.starts_with("transparency")),
            "{notes:?}"
        );
        assert!(
            notes.contains(
                &"texture maps are ignored (map_Kd, bump, map_Pr): its constant colours are used"
                    .to_string()
            ),
            "{notes:?}"
        );
        let (m, notes) = material(&only_material("newmtl a\nKs 0.5\nNs inf\n"));
        assert_eq!(m.exponent, MAX_EXPONENT, "{notes:?}");
        assert_eq!(notes, [format!("Ns inf is clamped to {MAX_EXPONENT}")]);
        let (m, notes) = material(&only_material("newmtl a\nKs 0.5\nNs -3\n"));
        assert_eq!(m.exponent, 0.0);
        assert_eq!(notes, ["Ns -3 is not an exponent; 0 is used"]);
        let (_, notes) = material(&only_material("newmtl a\nKd 0.5\nTr 0.5\n"));
        assert_eq!(notes.len(), 1, "{notes:?}");
        let (_, notes) = material(&only_material("newmtl a\nKd 0.5\nd 1\nTr 0\nNs 10000\n"));
        assert!(notes.is_empty(), "{notes:?}");
    }
}
