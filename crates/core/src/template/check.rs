use crate::InvalidInput;

/// Checks refractive indices: finite, positive, within `[1e-3, 1e3]`.
pub fn index(n: Real) -> Result<(), InvalidInput> {
    if !n.is_finite() {
        Err(InvalidInput::NonFinite)
    } else if !(n > 0.0) {
        Err(InvalidInput::NonPositiveIndex)
    } else if !(1e-3..=1e3).contains(&n) {
        Err(InvalidInput::IndexOutOfRange)
    } else {
        Ok(())
    }
}

/// Checks a glass index and its medium's.
pub fn indices(n_glass: Real, n_medium: Real) -> Result<(), InvalidInput> {
    index(n_glass)?;
    index(n_medium)
}

/// Checks a length: finite and positive.
pub fn length(x: Real) -> Result<(), InvalidInput> {
    if !x.is_finite() {
        Err(InvalidInput::NonFinite)
    } else if !(x > 0.0) {
        Err(InvalidInput::BadPrimitive)
    } else {
        Ok(())
    }
}
