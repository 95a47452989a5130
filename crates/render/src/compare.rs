//! Image comparison: mean FLIP (NVIDIA's perceptual metric, the `nv-flip` crate), PSNR, the
//! share of pixels with FLIP above 0.1, and the agreement of two class maps.

/// What a comparison measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Mean FLIP error, in `[0, 1]`.
    pub flip_mean: f64,
    /// PSNR of the sRGB bytes, dB (infinite for identical images).
    pub psnr_db: f64,
    /// The share of pixels with FLIP above 0.1.
    pub frac_flip_over_0_1: f64,
    /// The share of pixels whose class agrees, when two class maps were given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class_agreement: Option<f64>,
}

/// Why two images cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The sizes differ.
    #[error("the images differ in size: {0}x{1} against {2}x{3}")]
    Size(u32, u32, u32, u32),
    /// An image has no pixels, or its data does not match its size.
    #[error("an image is empty or its data does not match its size")]
    Empty,
}

/// Compares two RGBA8 images of the same size; returns the measures and the FLIP error map (one
/// value per pixel).
pub fn compare(
    reference: &[u8],
    candidate: &[u8],
    width: u32,
    height: u32,
) -> Result<(Comparison, Vec<f32>), CompareError> {
    let n = width as usize * height as usize;
    if n == 0 || reference.len() != 4 * n || candidate.len() != 4 * n {
        return Err(CompareError::Empty);
    }
    let rgb = |img: &[u8]| -> Vec<u8> { img.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let (r, c) = (rgb(reference), rgb(candidate));
    let mse = r
        .iter()
        .zip(&c)
        .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
        .sum::<f64>()
        / r.len() as f64;
    let psnr_db = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    let map = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(width, height, &r),
        nv_flip::FlipImageRgb8::with_data(width, height, &c),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let values = map.to_vec();
    let flip_mean = values.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    let over = values.iter().filter(|&&v| v > 0.1).count() as f64 / n as f64;
    Ok((
        Comparison {
            flip_mean,
            psnr_db,
            frac_flip_over_0_1: over,
            class_agreement: None,
        },
        values,
    ))
}

/// The share of pixels where two class maps agree, over the first `height` rows (the maps' legends
/// below are not compared).
pub fn class_agreement(a: &[u8], b: &[u8], width: u32, height: u32) -> Result<f64, CompareError> {
    let n = width as usize * height as usize;
    if n == 0 || a.len() < 4 * n || b.len() < 4 * n {
        return Err(CompareError::Empty);
    }
    let same = a[..4 * n]
        .chunks_exact(4)
        .zip(b[..4 * n].chunks_exact(4))
        .filter(|(x, y)| x == y)
        .count();
    Ok(same as f64 / n as f64)
}

/// The pixels where glass is: every pixel whose class in `classes` (the reference tracer's, row
/// major) is not [`crate::classmap::DIRECT`], and their neighbours within one pixel (the glass's
/// silhouette). Mean FLIP over a whole image hides the glass where most pixels never see it.
pub fn glass_mask(classes: &[u32], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    let glass = |x: usize, y: usize| {
        classes
            .get(y * w + x)
            .is_some_and(|c| *c != crate::classmap::DIRECT)
    };
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (x.saturating_sub(1)..(x + 2).min(w))
                .any(|xx| (y.saturating_sub(1)..(y + 2).min(h)).any(|yy| glass(xx, yy)))
        })
        .collect()
}

/// The mean of `values` over the pixels of `mask` (`None` where it holds none).
pub fn masked_mean(values: &[f32], mask: &[bool]) -> Option<f64> {
    let (sum, n) = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .fold((0.0f64, 0usize), |(s, n), (v, _)| (s + *v as f64, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The FLIP error map as an RGBA heat map (magma).
pub fn heatmap(values: &[f32], width: u32, height: u32) -> Vec<u8> {
    let img = nv_flip::FlipImageFloat::with_data(width, height, values);
    let rgb = img.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    rgb.chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect()
}
