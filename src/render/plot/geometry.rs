//! Line geometry for drawing: clipping to the plotting area (Liang–Barsky;
//! plotters does not clip), min/max-preserving decimation of long series
//! ([`decimate`]), and splitting where a line turns back on itself
//! ([`split_at_reversals`]): plotters' bitmap backend joins the segments of a
//! wide line by intersecting their offset edges, which, at such a turn (a
//! chattering input), puts a vertex far outside the plot.

/// Splits a polyline where it turns back sharply, so that each piece can be
/// drawn wide without the bitmap backend's joins shooting out of the plot.
/// `pixels` are the points in backend pixels (as plotters will draw them,
/// one per point); a vertex where the line turns by more than 120° (an inner
/// angle under 60°) ends one piece and starts the next. Repeated pixels are
/// skipped when measuring the turn, as the backend skips them.
pub fn split_at_reversals(points: &[(f64, f64)], pixels: &[(i32, i32)]) -> Vec<Vec<(f64, f64)>> {
    let n = points.len().min(pixels.len());
    let mut pieces = Vec::new();
    let mut start = 0;
    // The last two points with distinct pixels.
    let (mut a, mut b): (Option<usize>, Option<usize>) = (None, None);
    for i in 0..n {
        let q = pixels[i];
        if b.is_some_and(|b| pixels[b] == q) {
            continue;
        }
        if let (Some(a), Some(b)) = (a, b) {
            let (pa, pb) = (pixels[a], pixels[b]);
            let u = ((pb.0 - pa.0) as f64, (pb.1 - pa.1) as f64);
            let v = ((q.0 - pb.0) as f64, (q.1 - pb.1) as f64);
            let cos = (u.0 * v.0 + u.1 * v.1) / (u.0.hypot(u.1) * v.0.hypot(v.1));
            if cos < -0.5 {
                // End the piece at the vertex (and its repeats); the next
                // piece starts there.
                pieces.push(points[start..i].to_vec());
                start = i - 1;
            }
        }
        a = b;
        b = Some(i);
    }
    if n > start + 1 {
        pieces.push(points[start..n].to_vec());
    }
    pieces
}

/// Keeps at most about `max_points` of a series (x increasing): the first and
/// last points and, in each of `max_points / 2` equal index buckets, the
/// minimum and the maximum in index order. Peaks and the envelope survive.
pub fn decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= max_points.max(4) {
        return points.to_vec();
    }
    let buckets = (max_points / 2).max(2);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(points[0]);
    for b in 0..buckets {
        let lo = (1 + b * (n - 2) / buckets).max(1);
        let hi = (1 + (b + 1) * (n - 2) / buckets).min(n - 1);
        if lo >= hi {
            continue;
        }
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if points[i].1 < points[imin].1 {
                imin = i;
            }
            if points[i].1 > points[imax].1 {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push(points[a]);
        if b != a {
            out.push(points[b]);
        }
    }
    out.push(points[n - 1]);
    out
}

/// The segment `a`–`b` clipped to the box, or `None` when it is outside
/// (Liang–Barsky).
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    Some((at(t0), at(t1)))
}

/// The polyline clipped to the box, as the pieces that remain inside.
/// Non-finite points break the line.
pub fn clip_polyline(
    points: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if points.len() == 1 && finite(&points[0]) {
        let p = points[0];
        if p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1 {
            return vec![vec![p]];
        }
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let clipped = if finite(&a) && finite(&b) {
            clip_segment(a, b, xr, yr)
        } else {
            None
        };
        match clipped {
            Some((ca, cb)) => {
                if current.last() != Some(&ca) {
                    if current.len() > 1 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(ca);
                }
                current.push(cb);
            }
            None => {
                if current.len() > 1 {
                    pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}
