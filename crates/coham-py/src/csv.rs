//! CSV rows of numeric columns, numbers printed exactly as C's `%.10g` prints them (what
//! `pandas.DataFrame.to_csv(float_format="%.10g")` writes, NaN as an empty field), about 20x
//! faster: the run files of 10^7 rows are written in seconds, chunk by chunk.
//!
//! A float is scaled to its ten significant digits with one correctly rounded multiplication
//! or division by an exact power of ten (|error| <= 1.2e-6 of the last digit's unit); when the
//! rounding could go either way within that error (the fraction within 1e-5 of one half), or
//! the power of ten is not exact (outside 1e-13 to 1e31), the digits come from the standard
//! library's exact formatting instead. Either way the digits are those of the exact value
//! rounded to ten, as C's printf gives them.

/// Exact powers of ten in f64 (10^0 to 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `a * 10^k` with at most two correctly rounded operations by exact powers of ten (|k| <= 44),
/// or None.
#[inline]
fn scale(a: f64, k: i32) -> Option<f64> {
    let p = |k: i32| POW10[k as usize];
    match k {
        0..=22 => Some(a * p(k)),
        23..=44 => Some(a * 1e22 * p(k - 22)),
        -22..=-1 => Some(a / p(-k)),
        -44..=-23 => Some(a / 1e22 / p(-k - 22)),
        _ => None,
    }
}

/// Ten significant digits of `a` (> 0, finite) as an integer in [10^9, 10^10) and the decimal
/// exponent of the first digit, or None where the fast path cannot be sure. The scaled value's
/// error is at most two roundings, 2.3e-6 of a unit of its last digit: a fraction further than
/// 1e-5 from one half rounds as the exact value does.
#[inline]
fn fast_digits(a: f64) -> Option<(u64, i32)> {
    // floor(log10(a)) from the binary exponent (log10(2) ~ 78913 / 2^18), corrected below.
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    if e2 < -1000 {
        return None; // subnormal: the exact path
    }
    let mut e = (e2 * 78_913) >> 18;
    for _ in 0..3 {
        let y = scale(a, 9 - e)?;
        if y < 1e9 {
            e -= 1;
            continue;
        }
        if y >= 1e10 {
            e += 1;
            continue;
        }
        let f = y - y.floor();
        if (f - 0.5).abs() < 1e-5 {
            return None;
        }
        let n = y.round() as u64;
        return Some(if n == 10_000_000_000 {
            (1_000_000_000, e + 1)
        } else {
            (n, e)
        });
    }
    None
}

/// The same from the standard library's exact formatting (`{:.9e}`: ten digits, correctly
/// rounded).
fn exact_digits(a: f64) -> (u64, i32) {
    let s = format!("{a:.9e}");
    let (mantissa, exp) = s.split_once('e').expect("{:e} has an exponent");
    let digits: u64 = mantissa
        .bytes()
        .filter(u8::is_ascii_digit)
        .fold(0, |n, d| n * 10 + u64::from(d - b'0'));
    (digits, exp.parse().expect("an integer exponent"))
}

/// Append `x` as `%.10g` prints it; NaN as nothing (an empty field).
pub fn push_g10(out: &mut Vec<u8>, x: f64) {
    if x.is_nan() {
        return;
    }
    if x.is_infinite() {
        out.extend_from_slice(if x > 0.0 { b"inf" } else { b"-inf" });
        return;
    }
    if x.is_sign_negative() {
        out.push(b'-');
    }
    if x == 0.0 {
        out.push(b'0');
        return;
    }
    let a = x.abs();
    let (n, e) = fast_digits(a).unwrap_or_else(|| exact_digits(a));
    let mut d = [0u8; 10];
    let mut m = n;
    for k in (0..10).rev() {
        d[k] = b'0' + (m % 10) as u8;
        m /= 10;
    }
    let last = d.iter().rposition(|&c| c != b'0').unwrap_or(0); // trailing zeros dropped
                                                                // At most 1 + 1 + 9 + 5 or 2 + 3 + 10 bytes: laid out on the stack, appended once.
    let mut buf = [0u8; 24];
    let mut len = 0;
    let mut put = |bytes: &[u8]| {
        buf[len..len + bytes.len()].copy_from_slice(bytes);
        len += bytes.len();
    };
    if !(-4..10).contains(&e) {
        put(&d[..1]);
        if last > 0 {
            put(b".");
            put(&d[1..=last]);
        }
        put(if e < 0 { b"e-" } else { b"e+" });
        let ea = e.unsigned_abs();
        if ea >= 100 {
            put(&[b'0' + (ea / 100) as u8]);
        }
        put(&[b'0' + (ea / 10 % 10) as u8, b'0' + (ea % 10) as u8]);
    } else if e >= 0 {
        let int = e as usize + 1;
        put(&d[..int]);
        if last >= int {
            put(b".");
            put(&d[int..=last]);
        }
    } else {
        put(b"0.");
        put(&b"000"[..(-e - 1) as usize]);
        put(&d[..=last]);
    }
    out.extend_from_slice(&buf[..len]);
}

/// One column of numbers.
pub enum Col<'a> {
    /// Printed as `%.10g`.
    F64(&'a [f64]),
    /// Printed as integers.
    U32(&'a [u32]),
    /// Printed as integers.
    I64(&'a [i64]),
}

impl Col<'_> {
    /// Rows in the column.
    pub fn len(&self) -> usize {
        match self {
            Col::F64(v) => v.len(),
            Col::U32(v) => v.len(),
            Col::I64(v) => v.len(),
        }
    }

    fn push(&self, out: &mut Vec<u8>, i: usize) {
        match self {
            Col::F64(v) => push_g10(out, v[i]),
            Col::U32(v) => push_int(out, i128::from(v[i])),
            Col::I64(v) => push_int(out, i128::from(v[i])),
        }
    }
}

/// Append an integer in decimal.
fn push_int(out: &mut Vec<u8>, v: i128) {
    let mut buf = [0u8; 40];
    let mut at = buf.len();
    let mut m = v.unsigned_abs();
    loop {
        at -= 1;
        buf[at] = b'0' + (m % 10) as u8;
        m /= 10;
        if m == 0 {
            break;
        }
    }
    if v < 0 {
        at -= 1;
        buf[at] = b'-';
    }
    out.extend_from_slice(&buf[at..]);
}

/// Rows `lo..hi` of `cols`, comma-separated, each ended by a newline.
pub fn rows(cols: &[Col<'_>], lo: usize, hi: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity((hi - lo) * cols.len() * 12);
    for i in lo..hi {
        for (j, c) in cols.iter().enumerate() {
            if j > 0 {
                out.push(b',');
            }
            c.push(&mut out, i);
        }
        out.push(b'\n');
    }
    out
}

/// Every row of `cols`, formatted on up to `threads` threads.
pub fn all_rows(cols: &[Col<'_>], threads: usize) -> Vec<u8> {
    let n = cols.first().map_or(0, Col::len);
    let threads = threads.clamp(1, 8).min(n.div_ceil(10_000).max(1));
    if threads == 1 {
        return rows(cols, 0, n);
    }
    let per = n.div_ceil(threads);
    let parts: Vec<Vec<u8>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| s.spawn(move || rows(cols, (t * per).min(n), ((t + 1) * per).min(n))))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a formatting thread"))
            .collect()
    });
    parts.concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(x: f64) -> String {
        let mut v = Vec::new();
        push_g10(&mut v, x);
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn as_printf_prints_them() {
        // Values and what C's printf("%.10g") prints (checked against Python's "%.10g" % x).
        for (x, want) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (1.4, "1.4"),
            (0.1, "0.1"),
            (100.0, "100"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (1234567890.0, "1234567890"),
            (12345678901.0, "1.23456789e+10"),
            (9.99999999995, "10"),
            (9.9999999994, "9.999999999"),
            (-1.1770490677192393, "-1.177049068"),
            (49.41530859719297, "49.4153086"),
            (1e300, "1e+300"),
            (-3.552713678800501e-15, "-3.552713679e-15"),
            (1.5e-40, "1.5e-40"),
            (6.02214076e23, "6.02214076e+23"),
            (2.5e-310, "2.5e-310"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::NAN, ""),
        ] {
            assert_eq!(g(x), want, "{x:e}");
        }
    }

    #[test]
    fn the_fast_path_agrees_with_exact_formatting() {
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Any bits, and values of the magnitudes the fast path takes (1e-40 to 1e50).
            let scaled = (s >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((s % 90) as i32 - 40);
            for x in [f64::from_bits(s), scaled] {
                if !x.is_finite() || x == 0.0 {
                    continue;
                }
                if let Some(fast) = fast_digits(x.abs()) {
                    assert_eq!(fast, exact_digits(x.abs()), "{x:e}");
                }
            }
        }
    }

    #[test]
    fn rows_in_parallel_are_the_rows() {
        let a: Vec<f64> = (0..50_000).map(|k| f64::from(k) * 0.37 - 999.0).collect();
        let b: Vec<u32> = (0..50_000).collect();
        let mut v = Vec::new();
        push_int(&mut v, -1_234_567);
        push_int(&mut v, 0);
        assert_eq!(v, b"-12345670");
        let cols = [Col::F64(&a), Col::U32(&b)];
        assert_eq!(all_rows(&cols, 3), rows(&cols, 0, 50_000));
        assert!(rows(&cols, 0, 2).starts_with(b"-999,0\n-998.63,1\n"));
    }
}
