//! PNG files written byte by byte (PNG spec, ISO/IEC 15948), so a case can declare
//! any header it likes: valid small images, corrupt ones and decompression bombs.

/// PNG signature.
pub const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

/// CRC-32 (ISO 3309, the one PNG chunks use), bitwise: the inputs here are tiny.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// Adler-32 (RFC 1950), the zlib stream checksum.
pub fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in bytes {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// A zlib stream of stored (uncompressed) deflate blocks (RFC 1951 section 3.2.4).
pub fn zlib_stored(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let mut blocks = data.chunks(65535).peekable();
    if blocks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xFF, 0xFF]);
    }
    while let Some(block) = blocks.next() {
        let last = blocks.peek().is_none();
        out.push(last as u8);
        let len = block.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(block);
    }
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

/// One chunk: length, type, data, CRC over type and data.
pub fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut c = Vec::with_capacity(12 + data.len());
    c.extend_from_slice(&(data.len() as u32).to_be_bytes());
    c.extend_from_slice(kind);
    c.extend_from_slice(data);
    let mut crc_input = kind.to_vec();
    crc_input.extend_from_slice(data);
    c.extend_from_slice(&crc32(&crc_input).to_be_bytes());
    c
}

/// IHDR data: width, height, bit depth, colour type (6 = RGBA, 2 = RGB, 0 = grey).
pub fn ihdr(width: u32, height: u32, bit_depth: u8, color_type: u8) -> Vec<u8> {
    let mut d = Vec::with_capacity(13);
    d.extend_from_slice(&width.to_be_bytes());
    d.extend_from_slice(&height.to_be_bytes());
    d.extend_from_slice(&[bit_depth, color_type, 0, 0, 0]);
    d
}

/// A complete PNG from a header and already-filtered scanline bytes.
pub fn png(ihdr_data: &[u8], raw_scanlines: &[u8]) -> Vec<u8> {
    let mut out = SIGNATURE.to_vec();
    out.extend(chunk(b"IHDR", ihdr_data));
    out.extend(chunk(b"IDAT", &zlib_stored(raw_scanlines)));
    out.extend(chunk(b"IEND", &[]));
    out
}

/// A valid 8-bit RGBA checkerboard (black/white texels, opaque).
pub fn checker_rgba(width: u32, height: u32) -> Vec<u8> {
    let mut raw = Vec::new();
    for y in 0..height {
        raw.push(0); // filter type None
        for x in 0..width {
            let v = if (x + y) % 2 == 0 { 255 } else { 0 };
            raw.extend_from_slice(&[v, v, v, 255]);
        }
    }
    png(&ihdr(width, height, 8, 6), &raw)
}

/// A decompression bomb: a PNG of a few dozen bytes whose header declares
/// `width x height` RGBA8 (100000 x 100000 would be 40 GB decoded) and whose data is
/// one empty row. A decoder that allocates from the header runs out of memory.
pub fn bomb(width: u32, height: u32) -> Vec<u8> {
    png(&ihdr(width, height, 8, 6), &[0])
}
