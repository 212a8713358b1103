//! Animated GIFs from RGB frames, in pure Rust: one fixed 255-colour palette (a 6×7×6 colour
//! cube and 3 greys; index 255 is transparent), a 32×32×32 lookup from colour to nearest palette
//! entry, and frames that store only the pixels that changed since the previous frame (the rest
//! transparent, cropped to the changed rectangle), so that a 30 s replay stays small.

use std::borrow::Cow;

/// The transparent palette index of every frame after the first.
const CLEAR: u8 = 255;

/// The palette, 256 RGB triples (the last unused: transparent).
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    let level = |k: usize, n: usize| (k * 255 / (n - 1)) as u8;
    for r in 0..6 {
        for g in 0..7 {
            for b in 0..6 {
                p.extend([level(r, 6), level(g, 7), level(b, 6)]);
            }
        }
    }
    // 252 colours; three greys between the cube's levels where text antialiasing lands.
    for v in [32u8, 96, 224] {
        p.extend([v, v, v]);
    }
    p.extend([0, 0, 0]); // CLEAR
    p
}

/// Nearest palette index for every 5-bit-per-channel colour.
fn lookup(palette: &[u8]) -> Vec<u8> {
    let mut lut = vec![0u8; 32 * 32 * 32];
    for (i, slot) in lut.iter_mut().enumerate() {
        let c = [(i >> 10) & 31, (i >> 5) & 31, i & 31].map(|v| (v * 255 / 31) as i32);
        let mut best = (i32::MAX, 0u8);
        for (k, p) in palette.chunks_exact(3).take(CLEAR as usize).enumerate() {
            let d: i32 = (0..3).map(|j| (c[j] - i32::from(p[j])).pow(2)).sum();
            if d < best.0 {
                best = (d, k as u8);
            }
        }
        *slot = best.1;
    }
    lut
}

/// Writes frames one by one into an animated GIF that loops for ever.
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    size: (u16, u16),
    lut: Vec<u8>,
    previous: Option<Vec<u8>>,
    frames: usize,
}

impl GifWriter {
    /// A GIF of `width` × `height` pixels.
    pub fn new(width: u32, height: u32) -> Result<GifWriter, String> {
        let size = (
            u16::try_from(width).map_err(|_| "a GIF is at most 65535 pixels wide")?,
            u16::try_from(height).map_err(|_| "a GIF is at most 65535 pixels high")?,
        );
        let palette = palette();
        let mut encoder =
            gif::Encoder::new(Vec::new(), size.0, size.1, &palette).map_err(|e| e.to_string())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        Ok(GifWriter {
            encoder,
            size,
            lut: lookup(&palette),
            previous: None,
            frames: 0,
        })
    }

    /// Adds a frame of RGB pixels (row-major, 3 bytes each) shown for `delay_cs` hundredths of a
    /// second.
    pub fn frame(&mut self, rgb: &[u8], delay_cs: u16) -> Result<(), String> {
        let (w, h) = (usize::from(self.size.0), usize::from(self.size.1));
        assert_eq!(rgb.len(), w * h * 3, "one RGB triple per pixel");
        let indices: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|c| {
                let k = (usize::from(c[0] >> 3) << 10)
                    | (usize::from(c[1] >> 3) << 5)
                    | usize::from(c[2] >> 3);
                self.lut[k]
            })
            .collect();
        let mut frame = gif::Frame {
            delay: delay_cs,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        };
        match &self.previous {
            None => {
                frame.width = self.size.0;
                frame.height = self.size.1;
                frame.buffer = Cow::Borrowed(&indices);
                self.encoder
                    .write_frame(&frame)
                    .map_err(|e| e.to_string())?;
            }
            Some(prev) => {
                // The rectangle of changed pixels (one pixel when nothing changed: a GIF frame
                // cannot be empty).
                let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
                for y in 0..h {
                    let row = &indices[y * w..(y + 1) * w];
                    let old = &prev[y * w..(y + 1) * w];
                    if let Some(first) = (0..w).find(|&x| row[x] != old[x]) {
                        let last = (0..w).rev().find(|&x| row[x] != old[x]).unwrap_or(first);
                        (x0, x1) = (x0.min(first), x1.max(last));
                        (y0, y1) = (y0.min(y), y1.max(y));
                    }
                }
                if x0 > x1 {
                    (x0, y0, x1, y1) = (0, 0, 0, 0);
                }
                let mut buffer = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let k = y * w + x;
                        buffer.push(if indices[k] == prev[k] {
                            CLEAR
                        } else {
                            indices[k]
                        });
                    }
                }
                frame.left = x0 as u16;
                frame.top = y0 as u16;
                frame.width = (x1 - x0 + 1) as u16;
                frame.height = (y1 - y0 + 1) as u16;
                frame.transparent = Some(CLEAR);
                frame.buffer = Cow::Owned(buffer);
                self.encoder
                    .write_frame(&frame)
                    .map_err(|e| e.to_string())?;
            }
        }
        self.previous = Some(indices);
        self.frames += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The finished file.
    pub fn finish(self) -> Result<Vec<u8>, String> {
        self.encoder.into_inner().map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_through_a_decoder() {
        let (w, h) = (40u32, 30u32);
        let mut g = GifWriter::new(w, h).unwrap();
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        g.frame(&rgb, 10).unwrap();
        // A red square, then nothing changes.
        for y in 5..10 {
            for x in 20..25 {
                let k = ((y * w + x) * 3) as usize;
                rgb[k..k + 3].copy_from_slice(&[255, 0, 0]);
            }
        }
        g.frame(&rgb, 10).unwrap();
        g.frame(&rgb, 10).unwrap();
        assert_eq!(g.frames(), 3);
        let bytes = g.finish().unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(bytes.as_slice()).unwrap();
        let mut canvas = vec![0u8; (w * h * 4) as usize];
        let mut n = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            // Composite the frame onto the canvas (transparent pixels keep what was there).
            for y in 0..usize::from(f.height) {
                for x in 0..usize::from(f.width) {
                    let s = (y * usize::from(f.width) + x) * 4;
                    if f.buffer[s + 3] == 0 {
                        continue;
                    }
                    let (cx, cy) = (x + usize::from(f.left), y + usize::from(f.top));
                    let t = (cy * w as usize + cx) * 4;
                    canvas[t..t + 4].copy_from_slice(&f.buffer[s..s + 4]);
                }
            }
            if n == 1 {
                assert_eq!((f.left, f.top, f.width, f.height), (20, 5, 5, 5), "cropped");
            }
            n += 1;
        }
        assert_eq!(n, 3);
        let px = |x: u32, y: u32| {
            let k = ((y * w + x) * 4) as usize;
            [canvas[k], canvas[k + 1], canvas[k + 2]]
        };
        assert_eq!(px(22, 7), [255, 0, 0]);
        assert_eq!(px(2, 2), [255, 255, 255]);
    }
}
