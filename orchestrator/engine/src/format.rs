//! How results are written as text: reals exact and short, CSV fields quoted when needed.
//! Used by the observers, the slave values' `Display` and the survey's files.

/// Formats reals for result files: the shorter of Rust's shortest round-trip decimal
/// (`1000.5`, `-0`) and its shortest round-trip exponent form (`1e300`, `2.2e-308`), the
/// decimal on a tie. Both parse back to the same bits, and a subnormal stays ~10 characters
/// instead of the 300+ digits of the plain decimal.
///
/// The shortest digits come from `ryu` once per value, and only the chosen form is written:
/// the same text as formatting with `{}` and `{:e}` and keeping the shorter, at a fraction
/// of the cost (test `ryu_text_equals_the_two_std_forms`). Holds its buffers, so the hot
/// path does not allocate.
#[derive(Default)]
pub struct RealFormat {
    digits: ryu::Buffer,
    out: String,
}

impl std::fmt::Debug for RealFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RealFormat")
    }
}

impl RealFormat {
    pub fn format(&mut self, x: f64) -> &str {
        self.out.clear();
        if !x.is_finite() || x == 0.0 {
            // `{}` and `{:e}` give NaN, inf, -inf, 0 and -0 (against 0e0): the decimal.
            use std::fmt::Write as _;
            // Writing to a String cannot fail.
            let _ = write!(self.out, "{x}");
            return &self.out;
        }
        // ryu's text is some placement of the shortest round-trip digits: "123.0", "0.00012",
        // "1e16", "1.5e300". Read back the digits d1..dn and the exponent e of 0.d1..dn·10^e.
        let text = self.digits.format_finite(x);
        let unsigned = text.strip_prefix('-').unwrap_or(text);
        // An exponent is "e", a sign and at most 3 digits: any 'e' is in the last 5 bytes
        // (a scan of the whole text was 4 % of `drape run`'s time).
        let tail = &text.as_bytes()[text.len().saturating_sub(5)..];
        if !tail.contains(&b'e') && !text.ends_with(".0") && !unsigned.starts_with("0.0") {
            // "ddd.ddd" with a nonzero digit before or just after the point: the plain form,
            // n + 1 or n + 2 characters, beats any exponent form (n + 3 or more). Most
            // recorded reals take this path.
            self.out.push_str(text);
            return &self.out;
        }
        let (negative, text) = match text.strip_prefix('-') {
            Some(t) => (true, t),
            None => (false, text),
        };
        let (mantissa, exp10) = match text.split_once('e') {
            Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
            None => (text, 0),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let mut digits = [0u8; 32];
        let mut n = 0;
        let mut point = int.len() as i32 + exp10;
        for &b in int.as_bytes().iter().chain(frac.as_bytes()) {
            if n == 0 && b == b'0' {
                point -= 1;
            } else if n < digits.len() {
                digits[n] = b;
                n += 1;
            }
        }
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
        if negative {
            self.out.push('-');
        }
        if exp_len < plain_len {
            self.out.push(char::from(digits[0]));
            if n > 1 {
                self.out.push('.');
                self.out.push_str(ascii(&digits[1..]));
            }
            self.out.push('e');
            self.out.push_str(itoa(e, &mut [0u8; 12]));
        } else if point <= 0 {
            self.out.push_str("0.");
            self.out.extend(std::iter::repeat_n('0', (-point) as usize));
            self.out.push_str(ascii(digits));
        } else if point < ni {
            self.out.push_str(ascii(&digits[..point as usize]));
            self.out.push('.');
            self.out.push_str(ascii(&digits[point as usize..]));
        } else {
            self.out.push_str(ascii(digits));
            self.out
                .extend(std::iter::repeat_n('0', (point - ni) as usize));
        }
        &self.out
    }
}

/// Digits as text (they are ASCII digits: ryu wrote them).
fn ascii(d: &[u8]) -> &str {
    std::str::from_utf8(d).unwrap_or("")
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
fn itoa(e: i32, buf: &mut [u8; 12]) -> &str {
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
    std::str::from_utf8(&buf[i..]).unwrap_or("0")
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
    /// shortest candidates: std rounds that last digit up, ryu to even. Both parse back to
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
    fn ryu_text_is_the_std_text_but_for_exact_ties_to_even() {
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
