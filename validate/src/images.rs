//! Decoding one image under a memory limit, to learn its size and pixel format.

use std::io::{BufRead, BufReader, Cursor, Seek};
use std::path::Path;

use image::{ColorType, ImageDecoder, ImageFormat, ImageReader, Limits};

use crate::error::ReadError;

/// The most memory one decoded image may take; larger images are reported, not decoded.
pub(crate) const MAX_DECODED_IMAGE_BYTES: u64 = 512 * 1024 * 1024;

/// What decoding an image told.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ImageInfo {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The pixel format the file stores.
    pub color: ColorType,
}

/// Why an image could not be checked.
#[derive(Debug, thiserror::Error)]
pub(crate) enum ImageError {
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The content is another format than the name says.
    #[error("{found} content")]
    WrongFormat {
        /// What the content looks like.
        found: String,
    },
    /// The decoder refused it.
    #[error("undecodable: {0}")]
    Decode(#[from] image::ImageError),
    /// What decoding the same bytes said while they streamed past.
    #[error("{0}")]
    Recorded(String),
    /// Too large to decode within the limit.
    #[error(
        "{width}x{height}, {bytes} bytes decoded, over the {MAX_DECODED_IMAGE_BYTES}-byte limit"
    )]
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Decoded size.
        bytes: u64,
    },
}

/// Decodes the whole image at `path`, which must be of `format`.
pub(crate) fn decode_image_file(path: &Path, format: ImageFormat) -> Result<ImageInfo, ImageError> {
    let meta = std::fs::metadata(path).map_err(ReadError::from)?;
    if meta.is_dir() {
        return Err(ReadError::IsDir.into());
    }
    let file = std::fs::File::open(path).map_err(ReadError::from)?;
    let reader = ImageReader::new(BufReader::new(file))
        .with_guessed_format()
        .map_err(ReadError::from)?;
    check_format(reader.format(), format)?;
    decode(reader)
}

/// What decoding an image held in memory told, whatever format was expected of it.
#[derive(Clone, Debug)]
pub(crate) struct ImageFacts {
    guessed: Option<ImageFormat>,
    decoded: Result<ImageInfo, String>,
}

impl ImageFacts {
    /// Guesses the format of `bytes` and decodes them as that format.
    pub fn of(bytes: &[u8]) -> Self {
        let reader = match ImageReader::new(Cursor::new(bytes)).with_guessed_format() {
            Ok(reader) => reader,
            Err(e) => {
                return ImageFacts {
                    guessed: None,
                    decoded: Err(ImageError::Read(ReadError::from(e)).to_string()),
                }
            }
        };
        let guessed = reader.format();
        ImageFacts {
            guessed,
            decoded: decode(reader).map_err(|e| e.to_string()),
        }
    }

    /// What [`decode_image_file`] would have said of the same bytes.
    pub fn expect(&self, format: ImageFormat) -> Result<ImageInfo, ImageError> {
        check_format(self.guessed, format)?;
        self.decoded.clone().map_err(ImageError::Recorded)
    }
}

fn check_format(guessed: Option<ImageFormat>, format: ImageFormat) -> Result<(), ImageError> {
    match guessed {
        Some(found) if found == format => Ok(()),
        Some(found) => Err(ImageError::WrongFormat {
            found: format!("{found:?}"),
        }),
        None => Err(ImageError::WrongFormat {
            found: "unrecognised".to_string(),
        }),
    }
}

fn decode<R: BufRead + Seek>(mut reader: ImageReader<R>) -> Result<ImageInfo, ImageError> {
    let mut limits = Limits::default();
    limits.max_alloc = Some(MAX_DECODED_IMAGE_BYTES);
    reader.limits(limits);
    let decoder = reader.into_decoder()?;
    let (width, height) = decoder.dimensions();
    let color = decoder.color_type();
    let bytes = decoder.total_bytes();
    let too_large = ImageError::TooLarge {
        width,
        height,
        bytes,
    };
    if bytes > MAX_DECODED_IMAGE_BYTES {
        return Err(too_large);
    }
    let len = usize::try_from(bytes).map_err(|_| too_large)?;
    let mut buffer = vec![0u8; len];
    decoder.read_image(&mut buffer)?;
    Ok(ImageInfo {
        width,
        height,
        color,
    })
}

/// A pixel format in words.
pub(crate) fn describe_color(color: ColorType) -> String {
    match color {
        ColorType::L8 => "8-bit grayscale".to_string(),
        ColorType::L16 => "16-bit grayscale".to_string(),
        ColorType::La8 => "8-bit grayscale with alpha".to_string(),
        ColorType::La16 => "16-bit grayscale with alpha".to_string(),
        ColorType::Rgb8 => "8-bit RGB".to_string(),
        ColorType::Rgb16 => "16-bit RGB".to_string(),
        ColorType::Rgba8 => "8-bit RGBA".to_string(),
        ColorType::Rgba16 => "16-bit RGBA".to_string(),
        other => format!("{other:?}"),
    }
}
