//! The arithmetic every evaluator shares (constant folder, IR interpreter,
//! VM), so that they agree bit for bit (S9/S10). Booleans are 0.0 / 1.0.

use crate::syntax::ast::BinOp;

#[inline(always)]
pub fn b2f(b: bool) -> f64 {
    // Branch-free: exactly 0.0 or 1.0.
    f64::from(u8::from(b))
}

#[inline(always)]
pub fn truthy(x: f64) -> bool {
    x != 0.0
}

#[inline(always)]
pub fn not(x: f64) -> f64 {
    b2f(x == 0.0)
}

/// `f64::min` with its unspecified cases fixed (so that the native code of
/// `vm::native` can compute exactly the same): NaN in `a` gives `b`, and
/// `b` only when strictly smaller, so a tie (`0.0` against `-0.0`) keeps `a`.
#[inline(always)]
pub fn min(a: f64, b: f64) -> f64 {
    if b < a || a.is_nan() {
        b
    } else {
        a
    }
}

/// As [`min`]: NaN in `a` gives `b`, a tie keeps `a`.
#[inline(always)]
pub fn max(a: f64, b: f64) -> f64 {
    if b > a || a.is_nan() {
        b
    } else {
        a
    }
}

#[inline(always)]
pub fn binary(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Lt => b2f(a < b),
        BinOp::Le => b2f(a <= b),
        BinOp::Gt => b2f(a > b),
        BinOp::Ge => b2f(a >= b),
        BinOp::Eq => b2f(a == b),
        BinOp::Ne => b2f(a != b),
        BinOp::And => b2f(truthy(a) && truthy(b)),
        BinOp::Or => b2f(truthy(a) || truthy(b)),
    }
}

/// Segment index `i` with `axis[i] <= x < axis[i+1]` (clamped to the ends).
#[inline]
fn segment(axis: &[f64], x: f64) -> usize {
    let n = axis.len();
    if n < 2 || x.is_nan() || x <= axis[0] {
        return 0;
    }
    if x >= axis[n - 1] {
        return n - 2;
    }
    // Binary search over a short sorted axis.
    let (mut lo, mut hi) = (0usize, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if axis[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Interpolation weight of `x` in segment `i`; clamped to [0, 1] unless extrapolating.
#[inline]
fn weight(axis: &[f64], i: usize, x: f64, extrapolate: bool) -> f64 {
    if axis.len() < 2 {
        return 0.0;
    }
    let w = (x - axis[i]) / (axis[i + 1] - axis[i]);
    if extrapolate {
        if w.is_nan() {
            0.0
        } else {
            w
        }
    } else if w > 1.0 {
        1.0
    } else if w > 0.0 {
        w
    } else {
        0.0
    }
}

/// 1-D linear interpolation (S8). Never panics on a verified table: `data.len() == axis.len() >= 1`.
#[inline(always)]
pub fn lookup1(axis: &[f64], data: &[f64], x: f64, extrapolate: bool) -> f64 {
    if axis.len() < 2 || data.len() < 2 {
        return data.first().copied().unwrap_or(0.0);
    }
    let i = segment(axis, x);
    let w = weight(axis, i, x, extrapolate);
    data[i] + w * (data[i + 1] - data[i])
}

/// 2-D bilinear interpolation; `data` row-major over the first axis.
#[inline(always)]
pub fn lookup2(ax: &[f64], ay: &[f64], data: &[f64], x: f64, y: f64, extrapolate: bool) -> f64 {
    let (nx, ny) = (ax.len(), ay.len());
    if nx == 0 || ny == 0 || data.len() < nx * ny {
        return 0.0;
    }
    let (i, wx) = if nx >= 2 {
        let i = segment(ax, x);
        (i, weight(ax, i, x, extrapolate))
    } else {
        (0, 0.0)
    };
    let (j, wy) = if ny >= 2 {
        let j = segment(ay, y);
        (j, weight(ay, j, y, extrapolate))
    } else {
        (0, 0.0)
    };
    let i1 = if nx >= 2 { i + 1 } else { i };
    let j1 = if ny >= 2 { j + 1 } else { j };
    let z00 = data[i * ny + j];
    let z01 = data[i * ny + j1];
    let z10 = data[i1 * ny + j];
    let z11 = data[i1 * ny + j1];
    let a = z00 + wy * (z01 - z00);
    let b = z10 + wy * (z11 - z10);
    a + wx * (b - a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_interpolates_and_clamps() {
        let ax = [0.0, 10.0, 20.0];
        let d = [0.0, 100.0, 50.0];
        assert_eq!(lookup1(&ax, &d, 5.0, false), 50.0);
        assert_eq!(lookup1(&ax, &d, -5.0, false), 0.0);
        assert_eq!(lookup1(&ax, &d, 25.0, false), 50.0);
        assert_eq!(lookup1(&ax, &d, 25.0, true), 25.0);
        assert_eq!(lookup1(&ax, &d, f64::NAN, false), 0.0);
    }

    #[test]
    fn lookup2_bilinear() {
        let ax = [0.0, 1.0];
        let ay = [0.0, 2.0];
        let d = [0.0, 2.0, 10.0, 12.0];
        assert_eq!(lookup2(&ax, &ay, &d, 0.5, 1.0, false), 6.0);
        assert_eq!(lookup2(&ax, &ay, &d, 9.0, 9.0, false), 12.0);
    }
}
