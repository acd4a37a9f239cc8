//! The state codec: each model block declares its serialized fields once, in layout order,
//! with [`state_codec!`](crate::state_codec); the same list writes and reads them, on the little-endian
//! [`StateWriter`]/[`StateReader`] of [`crate::state_io`].
//!
//! A field is one of
//! - a value with its own layout ([`Field`]): `f64` (finite when read), `u64`, `i64`, `i32`
//!   (written as `i64`), `bool`, `Option<f64>` (a flag and the value, 0 when absent), a
//!   vector or array of `f64` (its length, then the values; read back only at the length the
//!   reader already has), an array of such rows (each row on its own), an enum declared with
//!   [`int_enum!`](crate::int_enum) (its code as `i64`), a block with a `state_codec!` of
//!   its own, `(get, set)` as in a group, or `{put, take}`: functions that write and read a
//!   part whose shape depends on fields read before it (`put(&self, &mut StateWriter)`,
//!   `take(&mut self, &mut StateReader) -> StateResult<()>`);
//! - a group `[a, b.c, ..]`: the listed places as one vector of `f64` ([`Scalars`]: `f64`,
//!   `bool` as 0/1, counts as integral values, enums by their code, arrays and small blocks
//!   as several values), `_` for an unused slot (written 0, ignored when read) and
//!   `(get, set)` for a value that is no place of its own (`get(&self) -> T`,
//!   `set(&mut self, T) -> StateResult<()>`).
//!
//! Reading fills the fields in place, so the values a block already holds (its parameters,
//! the lengths of its vectors) are those the state must fit; `check` then validates the whole
//! (plausible magnitudes, consistent counts) and rebuilds what derives from the fields. A
//! failed read may leave a block half-written: [`restore`] reads into a copy and keeps it only
//! on success.

use crate::state_io::{StateReader, StateResult, StateWriter};

/// A value with its own place in a state layout.
pub trait Field {
    fn put(&self, w: &mut StateWriter);
    /// Reads the value into `self`, refusing malformed or implausible bytes.
    fn take(&mut self, r: &mut StateReader) -> StateResult<()>;
}

/// A value stored as `N` consecutive elements of a group (a vector of `f64`).
pub trait Scalars {
    const N: usize;
    fn put(&self, out: &mut Vec<f64>);
    /// Reads the value from exactly `N` elements.
    fn take(&mut self, v: &[f64]) -> StateResult<()>;
}

/// Reads a state into a copy of `target` and keeps the copy only when all of it is valid.
pub fn restore<T: Field + Clone>(target: &mut T, r: &mut StateReader) -> StateResult<()> {
    let mut copy = target.clone();
    copy.take(r)?;
    *target = copy;
    Ok(())
}

impl Field for f64 {
    fn put(&self, w: &mut StateWriter) {
        w.f64(*self);
    }
    fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
        *self = r.finite()?;
        Ok(())
    }
}

/// A value written by the `StateWriter` method of its name and read back by the reader's.
macro_rules! primitive_field {
    ($($t:ident),+) => {$(
        impl Field for $t {
            fn put(&self, w: &mut StateWriter) {
                w.$t(*self);
            }
            fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
                *self = r.$t()?;
                Ok(())
            }
        }
    )+};
}

primitive_field!(u64, i64, bool);

impl Field for i32 {
    fn put(&self, w: &mut StateWriter) {
        w.i64(*self as i64);
    }
    fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
        let v = r.i64()?;
        *self = i32::try_from(v).map_err(|_| format!("state: integer {v} out of range"))?;
        Ok(())
    }
}

impl Field for Option<f64> {
    fn put(&self, w: &mut StateWriter) {
        w.bool(self.is_some());
        w.f64(self.unwrap_or(0.0));
    }
    fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
        let has = r.bool()?;
        let v = r.finite()?;
        *self = has.then_some(v);
        Ok(())
    }
}

/// A vector of values: its length, then the values (read back at the length it has).
macro_rules! vector_field {
    ($(impl$(<const $n:ident: usize>)? for $t:ty;)+) => {$(
        impl$(<const $n: usize>)? Field for $t {
            fn put(&self, w: &mut StateWriter) {
                w.f64s(self);
            }
            fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
                r.f64s_into(self)
            }
        }
    )+};
}

vector_field! {
    impl for [f64];
    impl for Vec<f64>;
    impl<const N: usize> for [f64; N];
}

/// Rows of a matrix, each as a vector of its own.
impl<const N: usize, const M: usize> Field for [[f64; M]; N] {
    fn put(&self, w: &mut StateWriter) {
        for row in self {
            w.f64s(row);
        }
    }
    fn take(&mut self, r: &mut StateReader) -> StateResult<()> {
        for row in self.iter_mut() {
            r.f64s_into(row)?;
        }
        Ok(())
    }
}

impl Scalars for f64 {
    const N: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        *self = v[0];
        Ok(())
    }
}

impl Scalars for bool {
    const N: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self as u8 as f64);
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        *self = match v[0] {
            0.0 => false,
            1.0 => true,
            x => return Err(format!("state: flag {x}")),
        };
        Ok(())
    }
}

/// Counts below 2^53 are exact in an `f64`.
const MAX_COUNT: f64 = 9.0e15;

fn count(x: f64) -> StateResult<f64> {
    if (0.0..MAX_COUNT).contains(&x) && x.fract() == 0.0 {
        Ok(x)
    } else {
        Err(format!("state: count {x}"))
    }
}

impl Scalars for u64 {
    const N: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self as f64);
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        *self = count(v[0])? as u64;
        Ok(())
    }
}

impl Scalars for usize {
    const N: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(*self as f64);
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        *self = count(v[0])? as usize;
        Ok(())
    }
}

impl<const K: usize> Scalars for [f64; K] {
    const N: usize = K;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(self);
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        self.copy_from_slice(v);
        Ok(())
    }
}

/// Row-major.
impl Scalars for nalgebra::Matrix3<f64> {
    const N: usize = 9;
    fn put(&self, out: &mut Vec<f64>) {
        for i in 0..3 {
            for j in 0..3 {
                out.push(self[(i, j)]);
            }
        }
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        for i in 0..3 {
            for j in 0..3 {
                self[(i, j)] = v[3 * i + j];
            }
        }
        Ok(())
    }
}

impl Scalars for nalgebra::Vector3<f64> {
    const N: usize = 3;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend(self.iter());
    }
    fn take(&mut self, v: &[f64]) -> StateResult<()> {
        self.copy_from_slice(v);
        Ok(())
    }
}

/// The number of elements of a group item (for the macros).
#[doc(hidden)]
pub fn len_of<T: Scalars>(_: &T) -> usize {
    T::N
}

/// Writes or reads one group (see the module documentation); used by [`state_codec!`].
#[doc(hidden)]
#[macro_export]
macro_rules! codec_group {
    (put $s:ident $v:ident;) => {};
    (put $s:ident $v:ident; _ $(, $($rest:tt)*)?) => {
        $v.push(0.0);
        $crate::codec_group!(put $s $v; $($($rest)*)?);
    };
    (put $s:ident $v:ident; ($get:expr, $set:expr) $(, $($rest:tt)*)?) => {
        $crate::codec::Scalars::put(&($get)(&*$s), &mut $v);
        $crate::codec_group!(put $s $v; $($($rest)*)?);
    };
    (put $s:ident $v:ident; $($f:ident).+ $(, $($rest:tt)*)?) => {
        $crate::codec::Scalars::put(&$s.$($f).+, &mut $v);
        $crate::codec_group!(put $s $v; $($($rest)*)?);
    };
    (take $s:ident $v:ident $at:ident;) => {};
    (take $s:ident $v:ident $at:ident; _ $(, $($rest:tt)*)?) => {
        $at += 1;
        $crate::codec_group!(take $s $v $at; $($($rest)*)?);
    };
    (take $s:ident $v:ident $at:ident; ($get:expr, $set:expr) $(, $($rest:tt)*)?) => {
        let mut x = ($get)(&*$s);
        let n = $crate::codec::len_of(&x);
        $crate::codec::Scalars::take(&mut x, &$v[$at..$at + n])?;
        ($set)(&mut *$s, x)?;
        $at += n;
        $crate::codec_group!(take $s $v $at; $($($rest)*)?);
    };
    (take $s:ident $v:ident $at:ident; $($f:ident).+ $(, $($rest:tt)*)?) => {
        let n = $crate::codec::len_of(&$s.$($f).+);
        $crate::codec::Scalars::take(&mut $s.$($f).+, &$v[$at..$at + n])?;
        $at += n;
        $crate::codec_group!(take $s $v $at; $($($rest)*)?);
    };
    (len $s:ident;) => { 0 };
    (len $s:ident; _ $(, $($rest:tt)*)?) => {
        1 + $crate::codec_group!(len $s; $($($rest)*)?)
    };
    (len $s:ident; ($get:expr, $set:expr) $(, $($rest:tt)*)?) => {
        $crate::codec::len_of(&($get)(&*$s)) + $crate::codec_group!(len $s; $($($rest)*)?)
    };
    (len $s:ident; $($f:ident).+ $(, $($rest:tt)*)?) => {
        $crate::codec::len_of(&$s.$($f).+) + $crate::codec_group!(len $s; $($($rest)*)?)
    };
}

/// Writes or reads the items of a layout in order; used by [`state_codec!`].
#[doc(hidden)]
#[macro_export]
macro_rules! codec_items {
    (put $s:ident $w:ident;) => {};
    (put $s:ident $w:ident; [$($g:tt)*] $(, $($rest:tt)*)?) => {
        let mut v = Vec::with_capacity($crate::codec_group!(len $s; $($g)*));
        $crate::codec_group!(put $s v; $($g)*);
        $w.f64s(&v);
        $crate::codec_items!(put $s $w; $($($rest)*)?);
    };
    (put $s:ident $w:ident; {$put:expr, $take:expr} $(, $($rest:tt)*)?) => {
        ($put)(&*$s, &mut *$w);
        $crate::codec_items!(put $s $w; $($($rest)*)?);
    };
    (put $s:ident $w:ident; ($get:expr, $set:expr) $(, $($rest:tt)*)?) => {
        $crate::codec::Field::put(&($get)(&*$s), $w);
        $crate::codec_items!(put $s $w; $($($rest)*)?);
    };
    (put $s:ident $w:ident; $($f:ident).+ $(, $($rest:tt)*)?) => {
        $crate::codec::Field::put(&$s.$($f).+, $w);
        $crate::codec_items!(put $s $w; $($($rest)*)?);
    };
    (take $s:ident $r:ident;) => {};
    (take $s:ident $r:ident; [$($g:tt)*] $(, $($rest:tt)*)?) => {
        let mut v = vec![0.0; $crate::codec_group!(len $s; $($g)*)];
        $r.f64s_into(&mut v)?;
        let mut at = 0usize;
        $crate::codec_group!(take $s v at; $($g)*);
        debug_assert_eq!(at, v.len());
        $crate::codec_items!(take $s $r; $($($rest)*)?);
    };
    (take $s:ident $r:ident; {$put:expr, $take:expr} $(, $($rest:tt)*)?) => {
        ($take)(&mut *$s, &mut *$r)?;
        $crate::codec_items!(take $s $r; $($($rest)*)?);
    };
    (take $s:ident $r:ident; ($get:expr, $set:expr) $(, $($rest:tt)*)?) => {
        let mut x = ($get)(&*$s);
        $crate::codec::Field::take(&mut x, $r)?;
        ($set)(&mut *$s, x)?;
        $crate::codec_items!(take $s $r; $($($rest)*)?);
    };
    (take $s:ident $r:ident; $($f:ident).+ $(, $($rest:tt)*)?) => {
        $crate::codec::Field::take(&mut $s.$($f).+, $r)?;
        $crate::codec_items!(take $s $r; $($($rest)*)?);
    };
}

/// Declares the serialized layout of a struct: implements [`Field`] for it.
///
/// ```ignore
/// state_codec! {
///     Backspin, tag STATE_TAG, "backspin state", check Self::check_state;
///     state, [omega_R, omega_1s, M_max, m_stuck, a_stop]
/// }
/// ```
/// `tag` (optional): a `u64` written first and refused with `"<name>: wrong tag/version"` (and
/// both tags) when it differs; `check` (optional): `fn(&mut Self) -> StateResult<()>` run after every field
/// was read.
#[macro_export]
macro_rules! state_codec {
    ($ty:ty $(, tag $tag:expr, $name:literal)? $(, check $check:expr)?; $($items:tt)*) => {
        impl $crate::codec::Field for $ty {
            fn put(&self, w: &mut $crate::state_io::StateWriter) {
                $( w.u64($tag); )?
                let s = self;
                $crate::codec_items!(put s w; $($items)*);
            }
            fn take(
                &mut self,
                r: &mut $crate::state_io::StateReader,
            ) -> $crate::state_io::StateResult<()> {
                $(
                    let tag = r.u64()?;
                    if tag != $tag {
                        return Err(format!(
                            concat!($name, ": wrong tag/version {:#018x} (this build reads {:#018x})"),
                            tag, $tag
                        ));
                    }
                )?
                let s = self;
                $crate::codec_items!(take s r; $($items)*);
                $( ($check)(s)?; )?
                Ok(())
            }
        }
    };
}

/// A C-like enum with integer codes: the enum, `code()`, `from_code()` (None for a code of no
/// variant), `ALL`, and its [`Field`] (the code as `i64`) and [`Scalars`] (the code as one
/// `f64`) layouts. The codes are the FMU's integer outputs and the serialized values.
#[macro_export]
macro_rules! int_enum {
    (
        $(#[$m:meta])*
        $vis:vis enum $name:ident : $repr:ident {
            $( $(#[$vm:meta])* $v:ident = $code:expr ),+ $(,)?
        }
    ) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr($repr)]
        $vis enum $name {
            $( $(#[$vm])* $v = $code ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; [$($name::$v),+].len()] = [$($name::$v),+];

            /// The integer code.
            pub const fn code(self) -> $repr {
                self as $repr
            }

            /// The variant of this code, if any.
            pub fn from_code(v: i64) -> Option<Self> {
                Self::ALL.into_iter().find(|s| s.code() as i64 == v)
            }
        }

        impl $crate::codec::Field for $name {
            fn put(&self, w: &mut $crate::state_io::StateWriter) {
                w.i64(self.code() as i64);
            }
            fn take(
                &mut self,
                r: &mut $crate::state_io::StateReader,
            ) -> $crate::state_io::StateResult<()> {
                let v = r.i64()?;
                *self = Self::from_code(v)
                    .ok_or_else(|| format!(concat!("state: ", stringify!($name), " {}"), v))?;
                Ok(())
            }
        }

        impl $crate::codec::Scalars for $name {
            const N: usize = 1;
            fn put(&self, out: &mut Vec<f64>) {
                out.push(self.code() as f64);
            }
            fn take(&mut self, v: &[f64]) -> $crate::state_io::StateResult<()> {
                *self = Some(v[0])
                    .filter(|x| x.fract() == 0.0 && x.abs() < 1e9)
                    .and_then(|x| Self::from_code(x as i64))
                    .ok_or_else(|| format!(concat!("state: ", stringify!($name), " {}"), v[0]))?;
                Ok(())
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    int_enum! {
        enum Colour: i32 { Red = 0, Green = 1, Gone = -1 }
    }

    #[derive(Clone, Debug, PartialEq)]
    struct Block {
        tag_free: f64,
        colour: Colour,
        n: usize,
        on: bool,
        v: Vec<f64>,
        m: [[f64; 2]; 2],
        hidden: f64,
    }

    impl Block {
        fn hidden(&self) -> f64 {
            self.hidden * 2.0
        }
        fn set_hidden(&mut self, x: f64) -> StateResult<()> {
            self.hidden = x / 2.0;
            Ok(())
        }
        fn check(&mut self) -> StateResult<()> {
            if self.n > 5 {
                return Err("block: n > 5".into());
            }
            Ok(())
        }
    }

    const TAG: u64 = 0x7a67;

    state_codec! {
        Block, tag TAG, "block", check Block::check;
        tag_free, colour, [n, on, _, (Block::hidden, Block::set_hidden)], v, m
    }

    fn block() -> Block {
        Block {
            tag_free: 1.5,
            colour: Colour::Gone,
            n: 3,
            on: true,
            v: vec![1.0, 2.0, 3.0],
            m: [[1.0, 2.0], [3.0, 4.0]],
            hidden: 0.25,
        }
    }

    fn bytes(b: &Block) -> Vec<u8> {
        let mut w = StateWriter::default();
        b.put(&mut w);
        w.bytes
    }

    #[test]
    fn the_layout_is_the_listed_order() {
        let mut w = StateWriter::default();
        w.u64(TAG);
        w.f64(1.5);
        w.i64(-1);
        w.f64s(&[3.0, 1.0, 0.0, 0.5]);
        w.f64s(&[1.0, 2.0, 3.0]);
        w.f64s(&[1.0, 2.0]);
        w.f64s(&[3.0, 4.0]);
        assert_eq!(bytes(&block()), w.bytes);
    }

    #[test]
    fn reading_back_gives_the_same_block() {
        let b = block();
        let mut c = Block {
            tag_free: 0.0,
            colour: Colour::Red,
            n: 0,
            on: false,
            v: vec![0.0; 3],
            m: [[0.0; 2]; 2],
            hidden: 0.0,
        };
        let data = bytes(&b);
        let mut r = StateReader::new(&data);
        restore(&mut c, &mut r).unwrap();
        r.finish().unwrap();
        assert_eq!(c, b);
    }

    #[test]
    fn bad_tag_code_flag_length_and_check_are_refused_unchanged() {
        let good = bytes(&block());
        let bad = |at: usize, byte: u8| {
            let mut d = good.clone();
            d[at] = byte;
            let mut c = block();
            c.hidden = 7.0;
            let e = restore(&mut c, &mut StateReader::new(&d)).unwrap_err();
            assert_eq!(c.hidden, 7.0, "unchanged after {e}");
            e
        };
        assert!(bad(0, 0).contains("block: wrong tag/version"));
        assert!(bad(16, 5).contains("Colour"));
        // the flag `on` (second group element, bytes 40..48) as 0.5
        let mut d = good.clone();
        d[40..48].copy_from_slice(&0.5f64.to_le_bytes());
        assert!(restore(&mut block(), &mut StateReader::new(&d))
            .unwrap_err()
            .contains("flag"));
        // n = 6 passes the count but not the check
        d = good.clone();
        d[32..40].copy_from_slice(&6.0f64.to_le_bytes());
        assert!(restore(&mut block(), &mut StateReader::new(&d))
            .unwrap_err()
            .contains("n > 5"));
        // a vector of another length
        let mut short = block();
        short.v.pop();
        assert!(restore(&mut short, &mut StateReader::new(&good)).is_err());
    }

    #[test]
    fn enum_codes() {
        assert_eq!(Colour::from_code(-1), Some(Colour::Gone));
        assert_eq!(Colour::from_code(2), None);
        assert_eq!(Colour::Green.code(), 1);
        assert_eq!(Colour::ALL.len(), 3);
    }
}
