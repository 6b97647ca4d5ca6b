//! The elimination of `E_k` from a transition `E_k x_{k+1} + M_k z_k = b_k`: `x_{k+1} = F_k
//! z_k + c_k` with `F_k = -E_k^-1 M_k`, `c_k = E_k^-1 b_k`, by Gauss-Jordan elimination of the
//! augmented rows `[E | M | b]` ([`eliminate`]).
//!
//! Where the structural pattern of `E_k` is upper triangular with its diagonal (the MPC's
//! trapezoidal dynamics: each attitude and position row couples the next angular and linear
//! velocities; the identity of the arm-aware dynamics), partial pivoting always picks the
//! diagonal and every entry below it stays zero, so the elimination visits only the entries
//! its pattern can fill ([`Pattern`], made once at set-up): the same operations on the
//! non-zeros, the same bits as the dense elimination, without its passes over zeros.

use super::{above, Stage, PIVOT_MIN};

/// The structure of one transition's augmented rows `[E | M | b]` (n x (n + nv + 1),
/// row-major), found at set-up.
#[derive(Debug, Clone, Default)]
pub(super) struct Pattern {
    /// `E`'s pattern is upper triangular with its diagonal: the sparse elimination applies.
    triangular: bool,
    /// Per row, the columns its entries can occupy during and after the elimination
    /// (ascending): `cols[start[r]..start[r + 1]]`.
    start: Vec<usize>,
    cols: Vec<usize>,
    /// Per column `j < n` of `E`, the rows above the diagonal that can hold an entry there
    /// when column `j` is eliminated: `above_rows[above_start[j]..above_start[j + 1]]`.
    above_start: Vec<usize>,
    above_rows: Vec<usize>,
    /// Per column `j` of `F` (`nv`), the rows that can hold an entry (ascending):
    /// `f_rows[f_start[j]..f_start[j + 1]]`.
    f_start: Vec<usize>,
    f_rows: Vec<usize>,
}

impl Pattern {
    /// Whether the sparse elimination applies.
    #[cfg(test)]
    pub(super) fn is_triangular(&self) -> bool {
        self.triangular
    }

    /// The pattern of `n` augmented rows of `width = n + nv + 1` columns with structural
    /// entries at the flat indices `entries` (`b`, the last column, counts as structural).
    pub(super) fn new(n: usize, width: usize, entries: impl IntoIterator<Item = usize>) -> Self {
        if n == 0 {
            return Self::default();
        }
        let mut nz = vec![false; n * width];
        for idx in entries {
            nz[idx] = true;
        }
        for r in 0..n {
            nz[r * width + width - 1] = true;
        }
        let triangular = (0..n).all(|r| nz[r * width + r] && (0..r).all(|j| !nz[r * width + j]));
        if !triangular {
            return Self::default();
        }
        // Symbolic elimination: at step `col`, every row with an entry in column `col` takes
        // row `col`'s pattern from `col` on (row `col` itself is not changed before its step:
        // it has no entry left of the diagonal).
        let mut above_start = vec![0];
        let mut above_rows = Vec::new();
        for col in 0..n {
            for r in 0..col {
                if nz[r * width + col] {
                    above_rows.push(r);
                    for j in col..width {
                        if nz[col * width + j] {
                            nz[r * width + j] = true;
                        }
                    }
                }
            }
            above_start.push(above_rows.len());
        }
        let mut start = vec![0];
        let mut cols = Vec::new();
        for r in 0..n {
            cols.extend((0..width).filter(|&j| nz[r * width + j]));
            start.push(cols.len());
        }
        let nv = width - n - 1;
        let mut f_start = vec![0];
        let mut f_rows = Vec::new();
        for j in 0..nv {
            f_rows.extend((0..n).filter(|&r| nz[r * width + n + j]));
            f_start.push(f_rows.len());
        }
        Self {
            triangular,
            start,
            cols,
            above_start,
            above_rows,
            f_start,
            f_rows,
        }
    }
}

/// Solves `E x_{k+1} = b - M z_k` for `F = -E^-1 M`, `c = E^-1 b` (partial pivoting) and
/// records the non-zeros of F by column (ascending rows).
pub(super) fn eliminate(st: &mut Stage) -> Result<(), &'static str> {
    let n = st.nx1;
    if n == 0 {
        return Ok(());
    }
    if st.transition.triangular {
        eliminate_triangular(st)
    } else {
        eliminate_dense(st)
    }
}

/// `|pivot|` against the largest entry of its row in `E`: an error when `E` is singular.
fn check_pivot(best: f64, row_scale: f64) -> Result<(), &'static str> {
    if !above(best, PIVOT_MIN * row_scale) || !best.is_finite() {
        return Err("singular dynamics");
    }
    Ok(())
}

/// [`eliminate`] over the entries of [`Pattern`] (upper triangular `E`).
fn eliminate_triangular(st: &mut Stage) -> Result<(), &'static str> {
    let Stage {
        nx1: n,
        aug_raw,
        aug,
        fc,
        c,
        fcol_start,
        fcol_row,
        fcol_val,
        transition: pat,
        ..
    } = st;
    let n = *n;
    let width = aug.len() / n;
    for r in 0..n {
        for &j in &pat.cols[pat.start[r]..pat.start[r + 1]] {
            aug[r * width + j] = aug_raw[r * width + j];
        }
    }
    for col in 0..n {
        // The pivot is the diagonal: every entry below it is zero.
        let row = &pat.cols[pat.start[col]..pat.start[col + 1]];
        let best = aug[col * width + col].abs();
        let row_scale = row
            .iter()
            .take_while(|&&j| j < n)
            .map(|&j| aug[col * width + j].abs())
            .fold(0.0, f64::max);
        check_pivot(best, row_scale)?;
        let d = 1.0 / aug[col * width + col];
        for &j in row {
            aug[col * width + j] *= d;
        }
        for &r in &pat.above_rows[pat.above_start[col]..pat.above_start[col + 1]] {
            let factor = aug[r * width + col];
            if factor != 0.0 {
                let (top, bottom) = aug.split_at_mut(col * width);
                let target = &mut top[r * width..(r + 1) * width];
                for &j in row {
                    target[j] -= factor * bottom[j];
                }
            }
        }
    }
    let f_rows = |j: usize| {
        pat.f_rows[pat.f_start[j]..pat.f_start[j + 1]]
            .iter()
            .copied()
    };
    record(aug, n, f_rows, fc, c, (fcol_start, fcol_row, fcol_val));
    Ok(())
}

/// [`eliminate`] over every entry (any non-singular `E`).
pub(super) fn eliminate_dense(st: &mut Stage) -> Result<(), &'static str> {
    let n = st.nx1;
    let nv = st.nu + st.nx;
    let width = n + nv + 1;
    st.aug.copy_from_slice(&st.aug_raw);
    let a = &mut st.aug;
    for col in 0..n {
        let mut piv = col;
        let mut best = a[col * width + col].abs();
        for r in col + 1..n {
            let v = a[r * width + col].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        let row_scale = (0..n).map(|j| a[piv * width + j].abs()).fold(0.0, f64::max);
        check_pivot(best, row_scale)?;
        if piv != col {
            for j in 0..width {
                a.swap(col * width + j, piv * width + j);
            }
        }
        let d = 1.0 / a[col * width + col];
        for j in col..width {
            a[col * width + j] *= d;
        }
        for r in 0..n {
            if r != col {
                let factor = a[r * width + col];
                if factor != 0.0 {
                    for j in col..width {
                        a[r * width + j] -= factor * a[col * width + j];
                    }
                }
            }
        }
    }
    let Stage {
        aug,
        fc,
        c,
        fcol_start,
        fcol_row,
        fcol_val,
        ..
    } = st;
    record(aug, n, |_| 0..n, fc, c, (fcol_start, fcol_row, fcol_val));
    Ok(())
}

/// Reads `F = -(the M part)` (by columns into `fc`, and its non-zeros per column in ascending
/// rows into `fcol = (start, row, value)`) and `c` (the last column) from the `n` eliminated
/// augmented rows `aug`; `rows(j)`: the rows that can hold an entry of column j of F
/// (ascending).
fn record<I: Iterator<Item = usize>>(
    aug: &[f64],
    n: usize,
    rows: impl Fn(usize) -> I,
    fc: &mut [f64],
    c: &mut [f64],
    (fcol_start, fcol_row, fcol_val): (&mut [usize], &mut [usize], &mut [f64]),
) {
    let width = aug.len() / n;
    let nv = width - n - 1;
    let mut e = 0;
    for j in 0..nv {
        fcol_start[j] = e;
        for r in rows(j) {
            let v = -aug[r * width + n + j];
            fc[j * n + r] = v;
            if v != 0.0 {
                fcol_row[e] = r;
                fcol_val[e] = v;
                e += 1;
            }
        }
    }
    fcol_start[nv] = e;
    for (r, cr) in c.iter_mut().enumerate() {
        *cr = aug[r * width + width - 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stage with `n` states, `nv` stage variables and the augmented rows `aug`.
    fn stage(n: usize, nv: usize, aug: &[f64]) -> Stage {
        let width = n + nv + 1;
        let entries = (0..n * width).filter(|&i| aug[i] != 0.0);
        Stage {
            nu: nv,
            nx: 0,
            nx1: n,
            aug_raw: aug.to_vec(),
            aug: vec![0.0; aug.len()],
            c: vec![0.0; n],
            fcol_start: vec![0; nv + 1],
            fcol_row: vec![0; n * nv],
            fcol_val: vec![0.0; n * nv],
            fc: vec![0.0; n * nv],
            transition: Pattern::new(n, width, entries),
            ..Stage::default()
        }
    }

    #[test]
    fn the_triangular_elimination_matches_the_dense_one_bit_for_bit() {
        // E upper triangular with fill-in (row 0 couples 1 and 2, row 1 couples 2), M sparse.
        #[rustfmt::skip]
        let aug = [
            2.0, -0.3, 0.7,   1.5, 0.0, -1.0,  4.0,
            0.0,  1.0, -0.25, 0.0, 2.0,  0.0, -1.0,
            0.0,  0.0, 0.5,   0.0, 0.0,  3.0,  0.5,
        ];
        let mut tri = stage(3, 3, &aug);
        assert!(tri.transition.triangular);
        let mut dense = tri.clone();
        eliminate_triangular(&mut tri).unwrap();
        eliminate_dense(&mut dense).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // Equal values (the dense elimination writes F's structural zeros as -0).
        assert_eq!(tri.fc, dense.fc);
        assert_eq!(bits(&tri.c), bits(&dense.c));
        assert_eq!(tri.fcol_start, dense.fcol_start);
        assert_eq!(tri.fcol_row, dense.fcol_row);
        assert_eq!(bits(&tri.fcol_val), bits(&dense.fcol_val));
        // Known answers: E F = -M and E c = b.
        let (n, nv, width) = (3, 3, 7);
        for r in 0..n {
            for j in 0..=nv {
                let ex: f64 = (0..n)
                    .map(|q| {
                        let x = if j < nv { tri.fc[j * n + q] } else { tri.c[q] };
                        aug[r * width + q] * x
                    })
                    .sum();
                let want = if j < nv {
                    -aug[r * width + n + j]
                } else {
                    aug[r * width + width - 1]
                };
                assert!(
                    (ex - want).abs() < 1e-14,
                    "row {r} column {j}: {ex} against {want}"
                );
            }
        }
        // Row 2 of M reaches row 0 only through the fill-in of the elimination.
        assert!(tri.fc[2 * n] != 0.0);
    }

    #[test]
    fn a_singular_triangular_transition_is_rejected() {
        #[rustfmt::skip]
        let aug = [
            1e-20, 2.0, 1.0, 0.0,
            0.0,   1.0, 0.0, 1.0,
        ];
        let mut st = stage(2, 1, &aug);
        assert!(st.transition.triangular);
        assert_eq!(eliminate_triangular(&mut st), Err("singular dynamics"));
    }

    #[test]
    fn a_lower_entry_takes_the_dense_elimination() {
        let aug = [1.0, 0.0, 1.0, 0.0, 0.5, 1.0, 0.0, 1.0];
        let st = stage(2, 1, &aug);
        assert!(!st.transition.triangular);
    }
}
