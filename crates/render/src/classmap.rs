//! Class ids, shared by the tracer and the GPU renderer, and false-colour class maps with a legend.
use crate::font;

/// The class id of rays that meet no glass.
pub const DIRECT: u32 = 0;
/// The class id of paths not in the class sets: more events than enumerated, or through more than
/// one primitive.
pub const OTHER: u32 = u32::MAX;

/// The colour of a class in class maps: [`vitreous_core::classes::NO_GLASS`] is dark grey, others
/// cycle through a palette of distinct hues, by id.
pub fn color(id: u32) -> [u8; 4] {
    const PALETTE: [[u8; 3]; 12] = [
        [230, 25, 75],
        [60, 180, 75],
        [255, 225, 25],
        [0, 130, 200],
        [245, 130, 48],
        [145, 30, 180],
        [70, 240, 240],
        [240, 50, 230],
        [210, 245, 60],
        [250, 190, 212],
        [0, 128, 128],
        [170, 110, 40],
    ];
    if id == 0 {
        return [40, 40, 40, 255];
    }
    let c = PALETTE[(id as usize * 7) % PALETTE.len()];
    [c[0], c[1], c[2], 255]
}

/// An RGBA image of the class map (`ids` row-major), with a legend strip below it listing each
/// class present with its colour, label and share of the pixels.
pub fn render(ids: &[u32], width: u32, height: u32, labels: &dyn Fn(u32) -> String) -> (Vec<[u8; 4]>, u32) {
    let mut present: Vec<(u32, usize)> = Vec::new();
    for &id in ids {
        match present.iter_mut().find(|(i, _)| *i == id) {
            Some(p) => p.1 += 1,
            None => present.push((id, 1)),
        }
    }
    present.sort();
    let line = 12u32;
    let legend = line * present.len() as u32 + 4;
    let total_h = height + legend;
    let mut px = vec![[255u8; 4]; (width * total_h) as usize];
    for (k, &id) in ids.iter().enumerate() {
        px[k] = color(id);
    }
    for (row, (id, count)) in present.iter().enumerate() {
        let y = height + 2 + row as u32 * line;
        for dy in 0..9 {
            for dx in 0..9 {
                let (x, yy) = (2 + dx, y + dy);
                if x < width {
                    px[(yy * width + x) as usize] = color(*id);
                }
            }
        }
        let text = format!(
            "{} {} {:.1}%",
            id,
            labels(*id),
            100.0 * *count as f64 / ids.len().max(1) as f64
        );
        font::draw_text(&mut px, width, 14, y as i64 + 1, 1, &text, [0, 0, 0, 255]);
    }
    (px, total_h)
}
