//! Image comparison: mean FLIP (NVIDIA's perceptual metric, the `nv-flip` crate), PSNR, the
//! share of pixels with FLIP above 0.1, and the agreement of two class maps.

/// An RGBA8 image to compare: sRGB bytes, rows from the top, `4 * width * height` of them (what
/// the tracer's `rgba8()` and the renderer's frame hold).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgba8<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The bytes.
    pub bytes: &'a [u8],
}

impl<'a> Rgba8<'a> {
    /// The image of `bytes`, `width` x `height`.
    pub fn new(bytes: &'a [u8], width: u32, height: u32) -> Self {
        Self { width, height, bytes }
    }
}

/// A class map: one class id per pixel (the tracer's ids: [`crate::classmap::DIRECT`] where no
/// glass is met), rows from the top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassIds<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The ids.
    pub ids: &'a [u32],
}

impl<'a> ClassIds<'a> {
    /// The map of `ids`, `width` x `height`.
    pub fn new(ids: &'a [u32], width: u32, height: u32) -> Self {
        Self { width, height, ids }
    }
}

/// The FLIP error of each pixel, in `[0, 1]`, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct FlipMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The errors.
    pub values: Vec<f32>,
}

impl FlipMap {
    /// The mean error over the pixels of `mask` (`None` where it holds none, or it is of another
    /// size).
    pub fn mean_over(&self, mask: &GlassMask) -> Option<f64> {
        if (mask.width, mask.height) != (self.width, self.height) {
            return None;
        }
        masked_mean(&self.values, &mask.pixels)
    }

    /// The errors as an RGBA heat map (magma).
    pub fn heatmap(&self) -> Vec<u8> {
        heatmap(&self.values, self.width, self.height)
    }
}

/// Where glass is: every pixel whose class is not [`crate::classmap::DIRECT`], and its
/// neighbours within one pixel (the glass's silhouette). Mean FLIP over a whole image hides the
/// glass where most pixels never see it.
#[derive(Clone, Debug, PartialEq)]
pub struct GlassMask {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `true` where glass is, rows from the top.
    pub pixels: Vec<bool>,
}

impl GlassMask {
    /// The glass pixels of a class map (the reference tracer's).
    pub fn of(classes: ClassIds) -> Self {
        Self {
            width: classes.width,
            height: classes.height,
            pixels: glass_mask(classes.ids, classes.width, classes.height),
        }
    }

    /// The number of glass pixels.
    pub fn count(&self) -> usize {
        self.pixels.iter().filter(|&&g| g).count()
    }
}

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
    /// The error of each pixel.
    #[serde(skip)]
    pub flip: FlipMap,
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

/// Compares two RGBA8 images of the same size: the measures, and the FLIP error of each pixel.
pub fn compare(reference: Rgba8, candidate: Rgba8) -> Result<Comparison, CompareError> {
    let (width, height) = (reference.width, reference.height);
    if (candidate.width, candidate.height) != (width, height) {
        return Err(CompareError::Size(
            width,
            height,
            candidate.width,
            candidate.height,
        ));
    }
    let n = width as usize * height as usize;
    if n == 0 || reference.bytes.len() != 4 * n || candidate.bytes.len() != 4 * n {
        return Err(CompareError::Empty);
    }
    let rgb = |img: &[u8]| -> Vec<u8> { img.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let (r, c) = (rgb(reference.bytes), rgb(candidate.bytes));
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
    Ok(Comparison {
        flip_mean,
        psnr_db,
        frac_flip_over_0_1: over,
        class_agreement: None,
        flip: FlipMap {
            width,
            height,
            values,
        },
    })
}

/// The share of pixels where two class maps of the same size agree.
pub fn class_agreement(a: ClassIds, b: ClassIds) -> Result<f64, CompareError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(CompareError::Size(a.width, a.height, b.width, b.height));
    }
    let n = a.width as usize * a.height as usize;
    if n == 0 || a.ids.len() != n || b.ids.len() != n {
        return Err(CompareError::Empty);
    }
    let same = a.ids.iter().zip(b.ids).filter(|(x, y)| x == y).count();
    Ok(same as f64 / n as f64)
}

/// [`GlassMask::of`]'s pixels.
fn glass_mask(classes: &[u32], width: u32, height: u32) -> Vec<bool> {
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
fn masked_mean(values: &[f32], mask: &[bool]) -> Option<f64> {
    let (sum, n) = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .fold((0.0f64, 0usize), |(s, n), (v, _)| (s + *v as f64, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The FLIP error map as an RGBA heat map (magma).
fn heatmap(values: &[f32], width: u32, height: u32) -> Vec<u8> {
    let img = nv_flip::FlipImageFloat::with_data(width, height, values);
    let rgb = img.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    rgb.chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect()
}
