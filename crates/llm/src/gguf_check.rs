//! A GGUF file's header checked before candle reads it: candle's reader trusts the
//! counts and lengths it finds (a tensor count of 2^40, a string of 2^60 bytes, a
//! dimension of 2^40) and allocates or loops on them. This scan reads the header
//! with every count and length bounded by the bytes the file has, allocates nothing
//! from them, and then checks that every tensor's data lies inside the file.

use std::io::{Read, Seek, SeekFrom};

/// The most dimensions a tensor may have.
const MAX_DIMS: u64 = 4;
/// The deepest nesting of metadata arrays.
const MAX_NESTING: usize = 4;

/// A bounded reader over a file of known length.
struct Scan<'a, R> {
    r: &'a mut R,
    len: u64,
    pos: u64,
}

impl<R: Read + Seek> Scan<'_, R> {
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut b = [0u8; N];
        self.r
            .read_exact(&mut b)
            .map_err(|_| format!("the header ends early, at byte {}", self.pos))?;
        self.pos += N as u64;
        Ok(b)
    }

    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.bytes()?))
    }

    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.bytes()?))
    }

    /// Skips `n` bytes, which must lie inside the file.
    fn skip(&mut self, n: u64, what: &str) -> Result<(), String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.len);
        let Some(end) = end else {
            return Err(format!(
                "{what} of {n} bytes at byte {} runs past the file's end",
                self.pos
            ));
        };
        self.r
            .seek(SeekFrom::Start(end))
            .map_err(|e| e.to_string())?;
        self.pos = end;
        Ok(())
    }

    /// A count of items of at least `each` bytes that the rest of the file can hold.
    fn count(&mut self, each: u64, what: &str) -> Result<u64, String> {
        let n = self.u64()?;
        if n.saturating_mul(each) > self.len - self.pos.min(self.len) {
            return Err(format!(
                "{what} {n} at byte {} exceeds what the file holds",
                self.pos - 8
            ));
        }
        Ok(n)
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        let n = self.count(1, &format!("{what} length"))?;
        self.skip(n, what)
    }

    fn value(&mut self, kind: u32, depth: usize) -> Result<(), String> {
        match kind {
            0 | 1 | 7 => self.skip(1, "a value"),
            2 | 3 => self.skip(2, "a value"),
            4..=6 => self.skip(4, "a value"),
            10..=12 => self.skip(8, "a value"),
            8 => self.string("a string value"),
            9 if depth < MAX_NESTING => {
                let inner = self.u32()?;
                let n = self.count(1, "an array length")?;
                for _ in 0..n {
                    self.value(inner, depth + 1)?;
                }
                Ok(())
            }
            9 => Err("metadata arrays nest too deep".into()),
            k => Err(format!("unknown metadata type {k} at byte {}", self.pos)),
        }
    }
}

/// Checks the header of the GGUF file `r` of `len` bytes (from its start).
pub fn check_header<R: Read + Seek>(r: &mut R, len: u64) -> Result<(), String> {
    let mut s = Scan { r, len, pos: 0 };
    if &s.bytes::<4>()? != b"GGUF" {
        return Err("no GGUF magic".into());
    }
    let version = s.u32()?;
    if !(2..=3).contains(&version) {
        return Err(format!("GGUF version {version} (2 and 3 are read)"));
    }
    let tensors = s.count(24, "a tensor count of")?;
    let kvs = s.count(12, "a metadata count of")?;
    for _ in 0..kvs {
        s.string("a metadata key")?;
        let kind = s.u32()?;
        s.value(kind, 0)?;
    }
    for _ in 0..tensors {
        s.string("a tensor name")?;
        let dims = u64::from(s.u32()?);
        if dims == 0 || dims > MAX_DIMS {
            return Err(format!("a tensor of {dims} dimensions at byte {}", s.pos));
        }
        let mut elems: u64 = 1;
        for _ in 0..dims {
            let d = s.u64()?;
            elems = elems
                .checked_mul(d)
                .filter(|&e| e > 0 && e <= len.saturating_mul(8))
                .ok_or_else(|| {
                    format!(
                        "a tensor dimension of {d} at byte {} (zero or beyond the file)",
                        s.pos - 8
                    )
                })?;
        }
        s.skip(12, "a tensor's type and offset")?;
    }
    r.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    Ok(())
}

/// Checks that every tensor's data lies inside a file of `len` bytes.
pub fn check_tensors(
    ct: &candle_core::quantized::gguf_file::Content,
    len: u64,
) -> Result<(), String> {
    for (name, t) in &ct.tensor_infos {
        let elems = t.shape.elem_count() as u64;
        let block = t.ggml_dtype.block_size() as u64;
        let bytes = (elems / block).checked_mul(t.ggml_dtype.type_size() as u64);
        let end = bytes.and_then(|b| ct.tensor_data_offset.checked_add(t.offset)?.checked_add(b));
        if !elems.is_multiple_of(block) || end.is_none_or(|e| e > len) {
            return Err(format!(
                "tensor `{name}`: its data lies beyond the file's {len} bytes"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// A GGUF v3 header: `kvs` (key, type, value bytes) and tensors (name, dims,
    /// type, offset), with `data` bytes after it.
    fn gguf(
        kvs: &[(&str, u32, Vec<u8>)],
        tensors: &[(&str, &[u64], u32, u64)],
        data: usize,
    ) -> Vec<u8> {
        let mut b = b"GGUF".to_vec();
        b.extend(3u32.to_le_bytes());
        b.extend((tensors.len() as u64).to_le_bytes());
        b.extend((kvs.len() as u64).to_le_bytes());
        let string = |b: &mut Vec<u8>, s: &str| {
            b.extend((s.len() as u64).to_le_bytes());
            b.extend(s.as_bytes());
        };
        for (k, t, v) in kvs {
            string(&mut b, k);
            b.extend(t.to_le_bytes());
            b.extend(v);
        }
        for (name, dims, ty, off) in tensors {
            string(&mut b, name);
            b.extend((dims.len() as u32).to_le_bytes());
            for d in *dims {
                b.extend(d.to_le_bytes());
            }
            b.extend(ty.to_le_bytes());
            b.extend(off.to_le_bytes());
        }
        b.resize(b.len().div_ceil(32) * 32 + data, 0);
        b
    }

    fn check(bytes: &[u8]) -> Result<(), String> {
        check_header(&mut Cursor::new(bytes), bytes.len() as u64)
    }

    #[test]
    fn a_well_formed_header_passes_and_its_tensors_read() {
        let b = gguf(
            &[(
                "general.architecture",
                8,
                [5u64.to_le_bytes().to_vec(), b"qwen2".to_vec()].concat(),
            )],
            &[("w", &[4, 2], 0, 0)],
            32,
        );
        check(&b).unwrap();
        let ct = candle_core::quantized::gguf_file::Content::read(&mut Cursor::new(&b)).unwrap();
        check_tensors(&ct, b.len() as u64).unwrap();
        check_tensors(&ct, b.len() as u64 - 1).unwrap_err();
    }

    #[test]
    fn hostile_counts_lengths_and_dimensions_are_refused_without_allocating() {
        let mut huge_count = gguf(&[], &[], 0);
        huge_count[8..16].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let mut long_key = gguf(&[], &[], 0)[..24].to_vec();
        long_key[16..24].copy_from_slice(&1u64.to_le_bytes());
        long_key.extend((1u64 << 60).to_le_bytes());
        long_key.extend([0u8; 16]);
        let cases = [
            (huge_count, "tensor count"),
            (long_key, "metadata key length"),
            (
                gguf(&[], &[("w", &[1 << 40, 1 << 40], 0, 0)], 0),
                "tensor dimension",
            ),
            (gguf(&[], &[("w", &[0], 0, 0)], 0), "tensor dimension of 0"),
            (
                gguf(&[("k", 99, vec![])], &[], 0),
                "unknown metadata type 99",
            ),
            (b"GGML".to_vec(), "no GGUF magic"),
        ];
        for (bytes, why) in cases {
            let err = check(&bytes).unwrap_err();
            assert!(err.contains(why), "{why}: {err}");
        }
    }
}
