//! Where points are near each other: the minimum periodic image and a
//! uniform grid of cubes (a cell list) that finds every pair within a
//! distance in O(points). Rods live in the fluid's periodic box, so two
//! points at z = 0.1 and z = L − 0.1 are 0.2 apart; every distance the
//! diagnostics, the start-up checks and the passage detector take goes
//! through [`min_image`].

use glam::DVec3;
use rayon::prelude::*;

/// The side of the periodic box distances are taken in, or None in free
/// space (a rod's own geometry, and tests of it).
pub type Period = Option<f64>;

/// The shortest of the differences d + nL (n ∈ ℤ³). For |d| < L/2 on each
/// axis it is d itself, bit for bit (d/L rounds to 0), so a scene whose
/// rods never reach across the box measures exactly what it did before
/// images were taken into account.
#[inline]
pub fn min_image(d: DVec3, period: Period) -> DVec3 {
    match period {
        Some(l) => d - l * (d / l).round(),
        None => d,
    }
}

/// |a − b|² in the minimum image.
#[inline]
pub fn distance_squared(a: DVec3, b: DVec3, period: Period) -> f64 {
    min_image(a - b, period).length_squared()
}

/// Relative margin of a cell's side over the distance it must capture: the
/// cell coordinates (p − origin)/side carry a rounding error of a few ε times
/// |p − origin|/side ≤ [`MAX_CELLS_PER_AXIS`], about 2e-7 cells at most, so
/// two points whose computed distance is at most the target always land in
/// the same or adjacent cells.
const CELL_MARGIN: f64 = 1e-6;

/// Beyond this many cells along an axis (points spread far wider than the
/// distance sought, or non-finite extents) the margin above no longer holds;
/// callers answer with their exhaustive loop instead.
pub const MAX_CELLS_PER_AXIS: f64 = 1e9;

pub fn bounds<'a>(points: impl Iterator<Item = &'a DVec3>) -> (DVec3, DVec3) {
    points.fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// The largest distance two of `points` can be apart, as the searches see
/// it: their spread, and in a periodic box no more than its side.
pub fn extent<'a>(points: impl Iterator<Item = &'a DVec3>, period: Period) -> f64 {
    let (lo, hi) = bounds(points);
    let e = (hi - lo).max_element();
    match period {
        Some(l) => e.min(l),
        None => e,
    }
}

/// Points binned in a uniform grid of cubes: `order` lists point indices
/// grouped by cube, `cells` the occupied cubes (key, start, end) sorted by
/// key, so a cube is found by binary search and the layout, hence every
/// loop over it, is the same on every run. In a periodic box the cubes
/// tile the box (m per axis) and a neighbour of the last cube is the first.
pub struct CellList {
    origin: DVec3,
    side: f64,
    /// Cubes per axis of a periodic box; None in free space.
    wrap: Option<i64>,
    pub cells: Vec<([i64; 3], usize, usize)>,
    order: Vec<usize>,
}

impl CellList {
    /// Cubes of side at least `reach` · (1 + margin), so that pairs at
    /// computed (minimum-image) distance ≤ `reach` are in the same or
    /// adjacent cubes; `None` when that many cubes per axis would break the
    /// rounding argument of [`CELL_MARGIN`].
    pub fn new(x: &[DVec3], reach: f64, period: Period) -> Option<CellList> {
        let side = reach * (1.0 + CELL_MARGIN);
        let (origin, side, wrap) = match period {
            Some(l) => {
                if !(side > 0.0 && l / side <= MAX_CELLS_PER_AXIS && l.is_finite()) {
                    return None;
                }
                let m = ((l / side).floor() as i64).max(1);
                (DVec3::ZERO, l / m as f64, Some(m))
            }
            None => {
                let (lo, hi) = bounds(x.iter());
                let extent = (hi - lo).max_element();
                if !(side > 0.0 && extent / side <= MAX_CELLS_PER_AXIS) {
                    return None;
                }
                (lo, side, None)
            }
        };
        let mut grid = CellList {
            origin,
            side,
            wrap,
            cells: Vec::new(),
            order: Vec::new(),
        };
        let mut keyed: Vec<([i64; 3], usize)> = x
            .par_iter()
            .enumerate()
            .map(|(i, &p)| (grid.key(p), i))
            .collect();
        // Keys with their index are distinct: the unstable sort is deterministic.
        keyed.par_sort_unstable();
        grid.order = keyed.iter().map(|&(_, i)| i).collect();
        let mut start = 0;
        for k in 1..=keyed.len() {
            if k == keyed.len() || keyed[k].0 != keyed[start].0 {
                grid.cells.push((keyed[start].0, start, k));
                start = k;
            }
        }
        Some(grid)
    }

    /// Whether every cube neighbours every other (a periodic box two cubes
    /// or fewer across): a search in the neighbourhoods then saw all pairs.
    pub fn covers_all(&self) -> bool {
        self.wrap.is_some_and(|m| m <= 2)
    }

    /// The cube of `p`; cubes beyond the grid's points just hold nothing.
    pub fn key(&self, p: DVec3) -> [i64; 3] {
        let c = ((p - self.origin) / self.side).floor();
        // Saturating casts: a far query point gets a far (empty) key.
        let k = [c.x as i64, c.y as i64, c.z as i64];
        match self.wrap {
            Some(m) => k.map(|v| v.rem_euclid(m)),
            None => k,
        }
    }

    pub fn members(&self, cell: usize) -> &[usize] {
        let (_, a, b) = self.cells[cell];
        &self.order[a..b]
    }

    /// Indices into `cells` of the occupied cubes among the 27 around `key`,
    /// each once (in a box one or two cubes across, several offsets name
    /// the same cube), in ascending order.
    pub fn neighbours(&self, key: [i64; 3]) -> impl Iterator<Item = usize> + '_ {
        // A fixed array, not a Vec: the passage check asks once per cell
        // every step.
        let mut found = [0usize; 27];
        let mut n = 0;
        for dz in -1..=1i64 {
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let mut k = [
                        key[0].saturating_add(dx),
                        key[1].saturating_add(dy),
                        key[2].saturating_add(dz),
                    ];
                    if let Some(m) = self.wrap {
                        k = k.map(|v| v.rem_euclid(m));
                    }
                    if let Ok(i) = self.cells.binary_search_by(|c| c.0.cmp(&k)) {
                        found[n] = i;
                        n += 1;
                    }
                }
            }
        }
        if self.wrap.is_some() {
            found[..n].sort_unstable();
            let mut kept = 0;
            for j in 0..n {
                if kept == 0 || found[j] != found[kept - 1] {
                    found[kept] = found[j];
                    kept += 1;
                }
            }
            n = kept;
        }
        found.into_iter().take(n)
    }
}
