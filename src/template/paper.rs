//! §3.1 A drawing on paper, photographed or scanned: the paper removes the background for us if
//! we read it as paper. The paper is the largest light region (a table or a dark floor around it
//! is not paper); ink is what is clearly darker or more coloured than the paper *near it* (a
//! local estimate, so uneven light and shadows do not turn paper into ink); strokes are closed
//! across gaps of about their own width, the areas they enclose are filled, and the result is
//! thickened a little so a limb drawn as one stroke still has an inside to mesh. Ink that runs
//! into the paper's own edge (its shadow, a fold) is never the character.

use super::mask::Mask;
use image::RgbaImage;
use spade::{DelaunayTriangulation, Point2, Triangulation};

/// What the paper reading found, for the status line and the choice of mode.
#[derive(Clone, Debug)]
pub struct PaperReport {
    /// The character: strokes closed, enclosed areas filled, thickened.
    pub mask: Mask,
    /// Share of the picture that is the sheet.
    pub paper_share: f64,
    /// Share of the paper that is ink.
    pub ink_share: f64,
    /// Typical stroke width, in pixels of the picture given.
    pub stroke: f64,
}

/// A pixel is ink when it is this much darker than the paper around it (a share of the paper's
/// brightness)…
const DARKER: f32 = 0.14;
/// …or this much more coloured (max − min of its channels, over the paper's own).
const MORE_COLOURED: f32 = 60.0;
/// Strokes meeting the picture's edge at most this part of its long side apart are closed along
/// it (a limb or a tail cut by the edge of a scan).
const EDGE_GAP: usize = 12;
/// The sheet must be at least this share of the picture to be read as a drawing on paper (a
/// phone held far enough to take the whole sheet leaves it a quarter of the picture or less)…
const MIN_PAPER: f64 = 0.2;
/// …and its ink between these shares of the paper (a blank page has none; a painting is all ink).
const INK_RANGE: (f64, f64) = (0.002, 0.45);

fn grey(p: &[u8]) -> f32 {
    0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2])
}

fn chroma(p: &[u8]) -> f32 {
    let hi = p[0].max(p[1]).max(p[2]);
    let lo = p[0].min(p[1]).min(p[2]);
    f32::from(hi - lo)
}

/// Otsu's threshold of a histogram of 256 bins: the level that best splits it in two.
fn otsu(hist: &[u64; 256]) -> u8 {
    let total: u64 = hist.iter().sum();
    let sum: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &n)| i as f64 * n as f64)
        .sum();
    let (mut below, mut sum_below, mut best, mut level) = (0u64, 0.0f64, -1.0f64, 128u8);
    for (i, &n) in hist.iter().enumerate() {
        below += n;
        sum_below += i as f64 * n as f64;
        let above = total - below;
        if below == 0 || above == 0 {
            continue;
        }
        let (m0, m1) = (sum_below / below as f64, (sum - sum_below) / above as f64);
        let between = below as f64 * above as f64 * (m0 - m1).powi(2);
        if between > best {
            best = between;
            level = i as u8;
        }
    }
    level
}

/// Sums of `v` over boxes, by an integral image: `mean(x, y)` of the box of half-side `r`.
struct BoxSums {
    w: usize,
    h: usize,
    sat: Vec<f64>,
}

impl BoxSums {
    fn new(w: usize, h: usize, v: impl Fn(usize) -> f64) -> Self {
        let mut sat = vec![0.0; (w + 1) * (h + 1)];
        for y in 0..h {
            let mut row = 0.0;
            for x in 0..w {
                row += v(y * w + x);
                sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
            }
        }
        BoxSums { w, h, sat }
    }

    fn sum(&self, x: usize, y: usize, r: usize) -> f64 {
        let (x0, y0) = (x.saturating_sub(r), y.saturating_sub(r));
        let (x1, y1) = ((x + r + 1).min(self.w), (y + r + 1).min(self.h));
        let s = |x: usize, y: usize| self.sat[y * (self.w + 1) + x];
        s(x1, y1) - s(x0, y1) - s(x1, y0) + s(x0, y0)
    }
}

/// Grows (`grow`) or shrinks the set pixels by a square of half-side `r`, separably: a running
/// count of set pixels in the window along each row, then down each column (all columns at once,
/// row by row, so memory is read in order). What lies beyond the picture's edge neither grows into
/// it nor eats into a figure touching it.
fn morph(m: &Mask, r: usize, grow: bool) -> Mask {
    if r == 0 {
        return m.clone();
    }
    let (w, h) = (m.width, m.height);
    let decide =
        |count: usize, window: usize| u8::from(if grow { count > 0 } else { count == window });
    let mut mid = vec![0u8; w * h];
    for y in 0..h {
        let row = &m.data[y * w..(y + 1) * w];
        let out = &mut mid[y * w..(y + 1) * w];
        let mut count: usize = row[..r.min(w)].iter().map(|&v| usize::from(v != 0)).sum();
        for x in 0..w {
            if x + r < w {
                count += usize::from(row[x + r] != 0);
            }
            if x > r {
                count -= usize::from(row[x - r - 1] != 0);
            }
            out[x] = decide(count, (x + r).min(w - 1) + 1 - x.saturating_sub(r));
        }
    }
    let mut data = vec![0u8; w * h];
    let mut count = vec![0usize; w];
    for y in 0..r.min(h) {
        for (c, &v) in count.iter_mut().zip(&mid[y * w..(y + 1) * w]) {
            *c += usize::from(v != 0);
        }
    }
    for y in 0..h {
        if y + r < h {
            for (c, &v) in count.iter_mut().zip(&mid[(y + r) * w..(y + r + 1) * w]) {
                *c += usize::from(v != 0);
            }
        }
        if y > r {
            for (c, &v) in count.iter_mut().zip(&mid[(y - r - 1) * w..(y - r) * w]) {
                *c -= usize::from(v != 0);
            }
        }
        let window = (y + r).min(h - 1) + 1 - y.saturating_sub(r);
        for (o, &c) in data[y * w..(y + 1) * w].iter_mut().zip(&count) {
            *o = decide(c, window);
        }
    }
    Mask {
        width: w,
        height: h,
        data,
    }
}

/// Ink pieces smaller than this many pixels are paper texture or noise.
const SPECK: usize = 12;

/// `m` without its 8-connected pieces of fewer than `least` pixels.
fn without_specks(m: &Mask, least: usize) -> Mask {
    let (w, h) = (m.width, m.height);
    let mut out = m.clone();
    let mut seen = vec![false; w * h];
    let mut piece = Vec::new();
    for start in 0..w * h {
        if m.data[start] == 0 || seen[start] {
            continue;
        }
        seen[start] = true;
        piece.clear();
        piece.push(start);
        let mut k = 0;
        while k < piece.len() {
            let i = piece[k];
            k += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if m.data[j] != 0 && !seen[j] {
                    seen[j] = true;
                    piece.push(j);
                }
            }
        }
        if piece.len() < least {
            for &i in &piece {
                out.data[i] = 0;
            }
        }
    }
    out
}

/// Everything the border cannot reach through clear pixels is filled (4-connected flood).
fn fill_enclosed(m: &Mask) -> Mask {
    let (w, h) = (m.width, m.height);
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w)
        .flat_map(|x| [x, (h - 1) * w + x])
        .chain((0..h).flat_map(|y| [y * w, y * w + w - 1]))
        .collect();
    while let Some(i) = stack.pop() {
        if outside[i] || m.data[i] != 0 {
            continue;
        }
        outside[i] = true;
        let (x, y) = (i % w, i / w);
        if x > 0 {
            stack.push(i - 1);
        }
        if x + 1 < w {
            stack.push(i + 1);
        }
        if y > 0 {
            stack.push(i - w);
        }
        if y + 1 < h {
            stack.push(i + w);
        }
    }
    Mask {
        width: w,
        height: h,
        data: outside.iter().map(|&o| u8::from(!o)).collect(),
    }
}

/// The median length of the runs of set pixels along rows and columns: a stroke's width.
fn stroke_width(m: &Mask) -> f64 {
    let (w, h) = (m.width, m.height);
    let mut runs: Vec<usize> = Vec::new();
    let mut scan = |n: usize, lines: usize, at: &dyn Fn(usize, usize) -> usize| {
        for line in 0..lines {
            let mut run = 0;
            for k in 0..=n {
                if k < n && m.data[at(line, k)] != 0 {
                    run += 1;
                } else if run > 0 {
                    runs.push(run);
                    run = 0;
                }
            }
        }
    };
    scan(w, h, &|line, k| line * w + k);
    scan(h, w, &|line, k| k * w + line);
    if runs.is_empty() {
        return 1.0;
    }
    let mid = runs.len() / 2;
    *runs.select_nth_unstable(mid).1 as f64
}

/// `m` with each run of clear pixels along the picture's edge set, where set pixels bound it on
/// both sides and it is at most `longest` long: the edge closes the strokes that meet it.
fn close_along_edges(m: &Mask, longest: usize) -> Mask {
    let (w, h) = (m.width, m.height);
    let mut out = m.clone();
    // The edge walked once round, as pixel indices: top, right, bottom, left.
    let ring: Vec<usize> = (0..w)
        .chain((1..h).map(|y| y * w + w - 1))
        .chain((0..w.saturating_sub(1)).rev().map(|x| (h - 1) * w + x))
        .chain((1..h.saturating_sub(1)).rev().map(|y| y * w))
        .collect();
    let mut last_set: Option<usize> = None;
    for (k, &i) in ring.iter().enumerate() {
        if m.data[i] == 0 {
            continue;
        }
        if let Some(j) = last_set {
            if k - j > 1 && k - j - 1 <= longest {
                for &p in &ring[j + 1..k] {
                    out.data[p] = 1;
                }
            }
        }
        last_set = Some(k);
    }
    out
}

/// The convex hull of a mask's set pixels, filled: the hull of each row's outermost pixel
/// corners (spade's hull), then each row filled between where the hull's edges cross it.
fn convex_hull(m: &Mask) -> Mask {
    let (w, h) = (m.width, m.height);
    let mut hull = Mask::new(w, h);
    let mut tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    for y in 0..h {
        let row = &m.data[y * w..(y + 1) * w];
        let (Some(a), Some(b)) = (
            row.iter().position(|&v| v != 0),
            row.iter().rposition(|&v| v != 0),
        ) else {
            continue;
        };
        for (x, dy) in [(a, 0), (a, 1), (b + 1, 0), (b + 1, 1)] {
            // Pixel corners: integers, never NaN, so spade takes every one.
            let _ = tri.insert(Point2::new(x as f64, (y + dy) as f64));
        }
    }
    let corners: Vec<(f64, f64)> = tri
        .convex_hull()
        .map(|e| {
            let p = e.from().position();
            (p.x, p.y)
        })
        .collect();
    if corners.len() < 3 {
        return hull;
    }
    for y in 0..h {
        let yc = y as f64 + 0.5;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, &(x0, y0)) in corners.iter().enumerate() {
            let (x1, y1) = corners[(i + 1) % corners.len()];
            if (y0 <= yc) != (y1 <= yc) {
                let x = x0 + (yc - y0) / (y1 - y0) * (x1 - x0);
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        // Pixels whose centres lie between the crossings.
        let from = (lo - 0.5).ceil().max(0.0);
        let to = (hi - 0.5).floor().min(w as f64 - 1.0);
        if from <= to {
            hull.data[y * w + from as usize..=y * w + to as usize].fill(1);
        }
    }
    hull
}

/// Reads `img` as a drawing on paper, or says it is not one (`None`): too little paper, or no
/// ink on it, or ink everywhere.
pub fn read_paper(img: &RgbaImage) -> Option<PaperReport> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w < 8 || h < 8 {
        return None;
    }
    let px = img.as_raw();
    let g: Vec<f32> = px.chunks_exact(4).map(grey).collect();
    let c: Vec<f32> = px.chunks_exact(4).map(chroma).collect();
    let mut hist = [0u64; 256];
    for &v in &g {
        hist[v.clamp(0.0, 255.0) as usize] += 1;
    }
    let level = f32::from(otsu(&hist));
    // Light and not strongly coloured: paper, or something like it.
    let light = Mask {
        width: w,
        height: h,
        data: g
            .iter()
            .zip(&c)
            .map(|(&g, &c)| u8::from(g > level && c < MORE_COLOURED))
            .collect(),
    };
    let (largest, _, _) = super::mask::largest_component(&light);
    // The sheet, the paper with the drawing on it: a sheet is convex in a photo (a perspective view
    // of a rectangle), so it is the hull of the largest light region — whatever the strokes, a
    // shadow across it, or a drawing running off a scan's edge cut out of that region.
    let sheet = convex_hull(&largest);
    let paper_share = sheet.count() as f64 / (w * h) as f64;
    if paper_share < MIN_PAPER {
        return None;
    }
    // The paper's brightness and colour near each pixel, over a window about a twentieth of the
    // picture across: shadows and uneven light vary slower than that. Read twice: first from the
    // whole sheet, then from the sheet without what that first reading found clearly dark, so
    // the strokes do not darken the paper around them and a shadow stays paper.
    let r = (w.max(h) / 40).max(4);
    let near = BoxSums::new(w, h, |i| f64::from(sheet.data[i]));
    let near_grey = BoxSums::new(w, h, |i| f64::from(sheet.data[i]) * f64::from(g[i]));
    let paper = Mask {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let n = near.sum(x, y, r).max(1.0);
                let dark = f64::from(g[i]) < near_grey.sum(x, y, r) / n * f64::from(1.0 - DARKER);
                u8::from(sheet.data[i] != 0 && !dark && c[i] < MORE_COLOURED)
            })
            .collect(),
    };
    let count = BoxSums::new(w, h, |i| f64::from(paper.data[i]));
    let bright = BoxSums::new(w, h, |i| f64::from(paper.data[i]) * f64::from(g[i]));
    let colour = BoxSums::new(w, h, |i| f64::from(paper.data[i]) * f64::from(c[i]));
    let (paper_grey, paper_colour) = {
        let n = paper.count().max(1) as f64;
        let s: f64 = (0..w * h)
            .map(|i| f64::from(paper.data[i]) * f64::from(g[i]))
            .sum();
        let t: f64 = (0..w * h)
            .map(|i| f64::from(paper.data[i]) * f64::from(c[i]))
            .sum();
        (s / n, t / n)
    };
    // Ink only well inside the sheet: the band along its edge is the paper's own edge and shadow.
    let inner = morph(&sheet, r / 2, false);
    let mut ink = Mask::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if inner.data[i] == 0 {
                continue;
            }
            let n = count.sum(x, y, r);
            let (pg, pc) = if n > 0.0 {
                (bright.sum(x, y, r) / n, colour.sum(x, y, r) / n)
            } else {
                (paper_grey, paper_colour)
            };
            let dark = f64::from(g[i]) < pg * f64::from(1.0 - DARKER);
            let coloured = f64::from(c[i]) > pc + f64::from(MORE_COLOURED);
            ink.data[i] = u8::from(dark || coloured);
        }
    }
    let ink_share = ink.count() as f64 / sheet.count().max(1) as f64;
    if !(INK_RANGE.0..=INK_RANGE.1).contains(&ink_share) {
        return None;
    }
    // Specks of paper texture are not strokes (a thin pencil line is, however thin: an opening
    // would erase a line two pixels wide).
    let ink = without_specks(&ink, SPECK);
    let stroke = stroke_width(&ink);
    // Gaps up to about one and a half strokes wide are closed, then the enclosed areas filled,
    // then the closing undone; a stroke on its own is thickened to three times its width.
    let gap = ((1.5 * stroke).round() as usize).clamp(2, 12);
    let thicken = (stroke.round() as usize).clamp(1, 6);
    // A drawing that runs off the picture's edge (a scan that cut the tail) is closed along
    // that edge where its strokes meet it a short way apart, so what they enclose is filled.
    let closed = fill_enclosed(&close_along_edges(
        &morph(&ink, gap, true),
        w.max(h) / EDGE_GAP,
    ));
    let body = morph(&closed, gap, false);
    // Only strokes away from a filled part are thickened: an outline keeps its own width.
    let solid = morph(&morph(&body, thicken + 1, false), thicken + 1 + gap, true);
    let sticks = Mask {
        width: w,
        height: h,
        data: ink
            .data
            .iter()
            .zip(&solid.data)
            .map(|(&i, &s)| u8::from(i != 0 && s == 0))
            .collect(),
    };
    let thick = morph(&sticks, thicken, true);
    let mask = Mask {
        width: w,
        height: h,
        data: body
            .data
            .iter()
            .zip(&thick.data)
            .zip(&inner.data)
            .map(|((&a, &b), &inside)| u8::from((a != 0 || b != 0) && inside != 0))
            .collect(),
    };
    Some(PaperReport {
        mask,
        paper_share,
        ink_share,
        stroke,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    /// A stick figure in pencil: a round head outline with a gap, a body, arms and legs one
    /// stroke each, on paper lit unevenly, with a dark table around the sheet.
    fn pencil_figure() -> RgbaImage {
        RgbaImage::from_fn(600, 500, |x, y| {
            let (xf, yf) = (x as f32, y as f32);
            let on_sheet = (60.0..540.0).contains(&xf) && (40.0..470.0).contains(&yf);
            if !on_sheet {
                return Rgba([90, 60, 40, 255]);
            }
            // Light falls off to the right: paper from 245 to 175.
            let paper = 245.0 - 70.0 * (xf - 60.0) / 480.0;
            let seg = |a: (f32, f32), b: (f32, f32)| {
                crate::geom::segment_distance_f32(
                    glam::Vec2::new(xf, yf),
                    glam::Vec2::new(a.0, a.1),
                    glam::Vec2::new(b.0, b.1),
                )
            };
            let head = ((xf - 300.0).hypot(yf - 130.0) - 45.0).abs();
            let gap = (xf - 300.0).abs() < 6.0 && yf < 100.0;
            let d = [
                if gap { f32::MAX } else { head },
                seg((300.0, 175.0), (300.0, 320.0)),
                seg((300.0, 210.0), (220.0, 280.0)),
                seg((300.0, 210.0), (380.0, 280.0)),
                seg((300.0, 320.0), (250.0, 430.0)),
                seg((300.0, 320.0), (350.0, 430.0)),
            ]
            .into_iter()
            .fold(f32::MAX, f32::min);
            let v = if d < 1.6 { paper * 0.45 } else { paper };
            Rgba([v as u8, v as u8, (v - 4.0) as u8, 255])
        })
    }

    #[test]
    fn a_pencil_figure_on_unevenly_lit_paper_is_found_whole_and_the_table_is_not() {
        let img = pencil_figure();
        let r = read_paper(&img).expect("a drawing on paper");
        // The head, closed across its gap and filled.
        assert!(r.mask.at(300, 130));
        assert!(
            r.mask.at(300, 95),
            "the gap at the top of the head is closed"
        );
        // Every limb, thick enough to mesh (a few pixels either side of the stroke).
        for (x, y) in [(240, 262), (360, 262), (262, 404), (338, 404), (300, 250)] {
            assert!(r.mask.at(x, y), "limb at {x},{y}");
            assert!(
                r.mask.at(x + 2, y) && r.mask.at(x - 2, y),
                "limb at {x},{y} is thick"
            );
        }
        // Not the paper beside it, its darker right side, its edge, nor the table.
        for (x, y) in [
            (150, 300),
            (500, 300),
            (62, 300),
            (538, 300),
            (20, 20),
            (580, 480),
        ] {
            assert!(!r.mask.at(x, y), "{x},{y}");
        }
        let (kept, pieces, _) = crate::template::mask::largest_component(&r.mask);
        assert_eq!(pieces, 1, "one figure");
        assert_eq!(kept.count(), r.mask.count());
    }

    #[test]
    fn an_outline_running_off_a_scans_edge_under_a_shadow_is_filled() {
        // A scan (paper all round): a body outline whose tail runs off the left edge, and a soft
        // shadow darker than the table would be over its right end.
        let img = RgbaImage::from_fn(500, 400, |x, y| {
            let (xf, yf) = (x as f32, y as f32);
            let shade = (-(((xf - 380.0).powi(2) + (yf - 150.0).powi(2)) / 6000.0)).exp();
            let paper = 240.0 * (1.0 - 0.55 * shade);
            let body = ((xf - 250.0) / 150.0).powi(2) + ((yf - 200.0) / 70.0).powi(2);
            let rim = (body.sqrt() - 1.0).abs() * 70.0 < 2.0;
            let tail = xf < 110.0 && ((yf - 190.0).abs() - 12.0).abs() < 2.0;
            let v = if (rim && !(xf < 110.0 && (yf - 190.0).abs() < 12.0)) || tail {
                paper * 0.35
            } else {
                paper
            };
            Rgba([v as u8, v as u8, v as u8, 255])
        });
        let r = read_paper(&img).expect("a drawing on paper");
        // Inside the body (under the shadow too) and inside the tail, which the edge closes.
        for (x, y) in [(250, 200), (370, 190), (40, 190), (2, 190)] {
            assert!(r.mask.at(x, y), "{x},{y} is the character");
        }
        // Paper above and below, in the shadow and out of it.
        for (x, y) in [(250, 60), (380, 60), (40, 330), (480, 380)] {
            assert!(!r.mask.at(x, y), "{x},{y} is paper");
        }
    }

    #[test]
    fn a_blank_page_and_a_photo_without_paper_are_not_drawings() {
        let blank = RgbaImage::from_pixel(200, 200, Rgba([240, 240, 236, 255]));
        assert!(read_paper(&blank).is_none());
        let dark = RgbaImage::from_fn(200, 200, |x, y| {
            Rgba([(x % 97) as u8 + 40, (y % 89) as u8 + 30, 60, 255])
        });
        assert!(read_paper(&dark).is_none());
    }

    #[test]
    fn morphology_grows_and_shrinks_by_the_square() {
        let m = Mask::from_fn(21, 21, |x, y| x == 10 && y == 10);
        let grown = morph(&m, 3, true);
        assert_eq!(grown.count(), 49);
        assert_eq!(morph(&grown, 3, false).count(), 1);
        assert_eq!(morph(&grown, 4, false).count(), 0);
    }
}
