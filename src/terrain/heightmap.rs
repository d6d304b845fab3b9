//! The elevation grid every simulator queries: bilinear height, normal and slope.

/// A regular grid of heights. Cell (i, j) sits at `origin + (i, j) * resolution`; heights are
/// stored row-major with j (y) as the row, so row 0 is the southern edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Heightmap {
    pub nx: usize,
    pub ny: usize,
    /// World position of sample (0, 0), m.
    pub origin: (f64, f64),
    /// Sample spacing, m.
    pub resolution: f64,
    /// f32 keeps a 20 m x 20 m map at 5 cm inside the L2 cache for the simulator's hot loop.
    pub heights: Vec<f32>,
    /// 1 / resolution: queries multiply instead of divide (they run for every wheel, every step).
    inv_resolution: f64,
}

impl Heightmap {
    pub fn flat(nx: usize, ny: usize, origin: (f64, f64), resolution: f64) -> Heightmap {
        Heightmap::new(nx, ny, origin, resolution, vec![0.0; nx * ny])
    }

    /// A grid of `heights` (row-major, row 0 = southern edge); `heights.len()` must be `nx * ny`.
    pub fn new(nx: usize, ny: usize, origin: (f64, f64), resolution: f64, heights: Vec<f32>) -> Heightmap {
        assert_eq!(heights.len(), nx * ny, "heightmap size");
        Heightmap {
            nx,
            ny,
            origin,
            resolution,
            heights,
            inv_resolution: 1.0 / resolution,
        }
    }

    /// Extent (min_x, min_y, max_x, max_y) covered by samples.
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        let (w, d) = (
            (self.nx - 1) as f64 * self.resolution,
            (self.ny - 1) as f64 * self.resolution,
        );
        (self.origin.0, self.origin.1, self.origin.0 + w, self.origin.1 + d)
    }

    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (a, b, c, d) = self.bounds();
        x >= a && x <= c && y >= b && y <= d
    }

    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.heights[j * self.nx + i] as f64
    }

    pub fn set(&mut self, i: usize, j: usize, h: f64) {
        self.heights[j * self.nx + i] = h as f32;
    }

    /// World position of sample (i, j).
    pub fn position(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.origin.0 + i as f64 * self.resolution,
            self.origin.1 + j as f64 * self.resolution,
        )
    }

    /// The grid as the simulator's lane loops read it (see [`Grid`]).
    #[inline]
    pub fn grid(&self) -> Grid<'_> {
        assert!(
            self.nx >= 2
                && self.ny >= 2
                && self.heights.len() == self.nx * self.ny
                && self.heights.len() <= i32::MAX as usize,
            "heightmap of {} x {} samples holding {}",
            self.nx,
            self.ny,
            self.heights.len()
        );
        Grid {
            heights: &self.heights,
            nx: self.nx as i32,
            origin: self.origin,
            inv_resolution: self.inv_resolution,
            max: ((self.nx - 1) as f64, (self.ny - 1) as f64),
            last_cell: (self.nx as i32 - 2, self.ny as i32 - 2),
        }
    }

    /// Bilinear height at (x, y).
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.grid().height(x, y)
    }

    /// Bilinear height and its gradient (dh/dx, dh/dy) at (x, y), in one lookup.
    #[inline]
    pub fn height_and_gradient(&self, x: f64, y: f64) -> (f64, f64, f64) {
        self.grid().height_and_gradient(x, y)
    }

    /// Upward unit surface normal at (x, y).
    #[inline]
    pub fn normal(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (_, gx, gy) = self.height_and_gradient(x, y);
        let inv = 1.0 / (gx * gx + gy * gy + 1.0).sqrt();
        (-gx * inv, -gy * inv, inv)
    }

    /// Slope angle at (x, y), radians from horizontal.
    pub fn slope(&self, x: f64, y: f64) -> f64 {
        let (_, gx, gy) = self.height_and_gradient(x, y);
        (gx * gx + gy * gy).sqrt().atan()
    }

    /// Smallest and largest height.
    pub fn height_range(&self) -> (f64, f64) {
        self.heights
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
                (lo.min(h as f64), hi.max(h as f64))
            })
    }
}

/// A [`Heightmap`] checked once for shape, then read without bounds checks: a lane loop that
/// looks up a wheel of every body vectorises only when its reads cannot branch to a panic (the
/// four samples of each lane become gathers). The cell of any query, NaN and infinities
/// included, is clamped into the grid, so every read is in bounds by construction.
#[derive(Clone, Copy)]
pub struct Grid<'a> {
    heights: &'a [f32],
    nx: i32,
    origin: (f64, f64),
    inv_resolution: f64,
    /// The largest sample index along x and y, as floats.
    max: (f64, f64),
    /// The last cell's lower-left sample index along x and y.
    last_cell: (i32, i32),
}

impl Grid<'_> {
    /// The four samples around (x, y) and the fractional offsets inside their cell (outside the
    /// map the terrain continues flat at the edge height; leaving the map is detected elsewhere).
    #[inline(always)]
    fn corners(&self, x: f64, y: f64) -> ([f64; 4], f64, f64) {
        let fx = ((x - self.origin.0) * self.inv_resolution).clamp(0.0, self.max.0);
        let fy = ((y - self.origin.1) * self.inv_resolution).clamp(0.0, self.max.1);
        let i = self.cell(fx).min(self.last_cell.0);
        let j = self.cell(fy).min(self.last_cell.1);
        let base = (j * self.nx + i) as usize;
        let nx = self.nx as usize;
        // SAFETY: `Heightmap::grid` checked nx, ny >= 2 and len = nx * ny; 0 <= i <= nx - 2 and
        // 0 <= j <= ny - 2, so base + nx + 1 <= (ny - 2) nx + (nx - 2) + nx + 1 = len - 1.
        let at = |k: usize| unsafe { *self.heights.get_unchecked(k) } as f64;
        (
            [at(base), at(base + 1), at(base + nx), at(base + nx + 1)],
            fx - i as f64,
            fy - j as f64,
        )
    }

    /// The sample index at or below `f`, a float index clamped into the grid (`[0, max]`
    /// along its axis) or NaN, which takes index 0, as `f as i32` gives both. Not `f as i32`:
    /// its saturation makes LLVM convert lane by lane, six instructions a lane, where this is
    /// one vector conversion (docs/BENCHMARKS.md, "Fewer loops").
    #[inline(always)]
    fn cell(&self, f: f64) -> i32 {
        let f = if f.is_nan() { 0.0 } else { f };
        debug_assert!((0.0..=self.max.0.max(self.max.1)).contains(&f), "unclamped index {f}");
        // SAFETY: the callers clamp `f` into [0, max] along its axis, and NaN became 0 above;
        // `Heightmap::grid` checked that the samples number at most i32::MAX, so max < i32::MAX
        // and the truncation is exact and in range.
        unsafe { f.to_int_unchecked::<i32>() }
    }

    /// Bilinear height at (x, y).
    #[inline(always)]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let ([h00, h10, h01, h11], tx, ty) = self.corners(x, y);
        let h0 = h00 + (h10 - h00) * tx;
        let h1 = h01 + (h11 - h01) * tx;
        h0 + (h1 - h0) * ty
    }

    /// Bilinear height and its gradient (dh/dx, dh/dy) at (x, y), in one lookup.
    #[inline(always)]
    pub fn height_and_gradient(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let ([h00, h10, h01, h11], tx, ty) = self.corners(x, y);
        let h0 = h00 + (h10 - h00) * tx;
        let h1 = h01 + (h11 - h01) * tx;
        let h = h0 + (h1 - h0) * ty;
        let dx = ((h10 - h00) * (1.0 - ty) + (h11 - h01) * ty) * self.inv_resolution;
        let dy = (h1 - h0) * self.inv_resolution;
        (h, dx, dy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(a: f64, b: f64) -> Heightmap {
        let mut m = Heightmap::flat(11, 11, (-1.0, 2.0), 0.5);
        for j in 0..11 {
            for i in 0..11 {
                let (x, y) = m.position(i, j);
                m.set(i, j, a * x + b * y);
            }
        }
        m
    }

    #[test]
    fn bilinear_is_exact_on_planes() {
        let m = plane(0.25, -0.5);
        for &(x, y) in &[(0.3, 3.1), (-1.0, 2.0), (4.0, 7.0), (1.77, 5.5)] {
            assert!((m.height(x, y) - (0.25 * x - 0.5 * y)).abs() < 1e-6);
        }
        let (nx, ny, nz) = m.normal(1.0, 4.0);
        let len = (0.25f64 * 0.25 + 0.25 + 1.0).sqrt();
        assert!((nx + 0.25 / len).abs() < 1e-6 && (ny - 0.5 / len).abs() < 1e-6 && (nz - 1.0 / len).abs() < 1e-6);
        assert!((m.slope(1.0, 4.0) - (0.25f64 * 0.25 + 0.25).sqrt().atan()).abs() < 1e-6);
    }

    /// `Grid` reads without bounds checks because every query's cell is clamped into the grid:
    /// infinities land on the edge, NaN on the first cell (and stays NaN).
    #[test]
    fn any_query_reads_inside_the_grid() {
        let mut m = Heightmap::flat(3, 2, (0.0, 0.0), 1.0);
        m.set(2, 1, 4.0);
        assert_eq!(m.height(f64::INFINITY, f64::INFINITY), 4.0);
        assert_eq!(m.height(f64::NEG_INFINITY, 1e300), 0.0);
        assert_eq!(m.height(1e18, -1e18), 0.0);
        assert!(m.height(f64::NAN, 0.5).is_nan());
        let (h, dx, dy) = m.height_and_gradient(f64::INFINITY, 0.5);
        // The edge cell's slope continues: its samples 0, 0 (y = 0) and 0, 4 (y = 1).
        assert_eq!((h, dx, dy), (2.0, 2.0, 4.0));
    }

    /// The vector-friendly conversion is `as i32` for every index a query clamps into the grid.
    #[test]
    fn a_cell_index_converts_as_as_i32_does() {
        let m = Heightmap::flat(4001, 3, (0.0, 0.0), 1.0);
        let g = m.grid();
        let mut all = vec![0.0, -0.0, 0.5, 0.999_999_999, 1.0, 7.25, 3999.999, 4000.0];
        all.extend((0..10_000).map(|k| k as f64 * 0.37));
        for f in all {
            assert_eq!(g.cell(f), f as i32, "{f}");
        }
        assert_eq!(g.cell(f64::NAN), 0);
    }

    #[test]
    fn bilinear_interpolates_a_bump() {
        let mut m = Heightmap::flat(3, 3, (0.0, 0.0), 1.0);
        m.set(1, 1, 1.0);
        assert_eq!(m.height(1.0, 1.0), 1.0);
        assert_eq!(m.height(0.5, 1.0), 0.5);
        assert_eq!(m.height(0.5, 0.5), 0.25);
        // Outside the grid the edge value continues.
        assert_eq!(m.height(-5.0, 1.0), 0.0);
        assert_eq!(m.bounds(), (0.0, 0.0, 2.0, 2.0));
    }
}
