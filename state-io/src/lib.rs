//! Portable little-endian serialization of model state (used for FMU state serialization).
//!
//! A model writes its state as a flat sequence of values; the reader checks every length and
//! returns an error (never panics, never reads out of bounds) on truncated or foreign bytes.

/// Appends values to a byte buffer in little-endian order.
#[derive(Default)]
pub struct StateWriter {
    pub bytes: Vec<u8>,
}

impl StateWriter {
    pub fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.f64(*x);
        }
    }
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i64(&mut self, v: i64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(v as u8);
    }
}

/// Reads values written by [`StateWriter`], refusing anything malformed.
pub struct StateReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

pub type StateResult<T> = Result<T, String>;

impl<'a> StateReader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        StateReader { bytes, pos: 0 }
    }
    fn take<const N: usize>(&mut self) -> StateResult<[u8; N]> {
        let end = self.pos.checked_add(N).ok_or("state: length overflow")?;
        let s = self
            .bytes
            .get(self.pos..end)
            .ok_or_else(|| format!("state: truncated at byte {}", self.pos))?;
        self.pos = end;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    pub fn f64(&mut self) -> StateResult<f64> {
        Ok(f64::from_le_bytes(self.take::<8>()?))
    }
    /// A finite f64 (state values are never NaN/inf; a non-finite one means corrupt bytes).
    pub fn finite(&mut self) -> StateResult<f64> {
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("state: non-finite value before byte {}", self.pos))
        }
    }
    /// Reads a vector of exactly `expected` finite values into `out`.
    pub fn f64s_into(&mut self, out: &mut [f64]) -> StateResult<()> {
        let n = self.u64()?;
        if n != out.len() as u64 {
            return Err(format!(
                "state: vector of {} values, expected {}",
                n,
                out.len()
            ));
        }
        for x in out.iter_mut() {
            *x = self.finite()?;
        }
        Ok(())
    }
    pub fn u64(&mut self) -> StateResult<u64> {
        Ok(u64::from_le_bytes(self.take::<8>()?))
    }
    pub fn i64(&mut self) -> StateResult<i64> {
        Ok(i64::from_le_bytes(self.take::<8>()?))
    }
    pub fn bool(&mut self) -> StateResult<bool> {
        match self.take::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("state: invalid boolean byte {b}")),
        }
    }
    /// The next `n` raw bytes.
    pub fn slice(&mut self, n: u64) -> StateResult<&'a [u8]> {
        let n = usize::try_from(n).map_err(|_| "state: length overflow")?;
        let end = self.pos.checked_add(n).ok_or("state: length overflow")?;
        let s = self
            .bytes
            .get(self.pos..end)
            .ok_or_else(|| format!("state: truncated at byte {}", self.pos))?;
        self.pos = end;
        Ok(s)
    }
    /// Fails unless every byte was consumed.
    pub fn finish(&self) -> StateResult<()> {
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(format!(
                "state: {} trailing bytes",
                self.bytes.len() - self.pos
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_byte_exact() {
        let mut w = StateWriter::default();
        w.f64(1.5);
        w.f64s(&[1.0, -2.0]);
        w.bool(true);
        w.i64(-7);
        let mut r = StateReader::new(&w.bytes);
        assert_eq!(r.f64().unwrap(), 1.5);
        let mut v = [0.0; 2];
        r.f64s_into(&mut v).unwrap();
        assert_eq!(v, [1.0, -2.0]);
        assert!(r.bool().unwrap());
        assert_eq!(r.i64().unwrap(), -7);
        r.finish().unwrap();
    }

    #[test]
    fn truncated_and_wrong_length_are_errors() {
        let mut w = StateWriter::default();
        w.f64s(&[1.0, 2.0, 3.0]);
        let mut v = [0.0; 2];
        assert!(StateReader::new(&w.bytes).f64s_into(&mut v).is_err());
        let mut v = [0.0; 3];
        assert!(StateReader::new(&w.bytes[..10]).f64s_into(&mut v).is_err());
        assert!(StateReader::new(&[7u8]).bool().is_err());
    }
}
