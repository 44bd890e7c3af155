//! An 8-bit RGB image, PNG encoding and decoding.

use std::io::{self, Write};

use crate::error::RenderError;

/// An 8-bit sRGB image, row-major from the top-left corner, 3 bytes (R, G, B) per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl Image {
    /// A `width × height` image filled with `color`.
    pub fn new(width: u32, height: u32, color: [u8; 3]) -> Image {
        let n = width as usize * height as usize;
        let mut pixels = Vec::with_capacity(3 * n);
        for _ in 0..n {
            pixels.extend_from_slice(&color);
        }
        Image {
            width,
            height,
            pixels,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The raw RGB bytes, row-major, 3 per pixel.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// The colour at pixel (x, y); `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]])
    }

    /// Sets pixel (x, y) (ignored outside the image).
    pub fn set(&mut self, x: u32, y: u32, color: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.pixels[i..i + 3].copy_from_slice(&color);
        }
    }

    /// Mixes `color` into pixel (x, y) with opacity `alpha` in [0, 1] (ignored outside).
    pub fn blend(&mut self, x: i64, y: i64, color: [u8; 3], alpha: f32) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        let a = alpha.clamp(0.0, 1.0);
        for (k, &c) in color.iter().enumerate() {
            let old = f32::from(self.pixels[i + k]);
            self.pixels[i + k] = (old + (f32::from(c) - old) * a).round() as u8;
        }
    }

    /// Fills the rectangle [x0, x1) × [y0, y1) (clipped to the image).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 3]) {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        for y in y0.max(0)..y1.min(h) {
            for x in x0.max(0)..x1.min(w) {
                self.set(x as u32, y as u32, color);
            }
        }
    }

    /// Copies `other` with its top-left corner at (x, y) (clipped).
    pub fn paste(&mut self, other: &Image, x: u32, y: u32) {
        for j in 0..other.height {
            for i in 0..other.width {
                if let Some(c) = other.get(i, j) {
                    self.set(x + i, y + j, c);
                }
            }
        }
    }

    /// Builds an image from raw RGB bytes; `None` unless `pixels.len() == 3 · width · height`.
    pub fn from_rgb(width: u32, height: u32, pixels: Vec<u8>) -> Option<Image> {
        (pixels.len() == 3 * width as usize * height as usize).then_some(Image {
            width,
            height,
            pixels,
        })
    }

    /// Encodes the image as an 8-bit RGB PNG.
    pub fn write_png(&self, out: &mut dyn Write) -> io::Result<()> {
        let mut encoder = png::Encoder::new(out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let to_io = |e: png::EncodingError| match e {
            png::EncodingError::IoError(e) => e,
            other => io::Error::other(other),
        };
        let mut writer = encoder.write_header().map_err(to_io)?;
        writer.write_image_data(&self.pixels).map_err(to_io)?;
        writer.finish().map_err(to_io)
    }

    /// Decodes a PNG (any colour type and bit depth; alpha is dropped, grey is expanded to
    /// RGB, 16-bit samples are cut to 8 bits).
    pub fn decode_png(bytes: &[u8]) -> Result<Image, RenderError> {
        let bad = |e: png::DecodingError| RenderError::Png(e.to_string());
        let mut decoder = png::Decoder::new(io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info().map_err(bad)?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| RenderError::Png("image too large".into()))?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(bad)?;
        buf.truncate(info.buffer_size());
        let channels = match info.color_type {
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Indexed => {
                return Err(RenderError::Png("indexed colour was not expanded".into()));
            }
        };
        let mut pixels = Vec::with_capacity(3 * info.width as usize * info.height as usize);
        for row in buf.chunks_exact(info.line_size) {
            for px in row[..channels * info.width as usize].chunks_exact(channels) {
                if channels < 3 {
                    pixels.extend_from_slice(&[px[0]; 3]);
                } else {
                    pixels.extend_from_slice(&px[..3]);
                }
            }
        }
        Image::from_rgb(info.width, info.height, pixels)
            .ok_or_else(|| RenderError::Png("decoded size mismatch".into()))
    }
}

/// The supersampling factor to use for a `w × h` pixel canvas at `bytes` bytes per sample:
/// `wanted`, lowered (to 1 at least) until the canvas holds at most 2²⁸ bytes.
pub(crate) fn fit_supersample(wanted: usize, w: usize, h: usize, bytes: usize) -> usize {
    let mut s = wanted.max(1);
    while s > 1 && (w * s).saturating_mul(h * s).saturating_mul(bytes) > 1 << 28 {
        s -= 1;
    }
    s
}

/// A supersampled drawing surface: `s × s` samples per final pixel, resolved into an
/// [`Image`] by averaging.
pub(crate) struct Canvas {
    pub width: usize,
    pub height: usize,
    pub samples: Vec<[u8; 3]>,
}

impl Canvas {
    /// A canvas of `width × height` samples filled with `color`.
    pub fn new(width: usize, height: usize, color: [u8; 3]) -> Canvas {
        Canvas {
            width,
            height,
            samples: vec![color; width * height],
        }
    }

    /// Mixes `color` with opacity `alpha` into every sample of the triangle `v` (sample
    /// units).
    pub fn fill(&mut self, v: [[f64; 2]; 3], color: [u8; 3], alpha: f32) {
        let (w, h) = (self.width, self.height);
        let samples = &mut self.samples;
        if alpha >= 1.0 {
            crate::raster::fill_triangle(v, w, h, |x, y, _| samples[y * w + x] = color);
        } else {
            let a = alpha.max(0.0);
            crate::raster::fill_triangle(v, w, h, |x, y, _| {
                let old = &mut samples[y * w + x];
                for k in 0..3 {
                    let o = f32::from(old[k]);
                    old[k] = (o + (f32::from(color[k]) - o) * a).round() as u8;
                }
            });
        }
    }

    /// Draws the segment a–b `width` samples wide with square caps (see
    /// [`crate::raster::segment_quad`]).
    pub fn stroke(&mut self, a: [f64; 2], b: [f64; 2], width: f64, color: [u8; 3], alpha: f32) {
        if let Some(quad) = crate::raster::segment_quad(a, b, width) {
            self.fill(quad[0], color, alpha);
            self.fill(quad[1], color, alpha);
        }
    }

    /// Averages `s × s` blocks into an image of `width / s × height / s` pixels.
    pub fn resolve(&self, s: usize) -> Image {
        let (w, h) = (self.width / s, self.height / s);
        let mut pixels = Vec::with_capacity(3 * w * h);
        let n = (s * s) as u32;
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 3];
                for j in 0..s {
                    let row = (y * s + j) * self.width + x * s;
                    for c in &self.samples[row..row + s] {
                        sum[0] += u32::from(c[0]);
                        sum[1] += u32::from(c[1]);
                        sum[2] += u32::from(c[2]);
                    }
                }
                pixels.extend(sum.map(|v| ((v + n / 2) / n) as u8));
            }
        }
        Image {
            width: w as u32,
            height: h as u32,
            pixels,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_keeps_every_pixel() {
        let mut img = Image::new(7, 5, [10, 20, 30]);
        img.set(3, 2, [255, 0, 128]);
        img.blend(0, 0, [255, 255, 255], 0.5);
        let mut bytes = Vec::new();
        img.write_png(&mut bytes).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let back = Image::decode_png(&bytes).unwrap();
        assert_eq!(back, img);
        assert_eq!(back.get(3, 2), Some([255, 0, 128]));
        assert_eq!(back.get(0, 0), Some([133, 138, 143]));
        assert_eq!(back.get(7, 0), None);
    }

    #[test]
    fn garbage_is_a_decoding_error_not_a_panic() {
        assert!(Image::decode_png(b"not a png").is_err());
        assert!(Image::decode_png(&[]).is_err());
    }

    #[test]
    fn supersampling_is_lowered_for_huge_canvases() {
        assert_eq!(fit_supersample(3, 1000, 1000, 3), 3);
        assert_eq!(fit_supersample(8, 8192, 8192, 3), 1);
        assert_eq!(fit_supersample(8, 4096, 4096, 19), 1);
        assert_eq!(fit_supersample(0, 10, 10, 3), 1);
        let s = fit_supersample(8, 2000, 2000, 3);
        assert!(s > 1 && (2000 * s) * (2000 * s) * 3 <= 1 << 28);
    }

    #[test]
    fn resolve_averages_blocks() {
        let mut c = Canvas::new(4, 2, [0, 0, 0]);
        c.samples[0] = [255, 255, 255];
        c.samples[1] = [255, 255, 255];
        let img = c.resolve(2);
        assert_eq!((img.width(), img.height()), (2, 1));
        assert_eq!(img.get(0, 0), Some([128, 128, 128]));
        assert_eq!(img.get(1, 0), Some([0, 0, 0]));
    }
}
