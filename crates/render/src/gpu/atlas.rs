//! Where each class's layer is drawn: a tile per drawn slot, as large as the slot's pixels (its
//! bounds in the classification), packed in shelves onto a page about as wide as it is high.
//! Every tile of a page is drawn in one render pass and one compositing pass reads them all, so a
//! frame's passes do not grow with the number of classes: a second page is started only past
//! [`PAGE_TEXELS`] (or the adapter's largest texture).

/// The most texels of one page (12 bytes each: a half-float colour and a depth): 384 MiB.
pub const PAGE_TEXELS: u64 = 32 << 20;

/// A slot's tile: its place on a page and the frame pixels it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// The page (a layer of the atlas texture).
    pub page: u32,
    /// Its top-left corner on the page.
    pub x: u32,
    /// Its top-left corner on the page.
    pub y: u32,
    /// The frame pixels it holds: `[x0, y0, x1, y1)`.
    pub bounds: [u32; 4],
}

impl Tile {
    /// Width.
    pub fn width(&self) -> u32 {
        self.bounds[2] - self.bounds[0]
    }

    /// Height.
    pub fn height(&self) -> u32 {
        self.bounds[3] - self.bounds[1]
    }

    /// What to add to a frame pixel to find it on the page.
    pub fn offset(&self) -> [i32; 2] {
        [
            self.x as i32 - self.bounds[0] as i32,
            self.y as i32 - self.bounds[1] as i32,
        ]
    }
}

/// The tiles of a frame's slots.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Atlas {
    /// The size of every page.
    pub page_size: (u32, u32),
    /// The number of pages (at least 1).
    pub pages: u32,
    /// Per slot, its tile (`None`: nothing drawn, as for the background).
    pub tiles: Vec<Option<Tile>>,
}

impl Atlas {
    /// Packs a tile for each slot with `Some` bounds (non-empty, inside the `frame` size) onto
    /// pages as wide as the square root of the tiles' area (at least the frame's width, at most
    /// `max_dim`) and as high as the tallest page needs (at most `max_dim` and [`PAGE_TEXELS`]):
    /// the tallest first, left to right in shelves, a new page when a shelf does not fit.
    pub fn pack(bounds: &[Option<[u32; 4]>], frame: (u32, u32), max_dim: u32) -> Self {
        let clip = |b: [u32; 4]| {
            let [x0, y0, x1, y1] = b;
            let (x1, y1) = (x1.min(frame.0), y1.min(frame.1));
            (x1 > x0 && y1 > y0).then_some([x0, y0, x1, y1])
        };
        let wanted: Vec<Option<[u32; 4]>> = bounds.iter().map(|b| b.and_then(clip)).collect();
        let max_dim = max_dim.max(1);
        let area: u64 = wanted
            .iter()
            .flatten()
            .map(|b| (b[2] - b[0]) as u64 * (b[3] - b[1]) as u64)
            .sum();
        let width = ((area as f64).sqrt().ceil() as u32)
            .max(frame.0)
            .clamp(1, max_dim);
        let max_height = (PAGE_TEXELS / width as u64).clamp(frame.1 as u64, max_dim as u64) as u32;
        let page_size = (width, max_height);
        let mut used = 1u32;
        let mut order: Vec<usize> = (0..wanted.len()).filter(|&s| wanted[s].is_some()).collect();
        let height = |s: usize| wanted[s].map_or(0, |b| b[3] - b[1]);
        order.sort_by(|&a, &b| height(b).cmp(&height(a)).then(a.cmp(&b)));
        let mut tiles = vec![None; wanted.len()];
        let (mut page, mut x, mut y, mut shelf) = (0u32, 0u32, 0u32, 0u32);
        for s in order {
            let Some(b) = wanted[s] else { continue };
            let (w, h) = ((b[2] - b[0]).min(page_size.0), (b[3] - b[1]).min(page_size.1));
            if x + w > page_size.0 {
                (x, y, shelf) = (0, y + shelf, 0);
            }
            if y + h > page_size.1 {
                (page, x, y, shelf) = (page + 1, 0, 0, 0);
            }
            tiles[s] = Some(Tile {
                page,
                x,
                y,
                bounds: [b[0], b[1], b[0] + w, b[1] + h],
            });
            x += w;
            shelf = shelf.max(h);
            used = used.max(y + h);
        }
        Self {
            page_size: (page_size.0, used.max(if page > 0 { page_size.1 } else { 1 })),
            pages: page + 1,
            tiles,
        }
    }

    /// The tiles on `page`, by slot.
    pub fn on_page(&self, page: u32) -> impl Iterator<Item = (u32, Tile)> + '_ {
        self.tiles
            .iter()
            .enumerate()
            .filter_map(move |(s, t)| t.filter(|t| t.page == page).map(|t| (s as u32, t)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn overlap(a: &Tile, b: &Tile) -> bool {
        a.page == b.page
            && a.x < b.x + b.width()
            && b.x < a.x + a.width()
            && a.y < b.y + b.height()
            && b.y < a.y + a.height()
    }

    #[test]
    fn tiles_hold_their_pixels_on_the_page_without_overlapping() {
        // Slots of every size up to the whole frame, some empty, some past its edge.
        let frame = (300, 200);
        let mut bounds = vec![None, Some([0, 0, 0, 5]), Some([10, 10, 400, 90])];
        for k in 0..60u32 {
            let (x0, y0) = ((k * 37) % 290, (k * 53) % 190);
            bounds.push(Some([x0, y0, x0 + 1 + (k * 71) % 300, y0 + 1 + (k * 29) % 200]));
        }
        bounds.push(Some([0, 0, 300, 200]));
        let atlas = Atlas::pack(&bounds, frame, 8192);
        assert!(
            atlas.tiles[0].is_none() && atlas.tiles[1].is_none(),
            "empty slots get no tile"
        );
        let tiles: Vec<Tile> = atlas.tiles.iter().flatten().copied().collect();
        assert_eq!(tiles.len(), bounds.len() - 2);
        for (s, t) in atlas.tiles.iter().enumerate() {
            let Some(t) = t else { continue };
            let b = bounds[s].unwrap();
            // The whole of the slot's pixels inside the frame.
            assert_eq!(
                t.bounds,
                [b[0], b[1], b[2].min(frame.0), b[3].min(frame.1)],
                "slot {s}"
            );
            assert!(t.x + t.width() <= atlas.page_size.0 && t.y + t.height() <= atlas.page_size.1);
            assert!(t.page < atlas.pages);
        }
        for (i, a) in tiles.iter().enumerate() {
            for b in &tiles[i + 1..] {
                assert!(!overlap(a, b), "{a:?} overlaps {b:?}");
            }
        }
        // Shelves fill pages: the tiles' area over the pages' is not wasted past a factor of 3.
        let area: u64 = tiles.iter().map(|t| (t.width() * t.height()) as u64).sum();
        let pages = atlas.pages as u64 * (frame.0 * frame.1) as u64;
        assert!(
            pages <= 3 * area + (frame.0 * frame.1) as u64,
            "{} pages for {area} px",
            atlas.pages
        );
        let on: usize = (0..atlas.pages).map(|p| atlas.on_page(p).count()).sum();
        assert_eq!(on, tiles.len());
    }
}
