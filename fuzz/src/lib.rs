//! Shared pieces of the fuzz targets: decoding fuzzer bytes into numbers, lengths
//! and flags, and the invariants the kernels must satisfy.

/// Special values every kernel must survive: signed zeros, NaN, infinities,
/// subnormals, the extremes of the finite range and values near the fast-math
/// cut-offs.
const SPECIALS: [f64; 24] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1e-300,
    1e-160,
    1e-8,
    1.0,
    -1.0,
    0.5,
    std::f64::consts::PI,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    1e5,
    1e15,
    1e155,
    1e300,
    f64::MAX,
    f64::MIN,
    -1e-300,
];

/// Reads fuzzer bytes as a stream of numbers and small integers. Each number is
/// one tag byte: below 128 a small multiple of 1/16 in `[-4, 4)`; below 192 the next
/// 8 bytes as raw `f64` bits (any NaN payload, subnormal or huge value); otherwise a
/// value from a table of special values. Exhausted input reads as zeros.
pub struct Reader<'a> {
    data: &'a [u8],
}

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Reader { data }
    }

    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// A number in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        self.byte() as usize % n
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub fn f64(&mut self) -> f64 {
        let tag = self.byte();
        if tag < 128 {
            (tag as f64 - 64.0) / 16.0
        } else if tag < 192 {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.byte();
            }
            f64::from_le_bytes(b)
        } else {
            SPECIALS[(tag - 192) as usize % SPECIALS.len()]
        }
    }

    /// `n` numbers.
    pub fn f64s(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.f64()).collect()
    }

    /// `n` elements of `width` numbers, then, if `ragged`, one to `width - 1` extra
    /// numbers so that the length is not a multiple of `width`.
    pub fn elements(&mut self, n: usize, width: usize, ragged: bool) -> Vec<f64> {
        let extra = if ragged && width > 1 {
            1 + self.below(width - 1)
        } else {
            0
        };
        self.f64s(n * width + extra)
    }
}

/// The layout of one kernel call: an element count, and whether the operands are
/// made ragged (a length that is not a multiple of the element width), the output
/// buffer the wrong size, or the elements tiled past the parallel threshold.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub n: usize,
    pub ragged: bool,
    pub bad_out: bool,
    pub tiled: bool,
}

impl Layout {
    pub fn read(r: &mut Reader) -> Self {
        let bits = r.byte();
        Layout {
            n: r.below(9),
            ragged: bits & 0b0000_0011 == 0b11,
            bad_out: bits & 0b0000_1100 == 0b1100,
            tiled: bits & 0xf0 == 0xf0,
        }
    }

    /// The output length for `n` elements of `width` numbers (one too many if
    /// `bad_out`).
    pub fn out_len(&self, n: usize, width: usize) -> usize {
        n * width + self.bad_out as usize
    }

    /// Whether a kernel given this layout, for an operand of `width` numbers per
    /// element, must fail on lengths alone (a width of 1 cannot be ragged).
    pub fn malformed(&self, width: usize) -> bool {
        (self.ragged && width > 1) || self.bad_out
    }
}

/// What every kernel target reads first: a reader over `data`, the operation byte and
/// the [`Layout`]; the reader is left at the bytes that follow.
pub fn start(data: &[u8]) -> (Reader<'_>, u8, Layout) {
    let mut r = Reader::new(data);
    let op = r.byte();
    let lay = Layout::read(&mut r);
    (r, op, lay)
}

/// Elements repeated until there are more than `kinemath::batch::PAR_THRESHOLD`, so
/// that the kernel takes its parallel path. Returns the buffer and the repeat count.
pub fn tile(elems: &[f64], width: usize) -> (Vec<f64>, usize) {
    let n = (elems.len() / width).max(1);
    let reps = kinemath::batch::PAR_THRESHOLD / n + 2;
    let mut v = Vec::with_capacity(elems.len() * reps);
    for _ in 0..reps {
        v.extend_from_slice(elems);
    }
    (v, reps)
}

/// Equal as bits, except that any NaN equals any NaN.
pub fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// Whether every number is finite and at most `limit` in magnitude.
pub fn in_range(v: &[f64], limit: f64) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() <= limit)
}

/// Asserts that `q` (4 numbers) is a unit quaternion to `tol`.
pub fn assert_unit(q: &[f64], tol: f64, what: &str, input: &[f64]) {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (n - 1.0).abs() <= tol,
        "{what}: |q| = {n} for {q:?} from {input:?}"
    );
}

/// Unit quaternions from arbitrary numbers: each finite, non-zero, in-range group of
/// four is normalised; any other group becomes the identity. Used where a kernel's
/// contract assumes unit input.
pub fn units(v: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(v.len());
    for c in v.chunks(4) {
        let ok = c.len() == 4 && in_range(c, 1e150);
        let n = if ok {
            c.iter().map(|x| x * x).sum::<f64>().sqrt()
        } else {
            0.0
        };
        if ok && n > 1e-150 {
            out.extend(c.iter().map(|x| x / n));
        } else {
            out.extend_from_slice(&[0.0, 0.0, 0.0, 1.0][..c.len()]);
        }
    }
    out
}
