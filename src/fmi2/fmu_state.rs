//! The serialized FMU state: a self-contained, versioned, GUID-tagged byte format, never a
//! memory image (a host may store it and restore it in another process).
//!
//! ```text
//! magic "RAEFMUST" | format u32 | guid len u32 | guid | payload len u64 | payload | SHA-256
//! payload: model_state u8 | start time f64 | ticks u64 | time f64 | last successful time f64
//!          | n params u32 | params f64.. | table file len u32 | table file | table SHA-256
//!          | tire file len u32 | tire file | tire SHA-256 (zeros with tireModel 0)
//!          | n inputs u32 | inputs f64.. | core len u64 | core state bytes
//! ```
//! All integers and floats little-endian; the checksum covers every byte before it.

use sha2::{Digest, Sha256};

pub const MAGIC: &[u8; 8] = b"RAEFMUST";
pub const FORMAT_VERSION: u32 = 1;
const CHECKSUM_LEN: usize = 32;

/// Everything an instance needs to continue bit-for-bit from where it was saved.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub model_state: u8,
    pub start_time: f64,
    pub ticks: u64,
    pub time: f64,
    pub last_successful_time: f64,
    pub params: Vec<f64>,
    pub rack_table_file: String,
    pub table_digest: [u8; 32],
    pub tire_file: String,
    pub tire_digest: [u8; 32],
    pub inputs: Vec<f64>,
    pub core: Vec<u8>,
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_bits().to_le_bytes());
}

pub fn encode(guid: &str, s: &Snapshot) -> Vec<u8> {
    let mut payload = Vec::with_capacity(256 + s.core.len());
    payload.push(s.model_state);
    put_f64(&mut payload, s.start_time);
    put_u64(&mut payload, s.ticks);
    put_f64(&mut payload, s.time);
    put_f64(&mut payload, s.last_successful_time);
    put_u32(&mut payload, s.params.len() as u32);
    s.params.iter().for_each(|&v| put_f64(&mut payload, v));
    put_u32(&mut payload, s.rack_table_file.len() as u32);
    payload.extend_from_slice(s.rack_table_file.as_bytes());
    payload.extend_from_slice(&s.table_digest);
    put_u32(&mut payload, s.tire_file.len() as u32);
    payload.extend_from_slice(s.tire_file.as_bytes());
    payload.extend_from_slice(&s.tire_digest);
    put_u32(&mut payload, s.inputs.len() as u32);
    s.inputs.iter().for_each(|&v| put_f64(&mut payload, v));
    put_u64(&mut payload, s.core.len() as u64);
    payload.extend_from_slice(&s.core);

    let mut out = Vec::with_capacity(payload.len() + guid.len() + 64);
    out.extend_from_slice(MAGIC);
    put_u32(&mut out, FORMAT_VERSION);
    put_u32(&mut out, guid.len() as u32);
    out.extend_from_slice(guid.as_bytes());
    put_u64(&mut out, payload.len() as u64);
    out.extend_from_slice(&payload);
    let checksum = Sha256::digest(&out);
    out.extend_from_slice(&checksum);
    out
}

/// Reads fields front to back; running off the end is a "truncated" error.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| format!("FMU state truncated while reading {what}"))?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn len(&mut self, what: &str) -> Result<usize, String> {
        usize::try_from(self.u64(what)?).map_err(|_| format!("FMU state: {what} length overflows"))
    }
    fn f64s(&mut self, expected: usize, what: &str) -> Result<Vec<f64>, String> {
        let n = self.u32(what)? as usize;
        if n != expected {
            return Err(format!(
                "FMU state holds {n} {what}, this FMU has {expected}"
            ));
        }
        (0..n).map(|_| self.f64(what)).collect()
    }
}

/// Checks and decodes a serialized state written by [`encode`] for `guid`.
pub fn decode(
    guid: &str,
    bytes: &[u8],
    n_params: usize,
    n_inputs: usize,
) -> Result<Snapshot, String> {
    let mut r = Reader { bytes, pos: 0 };
    if r.take(MAGIC.len(), "the magic number")? != MAGIC {
        return Err("not a RoadAdhesionEstimator FMU state (bad magic number)".into());
    }
    let version = r.u32("the format version")?;
    if version != FORMAT_VERSION {
        return Err(format!(
            "FMU state format version {version}, this FMU reads version {FORMAT_VERSION} only"
        ));
    }
    let guid_len = r.u32("the GUID length")? as usize;
    let state_guid = r.take(guid_len, "the GUID")?;
    let payload_len = r.len("the payload")?;
    let header_len = r.pos;
    let expected = header_len
        .checked_add(payload_len)
        .and_then(|n| n.checked_add(CHECKSUM_LEN));
    if expected != Some(bytes.len()) {
        return Err(format!(
            "FMU state truncated or padded: {} bytes, the header announces {}",
            bytes.len(),
            expected.map_or("more than addressable".to_string(), |n| n.to_string())
        ));
    }
    let (body, checksum) = bytes.split_at(bytes.len() - CHECKSUM_LEN);
    if Sha256::digest(body).as_slice() != checksum {
        return Err("FMU state corrupted (checksum mismatch)".into());
    }
    if state_guid != guid.as_bytes() {
        return Err(format!(
            "FMU state was saved by a different FMU (GUID {}, this FMU is {guid})",
            String::from_utf8_lossy(state_guid)
        ));
    }
    let mut p = Reader {
        bytes: &body[header_len..],
        pos: 0,
    };
    let model_state = p.u8("the model state")?;
    let start_time = p.f64("the start time")?;
    let ticks = p.u64("the tick count")?;
    let time = p.f64("the time")?;
    let last_successful_time = p.f64("the last successful time")?;
    let params = p.f64s(n_params, "parameters")?;
    let file_len = p.u32("the table file name")? as usize;
    let rack_table_file = String::from_utf8(p.take(file_len, "the table file name")?.to_vec())
        .map_err(|_| "FMU state: table file name is not UTF-8".to_string())?;
    let table_digest = p
        .take(32, "the table digest")?
        .try_into()
        .expect("32 bytes");
    let tire_len = p.u32("the tire file name")? as usize;
    let tire_file = String::from_utf8(p.take(tire_len, "the tire file name")?.to_vec())
        .map_err(|_| "FMU state: tire file name is not UTF-8".to_string())?;
    let tire_digest = p.take(32, "the tire digest")?.try_into().expect("32 bytes");
    let inputs = p.f64s(n_inputs, "inputs")?;
    let core_len = p.len("the estimator state")?;
    let core = p.take(core_len, "the estimator state")?.to_vec();
    if p.pos != p.bytes.len() {
        return Err(format!(
            "FMU state has {} unexpected trailing payload bytes",
            p.bytes.len() - p.pos
        ));
    }
    Ok(Snapshot {
        model_state,
        start_time,
        ticks,
        time,
        last_successful_time,
        params,
        rack_table_file,
        table_digest,
        tire_file,
        tire_digest,
        inputs,
        core,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            model_state: 3,
            start_time: 0.5,
            ticks: 1234,
            time: 1.734,
            last_successful_time: 1.734,
            params: vec![1.0, -2.5, f64::MIN_POSITIVE],
            rack_table_file: "wet.json".into(),
            table_digest: [7; 32],
            tire_file: "winter.tir".into(),
            tire_digest: [9; 32],
            inputs: vec![0.1, 13.9],
            core: (0..=255).collect(),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let bytes = encode("{g}", &sample());
        assert_eq!(decode("{g}", &bytes, 3, 2).unwrap(), sample());
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_rejected() {
        let bytes = encode("{g}", &sample());
        for n in 0..bytes.len() {
            assert!(
                decode("{g}", &bytes[..n], 3, 2).is_err(),
                "truncated to {n} accepted"
            );
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                assert!(
                    decode("{g}", &b, 3, 2).is_err(),
                    "flip of byte {i} bit {bit} accepted"
                );
            }
        }
    }

    #[test]
    fn other_guid_and_other_version_name_the_reason() {
        let bytes = encode("{g}", &sample());
        assert!(decode("{h}", &bytes, 3, 2)
            .unwrap_err()
            .contains("different FMU"));
        let mut old = bytes.clone();
        old[8..12].copy_from_slice(&0u32.to_le_bytes());
        assert!(decode("{g}", &old, 3, 2).unwrap_err().contains("version 0"));
        assert!(decode("{g}", &bytes, 4, 2)
            .unwrap_err()
            .contains("parameters"));
    }
}
