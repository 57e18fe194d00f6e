//! Number formatting of the `tress eval` contract: 9 significant digits, like C's `%.9g`.

/// Formats `v` with 9 significant digits in the shortest of fixed or scientific notation,
/// trailing zeros removed (C's `%.9g`), so an f32 value round-trips exactly.
pub fn g9(v: f64) -> String {
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    if !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    // Round to 9 significant digits first: the exponent after rounding decides the notation.
    let sci = format!("{v:.8e}");
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` always has an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    if (-4..9).contains(&exp) {
        let decimals = (8 - exp).max(0) as usize;
        strip_zeros(format!("{v:.decimals$}"))
    } else {
        let m = strip_zeros(mantissa.to_string());
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", exp.abs())
    }
}

fn strip_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::g9;

    #[test]
    fn matches_printf_g9() {
        assert_eq!(g9(0.000463963093), "0.000463963093");
        assert_eq!(g9(3.12023769e-37), "3.12023769e-37");
        assert_eq!(g9(1.19791998), "1.19791998");
        assert_eq!(g9(123456789.0), "123456789");
        assert_eq!(g9(1234567890.0), "1.23456789e+09");
        assert_eq!(g9(0.5), "0.5");
        assert_eq!(g9(-2.0), "-2");
        assert_eq!(g9(0.0000123), "1.23e-05");
        assert_eq!(g9(9.999999999e-5), "0.0001");
    }

    #[test]
    fn f32_round_trips() {
        for v in [0.1f32, 1.0 / 3.0, 7.654321e-20, 3.4e38, f32::MIN_POSITIVE] {
            let s = g9(f64::from(v));
            assert_eq!(s.parse::<f32>().unwrap(), v, "{s}");
        }
    }
}
