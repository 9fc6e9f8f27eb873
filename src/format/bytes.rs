//! Primitive encodings of the `.qlod` format (spec §3): little-endian integers, LEB128
//! varints, zig-zag signed integers, fixed-width ids, and CRC-32.
//!
//! Why LEB128 and not bincode's varint: bincode 2's `standard()` varint stores 0..=250 in
//! one byte and every value from 251 to 65535 in three (a `251` tag and a `u16`). Our
//! position residuals are mostly 100..1000 grid steps, right across that jump: LEB128 needs
//! two bytes there, bincode three. Measured on the bunny the records before compression
//! are 14% larger with bincode's scheme (see `RecordBytes::bincode` in the bake report).

use super::error::{DecodeError, DecodeErrorKind};

/// Zig-zag maps signed to unsigned: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...
#[inline]
pub(crate) const fn zigzag(v: i64) -> u64 {
    ((v << 1) ^ (v >> 63)) as u64
}

/// Inverse of [`zigzag`].
#[inline]
pub(crate) const fn unzigzag(u: u64) -> i64 {
    ((u >> 1) as i64) ^ -((u & 1) as i64)
}

/// Appends `v` as an LEB128 varint (7 bits per byte, low group first, high bit = more).
#[inline]
pub(crate) fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Appends a zig-zag varint.
#[inline]
pub(crate) fn put_svarint(out: &mut Vec<u8>, v: i64) {
    put_varint(out, zigzag(v));
}

/// Bytes [`put_varint`] writes for `v`.
pub(crate) fn varint_len(v: u64) -> usize {
    let bits = 64 - (v | 1).leading_zeros() as usize;
    bits.div_ceil(7)
}

/// Bytes bincode 2's `standard()` varint needs for `v` (for the size comparison only).
pub(crate) fn bincode_varint_len(v: u64) -> usize {
    match v {
        0..=250 => 1,
        251..=0xffff => 3,
        0x1_0000..=0xffff_ffff => 5,
        _ => 9,
    }
}

/// Width in bytes of a fixed-width id below `count` (spec §3.4): 1, 2, 3 or 4.
#[inline]
pub(crate) const fn id_width(count: u32) -> usize {
    if count <= 1 << 8 {
        1
    } else if count <= 1 << 16 {
        2
    } else if count <= 1 << 24 {
        3
    } else {
        4
    }
}

/// A cursor over untrusted bytes; `base` is the file offset of `data[0]` (for errors).
#[derive(Debug, Clone)]
pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    base: u64,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `data`, which starts at file offset `base`.
    pub fn new(data: &'a [u8], base: u64) -> Self {
        Cursor { data, pos: 0, base }
    }

    /// File offset of the next byte.
    pub fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// An error at the current offset.
    pub fn err(&self, kind: DecodeErrorKind) -> DecodeError {
        DecodeError { offset: self.offset(), kind }
    }

    /// The next `n` bytes.
    pub fn bytes(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], DecodeError> {
        if self.remaining() < n {
            return Err(self.err(DecodeErrorKind::Truncated { what, needed: n as u64, left: self.remaining() as u64 }));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// A byte.
    #[inline]
    pub fn u8(&mut self, what: &'static str) -> Result<u8, DecodeError> {
        match self.data.get(self.pos) {
            Some(&b) => {
                self.pos += 1;
                Ok(b)
            }
            None => Err(self.err(DecodeErrorKind::Truncated { what, needed: 1, left: 0 })),
        }
    }

    /// A little-endian `u16`.
    pub fn u16(&mut self, what: &'static str) -> Result<u16, DecodeError> {
        let b = self.bytes(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    /// A little-endian `u32`.
    pub fn u32(&mut self, what: &'static str) -> Result<u32, DecodeError> {
        let b = self.bytes(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A little-endian `u64`.
    pub fn u64(&mut self, what: &'static str) -> Result<u64, DecodeError> {
        let b = self.bytes(8, what)?;
        let mut a = [0; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    /// A little-endian IEEE-754 `f64` that must be finite.
    pub fn f64(&mut self, what: &'static str) -> Result<f64, DecodeError> {
        let at = self.offset();
        let v = f64::from_bits(self.u64(what)?);
        if !v.is_finite() {
            return Err(DecodeError { offset: at, kind: DecodeErrorKind::NotFinite { what } });
        }
        Ok(v)
    }

    /// A little-endian IEEE-754 `f32` that must be finite.
    pub fn f32(&mut self, what: &'static str) -> Result<f32, DecodeError> {
        let at = self.offset();
        let v = f32::from_bits(self.u32(what)?);
        if !v.is_finite() {
            return Err(DecodeError { offset: at, kind: DecodeErrorKind::NotFinite { what } });
        }
        Ok(v)
    }

    /// An LEB128 varint of at most 10 bytes whose value fits in 64 bits; over-long
    /// encodings (a final zero group after the first byte) are rejected so every value has
    /// one encoding.
    #[inline]
    pub fn varint(&mut self, what: &'static str) -> Result<u64, DecodeError> {
        // one and two bytes inline (most record fields); the rest, and every error, below
        if let Some(&b) = self.data.get(self.pos) {
            if b < 0x80 {
                self.pos += 1;
                return Ok(b as u64);
            }
            if let Some(&b1) = self.data.get(self.pos + 1) {
                // a final zero group would be over-long: left to `varint_slow` to refuse
                if b1 < 0x80 && b1 != 0 {
                    self.pos += 2;
                    return Ok((b & 0x7f) as u64 | (b1 as u64) << 7);
                }
            }
        }
        self.varint_slow(what)
    }

    /// The next `N` varints if each takes one or two bytes (well-formed: a second byte is
    /// a final non-zero group), with the bytes they take; `None` (nothing read) otherwise.
    /// A fast path for runs of small fields: the caller reads them again one by one, with
    /// their checks and errors, when it gets `None` or a value it must refuse.
    #[inline]
    pub fn peek_short_varints<const N: usize>(&self) -> Option<([u64; N], usize)> {
        let d = &self.data[self.pos..];
        let mut out = [0u64; N];
        let mut p = 0;
        for o in &mut out {
            let b = *d.get(p)?;
            if b < 0x80 {
                *o = b as u64;
                p += 1;
            } else {
                let b1 = *d.get(p + 1)?;
                if b1 >= 0x80 || b1 == 0 {
                    return None;
                }
                *o = (b & 0x7f) as u64 | (b1 as u64) << 7;
                p += 2;
            }
        }
        Some((out, p))
    }

    /// Skips `n` bytes that [`Self::peek_short_varints`] has read.
    #[inline]
    pub fn skip(&mut self, n: usize) {
        debug_assert!(n <= self.remaining());
        self.pos += n;
    }

    #[inline(never)]
    fn varint_slow(&mut self, what: &'static str) -> Result<u64, DecodeError> {
        let at = self.offset();
        let mut v: u64 = 0;
        for i in 0..10 {
            let b = self.u8(what)?;
            let group = (b & 0x7f) as u64;
            if i == 9 && b > 1 {
                return Err(DecodeError { offset: at, kind: DecodeErrorKind::BadVarint { what } });
            }
            v |= group << (7 * i);
            if b & 0x80 == 0 {
                if i > 0 && b == 0 {
                    return Err(DecodeError { offset: at, kind: DecodeErrorKind::BadVarint { what } });
                }
                return Ok(v);
            }
        }
        Err(DecodeError { offset: at, kind: DecodeErrorKind::BadVarint { what } })
    }

    /// A varint that must be at most `max`.
    #[inline]
    pub fn varint_max(&mut self, what: &'static str, max: u64) -> Result<u64, DecodeError> {
        let at = self.offset();
        let v = self.varint(what)?;
        if v > max {
            return Err(DecodeError { offset: at, kind: DecodeErrorKind::OutOfRange { what, value: v, max } });
        }
        Ok(v)
    }

    /// A zig-zag varint in `i32` range.
    #[inline]
    pub fn svarint(&mut self, what: &'static str) -> Result<i32, DecodeError> {
        let at = self.offset();
        let v = unzigzag(self.varint(what)?);
        i32::try_from(v).map_err(|_| DecodeError {
            offset: at,
            kind: DecodeErrorKind::OutOfRange { what, value: zigzag(v), max: u32::MAX as u64 },
        })
    }

    /// Three zig-zag varints (an offset or a residual), named `what` axis by axis.
    #[inline(always)]
    pub fn svarints(&mut self, what: [&'static str; 3]) -> Result<[i32; 3], DecodeError> {
        Ok([self.svarint(what[0])?, self.svarint(what[1])?, self.svarint(what[2])?])
    }

    /// A fixed-width little-endian id of `width` bytes that must be below `count`.
    #[inline]
    pub fn id(&mut self, what: &'static str, width: usize, count: u32) -> Result<u32, DecodeError> {
        let at = self.offset();
        let b = self.bytes(width, what)?;
        let mut a = [0u8; 4];
        a[..width].copy_from_slice(b);
        id_below(u32::from_le_bytes(a), count, what, at)
    }
}

/// `v`, an id read at file offset `at`, if it is below `count` (spec §3.4).
#[inline]
pub(crate) fn id_below(v: u32, count: u32, what: &'static str, at: u64) -> Result<u32, DecodeError> {
    if v >= count {
        return Err(DecodeError {
            offset: at,
            kind: DecodeErrorKind::OutOfRange { what, value: v as u64, max: count.saturating_sub(1) as u64 },
        });
    }
    Ok(v)
}

/// CRC-32 (IEEE 802.3, reflected, polynomial `0xEDB88320`, initial value and final xor
/// `0xFFFFFFFF`); `crc32(b"123456789") == 0xCBF43926`. Eight bytes a step ("slicing by
/// 8": table `k` gives the CRC of a byte followed by `k` zero bytes).
pub fn crc32(data: &[u8]) -> u32 {
    const TABLES: [[u32; 256]; 8] = {
        let mut t = [[0u32; 256]; 8];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                k += 1;
            }
            t[0][i] = c;
            i += 1;
        }
        let mut k = 1;
        while k < 8 {
            let mut i = 0;
            while i < 256 {
                let p = t[k - 1][i];
                t[k][i] = t[0][(p & 0xff) as usize] ^ (p >> 8);
                i += 1;
            }
            k += 1;
        }
        t
    };
    let t = &TABLES;
    let mut c = 0xFFFF_FFFFu32;
    let (blocks, rest) = data.as_chunks::<8>();
    for b in blocks {
        let lo = c ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        c = t[7][(lo & 0xff) as usize]
            ^ t[6][((lo >> 8) & 0xff) as usize]
            ^ t[5][((lo >> 16) & 0xff) as usize]
            ^ t[4][(lo >> 24) as usize]
            ^ t[3][b[4] as usize]
            ^ t[2][b[5] as usize]
            ^ t[1][b[6] as usize]
            ^ t[0][b[7] as usize];
    }
    for &b in rest {
        c = t[0][((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        // every length and alignment against the bytewise definition
        let bitwise = |d: &[u8]| {
            let mut c = 0xFFFF_FFFFu32;
            for &b in d {
                c ^= b as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                }
            }
            c ^ 0xFFFF_FFFF
        };
        let data: Vec<u8> = (0..100u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        for a in 0..9 {
            for e in a..data.len() {
                assert_eq!(crc32(&data[a..e]), bitwise(&data[a..e]), "{a}..{e}");
            }
        }
    }

    #[test]
    fn varint_golden_bytes() {
        let cases: [(u64, &[u8]); 6] = [
            (0, &[0x00]),
            (127, &[0x7f]),
            (128, &[0x80, 0x01]),
            (300, &[0xac, 0x02]),
            (16384, &[0x80, 0x80, 0x01]),
            (u64::MAX, &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01]),
        ];
        for (v, bytes) in cases {
            let mut out = Vec::new();
            put_varint(&mut out, v);
            assert_eq!(out, bytes, "{v}");
            assert_eq!(varint_len(v), bytes.len());
            assert_eq!(Cursor::new(bytes, 0).varint("v").unwrap(), v);
        }
        for (s, z) in [(0i64, 0u64), (-1, 1), (1, 2), (-2, 3), (150, 300)] {
            assert_eq!(zigzag(s), z);
            assert_eq!(unzigzag(z), s);
        }
    }

    #[test]
    fn varint_rejects_overlong_and_overflow() {
        assert!(Cursor::new(&[0x80, 0x00], 0).varint("v").is_err());
        assert!(Cursor::new(&[0xff; 10], 0).varint("v").is_err());
        assert!(Cursor::new(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02], 0).varint("v").is_err());
        assert!(Cursor::new(&[0x80], 0).varint("v").is_err());
    }
}
