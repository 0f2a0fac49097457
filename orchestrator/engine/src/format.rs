//! How results are written as text: reals exact and short, CSV fields quoted when needed.
//! Used by the observers, the slave values' `Display` and the survey's files.

/// Formats reals for result files: the shorter of Rust's shortest round-trip decimal
/// (`1000.5`, `-0`) and its shortest round-trip exponent form (`1e300`, `2.2e-308`), the
/// decimal on a tie. Both parse back to the same bits, and a subnormal stays ~10 characters
/// instead of the 300+ digits of the plain decimal.
///
/// The shortest digits come from `zmij` once per value (Schubfach; 0.6× ryu's time per value
/// on this project's result rows, the same text), and only the chosen form is written: the
/// same text as formatting with `{}` and `{:e}` and keeping the shorter, at a fraction of the
/// cost (test `shortest_text_is_the_std_text_but_for_exact_ties_to_even`). Holds its buffers,
/// so the hot path does not allocate.
#[derive(Default)]
pub struct RealFormat {
    digits: zmij::Buffer,
    out: Vec<u8>,
}

impl std::fmt::Debug for RealFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RealFormat")
    }
}

impl RealFormat {
    pub fn format(&mut self, x: f64) -> &str {
        self.format_bytes(x);
        // Only ASCII was written: digits, '-', '.', 'e', and std's "NaN", "inf".
        std::str::from_utf8(&self.out).unwrap_or("NaN")
    }

    /// [`RealFormat::format`] as bytes (what the CSV writer copies).
    pub fn format_bytes(&mut self, x: f64) -> &[u8] {
        self.out.clear();
        if !x.is_finite() || x == 0.0 {
            // `{}` and `{:e}` give NaN, inf, -inf, 0 and -0 (against 0e0): the decimal.
            use std::io::Write as _;
            // Writing to a Vec cannot fail.
            let _ = write!(self.out, "{x}");
            return &self.out;
        }
        // zmij's text is some placement of the shortest round-trip digits: "123.0", "0.00012",
        // "1e16", "1.5e300". Read back the digits d1..dn and the exponent of 0.d1..dn·10^point.
        let text = self.digits.format_finite(x).as_bytes();
        let unsigned = text.strip_prefix(b"-").unwrap_or(text);
        // An exponent is "e", a sign and at most 3 digits: any 'e' is in the last 5 bytes.
        let tail = &text[text.len().saturating_sub(5)..];
        if !tail.contains(&b'e') && !text.ends_with(b".0") && !unsigned.starts_with(b"0.0") {
            // "ddd.ddd" with a nonzero digit before or just after the point: the plain form,
            // n + 1 or n + 2 characters, beats any exponent form (n + 3 or more). Most
            // recorded reals take this path.
            self.out.extend_from_slice(text);
            return &self.out;
        }
        if let Some(rest) = unsigned.strip_prefix(b"0.00") {
            if !tail.contains(&b'e') {
                // 0.00…0d1..dn (|x| < 1e-2): n shortest digits after z zeros. The
                // plain form is 2 + z + n characters, the exponent form d1.d2..dn e-(z+1) is
                // n + (n > 1) + 3: the decimal is shorter or tied for z = 2 (the tie goes to
                // the decimal), the exponent form for z ≥ 3 when n > 1 (or z ≥ 2 when n = 1).
                let z = 2 + rest.iter().take_while(|&&b| b == b'0').count();
                let d = &unsigned[2 + z..];
                let n = d.len();
                let exp_len = n + usize::from(n > 1) + 3;
                if exp_len >= 2 + z + n {
                    self.out.extend_from_slice(text);
                } else {
                    if unsigned.len() < text.len() {
                        self.out.push(b'-');
                    }
                    push_exponent_form(&mut self.out, d, -(z as i32) - 1);
                }
                return &self.out;
            }
        }
        let negative = unsigned.len() < text.len();
        let mut digits = [0u8; 32];
        let mut n = 0;
        let mut point = 0i32; // digits before the point, leading zeros not counted
        let mut seen_point = false;
        let mut exp10 = 0i32;
        let mut i = 0;
        while i < unsigned.len() {
            match unsigned[i] {
                b'.' => seen_point = true,
                b'e' => {
                    let e = &unsigned[i + 1..];
                    let (neg, e) = match e.strip_prefix(b"-") {
                        Some(e) => (true, e),
                        None => (false, e.strip_prefix(b"+").unwrap_or(e)),
                    };
                    let m = e
                        .iter()
                        .fold(0i32, |m, &d| m * 10 + i32::from(d.wrapping_sub(b'0')));
                    exp10 = if neg { -m } else { m };
                    break;
                }
                b'0' if n == 0 => {
                    if seen_point {
                        point -= 1;
                    }
                }
                d => {
                    if n < digits.len() {
                        digits[n] = d;
                        n += 1;
                    }
                    if !seen_point {
                        point += 1;
                    }
                }
            }
            i += 1;
        }
        // Zeros after the first nonzero digit but before the point were counted as digits;
        // trailing zeros are dropped below (they belong to `point`).
        point += exp10;
        while n > 1 && digits[n - 1] == b'0' {
            n -= 1;
        }
        let digits = &digits[..n];
        let ni = n as i32;
        let plain_len = if point <= 0 {
            2 - point + ni
        } else if point < ni {
            ni + 1
        } else {
            point
        };
        let e = point - 1;
        let exp_len = ni + i32::from(n > 1) + 1 + decimal_len(e);
        let out = &mut self.out;
        if negative {
            out.push(b'-');
        }
        if exp_len < plain_len {
            push_exponent_form(out, digits, e);
        } else if point <= 0 {
            out.extend_from_slice(b"0.");
            out.extend(std::iter::repeat_n(b'0', (-point) as usize));
            out.extend_from_slice(digits);
        } else if point < ni {
            out.extend_from_slice(&digits[..point as usize]);
            out.push(b'.');
            out.extend_from_slice(&digits[point as usize..]);
        } else {
            out.extend_from_slice(digits);
            out.extend(std::iter::repeat_n(b'0', (point - ni) as usize));
        }
        &self.out
    }
}

/// `d1.d2..dn e<e>` (no point for one digit): the exponent form of the digits `d`.
fn push_exponent_form(out: &mut Vec<u8>, d: &[u8], e: i32) {
    out.push(d[0]);
    if d.len() > 1 {
        out.push(b'.');
        out.extend_from_slice(&d[1..]);
    }
    out.push(b'e');
    out.extend_from_slice(itoa(e, &mut [0u8; 12]));
}

/// Characters of `e` in decimal, with its minus sign.
fn decimal_len(e: i32) -> i32 {
    let mut len = i32::from(e < 0) + 1;
    let mut m = e.unsigned_abs();
    while m >= 10 {
        m /= 10;
        len += 1;
    }
    len
}

/// `e` in decimal, written into `buf`.
fn itoa(e: i32, buf: &mut [u8; 12]) -> &[u8] {
    let mut i = buf.len();
    let mut m = e.unsigned_abs();
    loop {
        i -= 1;
        buf[i] = b'0' + (m % 10) as u8;
        m /= 10;
        if m == 0 {
            break;
        }
    }
    if e < 0 {
        i -= 1;
        buf[i] = b'-';
    }
    &buf[i..]
}

/// [`RealFormat::format`] as a new String (outside hot paths).
pub fn fmt_real(x: f64) -> String {
    RealFormat::default().format(x).to_owned()
}

/// One CSV field as RFC 4180 wants it: quoted (inner quotes doubled) when it holds a comma,
/// a quote or a line break, else as it is.
pub fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: `{}` and `{:e}`, the shorter, the decimal on a tie.
    fn by_std(x: f64) -> String {
        let (plain, exp) = (format!("{x}"), format!("{x:e}"));
        if exp.len() < plain.len() {
            exp
        } else {
            plain
        }
    }

    /// Same text as `by_std`, except where the value lies exactly halfway between two
    /// shortest candidates: std rounds that last digit up, zmij to even. Both parse back to
    /// the same bits and have the same length. Returns whether it was such a tie.
    fn check(f: &mut RealFormat, x: f64) -> bool {
        let (ours, std) = (f.format(x).to_owned(), by_std(x));
        if x.is_nan() {
            assert_eq!(ours, "NaN");
            return false;
        }
        assert_eq!(
            ours.parse::<f64>().map(f64::to_bits),
            Ok(x.to_bits()),
            "{ours}"
        );
        if ours == std {
            return false;
        }
        let (a, b) = (ours.as_bytes(), std.as_bytes());
        let last = a.iter().zip(b).rposition(|(p, q)| p != q);
        let Some(i) = last else {
            panic!("{x:?}: {ours} against {std}");
        };
        let tie = a.len() == b.len()
            && a[..i] == b[..i]
            && a[i + 1..] == b[i + 1..]
            && a[i].abs_diff(b[i]) == 1
            && (a[i] - b'0').is_multiple_of(2);
        assert!(tie, "{x:?}: {ours} against {std}");
        true
    }

    #[test]
    fn shortest_text_is_the_std_text_but_for_exact_ties_to_even() {
        use rand::{Rng, SeedableRng};
        let mut f = RealFormat::default();
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1000.5,
            1e15,
            1e16,
            1e17,
            1e21,
            1e22,
            1e-5,
            1e-6,
            1e-7,
            123456.0,
            1.5e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            2.2e-308,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e5,
            1e6,
            100.0,
            0.001,
            12.5e-3,
            9.999e9,
        ];
        for x in special {
            assert!(!check(&mut f, x), "{x:?}");
            assert_eq!(f.format(x), by_std(x));
        }
        // Every bit pattern equally likely (all exponents), then reals of result-file sizes.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(20261215);
        let mut ties = 0;
        let n = 300_000;
        for _ in 0..n {
            ties += usize::from(check(&mut f, f64::from_bits(rng.random::<u64>())));
            let y = rng.random_range(-3000.0..3000.0) * 10f64.powi(rng.random_range(-12..6));
            ties += usize::from(check(&mut f, y));
            ties += usize::from(check(&mut f, (y * 1e3).round() / 1e3));
        }
        println!("exact ties: {ties} of {}", 3 * n);
        assert!(ties < 3 * n / 1000, "{ties}");
    }
}
