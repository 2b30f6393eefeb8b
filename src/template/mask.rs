//! §3.1 Foreground extraction: the paper removes the background by hand; we take the alpha channel
//! where the picture has one and otherwise key out the background colour by a flood fill from the
//! border, then keep the largest connected piece so the silhouette is one closed polygon.

use super::TemplateError;
use image::RgbaImage;
use std::io::Cursor;

/// Largest image side accepted, checked from the header before any pixel is decoded.
pub const MAX_SIDE: u32 = 12_000;
/// Largest pixel count accepted (50 megapixels, a 48 MP phone photo with room): a decode stays
/// under 200 MiB of RGBA, and the analysis runs at [`super::work::WORK_SIDE`] whatever the size.
pub const MAX_PIXELS: u64 = 50_000_000;

/// A binary image: 1 for foreground, 0 for background, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Mask {
    pub fn new(width: usize, height: usize) -> Self {
        Mask {
            width,
            height,
            data: vec![0; width * height],
        }
    }

    /// Builds a mask from a predicate over pixel coordinates (used by tests and the sample).
    pub fn from_fn(width: usize, height: usize, f: impl Fn(usize, usize) -> bool) -> Self {
        let mut m = Mask::new(width, height);
        for y in 0..height {
            for x in 0..width {
                m.data[y * width + x] = u8::from(f(x, y));
            }
        }
        m
    }

    /// Foreground test that treats everything outside the image as background.
    #[inline]
    pub fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.data[y as usize * self.width + x as usize] != 0
    }

    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }
}

/// How the foreground was found.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum MaskSource {
    Alpha,
    Keyed {
        colour: [u8; 3],
    },
    /// Ink on paper (see [`super::paper`]), with the typical stroke width in working pixels.
    Paper {
        stroke: f32,
    },
    /// A mask picture the user gave.
    Given,
}

impl MaskSource {
    /// The name the status line and `model --json`'s `mask_source` give it.
    pub fn name(&self) -> &'static str {
        match self {
            MaskSource::Alpha => "alpha",
            MaskSource::Keyed { .. } => "keyed",
            MaskSource::Paper { .. } => "paper",
            MaskSource::Given => "given",
        }
    }
}

#[derive(Clone, Debug)]
pub struct MaskReport {
    pub mask: Mask,
    pub source: MaskSource,
    /// Number of separate foreground pieces before the largest was kept.
    pub components: usize,
    /// Foreground pixels of the pieces that were dropped.
    pub dropped_pixels: usize,
}

/// Decodes PNG, JPEG, BMP or GIF (first frame) bytes, refusing oversized images from the header
/// alone, and turns the picture as its EXIF orientation says (JPEG and PNG), so a phone photo
/// stands as it was taken.
pub fn decode_image(bytes: &[u8]) -> Result<RgbaImage, TemplateError> {
    let err = |e: image::ImageError| TemplateError::Decode(e.to_string());
    let reader = || {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| TemplateError::Decode(e.to_string()))
    };
    let probe = reader()?;
    if probe.format().is_none() {
        return Err(TemplateError::Decode(
            "not a PNG, JPEG, BMP or GIF image".to_string(),
        ));
    }
    let (w, h) = probe.into_dimensions().map_err(err)?;
    check_size(w, h)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    limits.max_alloc = Some(MAX_PIXELS * 8);
    let mut r = reader()?;
    r.limits(limits);
    let mut decoder = r.into_decoder().map_err(err)?;
    // A broken EXIF block is no reason to refuse the picture: it is shown as stored.
    let orientation = image::ImageDecoder::orientation(&mut decoder)
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let img = image::DynamicImage::from_decoder(decoder).map_err(err)?;
    Ok(super::orient::orient(img, orientation))
}

pub fn check_size(w: u32, h: u32) -> Result<(), TemplateError> {
    if w == 0 || h == 0 {
        return Err(TemplateError::Decode(
            "the image is empty (0 pixels)".into(),
        ));
    }
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(TemplateError::TooLarge {
            width: w,
            height: h,
        });
    }
    Ok(())
}

/// How the character is told from its background.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum MaskMode {
    /// Alpha where it really separates the character, otherwise the border colour keyed out.
    #[default]
    Auto,
    /// The alpha channel, whatever it holds.
    Alpha,
    /// A background colour keyed out from the border: the given one, or the border's own.
    Key { colour: Option<[u8; 3]> },
    /// A drawing on paper: the paper and whatever lies around it are background, the strokes
    /// closed across small gaps and what they enclose is the character.
    Paper,
}

/// Alpha separates the character when at least this share of the border is transparent…
const ALPHA_BORDER_SHARE: f64 = 0.5;
/// …or at least this share of the whole picture is (a character touching every edge).
const ALPHA_PICTURE_SHARE: f64 = 0.05;

/// Whether the alpha channel really separates a character from its background: a few stray
/// translucent pixels in an opaque picture do not.
pub fn alpha_separates(img: &RgbaImage) -> bool {
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        return false;
    }
    let clear = |x: u32, y: u32| u32::from(img.get_pixel(x, y)[3] < 128);
    let border: u32 = (0..w).map(|x| clear(x, 0) + clear(x, h - 1)).sum::<u32>()
        + (0..h).map(|y| clear(0, y) + clear(w - 1, y)).sum::<u32>();
    let border_share = f64::from(border) / f64::from(2 * (w + h));
    let all = img.pixels().filter(|p| p[3] < 128).count();
    border_share >= ALPHA_BORDER_SHARE
        || all as f64 >= ALPHA_PICTURE_SHARE * f64::from(w) * f64::from(h)
}

/// Finds the character in the automatic way (see [`MaskMode::Auto`]).
/// `tolerance` is the RGB distance (0–441) within which a colour counts as the background.
pub fn foreground(img: &RgbaImage, tolerance: f32) -> Result<MaskReport, TemplateError> {
    foreground_with(img, MaskMode::Auto, tolerance)
}

/// Finds the character the way `mode` says, keeping the largest piece.
pub fn foreground_with(
    img: &RgbaImage,
    mode: MaskMode,
    tolerance: f32,
) -> Result<MaskReport, TemplateError> {
    let (raw, source) = raw_foreground(img, mode, tolerance)?;
    largest_piece(&raw, source)
}

/// The largest piece of `raw` as the character's mask; none at all is refused.
pub fn largest_piece(raw: &Mask, source: MaskSource) -> Result<MaskReport, TemplateError> {
    let (mask, components, dropped_pixels) = largest_component(raw);
    if mask.count() == 0 {
        return Err(TemplateError::NoForeground);
    }
    Ok(MaskReport {
        mask,
        source,
        components,
        dropped_pixels,
    })
}

/// Every pixel `mode` takes for the character, in all its pieces, and how it was told.
pub fn raw_foreground(
    img: &RgbaImage,
    mode: MaskMode,
    tolerance: f32,
) -> Result<(Mask, MaskSource), TemplateError> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return Err(TemplateError::NoForeground);
    }
    let use_alpha = match mode {
        MaskMode::Auto => alpha_separates(img),
        MaskMode::Alpha => true,
        MaskMode::Key { .. } | MaskMode::Paper => false,
    };
    let paper = match mode {
        MaskMode::Auto if !use_alpha => drawing_on_paper(img, tolerance),
        MaskMode::Paper => Some(super::paper::read_paper(img).ok_or(TemplateError::NoPaper)?),
        _ => None,
    };
    let (raw, source) = if let Some(p) = paper {
        let stroke = p.stroke as f32;
        (p.mask, MaskSource::Paper { stroke })
    } else if use_alpha {
        let m = Mask {
            width: w,
            height: h,
            data: img.pixels().map(|p| u8::from(p[3] >= 128)).collect(),
        };
        (m, MaskSource::Alpha)
    } else {
        let colour = match mode {
            MaskMode::Key {
                colour: Some(colour),
            } => colour,
            _ => border_colour(img),
        };
        (
            key_out(img, colour, tolerance),
            MaskSource::Keyed { colour },
        )
    };
    Ok((raw, source))
}

/// The paper reading of `img`, where the automatic choice should take it: the picture reads as
/// ink on paper with strokes thin beside it, and keying the border colour out would take far
/// more than the drawing (the sheet itself, when a table is around it) or far less (only the
/// strokes, when an outline has gaps). A cut-out on a plain ground is keyed as before.
fn drawing_on_paper(img: &RgbaImage, tolerance: f32) -> Option<super::paper::PaperReport> {
    let p = super::paper::read_paper(img)?;
    let long = f64::from(img.width().max(img.height()));
    if p.stroke > THIN_STROKE * long {
        return None;
    }
    let drawn = largest_component(&p.mask).0.count() as f64;
    let keyed = largest_component(&key_out(img, border_colour(img), tolerance))
        .0
        .count() as f64;
    let ratio = keyed / drawn.max(1.0);
    (!(KEYED_AGREES.0..=KEYED_AGREES.1).contains(&ratio)).then_some(p)
}

/// Strokes at most this share of the picture's long side wide are lines, not filled shapes.
const THIN_STROKE: f64 = 0.02;
/// Keying agrees with the paper reading when its piece is this many times the drawing's.
const KEYED_AGREES: (f64, f64) = (0.7, 1.6);

/// The per-channel median of the border pixels: robust to a character touching the edge.
pub(crate) fn border_colour(img: &RgbaImage) -> [u8; 3] {
    let (w, h) = (img.width(), img.height());
    let mut ch: [Vec<u8>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut push = |x: u32, y: u32| {
        let p = img.get_pixel(x, y);
        for c in 0..3 {
            ch[c].push(p[c]);
        }
    };
    for x in 0..w {
        push(x, 0);
        push(x, h - 1);
    }
    for y in 0..h {
        push(0, y);
        push(w - 1, y);
    }
    let mut out = [0u8; 3];
    for c in 0..3 {
        ch[c].sort_unstable();
        out[c] = ch[c][ch[c].len() / 2];
    }
    out
}

/// Flood fill from every border pixel close to the background colour; what it cannot reach is
/// foreground, so a white eye inside a character stays part of the character.
pub(crate) fn key_out(img: &RgbaImage, colour: [u8; 3], tolerance: f32) -> Mask {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let tol2 = tolerance * tolerance;
    // Each pixel's state: FOREGROUND (unlike the colour), OPEN (like it, not reached yet) or
    // REACHED (like it and joined to the border). Worked out in one pass first, so the fill
    // below only reads bytes: the tracker keys out every frame it tracks, and the per-pixel
    // colour test inside the fill was a quarter of its time.
    // (OPEN is the only state with its second bit set, so eight states hold none when their
    // word has no such bit.)
    const FOREGROUND: u8 = 1;
    const OPEN: u8 = 2;
    const REACHED: u8 = 0;
    const ALL_OPEN: u64 = u64::from_ne_bytes([OPEN; 8]);
    // Squared distances are whole numbers, so comparing with the tolerance's whole part is the
    // same test (a NaN or negative tolerance keys out nothing).
    let limit = if tol2 >= 0.0 {
        tol2.min(1e9).floor() as i32
    } else {
        -1
    };
    let [r, g, b] = colour.map(i32::from);
    let mut state = vec![FOREGROUND; w * h];
    for (s, p) in state.iter_mut().zip(img.as_raw().chunks_exact(4)) {
        let (dr, dg, db) = (
            i32::from(p[0]) - r,
            i32::from(p[1]) - g,
            i32::from(p[2]) - b,
        );
        if dr * dr + dg * dg + db * db <= limit {
            *s = OPEN;
        }
    }
    if w == 0 || h == 0 {
        return Mask {
            width: w,
            height: h,
            data: state,
        };
    }
    let mut stack: Vec<usize> = Vec::new();
    for x in 0..w {
        stack.extend([x, (h - 1) * w + x]);
    }
    for y in 0..h {
        stack.extend([y * w, y * w + w - 1]);
    }
    // Scanline fill: each open pixel taken runs left and right along its row, and the row
    // above and below get one seed per open run beside it.
    while let Some(i) = stack.pop() {
        if state[i] != OPEN {
            continue;
        }
        let row = i - i % w;
        let (mut l, mut r) = (i, i);
        while l > row && state[l - 1] == OPEN {
            l -= 1;
        }
        while r + 1 < row + w && state[r + 1] == OPEN {
            r += 1;
        }
        state[l..=r].fill(REACHED);
        let y = row / w;
        for next in [y.checked_sub(1), (y + 1 < h).then_some(y + 1)]
            .into_iter()
            .flatten()
        {
            let (start, end) = (next * w + (l - row), next * w + (r - row) + 1);
            let mut in_run = false;
            let mut k = start;
            while k < end {
                // Eight at a time where they are all open or all not (most of a backdrop and
                // most of a figure): this scan is most of the fill's time.
                if let Some(Ok(bytes)) =
                    (k + 8 <= end).then(|| <[u8; 8]>::try_from(&state[k..k + 8]))
                {
                    let word = u64::from_ne_bytes(bytes);
                    if word == ALL_OPEN {
                        if !in_run {
                            stack.push(k);
                            in_run = true;
                        }
                        k += 8;
                        continue;
                    }
                    if word & ALL_OPEN == 0 {
                        in_run = false;
                        k += 8;
                        continue;
                    }
                }
                let open = state[k] == OPEN;
                if open && !in_run {
                    stack.push(k);
                }
                in_run = open;
                k += 1;
            }
        }
    }
    for v in &mut state {
        *v = u8::from(*v != REACHED);
    }
    Mask {
        width: w,
        height: h,
        data: state,
    }
}

/// Keeps the largest 4-connected foreground piece; returns it, the piece count and the dropped pixels.
pub fn largest_component(m: &Mask) -> (Mask, usize, usize) {
    let (w, h) = (m.width, m.height);
    let mut label = vec![0u32; w * h];
    let mut sizes: Vec<usize> = vec![0];
    let mut stack = Vec::new();
    for start in 0..w * h {
        if m.data[start] == 0 || label[start] != 0 {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = (i % w, i / w);
            let mut visit = |j: usize| {
                if m.data[j] != 0 && label[j] == 0 {
                    label[j] = id;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        sizes.push(size);
    }
    let components = sizes.len() - 1;
    let Some((best, &best_size)) = sizes.iter().enumerate().skip(1).max_by_key(|(_, s)| **s) else {
        return (Mask::new(w, h), 0, 0);
    };
    let total: usize = sizes.iter().sum();
    let out = Mask {
        width: w,
        height: h,
        data: label.iter().map(|&l| u8::from(l == best as u32)).collect(),
    };
    (out, components, total - best_size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn the_scanline_fill_reaches_what_a_pixel_by_pixel_fill_reaches() {
        // Rings, a comb whose teeth open on the border and on each other, and noise: every
        // shape a run-based fill could miss (runs that meet below, pockets open only sideways).
        let img = RgbaImage::from_fn(61, 47, |x, y| {
            let (dx, dy) = (x as i32 - 30, y as i32 - 23);
            let ring = (dx * dx + dy * dy) / 40 % 3 == 1;
            let comb = y > 5 && y < 40 && x % 6 == 2 && (y % 11 != 0 || x > 40);
            let noise = (x * 37 + y * 91) % 17 == 0;
            if ring || comb || noise {
                Rgba([30, 90, 200, 255])
            } else {
                Rgba([250, 250, 245, 255])
            }
        });
        let colour = [250, 250, 245];
        let m = key_out(&img, colour, 30.0);
        // The plain fill: a pixel at a time from every border pixel, four neighbours each.
        let (w, h) = (61usize, 47usize);
        let like = |i: usize| {
            let p = img.as_raw();
            (0..3)
                .map(|c| (f32::from(p[4 * i + c]) - f32::from(colour[c])).powi(2))
                .sum::<f32>()
                <= 900.0
        };
        let mut reached = vec![false; w * h];
        let mut stack: Vec<usize> = (0..w)
            .flat_map(|x| [x, (h - 1) * w + x])
            .chain((0..h).flat_map(|y| [y * w, y * w + w - 1]))
            .collect();
        while let Some(i) = stack.pop() {
            if reached[i] || !like(i) {
                continue;
            }
            reached[i] = true;
            let (x, y) = (i % w, i / w);
            if x > 0 {
                stack.push(i - 1);
            }
            if x + 1 < w {
                stack.push(i + 1);
            }
            if y > 0 {
                stack.push(i - w);
            }
            if y + 1 < h {
                stack.push(i + w);
            }
        }
        let expected: Vec<u8> = reached.iter().map(|&r| u8::from(!r)).collect();
        assert_eq!(m.data, expected);
        // Some of the backdrop's colour is enclosed (inside the rings) and stays foreground.
        let enclosed = (0..w * h).filter(|&i| like(i) && !reached[i]).count();
        assert!(enclosed > 20, "{enclosed}");
    }

    #[test]
    fn keyed_background_keeps_enclosed_white_and_largest_piece() {
        // A dark ring with a white centre, plus a small speck in the corner.
        let mut img = RgbaImage::from_pixel(60, 60, Rgba([255, 255, 255, 255]));
        for y in 0..60 {
            for x in 0..60 {
                let d = ((x as f32 - 30.0).powi(2) + (y as f32 - 30.0).powi(2)).sqrt();
                if d < 20.0 && d > 8.0 {
                    img.put_pixel(x, y, Rgba([20, 40, 200, 255]));
                }
            }
        }
        img.put_pixel(2, 2, Rgba([0, 0, 0, 255]));
        let r = foreground(&img, 40.0).unwrap();
        assert_eq!(r.components, 2);
        assert_eq!(r.dropped_pixels, 1);
        assert!(r.mask.at(30, 30), "enclosed white stays foreground");
        assert!(!r.mask.at(2, 2));
        assert!(matches!(
            r.source,
            MaskSource::Keyed {
                colour: [255, 255, 255]
            }
        ));
    }

    #[test]
    fn alpha_is_used_when_present_and_keeps_holes() {
        let mut img = RgbaImage::from_pixel(40, 40, Rgba([0, 0, 0, 0]));
        for y in 5..35 {
            for x in 5..35 {
                if !(15..25).contains(&x) || !(15..25).contains(&y) {
                    img.put_pixel(x, y, Rgba([200, 10, 10, 255]));
                }
            }
        }
        let r = foreground(&img, 40.0).unwrap();
        assert_eq!(r.source, MaskSource::Alpha);
        assert!(!r.mask.at(20, 20));
        assert_eq!(r.mask.count(), 30 * 30 - 100);
    }

    #[test]
    fn stray_translucent_pixels_do_not_make_an_alpha_picture() {
        // Black shape on white, opaque but for a few half-transparent corner pixels (as some
        // editors save them): the shape must be keyed out, not the whole rectangle kept.
        let mut img = RgbaImage::from_pixel(80, 60, Rgba([255, 255, 255, 255]));
        for y in 20..40 {
            for x in 10..70 {
                img.put_pixel(x, y, Rgba([0, 0, 0, 255]));
            }
        }
        for (x, y) in [(0, 0), (1, 0), (0, 1), (79, 59), (78, 59)] {
            img.put_pixel(x, y, Rgba([255, 255, 255, 100]));
        }
        assert!(!alpha_separates(&img));
        let r = foreground(&img, 40.0).unwrap();
        assert!(matches!(r.source, MaskSource::Keyed { .. }));
        assert_eq!(r.mask.count(), 60 * 20);
        // The user can still insist on alpha, or key another colour.
        let r = foreground_with(&img, MaskMode::Alpha, 40.0).unwrap();
        assert_eq!(r.source, MaskSource::Alpha);
        assert!(r.mask.count() > 60 * 20);
        let r = foreground_with(
            &img,
            MaskMode::Key {
                colour: Some([0, 0, 0]),
            },
            40.0,
        );
        // Keying black from a white border reaches nothing: everything is foreground.
        assert_eq!(r.unwrap().mask.count(), 80 * 60);
    }

    #[test]
    fn blank_image_has_no_foreground() {
        let img = RgbaImage::from_pixel(30, 30, Rgba([250, 250, 250, 255]));
        assert!(matches!(
            foreground(&img, 40.0),
            Err(TemplateError::NoForeground)
        ));
    }

    #[test]
    fn empty_image_is_an_error_not_a_panic() {
        assert!(matches!(
            foreground(&RgbaImage::new(0, 0), 40.0),
            Err(TemplateError::NoForeground)
        ));
        assert!(matches!(
            foreground(&RgbaImage::new(5, 0), 40.0),
            Err(TemplateError::NoForeground)
        ));
    }

    #[test]
    fn a_photo_stands_as_its_exif_orientation_says() {
        use image::ImageEncoder;
        // Stored 40 wide and 20 high with a dark left half; EXIF 6 says "turn a quarter
        // clockwise to view", so it is seen 20 wide and 40 high, dark at the top.
        let stored = image::RgbImage::from_fn(40, 20, |x, _| {
            image::Rgb(if x < 20 {
                [10, 10, 10]
            } else {
                [250, 250, 250]
            })
        });
        // A TIFF block with one tag: orientation (0x0112), a SHORT of value 6.
        let mut exif = b"MM\0\x2a\0\0\0\x08\0\x01\x01\x12\0\x03\0\0\0\x01\0\x06\0\0".to_vec();
        exif.extend_from_slice(&[0, 0, 0, 0]);
        let mut bytes = Vec::new();
        let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95);
        enc.set_exif_metadata(exif).unwrap();
        enc.write_image(stored.as_raw(), 40, 20, image::ExtendedColorType::Rgb8)
            .unwrap();
        let seen = decode_image(&bytes).unwrap();
        assert_eq!(seen.dimensions(), (20, 40));
        assert!(seen.get_pixel(10, 5)[0] < 60, "{:?}", seen.get_pixel(10, 5));
        assert!(
            seen.get_pixel(10, 35)[0] > 200,
            "{:?}",
            seen.get_pixel(10, 35)
        );
        // A broken EXIF block is shown as stored rather than refused.
        let mut bytes = Vec::new();
        let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95);
        enc.set_exif_metadata(b"MM\0\x2a\xff\xff".to_vec()).unwrap();
        enc.write_image(stored.as_raw(), 40, 20, image::ExtendedColorType::Rgb8)
            .unwrap();
        assert_eq!(decode_image(&bytes).unwrap().dimensions(), (40, 20));
    }

    #[test]
    fn garbage_and_oversized_are_refused() {
        assert!(matches!(
            decode_image(b"hello"),
            Err(TemplateError::Decode(_))
        ));
        assert!(matches!(
            check_size(13_000, 10),
            Err(TemplateError::TooLarge { .. })
        ));
        assert!(matches!(
            check_size(8000, 7000),
            Err(TemplateError::TooLarge { .. })
        ));
        assert!(check_size(8000, 6000).is_ok());
    }
}
