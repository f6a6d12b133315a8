use crate::scene::CanvasConfig;
use nalgebra::{Vector2, Vector3};

/// A grid of cells on the table: 1 where there is ink.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    config: CanvasConfig,
    nx: usize,
    ny: usize,
    cells: Vec<u8>,
    /// Inked cells per block of BLOCK×BLOCK cells, so that erasing skips blank blocks.
    blocks: Vec<u32>,
    bx: usize,
    last_pen: Option<Vector2<f64>>,
    /// The pad of the previous erase, when it pressed hard enough (its cells are blank).
    last_pad: Option<Pad>,
    ever_inked: usize,
}

/// Block side in cells (16 × 4 blocks measured no faster on task 3's erasing).
const BLOCK: usize = 16;

/// An eraser's pad on the table: centre, its two axes and half sizes (m), and each axis's
/// slab in the form a row's span needs (`slabs`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pad {
    c: Vector2<f64>,
    ax: Vector2<f64>,
    ay: Vector2<f64>,
    half: [f64; 2],
    /// Per axis a: on the line y (from the centre) the slab |d·a| ≤ half is
    /// x ∈ −y·k ± h with k = a_y/a_x, h = half/|a_x|; or, when a_x is ~0, every x or none.
    slabs: [Slab; 2],
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Slab {
    Across { k: f64, h: f64 },
    Along { a_y: f64, half: f64 },
}

impl Pad {
    fn new(centre: &Vector3<f64>, axis_x: &Vector3<f64>, length_m: f64, width_m: f64) -> Self {
        let ax = Vector2::new(axis_x.x, axis_x.y);
        let ax = if ax.norm() > 1e-9 {
            ax.normalize()
        } else {
            Vector2::x()
        };
        Self::with(
            Vector2::new(centre.x, centre.y),
            ax,
            [0.5 * length_m, 0.5 * width_m],
        )
    }

    fn with(c: Vector2<f64>, ax: Vector2<f64>, half: [f64; 2]) -> Self {
        let ay = Vector2::new(-ax.y, ax.x);
        let slab = |a: Vector2<f64>, half: f64| {
            if a.x.abs() > 1e-12 {
                Slab::Across {
                    k: a.y / a.x,
                    h: half / a.x.abs(),
                }
            } else {
                Slab::Along { a_y: a.y, half }
            }
        };
        Self {
            c,
            ax,
            ay,
            half,
            slabs: [slab(ax, half[0]), slab(ay, half[1])],
        }
    }

    /// The same pad, `by` smaller on every side.
    fn shrunk(self, by: f64) -> Self {
        Self::with(self.c, self.ax, [self.half[0] - by, self.half[1] - by])
    }

    fn contains(&self, p: &Vector2<f64>) -> bool {
        let d = p - self.c;
        d.dot(&self.ax).abs() <= self.half[0] && d.dot(&self.ay).abs() <= self.half[1]
    }

    /// The world x-interval of the pad on the line of world ordinate y (both slabs), if it
    /// meets the line. Within rounding: callers widen it or shrink the pad.
    fn span(&self, y: f64) -> Option<(f64, f64)> {
        let y = y - self.c.y;
        let (mut x_lo, mut x_hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for slab in &self.slabs {
            match *slab {
                Slab::Across { k, h } => {
                    let m = -y * k;
                    x_lo = x_lo.max(m - h);
                    x_hi = x_hi.min(m + h);
                }
                Slab::Along { a_y, half } => {
                    if (y * a_y).abs() > half {
                        return None;
                    }
                }
            }
        }
        (x_lo <= x_hi).then_some((self.c.x + x_lo, self.c.x + x_hi))
    }
}

/// ⌊x⌋ by truncation, corrected below zero: `f64::floor` for |x| < 2⁶³ (cell indices), without
/// the libm call it is on baseline x86-64.
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

impl Canvas {
    /// A blank canvas (the configuration is validated first).
    pub fn new(config: CanvasConfig) -> eda::Result<Self> {
        config.validate()?;
        let nx = (config.size_m[0] / config.resolution_m).ceil().max(1.0) as usize;
        let ny = (config.size_m[1] / config.resolution_m).ceil().max(1.0) as usize;
        let bx = nx.div_ceil(BLOCK);
        let by = ny.div_ceil(BLOCK);
        Ok(Self {
            config,
            nx,
            ny,
            cells: vec![0; nx * ny],
            blocks: vec![0; bx * by],
            bx,
            last_pen: None,
            last_pad: None,
            ever_inked: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CanvasConfig {
        &self.config
    }

    fn cell(&self, p: &Vector2<f64>) -> (isize, isize) {
        let r = self.config.resolution_m;
        (
            floor((p.x - self.config.origin_m[0]) / r) as isize,
            floor((p.y - self.config.origin_m[1]) / r) as isize,
        )
    }

    fn centre(&self, i: usize, j: usize) -> Vector2<f64> {
        let r = self.config.resolution_m;
        Vector2::new(
            self.config.origin_m[0] + (i as f64 + 0.5) * r,
            self.config.origin_m[1] + (j as f64 + 0.5) * r,
        )
    }

    fn stamp(&mut self, c: &Vector2<f64>) {
        let rad = self.config.pen_radius_m;
        let k = (rad / self.config.resolution_m).ceil() as isize + 1;
        let (ci, cj) = self.cell(c);
        for i in ci - k..=ci + k {
            for j in cj - k..=cj + k {
                if i < 0 || j < 0 || i as usize >= self.nx || j as usize >= self.ny {
                    continue;
                }
                let (iu, ju) = (i as usize, j as usize);
                if (self.centre(iu, ju) - c).norm() <= rad {
                    let cell = &mut self.cells[ju * self.nx + iu];
                    if *cell == 0 {
                        *cell = 1;
                        self.ever_inked += 1;
                        self.blocks[(ju / BLOCK) * self.bx + iu / BLOCK] += 1;
                    }
                }
            }
        }
    }

    /// The pen at world `tip` pressing with normal force `force_n`: ink along the segment from
    /// its previous inking position.
    pub fn pen(&mut self, tip: &Vector3<f64>, force_n: f64) {
        let p = Vector2::new(tip.x, tip.y);
        self.last_pad = None;
        if force_n < self.config.threshold_n {
            self.last_pen = None;
            return;
        }
        // the segment's first point was stamped as the previous segment's last
        let (from, first) = match self.last_pen {
            Some(from) => (from, 1),
            None => (p, 0),
        };
        let steps = ((p - from).norm() / (0.5 * self.config.resolution_m))
            .ceil()
            .max(1.0) as usize;
        for s in first..=steps {
            let c = from + (p - from) * (s as f64 / steps as f64);
            self.stamp(&c);
        }
        self.last_pen = Some(p);
    }

    /// The eraser pad (centre `centre`, its length axis `axis_x` in the table plane, size
    /// length × width) pressing with total normal force `force_n`: removes the ink under it.
    ///
    /// Only cells that were not under the pad at the previous call need a look: those were
    /// erased then, and no ink comes between two calls (a pen clears the memory).
    pub fn erase(
        &mut self,
        centre: &Vector3<f64>,
        axis_x: &Vector3<f64>,
        length_m: f64,
        width_m: f64,
        force_n: f64,
    ) {
        if force_n < self.config.threshold_n {
            self.last_pad = None;
            return;
        }
        let pad = Pad::new(centre, axis_x, length_m, width_m);
        // the previous pad a nanometre smaller: its cells were erased whatever the rounding
        let before = self.last_pad.replace(pad).map(|p| p.shrunk(1e-9));
        // the pad's box: the rectangle's extent along x and y, a cell wider on every side (no
        // point of the pad lies outside it, rounding included)
        let (h, r) = (pad.half, self.config.resolution_m);
        let reach = Vector2::new(
            pad.ax.x.abs() * h[0] + pad.ay.x.abs() * h[1] + r,
            pad.ax.y.abs() * h[0] + pad.ay.y.abs() * h[1] + r,
        );
        let lo = self.cell(&(pad.c - reach));
        let hi = self.cell(&(pad.c + reach));
        let (i0, i1) = (lo.0.max(0), hi.0.min(self.nx as isize - 1));
        let (j0, j1) = (lo.1.max(0), hi.1.min(self.ny as isize - 1));
        // a pad wholly off the canvas, on any side
        if i0 > i1 || j0 > j1 {
            return;
        }
        let (i0, i1, j0, j1) = (i0 as usize, i1 as usize, j0 as usize, j1 as usize);
        let ox = self.config.origin_m[0];
        // cells per metre: the spans below are widened by a cell and the previous pad shrunk
        // by 1e-9 m, margins that rounding a product instead of a quotient does not reach
        let per_m = 1.0 / r;
        // by rows of blocks that hold ink under the pad's box, then row by row: the pad's
        // cells on the row (its span on the row's centre line widened by a cell; the exact
        // test decides each cell) less those under the previous pad
        let (b0, b1) = (i0 / BLOCK, i1 / BLOCK);
        for bj in j0 / BLOCK..=j1 / BLOCK {
            let row = bj * self.bx;
            if self.blocks[row + b0..=row + b1].iter().all(|b| *b == 0) {
                continue;
            }
            for j in (bj * BLOCK).max(j0)..=((bj + 1) * BLOCK - 1).min(j1) {
                let y = self.config.origin_m[1] + (j as f64 + 0.5) * r;
                let Some((x_lo, x_hi)) = pad.span(y) else {
                    continue;
                };
                let lo = (floor((x_lo - ox) * per_m) - 1.0).max(i0 as f64);
                let hi = (floor((x_hi - ox) * per_m) + 1.0).min(i1 as f64);
                if lo > hi {
                    continue;
                }
                let (lo, hi) = (lo as usize, hi as usize);
                // the cells whose centres lie in the previous pad's span
                let done = before.and_then(|p| p.span(y)).map(|(a, b)| {
                    let first = (-floor(0.5 - (a - ox) * per_m)).max(0.0) as usize;
                    let last = floor((b - ox) * per_m - 0.5);
                    (first, last)
                });
                match done {
                    Some((first, last)) if last >= first as f64 => {
                        let last = last as usize;
                        if first > lo {
                            self.erase_cells(&pad, j, lo, hi.min(first - 1));
                        }
                        if last < hi {
                            self.erase_cells(&pad, j, lo.max(last + 1), hi);
                        }
                    }
                    _ => self.erase_cells(&pad, j, lo, hi),
                }
            }
        }
    }

    /// Erase the cells of row j from i = lo to hi (inclusive) under `pad`, skipping blank
    /// blocks.
    fn erase_cells(&mut self, pad: &Pad, j: usize, lo: usize, hi: usize) {
        let row = (j / BLOCK) * self.bx;
        for bi in lo / BLOCK..=hi / BLOCK {
            if self.blocks[row + bi] == 0 {
                continue;
            }
            for i in (bi * BLOCK).max(lo)..=((bi + 1) * BLOCK - 1).min(hi) {
                let k = j * self.nx + i;
                if self.cells[k] != 0 && pad.contains(&self.centre(i, j)) {
                    self.cells[k] = 0;
                    self.blocks[row + bi] -= 1;
                }
            }
        }
    }

    /// Number of cells with ink now (the blocks keep the counts).
    pub fn ink_cells(&self) -> usize {
        self.blocks.iter().map(|b| *b as usize).sum()
    }

    /// Number of cells that ever held ink.
    pub fn ever_inked_cells(&self) -> usize {
        self.ever_inked
    }

    /// The centres (world x, y in m) of the cells with ink, row by row (by y, then x); blank
    /// blocks are skipped.
    pub fn ink_points(&self) -> Vec<[f64; 2]> {
        let mut v = Vec::with_capacity(self.ink_cells());
        for j in 0..self.ny {
            let row = (j / BLOCK) * self.bx;
            for bi in 0..self.bx {
                if self.blocks[row + bi] == 0 {
                    continue;
                }
                for i in bi * BLOCK..((bi + 1) * BLOCK).min(self.nx) {
                    if self.cells[j * self.nx + i] != 0 {
                        let c = self.centre(i, j);
                        v.push([c.x, c.y]);
                    }
                }
            }
        }
        v
    }

    /// Cell counts (nx, ny) and the raw cells (row-major by y), for pictures.
    pub fn raster(&self) -> (usize, usize, &[u8]) {
        (self.nx, self.ny, &self.cells)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cells a pad covers, every cell tested (what `erase` must do, block by block).
    fn erase_every_cell(c: &mut Canvas, centre: Vector2<f64>, angle: f64, l: f64, w: f64) {
        let (ax, ay) = (
            Vector2::new(angle.cos(), angle.sin()),
            Vector2::new(-angle.sin(), angle.cos()),
        );
        for j in 0..c.ny {
            for i in 0..c.nx {
                let d = c.centre(i, j) - centre;
                if d.dot(&ax).abs() <= 0.5 * l && d.dot(&ay).abs() <= 0.5 * w {
                    c.cells[j * c.nx + i] = 0;
                }
            }
        }
    }

    #[test]
    fn floor_by_truncation_is_floor() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999,
            -2.000_001,
            1e15 + 0.5,
            -1e15 - 0.5,
            4.5e18,
            -4.5e18,
            f64::EPSILON,
            -f64::EPSILON,
        ] {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
    }

    #[test]
    fn block_skipping_erases_and_counts_as_every_cell_would() {
        let config = CanvasConfig {
            origin_m: [0.0, 0.0],
            size_m: [0.1, 0.08],
            ..Default::default()
        };
        let mut fast = Canvas::new(config).unwrap();
        // a curve of ink across many blocks
        for k in 0..=400 {
            let s = k as f64 / 400.0;
            let p = Vector3::new(0.01 + 0.08 * s, 0.04 + 0.03 * (9.0 * s).sin(), 0.0);
            fast.pen(&p, 5.0);
        }
        let mut slow = fast.clone();
        let inked = fast.ink_cells();
        assert!(inked > 1000, "{inked} cells inked");
        // a pad sweeping along it at a turning angle
        // small steps (the pads overlap: only the new cells are looked at) and some passes
        // below the threshold (the memory cleared)
        for k in 0..600 {
            let s = k as f64 / 600.0;
            let x = 0.015 + 0.07 * s;
            let centre = Vector2::new(x, 0.04 + 0.03 * (9.0 * (x - 0.01) / 0.08).sin());
            let angle = 0.3 + 2.0 * s;
            let force = if k % 37 == 3 { 0.1 } else { 4.0 };
            let axis = Vector3::new(angle.cos(), angle.sin(), 0.0);
            fast.erase(
                &Vector3::new(centre.x, centre.y, 0.0),
                &axis,
                0.02,
                0.008,
                force,
            );
            if force >= slow.config.threshold_n {
                erase_every_cell(&mut slow, centre, angle, 0.02, 0.008);
            }
            assert_eq!(fast.cells, slow.cells, "pass {k}");
        }
        let left = slow.cells.iter().filter(|c| **c != 0).count();
        assert!(left > 0 && left < inked / 2, "{left} of {inked} cells left");
        assert_eq!(fast.ink_cells(), left);
        let mut every = Vec::new();
        for j in 0..slow.ny {
            for i in 0..slow.nx {
                if slow.cells[j * slow.nx + i] != 0 {
                    let c = slow.centre(i, j);
                    every.push([c.x, c.y]);
                }
            }
        }
        assert_eq!(fast.ink_points(), every);
    }

    #[test]
    fn a_pad_partly_or_wholly_off_the_canvas_erases_what_it_covers_on_it() {
        let config = CanvasConfig {
            origin_m: [0.0, 0.0],
            size_m: [0.05, 0.03],
            ..Default::default()
        };
        let mut fast = Canvas::new(config).unwrap();
        for k in 0..=30 {
            let y = 0.001 * k as f64;
            fast.pen(&Vector3::new(0.0, y, 0.0), 5.0);
            fast.pen(&Vector3::new(0.05, y, 0.0), 5.0);
            fast.pen(&Vector3::new(0.05, y, 0.0), 0.0);
        }
        let mut slow = fast.clone();
        let inked = fast.ink_cells();
        assert!(inked > 2000, "{inked} cells inked");
        // pads centred on a grid from well beyond each edge to well beyond the other
        for (k, (x, y)) in (0..14)
            .flat_map(|i| (0..12).map(move |j| (-0.04 + 0.01 * i as f64, -0.04 + 0.01 * j as f64)))
            .enumerate()
        {
            let angle = 0.4 * k as f64;
            let axis = Vector3::new(angle.cos(), angle.sin(), 0.0);
            fast.erase(&Vector3::new(x, y, 0.0), &axis, 0.02, 0.008, 4.0);
            erase_every_cell(&mut slow, Vector2::new(x, y), angle, 0.02, 0.008);
            assert_eq!(fast.cells, slow.cells, "pad at ({x:.2}, {y:.2})");
        }
        let left = fast.ink_cells();
        assert!(left > 0 && left < inked, "{left} of {inked} cells left");
    }
}
