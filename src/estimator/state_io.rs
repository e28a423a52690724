//! The saved estimator state as a little-endian word stream: every dynamic quantity is one
//! f64 or u64 word, so a round trip is bit-exact.
//!
//! Each component lists its dynamic fields once, in `visit_state`; the same list writes
//! ([`StateWriter`]) and reads ([`StateReader`]) the state, so the two orders cannot drift.

/// Walks a component's dynamic fields in their serialized order. The writer reads each
/// field; the reader overwrites it with the next word.
pub trait StateVisitor {
    /// True for the reader: the reachability checks of a loaded state run only then.
    const LOADING: bool;
    fn f64(&mut self, v: &mut f64) -> Result<(), String>;
    fn u64(&mut self, v: &mut u64) -> Result<(), String>;

    /// A flag as a u64 word, 0 or 1.
    fn bool(&mut self, v: &mut bool) -> Result<(), String> {
        let mut word = *v as u64;
        self.u64(&mut word)?;
        *v = match word {
            0 => false,
            1 => true,
            w => return Err(self.flag_error(w)),
        };
        Ok(())
    }

    fn f64s(&mut self, v: &mut [f64]) -> Result<(), String> {
        v.iter_mut().try_for_each(|x| self.f64(x))
    }

    /// The error for a flag word that is neither 0 nor 1 (only a reader can meet one).
    fn flag_error(&self, word: u64) -> String;
}

/// Appends words to a byte buffer.
pub struct StateWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        Self { buf }
    }
}

impl StateVisitor for StateWriter<'_> {
    const LOADING: bool = false;

    fn f64(&mut self, v: &mut f64) -> Result<(), String> {
        self.buf.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }

    fn u64(&mut self, v: &mut u64) -> Result<(), String> {
        self.buf.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }

    fn flag_error(&self, word: u64) -> String {
        format!("flag word {word} is not 0 or 1")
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

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

impl StateVisitor for StateReader<'_> {
    const LOADING: bool = true;

    /// Every dynamic quantity is finite; a NaN or ±Inf can only come from a crafted or
    /// corrupted state and would otherwise reach the outputs.
    fn f64(&mut self, v: &mut f64) -> Result<(), String> {
        let x = f64::from_le_bytes(self.word()?);
        if !x.is_finite() {
            return Err(format!(
                "estimator state: non-finite value {x} at byte {}",
                self.pos - 8
            ));
        }
        *v = x;
        Ok(())
    }

    fn u64(&mut self, v: &mut u64) -> Result<(), String> {
        *v = u64::from_le_bytes(self.word()?);
        Ok(())
    }

    fn flag_error(&self, word: u64) -> String {
        format!(
            "estimator state: flag word {word} at byte {} is not 0 or 1",
            self.pos - 8
        )
    }
}
