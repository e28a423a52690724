//! Little-endian word stream for `save_state`/`load_state`: every dynamic quantity is one
//! f64 or u64 word, so a round trip is bit-exact.

/// Appends words to a byte buffer.
pub struct StateWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        Self { buf }
    }

    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn bool(&mut self, v: bool) {
        self.u64(v as u64);
    }

    pub fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
}

/// Reads words back in the order they were written.
pub struct StateReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    fn word(&mut self) -> Result<[u8; 8], String> {
        let end = self.pos + 8;
        let bytes = self.data.get(self.pos..end).ok_or_else(|| {
            format!(
                "estimator state truncated at byte {} of {}",
                self.pos,
                self.data.len()
            )
        })?;
        self.pos = end;
        Ok(bytes.try_into().expect("slice of 8 bytes"))
    }

    /// Every dynamic quantity is finite; a NaN or ±Inf can only come from a crafted or
    /// corrupted state and would otherwise reach the outputs (found by
    /// tests/hardening_state.rs).
    pub fn f64(&mut self) -> Result<f64, String> {
        let v = f64::from_le_bytes(self.word()?);
        if !v.is_finite() {
            return Err(format!(
                "estimator state: non-finite value {v} at byte {}",
                self.pos - 8
            ));
        }
        Ok(v)
    }

    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.word()?))
    }

    pub fn bool(&mut self) -> Result<bool, String> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(format!(
                "estimator state: flag word {v} at byte {} is not 0 or 1",
                self.pos - 8
            )),
        }
    }

    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), String> {
        for x in out.iter_mut() {
            *x = self.f64()?;
        }
        Ok(())
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}
