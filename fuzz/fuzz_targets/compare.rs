//! The image comparison on arbitrary sizes and bytes: an error for mismatched or impossible sizes,
//! else finite metrics; never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let (w, h) = (data[0] as u32 % 33, data[1] as u32 % 33);
    let rest = &data[4..];
    let half = rest.len() / 2;
    let (a, b) = rest.split_at(half);
    let b = if data[2] % 2 == 0 {
        &b[..a.len().min(b.len())]
    } else {
        b
    };
    use vitreous_render::compare::{Rgba8, compare};
    // Sizes of the two images from the same bytes, equal or not.
    let h2 = if data[3] % 4 == 0 { h + 1 } else { h };
    if let Ok(m) = compare(Rgba8::new(a, w, h), Rgba8::new(b, w, h2)) {
        assert!(m.flip_mean.is_finite() && m.flip_mean >= 0.0, "{m:?}");
    }
});
