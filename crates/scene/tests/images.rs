//! Image files named by scenes and shaders (`ImageData::load`): a side over the texture limit
//! is refused from the header, before decoding, with an error naming the file.

use penumbra_scene::gltf_import::MAX_TEXTURE_DIMENSION;
use penumbra_scene::ImageData;

fn png(width: u32, height: u32) -> Vec<u8> {
    let mut bytes = Vec::new();
    image::RgbaImage::new(width, height)
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .expect("a PNG");
    bytes
}

#[test]
fn a_side_over_the_texture_limit_is_refused_before_decoding() {
    let dir = std::env::temp_dir().join(format!("penumbra-scene-images-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wide = dir.join("wide.png");
    std::fs::write(&wide, png(MAX_TEXTURE_DIMENSION + 1, 1)).unwrap();
    let e = ImageData::load(&wide).unwrap_err().to_string();
    assert!(
        e.contains("wide.png") && e.contains("8193x1") && e.contains("8192x8192"),
        "{e}"
    );
    let tall = dir.join("tall.png");
    std::fs::write(&tall, png(1, MAX_TEXTURE_DIMENSION + 1)).unwrap();
    assert!(ImageData::load(&tall)
        .unwrap_err()
        .to_string()
        .contains("1x8193"));
    let ok = dir.join("ok.png");
    std::fs::write(&ok, png(MAX_TEXTURE_DIMENSION, 1)).unwrap();
    let image = ImageData::load(&ok).unwrap();
    assert_eq!(
        (image.width, image.height, image.rgba8.len()),
        (8192, 1, 8192 * 4)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_header_claiming_a_huge_image_is_refused_without_allocating_it() {
    // A 1x1 PNG whose IHDR claims 100000 x 100000: decoding it would need 40 GB.
    let mut bytes = png(1, 1);
    bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    // The IHDR chunk's CRC covers its type and data (bytes 12..29), stored at 29..33.
    let crc = crc32(&bytes[12..29]);
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    let e = ImageData::decode(&bytes, "huge.png".as_ref())
        .unwrap_err()
        .to_string();
    assert!(e.contains("huge.png") && e.contains("100000x100000"), "{e}");
}

/// CRC-32 (IEEE), as PNG chunks use.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
