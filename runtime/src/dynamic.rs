//! Helpers of the dynamic API: slices to fixed-size arrays and back.

/// A slice as a fixed-size array reference; panics with the expected length otherwise.
pub fn fixed<const N: usize>(v: &[f64]) -> &[f64; N] {
    match v.try_into() {
        Ok(a) => a,
        Err(_) => panic!("expected {N} values, got {}", v.len()),
    }
}

/// Copies an `R × C` matrix into a row-major slice.
pub fn matrix_out<const R: usize, const C: usize>(m: &[[f64; C]; R], out: &mut [f64]) {
    assert_eq!(out.len(), R * C, "matrix output needs {} values", R * C);
    for (i, row) in m.iter().enumerate() {
        out[i * C..(i + 1) * C].copy_from_slice(row);
    }
}
