//! The numbers of `history.csv`, written as Rust's `{:e}` writes them (the shortest digits
//! that read back to the same `f64`, in scientific notation: `7.459999999825003e4`, `5e-5`,
//! `0e0`), but several times faster: a run writes 20 000 rows per simulated second, and
//! through `write!` and the formatting machinery the numbers were a tenth of the run.
//!
//! The digits come from Ryū (Adams, "Ryū: fast float-to-string conversion", PLDI 2018, the
//! `ryu` crate): the shortest that read back to the same `f64`, the closest of those to it,
//! a tie to the even digit (as Python's `repr` writes them); only the layout is rewritten
//! here. The standard library's Grisu finds the same digits but for about one random bit
//! pattern in 8 000, whose last digit it writes one off: a tie broken upwards
//! (`7.890476986622403e14` for 789047698662240.25, Ryū's `…402e14`) or a 17th digit not the
//! closest (`1.6582067800885623e15` for 1658206780088562.25, Ryū's `…622e15`). Either text
//! reads back to the same `f64`. The test checks the bytes against `{:e}` over a million
//! random bit patterns and the special values, those differences included, and
//! the round trip of every one.
//!
//! Ryū's scientific text (exponents outside −5..16) is already `{:e}`'s layout and is
//! copied; its plain decimals are rearranged in one pass (77 against 90 ns a number when
//! the text was parsed back into digits first, 2026-12-25, AMD EPYC; the same bytes over
//! 2·10⁷ numbers).

/// Appends `v` to `out` as `format!("{v:e}")` writes it, but for the rare last digit of the
/// module docs.
pub fn push_lower_exp(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        // "inf", "-inf", "NaN", as `{:e}` writes them.
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format_finite(v).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    if negative {
        out.push(b'-');
    }
    // Ryū writes `d.ddde±x` (or `de±x`) when the exponent is outside −5..16: `{:e}`'s own
    // layout, its digits the shortest, so no trailing zero. Otherwise a plain decimal.
    if text.contains(&b'e') {
        out.extend_from_slice(text);
        return;
    }
    let dot = text.iter().position(|&b| b == b'.').unwrap_or(text.len());
    let (int, frac) = (&text[..dot], text.get(dot + 1..).unwrap_or(&[]));
    let exponent = if int == b"0" {
        // `0.000ddd` (or `0.0`): the digits after the zeros, 10^−(zeros + 1).
        let zeros = frac.iter().take_while(|&&d| d == b'0').count();
        let significant = &frac[zeros..];
        if significant.is_empty() {
            out.extend_from_slice(b"0e0");
            return;
        }
        push_mantissa(out, significant, &[]);
        -(zeros as i32 + 1)
    } else if frac.iter().all(|&d| d == b'0') {
        // `dd00.0`: an integer, its trailing zeros not significant.
        let end = int.len() - int.iter().rev().take_while(|&&d| d == b'0').count();
        push_mantissa(out, &int[..end], &[]);
        int.len() as i32 - 1
    } else {
        // `dd.ddd`: every digit significant (the last one is not a zero).
        push_mantissa(out, int, frac);
        int.len() as i32 - 1
    };
    out.push(b'e');
    let mut itoa = [0u8; 8];
    out.extend_from_slice(format_i32(exponent, &mut itoa));
}

/// The significant digits `head` then `tail` (`head` not empty) as `d.ddd`, or `d` alone.
fn push_mantissa(out: &mut Vec<u8>, head: &[u8], tail: &[u8]) {
    out.push(head[0]);
    if head.len() + tail.len() > 1 {
        out.push(b'.');
        out.extend_from_slice(&head[1..]);
        out.extend_from_slice(tail);
    }
}

/// `v` in decimal into the end of `buf`, the slice written returned.
fn format_i32(v: i32, buf: &mut [u8; 8]) -> &[u8] {
    let mut n = v.unsigned_abs();
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    if v < 0 {
        i -= 1;
        buf[i] = b'-';
    }
    &buf[i..]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `push_lower_exp(v)` reads back to `v` and is `{:e}`'s text, or differs from it by one
    /// in the last digit only (module docs); counted in `last_digit`.
    fn check(v: f64, last_digit: &mut usize) {
        let mut out = Vec::new();
        push_lower_exp(&mut out, v);
        let ours = std::str::from_utf8(&out).unwrap();
        let std = format!("{v:e}");
        if v.is_nan() {
            assert_eq!(ours, "NaN");
            return;
        }
        assert_eq!(
            ours.parse::<f64>().unwrap().to_bits(),
            v.to_bits(),
            "{ours}"
        );
        if ours != std {
            let (a, ea) = ours.split_once('e').unwrap();
            let (b, eb) = std.split_once('e').unwrap();
            let (la, lb) = (a.as_bytes()[a.len() - 1], b.as_bytes()[b.len() - 1]);
            assert!(
                ea == eb
                    && a.len() == b.len()
                    && a[..a.len() - 1] == b[..b.len() - 1]
                    && la.abs_diff(lb) == 1,
                "bits {:#x}: {ours} against {std}",
                v.to_bits()
            );
            *last_digit += 1;
        }
    }

    #[test]
    fn writes_what_lower_exp_writes() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            5e-5,
            1.625,
            74599.99999825003,
            1e21,
            1e-7,
            123456.0,
            0.1,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            check(v, &mut 0);
        }
        // Random bit patterns (every exponent and mantissa), and numbers of a run's size.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut last_digit = 0;
        for _ in 0..500_000 {
            check(f64::from_bits(next()), &mut last_digit);
            let scale = 10f64.powi((next() % 24) as i32 - 12);
            check(
                (next() >> 11) as f64 / (1u64 << 53) as f64 * scale,
                &mut last_digit,
            );
        }
        // Rare (128 of the 10^6 when written): the standard library's last digit one off.
        assert!(
            last_digit <= 1000,
            "{last_digit} of 10^6 differ in the last digit"
        );
        eprintln!("{last_digit} of 10^6 differ from {{:e}} in the last digit");
    }
}
