//! The simulator's figures of a run: contact from its signals, and the drawing on its canvas
//! (ink against the demonstrated shapes, ink erased).

use std::collections::{BTreeMap, HashMap};

use crate::scene::Tool;
use eda::log::{Axis, Quantity};
use eda::run::Log;
use eda_task::metrics::{
    CONTACT_FORCE_MAX, CONTACT_FORCE_MEAN, CONTACT_FORCE_MIN, CONTACT_FRACTION, DEMO_COVERED,
    INK_CELLS, INK_ERASED, INK_TO_DEMO_MEAN,
};
use eda_task::DrawnPath;
use nalgebra::Vector2;

/// Contact figures over log rows [a, b), from the simulator's signals: `contact_fraction`,
/// and over the rows in contact `contact_force_{mean,max,min}_n` (the normal force).
pub fn contact_metrics(log: &Log, a: usize, b: usize, m: &mut BTreeMap<String, f64>) {
    if b <= a {
        return;
    }
    if let (Some(c), Some(fz)) = (
        log.find(Quantity::Contact),
        log.find(Quantity::ContactForce(Axis::Z)),
    ) {
        let n_contact = (a..b).filter(|&k| log.row(k)[c] > 0.0).count();
        m.insert(CONTACT_FRACTION.key(), n_contact as f64 / (b - a) as f64);
        if n_contact > 0 {
            let forces: Vec<f64> = (a..b)
                .filter(|&k| log.row(k)[c] > 0.0)
                .map(|k| log.row(k)[fz])
                .collect();
            m.insert(
                CONTACT_FORCE_MEAN.key(),
                forces.iter().sum::<f64>() / forces.len() as f64,
            );
            m.insert(
                CONTACT_FORCE_MAX.key(),
                forces.iter().cloned().fold(0.0, f64::max),
            );
            m.insert(
                CONTACT_FORCE_MIN.key(),
                forces.iter().cloned().fold(f64::INFINITY, f64::min),
            );
        }
    }
}

/// The drawing figures of a phase: ink against every shape drawn so far (with a pen), or the
/// fraction of the ink erased (with an eraser).
pub fn canvas_metrics(
    tool: Option<&Tool>,
    paths: &[DrawnPath],
    ink_before: usize,
    ink: &[[f64; 2]],
    ink_cells: usize,
    metrics: &mut BTreeMap<String, f64>,
) {
    metrics.insert(INK_CELLS.key(), ink_cells as f64);
    match tool {
        Some(Tool::Pen) if !paths.is_empty() => {
            // all ink against every shape drawn so far (a word has several)
            let demos: Vec<&[[f64; 2]]> = paths.iter().map(|(d, _)| d.as_slice()).collect();
            let (mean, coverage) = ink_vs_paths(ink, &demos, 0.002);
            // no ink: no distance to report (a NaN would be `null` in metrics.json)
            if mean.is_finite() {
                metrics.insert(INK_TO_DEMO_MEAN.key(), mean * 1000.0);
            }
            metrics.insert(DEMO_COVERED.key(), coverage);
        }
        Some(Tool::Eraser { .. }) if ink_before > 0 => {
            metrics.insert(INK_ERASED.key(), 1.0 - ink_cells as f64 / ink_before as f64);
        }
        _ => {}
    }
}

/// Mean distance (m) from ink points to the nearest of several polylines, and the fraction of
/// all their vertices that have ink within `radius_m`.
pub fn ink_vs_paths(ink: &[[f64; 2]], paths: &[&[[f64; 2]]], radius_m: f64) -> (f64, f64) {
    let paths: Vec<&[[f64; 2]]> = paths.iter().copied().filter(|p| p.len() >= 2).collect();
    if ink.is_empty() || paths.is_empty() {
        return (f64::NAN, 0.0);
    }
    let mut index: Vec<PathIndex> = paths.iter().map(|p| PathIndex::new(p)).collect();
    let mean = ink
        .iter()
        .map(|p| {
            index
                .iter_mut()
                .fold(f64::INFINITY, |best, i| i.distance(p, best))
        })
        .sum::<f64>()
        / ink.len() as f64;
    // coverage: a vertex is covered when some ink point lies within the radius (grid lookup)
    let mut grid: HashMap<(i64, i64), Vec<[f64; 2]>> = HashMap::new();
    for p in ink {
        grid.entry((
            (p[0] / radius_m).floor() as i64,
            (p[1] / radius_m).floor() as i64,
        ))
        .or_default()
        .push(*p);
    }
    let near = |q: &[f64; 2]| {
        let (ci, cj) = (
            (q[0] / radius_m).floor() as i64,
            (q[1] / radius_m).floor() as i64,
        );
        (ci - 1..=ci + 1).any(|i| {
            (cj - 1..=cj + 1).any(|j| {
                grid.get(&(i, j)).is_some_and(|pts| {
                    pts.iter()
                        .any(|p| (p[0] - q[0]).hypot(p[1] - q[1]) <= radius_m)
                })
            })
        })
    };
    let total: usize = paths.iter().map(|p| p.len()).sum();
    let covered = paths
        .iter()
        .flat_map(|p| p.iter())
        .filter(|q| near(q))
        .count();
    (mean, covered as f64 / total as f64)
}

/// Mean distance (m) from ink points to a polyline, and the fraction of the polyline's
/// vertices that have ink within `radius_m`.
pub fn ink_vs_path(ink: &[[f64; 2]], path: &[[f64; 2]], radius_m: f64) -> (f64, f64) {
    ink_vs_paths(ink, &[path], radius_m)
}

/// Nearest-segment queries on a polyline. Its segments are grouped in chunks of
/// [`CHUNK`] consecutive segments, each bounded by a capsule (its chord, widened by its
/// vertices' largest distance from the chord: a smooth path's chunk hugs its chord), and every
/// chunk is listed in the grid cells its vertices' bounding box touches, so a chunk within d of
/// a point has a cell within d of it. A query looks at the cells near the point, the capsules
/// in them that could beat the best distance so far, and their segments.
struct PathIndex<'a> {
    path: &'a [[f64; 2]],
    chunks: Vec<Chunk>,
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    /// The query that last looked at each chunk (a chunk sits in several cells).
    seen: Vec<u32>,
    query: u32,
    /// The segment nearest to the previous query: queries come in neighbouring order (canvas
    /// rows), so its distance is a tight first bound.
    last: usize,
}

/// Segments per chunk.
const CHUNK: usize = 16;

/// Segments `first..end` of a path and their capsule: chord from `a` to `b`, `radius`.
struct Chunk {
    first: usize,
    end: usize,
    a: Vector2<f64>,
    b: Vector2<f64>,
    radius: f64,
}

/// The distance from p to the segment a–b.
fn to_segment(a: &Vector2<f64>, b: &Vector2<f64>, p: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-30)).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

impl<'a> PathIndex<'a> {
    /// The cell size: 16 mm (the capsules do the fine work; 4 to 32 mm measured on task 3's ink,
    /// 12 mm and more equally fast), coarser for paths longer than 16 m across (at most ~10⁶
    /// cells).
    fn new(path: &'a [[f64; 2]]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in path {
            for a in 0..2 {
                lo[a] = lo[a].min(q[a]);
                hi[a] = hi[a].max(q[a]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = (extent / 1000.0).max(0.016);
        let nx = ((hi[0] - lo[0]) / cell) as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell) as usize + 1;
        let segments = path.len() - 1;
        let chunks: Vec<Chunk> = (0..segments)
            .step_by(CHUNK)
            .map(|first| {
                let end = (first + CHUNK).min(segments);
                let (a, b) = (Vector2::from(path[first]), Vector2::from(path[end]));
                let radius = path[first..=end]
                    .iter()
                    .map(|v| to_segment(&a, &b, &Vector2::from(*v)))
                    .fold(0.0, f64::max);
                Chunk {
                    first,
                    end,
                    a,
                    b,
                    radius,
                }
            })
            .collect();
        let mut index = Self {
            path,
            seen: vec![u32::MAX; chunks.len()],
            chunks,
            origin: lo,
            cell,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            query: 0,
            last: 0,
        };
        for (k, c) in index.chunks.iter().enumerate() {
            let (mut a, mut b) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for v in &path[c.first..=c.end] {
                for d in 0..2 {
                    a[d] = a[d].min(v[d]);
                    b[d] = b[d].max(v[d]);
                }
            }
            let (i0, j0) = index.cell_of(a[0], a[1]);
            let (i1, j1) = index.cell_of(b[0], b[1]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    index.cells[j * nx + i].push(k as u32);
                }
            }
        }
        index
    }

    /// The cell holding (x, y), clamped to the grid.
    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let f =
            |v: f64, o: f64, n: usize| (((v - o) / self.cell).floor().max(0.0) as usize).min(n - 1);
        (f(x, self.origin[0], self.nx), f(y, self.origin[1], self.ny))
    }

    fn segment(&self, s: usize, p: &Vector2<f64>) -> f64 {
        to_segment(
            &Vector2::from(self.path[s]),
            &Vector2::from(self.path[s + 1]),
            p,
        )
    }

    /// min(`bound`, the distance from p to the polyline). Rings of cells around p's cell are
    /// searched outwards; a cell of ring r is at least (r − 1) cells away (more when p lies
    /// outside the grid), so the search stops once that exceeds the best distance. Cells farther
    /// than the best distance so far are skipped, and so are chunks whose capsule is (a
    /// picometre of rounding aside).
    fn distance(&mut self, p: &[f64; 2], bound: f64) -> f64 {
        let pv = Vector2::from(*p);
        let mut best = bound.min(self.segment(self.last, &pv));
        self.query = self.query.wrapping_add(1);
        if self.query == u32::MAX {
            self.seen.fill(u32::MAX);
            self.query = 0;
        }
        let (ci, cj) = self.cell_of(p[0], p[1]);
        let (ci, cj) = (ci as isize, cj as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        for r in 0isize.. {
            if (r - 1) as f64 * self.cell >= best
                || (ci - r < 0 && cj - r < 0 && ci + r >= nx && cj + r >= ny)
            {
                break;
            }
            for j in (cj - r).max(0)..=(cj + r).min(ny - 1) {
                let y0 = self.origin[1] + j as f64 * self.cell;
                let dy = (y0 - p[1]).max(p[1] - (y0 + self.cell)).max(0.0);
                // on the ring: every cell of its top and bottom rows, the two ends otherwise
                let edge = (j - cj).abs() == r;
                let step = if edge { 1 } else { (2 * r).max(1) };
                let mut i = ci - r;
                while i <= ci + r {
                    if (0..nx).contains(&i) {
                        let x0 = self.origin[0] + i as f64 * self.cell;
                        let dx = (x0 - p[0]).max(p[0] - (x0 + self.cell)).max(0.0);
                        if dx * dx + dy * dy < best * best {
                            best = self.search_cell((j * nx + i) as usize, &pv, best);
                        }
                    }
                    i += step;
                }
            }
        }
        best
    }

    /// min(`best`, the distance from p to the chunks of `cell` not yet looked at).
    fn search_cell(&mut self, cell: usize, p: &Vector2<f64>, mut best: f64) -> f64 {
        for n in 0..self.cells[cell].len() {
            let k = self.cells[cell][n] as usize;
            if self.seen[k] == self.query {
                continue;
            }
            self.seen[k] = self.query;
            let c = &self.chunks[k];
            if to_segment(&c.a, &c.b, p) - c.radius > best + 1e-12 {
                continue;
            }
            for s in c.first..c.end {
                let d = self.segment(s, p);
                if d < best {
                    best = d;
                    self.last = s;
                }
            }
        }
        best
    }
}
