//! `polyomino tiling`: draws a seed patch at one or more subdivision levels
//! into a PNG, like the paper's Figures 4 and 9 — cells filled by scheme or
//! by structural index, piece boundaries dark, each piece's reference point
//! marked in red. Several levels (`--level 0..=3`) are drawn side by side;
//! `--rules` draws the two production rules instead.

use anyhow::{Context, bail};
use image::{Rgb, RgbImage};
use polyomino::tiling::{MAX_LEVEL, PatchRaster, Pentomino, rules, seed_patches};
use std::path::PathBuf;

/// Deepest level drawn (a level-7 patch is 1280 cells wide).
const MAX_DRAWN_LEVEL: u8 = 7;
/// The most pixels an output may have (768 MB of RGB).
const MAX_PIXELS: u64 = 1 << 28;
/// White space between panels, pixels.
const PANEL_GAP: u32 = 16;

/// How pieces are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Colouring {
    /// By subdivision scheme (yellow: scheme 0, blue: scheme 1); mirrored
    /// pieces a shade darker.
    Scheme,
    /// By structural index (a distinct hue per index).
    Index,
}

/// Arguments of `polyomino tiling`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Seed patch number (0-based).
    #[arg(long, required_unless_present = "rules", value_parser = parse_patch)]
    pub patch: Option<usize>,
    /// Draw the two production rules instead of a patch.
    #[arg(long, conflicts_with_all = ["patch", "level", "color"])]
    pub rules: bool,
    /// Subdivision level, or an inclusive range `A..=B` drawn side by side.
    #[arg(long, default_value = "0", value_parser = parse_levels)]
    pub level: Levels,
    /// Output PNG path.
    #[arg(long, value_parser = super::png_path)]
    pub png: PathBuf,
    /// Colouring of the pieces.
    #[arg(long, value_enum, default_value_t = Colouring::Scheme)]
    pub color: Colouring,
    /// Width of one panel in pixels (rounded down to whole pixels per cell),
    /// 1 to 16384.
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(1..=16_384))]
    pub size: u32,
}

/// An inclusive range of levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Levels {
    /// First level.
    pub first: u8,
    /// Last level (inclusive).
    pub last: u8,
}

fn parse_patch(text: &str) -> Result<usize, String> {
    let count = seed_patches().len();
    match text.trim().parse::<usize>() {
        Ok(k) if k < count => Ok(k),
        _ => Err(format!(
            "`{text}` is not a seed patch: there are {count} seed patches (0..={})",
            count - 1
        )),
    }
}

fn parse_levels(text: &str) -> Result<Levels, String> {
    let parse = |s: &str| match s.trim().parse::<u8>() {
        Ok(l) if l <= MAX_DRAWN_LEVEL => Ok(l),
        Ok(l) if l <= MAX_LEVEL => Err(format!(
            "level {l} is too deep to draw (at most {MAX_DRAWN_LEVEL})"
        )),
        _ => Err(format!(
            "`{s}` is not a level: the maximum subdivision level is {MAX_LEVEL} \
             (and at most {MAX_DRAWN_LEVEL} is drawn)"
        )),
    };
    let (first, last) = match text.split_once("..=") {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let l = parse(text)?;
            (l, l)
        }
    };
    if first > last {
        return Err(format!("empty level range `{text}`"));
    }
    Ok(Levels { first, last })
}

/// Runs `polyomino tiling`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let panel_count = match args.rules {
        true => rules().len() as u64,
        false => u64::from(args.level.last.saturating_sub(args.level.first)) + 1,
    };
    let pixels = panel_count * u64::from(args.size) * u64::from(args.size);
    if pixels > MAX_PIXELS {
        bail!(
            "{panel_count} panel(s) of {0}×{0} would be {pixels} pixels, more than the limit of \
             {MAX_PIXELS}; give a smaller --size or fewer levels",
            args.size
        );
    }
    let panels = if args.rules {
        draw_rules(args.size.max(6))
    } else {
        let Some(k) = args.patch else {
            bail!("give --patch K or --rules");
        };
        draw_patch_levels(&args, k)?
    };
    save_side_by_side(&panels, &args.png)
}

/// The panels of `--patch K --level A..=B`.
fn draw_patch_levels(args: &Args, k: usize) -> anyhow::Result<Vec<RgbImage>> {
    let patches = seed_patches();
    let Some(patch) = patches.get(k) else {
        bail!(
            "--patch {} is out of range: there are {} seed patches (0..={})",
            k,
            patches.len(),
            patches.len() - 1
        );
    };
    // `parse_levels` keeps levels to MAX_DRAWN_LEVEL.
    let deepest_cells = 10u32 << args.level.last;
    if args.size < deepest_cells {
        bail!(
            "--size {} is too small for level {}: it needs at least {deepest_cells} pixels",
            args.size,
            args.level.last
        );
    }

    (args.level.first..=args.level.last)
        .map(|level| {
            let pieces = patch
                .pieces_at(level)
                .with_context(|| format!("subdividing patch {k} to level {level}"))?;
            draw_panel(&pieces, level, args.size, args.color)
        })
        .collect()
}

/// Lays panels out left to right with white gaps and writes the PNG.
fn save_side_by_side(panels: &[RgbImage], path: &std::path::Path) -> anyhow::Result<()> {
    let width =
        panels.iter().map(|p| p.width()).sum::<u32>() + PANEL_GAP * (panels.len() as u32 + 1);
    let height = panels.iter().map(|p| p.height()).max().unwrap_or(0) + 2 * PANEL_GAP;
    let mut image = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let mut x = PANEL_GAP;
    for panel in panels {
        image::imageops::replace(&mut image, panel, i64::from(x), i64::from(PANEL_GAP));
        x += panel.width() + PANEL_GAP;
    }
    super::write_png(path, &image)
}

/// Yellow for scheme 0, blue for scheme 1; mirrored pieces a shade darker.
fn scheme_colour(scheme: u8, mirrored: bool) -> Rgb<u8> {
    let base: [u8; 3] = if scheme == 0 {
        [246, 206, 86]
    } else {
        [110, 165, 225]
    };
    let shade = |c: u8| if mirrored { c - c / 6 } else { c };
    Rgb(base.map(shade))
}

fn fill_colour(piece: &Pentomino, colouring: Colouring) -> Rgb<u8> {
    match colouring {
        Colouring::Scheme => scheme_colour(piece.scheme, piece.is_mirrored()),
        Colouring::Index => {
            // Golden-ratio hue spacing: neighbouring indices get distant hues.
            let hue = (f64::from(piece.structural_index) * 0.618_033_988_75).fract();
            let (s, v) = (0.55, 0.92);
            let h6 = hue * 6.0;
            let f = h6.fract();
            let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
            let (r, g, b) = match h6 as u32 {
                0 => (v, t, p),
                1 => (q, v, p),
                2 => (p, v, t),
                3 => (p, q, v),
                4 => (t, p, v),
                _ => (v, p, q),
            };
            Rgb([r, g, b].map(|c| (c * 255.0).round() as u8))
        }
    }
}

/// One level of the patch: `size / (10·2^level)` pixels per cell, `y` up.
fn draw_panel(
    pieces: &[Pentomino],
    level: u8,
    size: u32,
    colouring: Colouring,
) -> anyhow::Result<RgbImage> {
    let raster = PatchRaster::new(pieces, level).context("rasterising the patch")?;
    let cells = raster.side as i64;
    let fills: Vec<Rgb<u8>> = pieces.iter().map(|p| fill_colour(p, colouring)).collect();
    let refs: Vec<(i64, i64)> = pieces
        .iter()
        .map(|p| (p.origin_cells().x, p.origin_cells().y))
        .collect();
    let owner = |x: i64, y: i64| raster.owner_of(glam::I64Vec2::new(x, y));
    Ok(draw_cells(
        (cells, cells),
        size / cells as u32,
        owner,
        &fills,
        &refs,
    ))
}

/// The two production rules (like the paper's Figure 9, top): the doubled P
/// split into its 4 children, coloured by each child's scheme attribute
/// (rule 0 left, rule 1 right), each child's reference point in red.
fn draw_rules(size: u32) -> Vec<RgbImage> {
    rules()
        .iter()
        .map(|rule| {
            let owner = |x: i64, y: i64| {
                let c = glam::IVec2::new(x as i32, y as i32);
                rule.children
                    .iter()
                    .position(|child| child.cells().contains(&c))
                    .map(|i| i as u32)
            };
            let fills: Vec<Rgb<u8>> = rule
                .children
                .iter()
                .map(|c| scheme_colour(c.scheme, c.orientation.is_reflection()))
                .collect();
            let refs: Vec<(i64, i64)> = rule
                .children
                .iter()
                .map(|c| (i64::from(c.origin.x), i64::from(c.origin.y)))
                .collect();
            draw_cells((4, 6), size / 6, owner, &fills, &refs)
        })
        .collect()
}

/// Draws a cell grid of `cells = (width, height)` at `px` pixels per cell,
/// `y` up: each cell filled with its owner's colour (white where there is
/// no owner), dark lines where the owner changes, red discs at the given
/// reference lattice points. Below 3 pixels a cell the lines and below 4
/// the discs are left out: every cell of a P touches a boundary, so at 1
/// pixel a cell they covered the whole panel.
fn draw_cells(
    cells: (i64, i64),
    px: u32,
    owner: impl Fn(i64, i64) -> Option<u32>,
    fills: &[Rgb<u8>],
    refs: &[(i64, i64)],
) -> RgbImage {
    let (w, h) = (cells.0 as u32 * px, cells.1 as u32 * px);
    let line = if px >= 3 { (px / 10).max(1) } else { 0 };
    let dark = Rgb([30, 30, 40]);
    let mut image = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    for cy in 0..cells.1 {
        for cx in 0..cells.0 {
            let Some(me) = owner(cx, cy) else {
                continue;
            };
            let colour = fills[me as usize];
            // Which sides of the cell are piece boundaries.
            let differs = |dx: i64, dy: i64| owner(cx + dx, cy + dy) != Some(me);
            let (left, right, below, above) =
                (differs(-1, 0), differs(1, 0), differs(0, -1), differs(0, 1));
            let top = (cells.1 - 1 - cy) as u32 * px; // image row of the upper edge
            for dy in 0..px {
                for dx in 0..px {
                    let edge = (left && dx < line)
                        || (right && dx >= px - line)
                        || (above && dy < line)
                        || (below && dy >= px - line);
                    let pixel = if edge { dark } else { colour };
                    image.put_pixel(cx as u32 * px + dx, top + dy, pixel);
                }
            }
        }
    }
    // Reference points: a red disc at each piece's canonical (0, 0).
    let radius = (f64::from(px) / 4.0).max(1.0);
    let r = radius.ceil() as i64;
    for &(ox, oy) in refs.iter().filter(|_| px >= 4) {
        let (ox, oy) = (ox * i64::from(px), (cells.1 - oy) * i64::from(px));
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (ox + dx, oy + dy);
                let inside = (0..i64::from(w)).contains(&x) && (0..i64::from(h)).contains(&y);
                if inside && ((dx * dx + dy * dy) as f64) <= radius * radius {
                    image.put_pixel(x as u32, y as u32, Rgb([215, 30, 40]));
                }
            }
        }
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_ranges_parse() {
        assert_eq!(parse_levels("3"), Ok(Levels { first: 3, last: 3 }));
        assert_eq!(parse_levels("0..=3"), Ok(Levels { first: 0, last: 3 }));
        assert!(parse_levels("3..=1").is_err());
        assert!(parse_levels("x").is_err());
        assert!(parse_levels("300").is_err());
    }
}
