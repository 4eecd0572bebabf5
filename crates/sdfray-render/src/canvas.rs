//! 8-bit RGB images to compose: the shaded image, normal maps, heatmaps, the
//! colour bar with its labels, and the side-by-side mosaic of `sdfray
//! compare`. This module only draws; [`crate::output`] writes files.

use crate::colormap::ColorMap;
use crate::font;

/// An 8-bit sRGB image, row-major, pixel (0, 0) top-left.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[u8; 3]>,
}

/// Background of the panels around images (colour bars, labels).
pub const PANEL: [u8; 3] = [24, 24, 28];
/// Text colour on [`PANEL`].
pub const INK: [u8; 3] = [235, 235, 235];

impl Canvas {
    /// A canvas filled with `fill`.
    #[must_use]
    pub fn new(width: u32, height: u32, fill: [u8; 3]) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The pixel at `(x, y)`; panics outside the canvas.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets a pixel; does nothing outside the canvas.
    pub fn set(&mut self, x: u32, y: u32, rgb: [u8; 3]) {
        if x < self.width && y < self.height {
            self.pixels[y as usize * self.width as usize + x as usize] = rgb;
        }
    }

    /// Fills a rectangle, clipped to the canvas.
    pub fn fill_rect(&mut self, x: u32, y: u32, w: u32, h: u32, rgb: [u8; 3]) {
        for yy in y..y.saturating_add(h).min(self.height) {
            for xx in x..x.saturating_add(w).min(self.width) {
                self.set(xx, yy, rgb);
            }
        }
    }

    /// Copies `other` with its top-left corner at `(x, y)`, clipped.
    pub fn blit(&mut self, other: &Canvas, x: u32, y: u32) {
        for oy in 0..other.height {
            let ty = y + oy;
            if ty >= self.height {
                break;
            }
            for ox in 0..other.width {
                let tx = x + ox;
                if tx >= self.width {
                    break;
                }
                self.set(tx, ty, other.get(ox, oy));
            }
        }
    }

    /// Draws `text` with its top-left corner at `(x, y)` (see [`font`]).
    pub fn text(&mut self, x: u32, y: u32, text: &str, scale: u32, rgb: [u8; 3]) {
        font::rasterize(text, scale, |dx, dy| self.set(x + dx, y + dy, rgb));
    }

    /// The pixels as a flat `RGBRGB...` byte buffer.
    #[must_use]
    pub fn as_bytes(&self) -> Vec<u8> {
        self.pixels.iter().flatten().copied().collect()
    }
}

/// A font scale that suits an image `width` pixels wide: 1 up to ~300
/// pixels, 2 up to ~600, then one more step per 300 pixels, at most 4.
#[must_use]
pub fn label_scale(width: u32) -> u32 {
    (width / 300 + 1).clamp(1, 4)
}

/// A short label for a count: `1234`, `12.3k`, `4.56M`.
#[must_use]
pub fn format_count(v: f64) -> String {
    if !v.is_finite() {
        return "?".into();
    }
    if v.abs() < 10_000.0 {
        if v.fract() == 0.0 {
            format!("{v:.0}")
        } else if v.abs() < 10.0 {
            format!("{v:.2}")
        } else {
            format!("{v:.1}")
        }
    } else if v.abs() < 10_000_000.0 {
        format!("{:.1}k", v / 1000.0)
    } else {
        format!("{:.2}m", v / 1_000_000.0)
    }
}

/// A horizontal colour bar `width` pixels wide: the gradient from `min` to
/// `max` with tick marks, `min` under its left end, `max` under its right end,
/// the midpoint in the middle, and the quantity's name centred above.
#[must_use]
pub fn color_bar(width: u32, name: &str, min: f64, max: f64, map: ColorMap, scale: u32) -> Canvas {
    let pad = 4 * scale;
    let text_h = font::text_height(scale);
    let bar_h = 10 * scale;
    let tick = 3 * scale;
    let height = pad + text_h + pad + bar_h + tick + pad / 2 + text_h + pad;
    let mut c = Canvas::new(width, height, PANEL);

    let name_w = font::text_width(name, scale);
    c.text(width.saturating_sub(name_w) / 2, pad, name, scale, INK);

    let bar_x0 = pad;
    let bar_w = width.saturating_sub(2 * pad).max(2);
    let bar_y = pad + text_h + pad;
    for i in 0..bar_w {
        let u = i as f32 / (bar_w - 1) as f32;
        c.fill_rect(bar_x0 + i, bar_y, 1, bar_h, map.eval_u8(u));
    }

    // Ticks and labels at the ends and the middle; labels stay inside the canvas.
    let label_y = bar_y + bar_h + tick + pad / 2;
    let mid = (min + max) / 2.0;
    let marks = [(0.0, min), (0.5, mid), (1.0, max)];
    for (u, value) in marks {
        let x = bar_x0 + ((bar_w - 1) as f64 * u).round() as u32;
        c.fill_rect(
            x.saturating_sub(scale / 2),
            bar_y + bar_h,
            scale.max(1),
            tick,
            INK,
        );
        let label = format_count(value);
        let w = font::text_width(&label, scale);
        let lx = (x as i64 - w as i64 / 2)
            .clamp(pad as i64 / 2, width.saturating_sub(w + pad / 2) as i64)
            as u32;
        // The middle label is dropped when it would run into an end label.
        if u == 0.5 {
            let left_end = font::text_width(&format_count(min), scale) + pad * 2;
            let right_start =
                width.saturating_sub(font::text_width(&format_count(max), scale) + pad * 2);
            if lx < left_end || lx + w > right_start {
                continue;
            }
        }
        c.text(lx, label_y, &label, scale, INK);
    }
    c
}

/// One column of a mosaic: a label and images stacked under it.
#[derive(Debug, Clone)]
pub struct Panel {
    pub label: String,
    pub images: Vec<Canvas>,
}

/// Lays panels out in a grid (at most `max_columns` per row), each under its
/// label, and a footer (usually a shared colour bar) across the bottom.
#[must_use]
pub fn mosaic(panels: &[Panel], footer: Option<&Canvas>, max_columns: usize, scale: u32) -> Canvas {
    let gap = 4 * scale;
    let label_h = font::text_height(scale) + 2 * gap;
    let cell_w = panels
        .iter()
        .map(|p| {
            let img_w = p.images.iter().map(|i| i.width).max().unwrap_or(0);
            img_w.max(font::text_width(&p.label, scale) + 2 * gap)
        })
        .max()
        .unwrap_or(1);
    let cell_h = panels
        .iter()
        .map(|p| label_h + p.images.iter().map(|i| i.height + gap).sum::<u32>())
        .max()
        .unwrap_or(1);
    let columns = panels.len().clamp(1, max_columns.max(1)) as u32;
    let rows = (panels.len() as u32).div_ceil(columns).max(1);
    let grid_w = gap + columns * (cell_w + gap);
    let footer_w = footer.map_or(0, |f| f.width + 2 * gap);
    let width = grid_w.max(footer_w);
    let footer_h = footer.map_or(0, |f| f.height + gap);
    let height = gap + rows * cell_h + footer_h;
    let mut c = Canvas::new(width, height, PANEL);
    for (i, p) in panels.iter().enumerate() {
        let col = i as u32 % columns;
        let row = i as u32 / columns;
        let x0 = gap + col * (cell_w + gap);
        let mut y = gap + row * cell_h;
        let lw = font::text_width(&p.label, scale);
        c.text(
            x0 + cell_w.saturating_sub(lw) / 2,
            y + gap,
            &p.label,
            scale,
            INK,
        );
        y += label_h;
        for img in &p.images {
            c.blit(img, x0 + (cell_w - img.width) / 2, y);
            y += img.height + gap;
        }
    }
    if let Some(f) = footer {
        c.blit(f, (width - f.width) / 2, gap + rows * cell_h);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_short() {
        assert_eq!(format_count(0.0), "0");
        assert_eq!(format_count(256.0), "256");
        assert_eq!(format_count(3.25), "3.25");
        assert_eq!(format_count(42.5), "42.5");
        assert_eq!(format_count(12_345.0), "12.3k");
        assert_eq!(format_count(12_345_678.0), "12.35m");
    }

    #[test]
    fn color_bar_runs_from_the_first_to_the_last_colour() {
        let bar = color_bar(200, "evals", 0.0, 100.0, ColorMap::Viridis, 1);
        assert_eq!(bar.width, 200);
        // Somewhere in the bar row the leftmost and rightmost colours appear.
        let row: Vec<[u8; 3]> = (0..bar.width).map(|x| bar.get(x, 4 + 7 + 4 + 5)).collect();
        assert!(row.contains(&ColorMap::Viridis.eval_u8(0.0)));
        assert!(row.contains(&ColorMap::Viridis.eval_u8(1.0)));
        // Labels are drawn (ink appears below the bar).
        let ink = bar.pixels.iter().filter(|&&p| p == INK).count();
        assert!(ink > 50, "{ink} ink pixels");
    }

    #[test]
    fn mosaic_holds_every_panel() {
        let a = Canvas::new(10, 8, [255, 0, 0]);
        let b = Canvas::new(10, 8, [0, 255, 0]);
        let panels = vec![
            Panel {
                label: "a".into(),
                images: vec![a.clone(), b.clone()],
            },
            Panel {
                label: "b".into(),
                images: vec![b, a],
            },
        ];
        let m = mosaic(&panels, None, 4, 1);
        let reds = m.pixels.iter().filter(|&&p| p == [255, 0, 0]).count();
        let greens = m.pixels.iter().filter(|&&p| p == [0, 255, 0]).count();
        assert_eq!((reds, greens), (160, 160));
    }
}
