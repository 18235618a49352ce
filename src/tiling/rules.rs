//! The two production rules of the 2²-rep P-pentomino, derived at run time
//! by an exhaustive search, not typed in: every exact cover of the doubled P
//! (the canonical P scaled ×2, 20 unit cells) by 4 P-pentominoes in any of
//! their 8 orientations. There are exactly two (the paper's two
//! "subdivision schemes", Figure 9); they are rules 0 and 1, in the
//! lexicographic order of their placement lists.
//!
//! Child order (fixed, the geometric ordinal): children are listed by the
//! raster-first cell they cover (lowest `y`, then lowest `x`) in the
//! parent's canonical frame — the order in which a first-empty-cell exact
//! cover places them.
//!
//! Scheme attribute of the children: child `i` of rule `r` gets scheme
//! `(i + r) mod 2`. This is a choice (the paper's Figure 9 shows colours
//! but no rule for them): every rule has two children of each scheme, so
//! both production rules are used at every level and in every region, and
//! the two rules give opposite attributes to the same ordinal, so the
//! scheme pattern is not a function of the position in the parent alone.
//! The resulting tiling is non-periodic (tested on deep subdivisions).

use super::pentomino::{P_CELLS, oriented_cells};
use super::symmetry::Symmetry;
use glam::IVec2;
use std::sync::OnceLock;

/// One child in a production rule, in the parent's canonical frame measured
/// in child cells (the parent's canonical P occupies `[0,4) × [0,6)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RuleChild {
    /// Orientation of the child relative to the parent's canonical frame.
    pub orientation: Symmetry,
    /// The child's reference point (image of its canonical `(0, 0)`), in
    /// child cells of the parent's canonical frame.
    pub origin: IVec2,
    /// The subdivision scheme (rule index) the child itself uses.
    pub scheme: u8,
}

impl RuleChild {
    /// The 5 cells covered by the child, in child cells of the parent frame.
    pub fn cells(&self) -> [IVec2; 5] {
        oriented_cells(self.orientation).map(|c| c + self.origin)
    }
}

/// A production rule: how one P-pentomino splits into 4 half-size ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rule {
    /// The 4 children in the fixed geometric order (see the module doc).
    pub children: [RuleChild; 4],
}

/// A placement of a P-pentomino in the doubled P: orientation and origin.
pub type Placement = (Symmetry, IVec2);

/// The 20 cells of the doubled P: cell `c` belongs when `c / 2` (floor) is a
/// cell of the canonical P.
pub fn doubled_p_cells() -> Vec<IVec2> {
    let mut cells = Vec::with_capacity(20);
    for y in 0..6 {
        for x in 0..4 {
            let c = IVec2::new(x, y);
            if P_CELLS.contains(&(c / 2)) {
                cells.push(c);
            }
        }
    }
    cells
}

/// Every tiling of the doubled P by 4 P-pentominoes, as placement lists in
/// child order, found by exhaustive exact-cover search (first empty cell in
/// raster order; every orientation; every translation that covers it).
/// Sorted lexicographically.
pub fn enumerate_doubled_p_tilings() -> Vec<[Placement; 4]> {
    let region = doubled_p_cells();
    let inside = |c: IVec2| region.contains(&c);
    let mut covered = vec![false; region.len()];
    let index_of = |c: IVec2| region.iter().position(|&r| r == c);
    let mut found = Vec::new();
    let mut stack: Vec<Placement> = Vec::new();

    fn search(
        region: &[IVec2],
        inside: &dyn Fn(IVec2) -> bool,
        index_of: &dyn Fn(IVec2) -> Option<usize>,
        covered: &mut [bool],
        stack: &mut Vec<Placement>,
        found: &mut Vec<[Placement; 4]>,
    ) {
        // `region` is in raster order, so this is the raster-first empty cell.
        let Some(first) = covered.iter().position(|&c| !c) else {
            found.push([stack[0], stack[1], stack[2], stack[3]]);
            return;
        };
        let target = region[first];
        for orientation in Symmetry::ALL {
            let shape = oriented_cells(orientation);
            // The placed piece must cover `target` with its raster-first cell,
            // since every cell before `target` is already covered.
            let anchor = raster_first(&shape);
            let origin = target - anchor;
            let cells = shape.map(|c| c + origin);
            if cells
                .iter()
                .all(|&c| inside(c) && !covered[index_of(c).unwrap()])
            {
                for c in cells {
                    covered[index_of(c).unwrap()] = true;
                }
                stack.push((orientation, origin));
                search(region, inside, index_of, covered, stack, found);
                stack.pop();
                for c in cells {
                    covered[index_of(c).unwrap()] = false;
                }
            }
        }
    }

    search(
        &region,
        &inside,
        &index_of,
        &mut covered,
        &mut stack,
        &mut found,
    );
    found.sort_by_key(|t| t.map(|(s, o)| (s, o.x, o.y)));
    found
}

/// The raster-first cell (lowest `y`, then lowest `x`) of a cell list.
pub fn raster_first(cells: &[IVec2]) -> IVec2 {
    *cells
        .iter()
        .min_by_key(|c| (c.y, c.x))
        .expect("non-empty cell list")
}

/// The two production rules, derived once from
/// [`enumerate_doubled_p_tilings`]. Rule `r` is used by pieces of scheme `r`.
pub fn rules() -> &'static [Rule; 2] {
    static RULES: OnceLock<[Rule; 2]> = OnceLock::new();
    RULES.get_or_init(|| {
        let tilings = enumerate_doubled_p_tilings();
        assert_eq!(
            tilings.len(),
            2,
            "the doubled P-pentomino must have exactly 2 tilings by 4 P-pentominoes"
        );
        let make = |r: usize| Rule {
            children: std::array::from_fn(|i| RuleChild {
                orientation: tilings[r][i].0,
                origin: tilings[r][i].1,
                scheme: ((i + r) % 2) as u8,
            }),
        };
        [make(0), make(1)]
    })
}

/// One child of a piece in the piece's own frame: [`RuleChild`] with the
/// parent's orientation already applied, so that a subdivision is table
/// reads, additions and one multiplication per coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OrientedChild {
    /// The child's orientation (the parent's composed with the rule's).
    pub orientation: Symmetry,
    /// The child's reference point relative to the parent's, in child cells.
    pub offset: IVec2,
    /// The subdivision scheme the child itself uses.
    pub scheme: u8,
}

/// `oriented_rules()[scheme][orientation]`: the 4 children, in the rule's
/// geometric order, of a piece of that scheme and orientation (from
/// [`rules`]).
pub fn oriented_rules() -> &'static [[[OrientedChild; 4]; 8]; 2] {
    static ORIENTED: OnceLock<[[[OrientedChild; 4]; 8]; 2]> = OnceLock::new();
    ORIENTED.get_or_init(|| {
        let rules = rules();
        std::array::from_fn(|scheme| {
            std::array::from_fn(|o| {
                let parent = Symmetry::from_index(o as u8);
                rules[scheme].children.map(|rc| OrientedChild {
                    orientation: parent.compose(rc.orientation),
                    offset: parent.apply(rc.origin),
                    scheme: rc.scheme,
                })
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubled_p_has_20_cells() {
        assert_eq!(doubled_p_cells().len(), 20);
    }

    #[test]
    fn each_rule_covers_the_doubled_p_exactly_in_raster_order() {
        let region = doubled_p_cells();
        for rule in rules() {
            let mut seen = Vec::new();
            let mut last_first: Option<IVec2> = None;
            for child in &rule.children {
                let cells = child.cells();
                let first = raster_first(&cells);
                if let Some(prev) = last_first {
                    assert!((first.y, first.x) > (prev.y, prev.x));
                }
                last_first = Some(first);
                seen.extend(cells);
            }
            seen.sort_by_key(|c| (c.y, c.x));
            assert_eq!(seen, region);
            let schemes: Vec<u8> = rule.children.iter().map(|c| c.scheme).collect();
            assert_eq!(schemes.iter().filter(|&&s| s == 0).count(), 2);
        }
    }
}
