//! A 5 x 7 bitmap font for generated lettering and legends: upper-case letters, digits and a few
//! signs (lower case is drawn as upper case).

const GLYPHS: &[(char, [u8; 7])] = &[
    (
        'A',
        [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001],
    ),
    (
        'B',
        [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110],
    ),
    (
        'C',
        [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110],
    ),
    (
        'D',
        [0b11110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11110],
    ),
    (
        'E',
        [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111],
    ),
    (
        'F',
        [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000],
    ),
    (
        'G',
        [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111],
    ),
    (
        'H',
        [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001],
    ),
    (
        'I',
        [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
    ),
    (
        'J',
        [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100],
    ),
    (
        'K',
        [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001],
    ),
    (
        'L',
        [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111],
    ),
    (
        'M',
        [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001],
    ),
    (
        'N',
        [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001],
    ),
    (
        'O',
        [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110],
    ),
    (
        'P',
        [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000],
    ),
    (
        'Q',
        [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101],
    ),
    (
        'R',
        [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001],
    ),
    (
        'S',
        [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110],
    ),
    (
        'T',
        [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100],
    ),
    (
        'U',
        [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110],
    ),
    (
        'V',
        [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100],
    ),
    (
        'W',
        [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010],
    ),
    (
        'X',
        [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001],
    ),
    (
        'Y',
        [0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100, 0b00100],
    ),
    (
        'Z',
        [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111],
    ),
    (
        '0',
        [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110],
    ),
    (
        '1',
        [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
    ),
    (
        '2',
        [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111],
    ),
    (
        '3',
        [0b11110, 0b00001, 0b00001, 0b01110, 0b00001, 0b00001, 0b11110],
    ),
    (
        '4',
        [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010],
    ),
    (
        '5',
        [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110],
    ),
    (
        '6',
        [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110],
    ),
    (
        '7',
        [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000],
    ),
    (
        '8',
        [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110],
    ),
    (
        '9',
        [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100],
    ),
    ('-', [0, 0, 0, 0b11111, 0, 0, 0]),
    ('+', [0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0]),
    ('.', [0, 0, 0, 0, 0, 0b01100, 0b01100]),
    (',', [0, 0, 0, 0, 0b01100, 0b00100, 0b01000]),
    (':', [0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0]),
    (
        '(',
        [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010],
    ),
    (
        ')',
        [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000],
    ),
    (
        '>',
        [0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000],
    ),
    ('=', [0, 0, 0b11111, 0, 0b11111, 0, 0]),
    (
        '/',
        [0b00001, 0b00010, 0b00010, 0b00100, 0b01000, 0b01000, 0b10000],
    ),
    (
        '%',
        [0b11001, 0b11010, 0b00010, 0b00100, 0b01000, 0b01011, 0b10011],
    ),
    (
        '#',
        [0b01010, 0b11111, 0b01010, 0b01010, 0b01010, 0b11111, 0b01010],
    ),
];

/// The rows of a glyph (bit 4 is the leftmost column); unknown characters are blank.
pub fn glyph(c: char) -> [u8; 7] {
    let c = c.to_ascii_uppercase();
    GLYPHS
        .iter()
        .find(|(g, _)| *g == c)
        .map_or([0; 7], |(_, rows)| *rows)
}

/// The width in pixels of `text` at `scale` (6 columns a character, the last one's gap dropped).
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    (6 * n).saturating_sub(1) * scale
}

/// Draws `text` into an RGBA image of `width` columns, its top-left corner at `(x, y)`, each font
/// pixel a `scale` x `scale` block; clipped to the image.
pub fn draw_text(pixels: &mut [[u8; 4]], width: u32, x: i64, y: i64, scale: u32, text: &str, color: [u8; 4]) {
    let height = pixels.len() as i64 / width.max(1) as i64;
    for (k, c) in text.chars().enumerate() {
        let rows = glyph(c);
        let x0 = x + (6 * k as i64) * scale as i64;
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..5 {
                if bits & (0b10000 >> col) == 0 {
                    continue;
                }
                for dy in 0..scale as i64 {
                    for dx in 0..scale as i64 {
                        let px = x0 + col as i64 * scale as i64 + dx;
                        let py = y + r as i64 * scale as i64 + dy;
                        if px >= 0 && py >= 0 && px < width as i64 && py < height {
                            pixels[(py * width as i64 + px) as usize] = color;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letters_are_drawn_and_clipped() {
        let mut px = vec![[0u8; 4]; 20 * 10];
        draw_text(&mut px, 20, 1, 1, 1, "HI", [255; 4]);
        // H's left column, rows 1-7.
        assert!((1..8).all(|y| px[y * 20 + 1] == [255; 4]));
        assert_eq!(px[0], [0; 4]);
        // Clipped without a panic.
        draw_text(&mut px, 20, -3, 8, 2, "GRAPHICS", [9; 4]);
        assert_eq!(text_width("GRAPHICS", 2), 94);
        assert_eq!(glyph('g'), glyph('G'));
    }
}
