//! The binary message format between the server and the page: one JSON header and typed
//! arrays, so that an 871K-face mesh or label array crosses as raw little-endian numbers,
//! not as JSON text.
//!
//! Layout: `u32 MAGIC`, `u32 n`, `n` bytes of UTF-8 JSON (padded with spaces to a multiple of
//! 4), then the arrays back to back. The JSON object's `arrays` member maps each array's name
//! to `{"offset", "length", "type"}`: byte offset from the end of the padded JSON, element
//! count, and `"u32"` or `"f32"`; every offset is a multiple of 4, so the page views the
//! arrays in place (`new Uint32Array(buffer, base + offset, length)`).

use serde_json::{json, Value};

/// First word of every frame ("VSAF" in little-endian bytes).
pub const MAGIC: u32 = u32::from_le_bytes(*b"VSAF");

/// One typed array of a frame.
pub enum Array<'a> {
    /// 32-bit unsigned integers.
    U32(&'a [u32]),
    /// 32-bit floats.
    F32(&'a [f32]),
}

/// Encodes `header` (a JSON object) and `arrays` into one frame.
pub fn encode(mut header: Value, arrays: &[(&str, Array<'_>)]) -> Vec<u8> {
    let mut table = serde_json::Map::new();
    let mut offset = 0usize;
    for (name, a) in arrays {
        let (len, ty) = match a {
            Array::U32(v) => (v.len(), "u32"),
            Array::F32(v) => (v.len(), "f32"),
        };
        table.insert(
            (*name).to_string(),
            json!({"offset": offset, "length": len, "type": ty}),
        );
        offset += 4 * len;
    }
    header["arrays"] = Value::Object(table);
    let mut text = header.to_string().into_bytes();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + text.len() + offset);
    out.extend_from_slice(&MAGIC.to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&text);
    for (_, a) in arrays {
        match a {
            Array::U32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Array::F32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn arrays_are_aligned_and_described() {
        let f = encode(
            json!({"a": 1}),
            &[("x", Array::U32(&[1, 2, 3])), ("y", Array::F32(&[0.5]))],
        );
        assert_eq!(u32::from_le_bytes(f[0..4].try_into().unwrap()), MAGIC);
        let n = u32::from_le_bytes(f[4..8].try_into().unwrap()) as usize;
        assert_eq!(n % 4, 0);
        let h: Value = serde_json::from_slice(&f[8..8 + n]).unwrap();
        let base = 8 + n;
        let y = &h["arrays"]["y"];
        assert_eq!(y["offset"], 12);
        let o = base + y["offset"].as_u64().unwrap() as usize;
        assert_eq!(f32::from_le_bytes(f[o..o + 4].try_into().unwrap()), 0.5);
        assert_eq!(f.len(), base + 16);
        assert_eq!(h["a"], 1);
    }
}
