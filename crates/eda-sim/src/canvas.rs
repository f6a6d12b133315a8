use eda_task::scene::CanvasConfig;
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
    ever_inked: usize,
}

const BLOCK: usize = 16;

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
            ((p.x - self.config.origin_m[0]) / r).floor() as isize,
            ((p.y - self.config.origin_m[1]) / r).floor() as isize,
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
    pub fn erase(
        &mut self,
        centre: &Vector3<f64>,
        axis_x: &Vector3<f64>,
        length_m: f64,
        width_m: f64,
        force_n: f64,
    ) {
        if force_n < self.config.threshold_n {
            return;
        }
        let c = Vector2::new(centre.x, centre.y);
        let ax = Vector2::new(axis_x.x, axis_x.y);
        let ax = if ax.norm() > 1e-9 {
            ax.normalize()
        } else {
            Vector2::x()
        };
        let ay = Vector2::new(-ax.y, ax.x);
        let reach = 0.5 * (length_m.hypot(width_m));
        let lo = self.cell(&(c - Vector2::new(reach, reach)));
        let hi = self.cell(&(c + Vector2::new(reach, reach)));
        let (i0, i1) = (lo.0.max(0) as usize, hi.0.min(self.nx as isize - 1));
        let (j0, j1) = (lo.1.max(0) as usize, hi.1.min(self.ny as isize - 1));
        if i1 < 0 || j1 < 0 {
            return;
        }
        let (i1, j1) = (i1 as usize, j1 as usize);
        let r = self.config.resolution_m;
        // the pad's cell range on row j: its x-interval on the row's centre line (both slabs),
        // widened by a cell; the exact test below decides each cell
        let row_range = |j: usize| -> Option<(usize, usize)> {
            let y = self.config.origin_m[1] + (j as f64 + 0.5) * r - c.y;
            let (mut x_lo, mut x_hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for (axis, half) in [(ax, 0.5 * length_m), (ay, 0.5 * width_m)] {
                if axis.x.abs() > 1e-12 {
                    let a = (-half - y * axis.y) / axis.x;
                    let b = (half - y * axis.y) / axis.x;
                    x_lo = x_lo.max(a.min(b));
                    x_hi = x_hi.min(a.max(b));
                } else if (y * axis.y).abs() > half {
                    return None;
                }
            }
            let to_cell = |x: f64| ((c.x + x - self.config.origin_m[0]) / r).floor();
            let lo = (to_cell(x_lo) - 1.0).max(i0 as f64);
            let hi = (to_cell(x_hi) + 1.0).min(i1 as f64);
            (x_lo <= x_hi && lo <= hi).then_some((lo as usize, hi as usize))
        };
        // by rows of blocks that hold ink under the pad's box, then row by row: the pad's
        // range on the row once, then the blocks in it that hold ink
        let (b0, b1) = (i0 / BLOCK, i1 / BLOCK);
        for bj in j0 / BLOCK..=j1 / BLOCK {
            let row = bj * self.bx;
            if self.blocks[row + b0..=row + b1].iter().all(|b| *b == 0) {
                continue;
            }
            for j in (bj * BLOCK).max(j0)..=((bj + 1) * BLOCK - 1).min(j1) {
                let Some((lo, hi)) = row_range(j) else {
                    continue;
                };
                for bi in lo / BLOCK..=hi / BLOCK {
                    if self.blocks[row + bi] == 0 {
                        continue;
                    }
                    for i in (bi * BLOCK).max(lo)..=((bi + 1) * BLOCK - 1).min(hi) {
                        let k = j * self.nx + i;
                        if self.cells[k] == 0 {
                            continue;
                        }
                        let d = self.centre(i, j) - c;
                        if d.dot(&ax).abs() <= 0.5 * length_m && d.dot(&ay).abs() <= 0.5 * width_m {
                            self.cells[k] = 0;
                            self.blocks[row + bi] -= 1;
                        }
                    }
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
        // a pad sweeping at a turning angle, some passes below the threshold
        for k in 0..120 {
            let s = k as f64 / 120.0;
            let x = 0.015 + 0.07 * s;
            let centre = Vector2::new(x, 0.04 + 0.03 * (9.0 * (x - 0.01) / 0.08).sin());
            let angle = 0.3 + 2.0 * s;
            let force = if k % 7 == 3 { 0.1 } else { 4.0 };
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
}
