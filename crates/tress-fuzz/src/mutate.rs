//! Mutations: byte edits, tokens that broke tress before (huge and tiny numbers, NaN, counts
//! past u32, control characters), and structure-aware JSON edits; all from a seeded generator,
//! so a run is reproducible from its seed.

use serde_json::Value;

/// xorshift64*: small, fast, seeded, good enough to pick mutations.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed (0 is remapped: xorshift needs a non-zero state).
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// True with probability 1/`n`.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }

    /// One element of a non-empty slice.
    pub fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// Text tokens that are hard for a loader.
pub const TOKENS: &[&str] = &[
    "1e38",
    "-1e38",
    "3.4028235e38",
    "1e308",
    "1e999",
    "-0",
    "0",
    "NaN",
    "inf",
    "1e-45",
    "1e-300",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "-1",
    "65536",
    "2.5",
    "null",
    "[]",
    "{}",
    "\"\"",
    "[[[[[[[[",
    "\"\\u0000\"",
    "\"\\u001b[2J\"",
    "\"from\"",
    "\"output\"",
    "1e6",
    "1000001",
    "\r\n",
    "\"",
    ",",
    "\u{feff}",
    "\n\n",
    ",,,,",
    "\"a\"\"b\"",
    "true",
    "\"../../../../dev/zero\"",
    "\"/dev/zero\"",
    "\"graphs\"",
    "{\"from\": \"out\"}",
    "1e20",
];

/// Floats that are hard for numeric code.
pub const FLOATS: &[f64] = &[
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e-45,
    1e-30,
    1e-20,
    1e6,
    1.000001e6,
    1e20,
    1e30,
    1e38,
    3.4e38,
    -1e38,
    1e308,
    0.5,
    2.0,
    90.0,
    180.0,
    360.0,
    4294967295.0,
    65536.0,
    1e-7,
];

/// A byte-level mutation of `data` (`other` is another corpus member to splice from).
pub fn bytes(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let n = data.len();
    match rng.below(10) {
        0 if n > 0 => {
            let i = rng.below(n);
            data[i] ^= 1 << rng.below(8);
        }
        1 if n > 0 => {
            let i = rng.below(n);
            data[i] = rng.next() as u8;
        }
        2 => {
            let i = rng.below(n + 1);
            let t = rng.pick(TOKENS).as_bytes();
            data.splice(i..i, t.iter().copied());
        }
        3 if n > 0 => {
            let i = rng.below(n);
            let len = 1 + rng.below((n - i).min(64));
            data.drain(i..i + len);
        }
        4 if n > 0 => {
            let i = rng.below(n);
            let len = 1 + rng.below((n - i).min(256));
            let chunk: Vec<u8> = data[i..i + len].to_vec();
            let at = rng.below(n + 1);
            let most = if rng.one_in(8) { 200 } else { 3 };
            let times = 1 + rng.below(most);
            for _ in 0..times {
                data.splice(at..at, chunk.iter().copied());
            }
        }
        5 if n > 0 => data.truncate(rng.below(n)),
        6 if !other.is_empty() => {
            let i = rng.below(other.len());
            let len = 1 + rng.below((other.len() - i).min(512));
            let at = rng.below(n + 1);
            data.splice(at..at, other[i..i + len].iter().copied());
        }
        7 if n >= 4 => {
            // A 32-bit little-endian word set to a boundary value (counts and flags of a
            // binary header, floats of its arrays).
            let i = rng.below(n - 3) & !3;
            let v: u32 = match rng.below(6) {
                0 => u32::MAX,
                1 => 0,
                2 => 1 << rng.below(32),
                3 => (*rng.pick(FLOATS) as f32).to_bits(),
                4 => f32::NAN.to_bits(),
                _ => rng.next() as u32,
            };
            data[i..i + 4].copy_from_slice(&v.to_le_bytes());
        }
        8 => numbers(rng, data),
        _ => {
            let i = rng.below(n + 1);
            let c = [0u8, b'\r', b'\n', 0x1b, 0xff, b'"', b',', b'{', b'['];
            data.insert(i, *rng.pick(&c));
        }
    }
}

/// Replaces one number in the text with a hard one.
fn numbers(rng: &mut Rng, data: &mut Vec<u8>) {
    let starts: Vec<usize> = (0..data.len())
        .filter(|&i| data[i].is_ascii_digit() && (i == 0 || !data[i - 1].is_ascii_alphanumeric()))
        .collect();
    if starts.is_empty() {
        return;
    }
    let s = *rng.pick(&starts);
    let mut e = s;
    while e < data.len() && (data[e].is_ascii_alphanumeric() || b".-+".contains(&data[e])) {
        e += 1;
    }
    let v = rng.pick(FLOATS).to_string();
    data.splice(s..e, v.bytes());
}

/// A structure-aware edit of a JSON document: a value replaced by a hard one, a key or element
/// removed or duplicated, a link pointed elsewhere. `None` when the text is not JSON.
pub fn json(rng: &mut Rng, text: &[u8]) -> Option<Vec<u8>> {
    let mut v: Value = serde_json::from_slice(text).ok()?;
    let edits = 1 + rng.below(2);
    for _ in 0..edits {
        let mut paths = Vec::new();
        collect(&v, &mut Vec::new(), &mut paths);
        if paths.is_empty() {
            break;
        }
        let path = rng.pick(&paths).clone();
        let Some(slot) = get_mut(&mut v, &path) else {
            continue;
        };
        let old = slot.clone();
        *slot = match rng.below(11) {
            0 | 1 => Value::from(*rng.pick(FLOATS) * if rng.one_in(4) { -1.0 } else { 1.0 }),
            9 | 10 if old.is_number() => {
                // A plausible value: the old one scaled, so validation lets it through.
                let x = old.as_f64().unwrap_or(1.0);
                let k = [0.0, 0.5, 0.9, 1.1, 2.0, 10.0, -1.0][rng.below(7)];
                Value::from(x * k + if rng.one_in(3) { 1.0 } else { 0.0 })
            }
            3 => Value::from(rng.pick(TOKENS).trim_matches('"').to_string()),
            4 => Value::Null,
            5 => serde_json::json!([old.clone(), old.clone()]),
            6 => match &old {
                Value::Array(a) if !a.is_empty() => {
                    let mut a = a.clone();
                    let i = rng.below(a.len());
                    if rng.one_in(2) {
                        a.remove(i);
                    } else {
                        let x = a[i].clone();
                        a.insert(i, x);
                    }
                    Value::Array(a)
                }
                Value::Object(o) if !o.is_empty() => {
                    let mut o = o.clone();
                    let k = o
                        .keys()
                        .nth(rng.below(o.len()))
                        .cloned()
                        .unwrap_or_default();
                    o.remove(&k);
                    Value::Object(o)
                }
                other => other.clone(),
            },
            7 => serde_json::json!({"from": *rng.pick(&["out", "r", "tt", "trt", "x", ""])}),
            _ => Value::from(rng.next() as u32),
        };
    }
    let out = if rng.one_in(2) {
        serde_json::to_vec_pretty(&v)
    } else {
        serde_json::to_vec(&v)
    };
    out.ok()
}

fn collect(v: &Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(at.clone());
    match v {
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(i.to_string());
                collect(x, at, out);
                at.pop();
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                at.push(k.clone());
                collect(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[String]) -> Option<&'a mut Value> {
    let mut cur = v;
    for p in path {
        cur = match cur {
            Value::Array(a) => a.get_mut(p.parse::<usize>().ok()?)?,
            Value::Object(o) => o.get_mut(p)?,
            _ => return None,
        };
    }
    Some(cur)
}
