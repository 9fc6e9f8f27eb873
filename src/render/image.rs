//! [`Image`]: an RGBA8 picture and its PNG encoding.

use super::RenderError;
use std::io::Write;
use std::path::Path;

/// An 8-bit RGBA picture, rows top to bottom, straight (not premultiplied) alpha.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Image {
    /// A `width × height` image filled with `color`.
    ///
    /// # Panics
    /// If `width` or `height` is 0 (a PNG cannot have an empty side).
    #[must_use]
    pub fn new(width: u32, height: u32, color: [u8; 4]) -> Image {
        assert!(width > 0 && height > 0, "empty image {width}x{height}");
        let n = width as usize * height as usize;
        Image { width, height, rgba: color.repeat(n) }
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels: `4 · width · height` bytes, RGBA, row-major from the top-left corner.
    #[must_use]
    pub fn as_rgba(&self) -> &[u8] {
        &self.rgba
    }

    /// Pixel `(x, y)` (x right, y down).
    ///
    /// # Panics
    /// If `(x, y)` is outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2], self.rgba[i + 3]]
    }

    pub(crate) fn pixels_mut(&mut self) -> &mut [u8] {
        &mut self.rgba
    }

    /// Copies `src` with its top-left corner at `(x, y)`, clipped to this image.
    pub(crate) fn blit(&mut self, src: &Image, x: u32, y: u32) {
        if x >= self.width || y >= self.height {
            return;
        }
        let cols = src.width.min(self.width - x) as usize;
        let rows = src.height.min(self.height - y) as usize;
        for r in 0..rows {
            let d = 4 * ((y as usize + r) * self.width as usize + x as usize);
            let s = 4 * r * src.width as usize;
            self.rgba[d..d + 4 * cols].copy_from_slice(&src.rgba[s..s + 4 * cols]);
        }
    }

    /// The image as PNG file bytes (8-bit RGBA, or RGB when every pixel is opaque).
    ///
    /// Deterministic: equal images give equal bytes.
    #[must_use]
    pub fn encode_png(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.rgba.len() / 4);
        self.write_png_to(&mut out).expect("encoding into a Vec cannot fail for a valid image");
        out
    }

    /// Writes the image as a PNG file, atomically: the bytes go to a temporary file in the
    /// same directory, which then replaces `path`, so readers never see a partial file.
    ///
    /// # Errors
    /// [`RenderError::Write`] if the file cannot be created, written or renamed.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        let path = path.as_ref();
        crate::io::write_atomic(path, |w| self.write_png_to(w))
            .map_err(|source| RenderError::Write { path: path.to_path_buf(), source })
    }

    fn write_png_to(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let opaque = self.rgba.chunks_exact(4).all(|p| p[3] == 255);
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_depth(png::BitDepth::Eight);
        // Fast (fdeflate) with adaptive filters: measured on 1024² renders, 20-30 ms and
        // 0.46-1.6 MB, against 140-280 ms and 0.34-1.1 MB for the default zlib level, so
        // pictures in loops stay quick and files stay moderate.
        enc.set_compression(png::Compression::Fast);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let to_io = |e: png::EncodingError| match e {
            png::EncodingError::IoError(e) => e,
            other => std::io::Error::other(other),
        };
        if opaque {
            enc.set_color(png::ColorType::Rgb);
            let rgb: Vec<u8> = self.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
            let mut writer = enc.write_header().map_err(to_io)?;
            writer.write_image_data(&rgb).map_err(to_io)?;
            writer.finish().map_err(to_io)
        } else {
            enc.set_color(png::ColorType::Rgba);
            let mut writer = enc.write_header().map_err(to_io)?;
            writer.write_image_data(&self.rgba).map_err(to_io)?;
            writer.finish().map_err(to_io)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(bytes: &[u8]) -> (png::OutputInfo, Vec<u8>) {
        let mut reader = png::Decoder::new(bytes).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info, buf)
    }

    #[test]
    fn opaque_png_decodes_to_the_same_pixels() {
        let mut img = Image::new(3, 2, [10, 20, 30, 255]);
        img.pixels_mut()[4..8].copy_from_slice(&[200, 100, 0, 255]);
        let (info, buf) = decode(&img.encode_png());
        assert_eq!((info.width, info.height, info.color_type), (3, 2, png::ColorType::Rgb));
        let back: Vec<u8> = buf.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        assert_eq!(back, img.as_rgba());
    }

    #[test]
    fn translucent_png_keeps_alpha() {
        let img = Image::new(2, 2, [1, 2, 3, 0]);
        let (info, buf) = decode(&img.encode_png());
        assert_eq!(info.color_type, png::ColorType::Rgba);
        assert_eq!(buf, img.as_rgba());
    }

    #[test]
    fn write_png_replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("quadlod-render-image-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.png");
        std::fs::write(&path, b"old").unwrap();
        let img = Image::new(4, 4, [9, 9, 9, 255]);
        img.write_png(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), img.encode_png());
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.png")]);
        let err = img.write_png(dir.join("missing/b.png")).unwrap_err();
        assert!(matches!(err, RenderError::Write { .. }), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn blit_clips() {
        let mut dst = Image::new(4, 4, [0; 4]);
        dst.blit(&Image::new(3, 3, [7; 4]), 2, 2);
        assert_eq!(dst.pixel(3, 3), [7; 4]);
        assert_eq!(dst.pixel(1, 3), [0; 4]);
    }
}
