//! Text drawn on the CPU into the read-back image with the 8×8 bitmap font.

use image::{Rgba, RgbaImage};

/// Width and height in pixels of `text` drawn at `scale`.
pub fn text_size(text: &str, scale: u32) -> (u32, u32) {
    (8 * scale * text.chars().count() as u32, 8 * scale)
}

/// Draw `text` with its top-left corner at (x, y), each font pixel a
/// `scale × scale` block; characters outside ASCII draw as `?`. Clipped to
/// the image.
pub fn draw_text(img: &mut RgbaImage, x: u32, y: u32, text: &str, scale: u32, color: [u8; 3]) {
    let (w, h) = img.dimensions();
    for (n, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            b'?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let cx = x + 8 * scale * n as u32;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8u32 {
                // Bit 0 is the leftmost pixel of the row.
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = cx + col * scale + dx;
                        let py = y + row as u32 * scale + dy;
                        if px < w && py < h {
                            img.put_pixel(px, py, Rgba([color[0], color[1], color[2], 255]));
                        }
                    }
                }
            }
        }
    }
}

/// Blend a rectangle of `color` at `alpha` over the image (clipped).
pub fn fill_rect(img: &mut RgbaImage, x: u32, y: u32, w: u32, h: u32, color: [u8; 3], alpha: f32) {
    let (iw, ih) = img.dimensions();
    for py in y..(y + h).min(ih) {
        for px in x..(x + w).min(iw) {
            let p = img.get_pixel_mut(px, py);
            for (v, &c) in p.0.iter_mut().zip(&color) {
                let blended = f32::from(*v) * (1.0 - alpha) + f32::from(c) * alpha;
                *v = blended.round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_draw_and_differ() {
        let mut a = RgbaImage::new(40, 20);
        let mut b = RgbaImage::new(40, 20);
        draw_text(&mut a, 1, 1, "1", 2, [255, 255, 255]);
        draw_text(&mut b, 1, 1, "7", 2, [255, 255, 255]);
        let lit = |img: &RgbaImage| img.pixels().filter(|p| p.0[0] == 255).count();
        assert!(lit(&a) > 20 && lit(&b) > 20);
        assert_ne!(a, b);
        assert_eq!(text_size("t = 1.00 s", 2), (160, 16));
    }
}
