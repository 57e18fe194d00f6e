//! A debug rasterizer for looking at grooms: three orthographic views (front, side, back) of a
//! generated groom or a `.hair` file, strands drawn as anti-aliased lines with Kajiya-Kay shading
//! over the head ellipsoid, written as a PNG (a tiny stored-deflate encoder; no dependencies).
//!
//! `cargo run --release -p tress-hair --example preview -- [head|ball|FILE.hair] [straight|wavy|curly] [STRANDS] [OUT.png] [SEED]`

use glam::{Vec2, Vec3};
use std::path::Path;
use tress_hair::{generate, hairfile, Ellipsoid, GroomParams, HairShape, StrandSet, Style};

const W: usize = 420;
const H: usize = 520;

struct Panel {
    color: Vec<Vec3>,
    head_depth: Vec<f32>,
}

/// Camera basis for a view: right, up, toward-viewer.
fn basis(view: usize) -> (Vec3, Vec3, Vec3) {
    let toward = match view {
        0 => Vec3::Z,
        1 => Vec3::X,
        _ => -Vec3::Z,
    };
    let up = Vec3::Y;
    let right = up.cross(toward);
    (right, up, toward)
}

fn render_panel(
    s: &StrandSet,
    head: Option<Ellipsoid>,
    view: usize,
    center: Vec3,
    scale: f32,
) -> Panel {
    let (right, up, toward) = basis(view);
    let bg = Vec3::new(0.93, 0.93, 0.95);
    let mut color = vec![bg; W * H];
    let mut head_depth = vec![f32::NEG_INFINITY; W * H];
    let to_px = |p: Vec3| -> (Vec2, f32) {
        let q = p - center;
        (
            Vec2::new(
                W as f32 * 0.5 + q.dot(right) * scale,
                H as f32 * 0.5 - q.dot(up) * scale,
            ),
            q.dot(toward),
        )
    };
    let light = Vec3::new(0.4, 0.7, 0.6).normalize();
    if let Some(e) = head {
        for y in 0..H {
            for x in 0..W {
                let sx = (x as f32 + 0.5 - W as f32 * 0.5) / scale;
                let sy = -(y as f32 + 0.5 - H as f32 * 0.5) / scale;
                let origin = center + right * sx + up * sy + toward * 1000.0;
                if let Some(t) = e.ray_intersect(origin, -toward) {
                    let p = origin - toward * t;
                    let n = e.normal(p);
                    let d = n.dot(light).max(0.0);
                    color[y * W + x] = Vec3::new(0.85, 0.62, 0.5) * (0.25 + 0.75 * d);
                    head_depth[y * W + x] = (p - center).dot(toward);
                }
            }
        }
    }
    // Segments far to near (painter's order), skipping what the head hides.
    let mut segs: Vec<(f32, u32)> = Vec::with_capacity(s.points.len());
    for st in 0..s.strand_count() {
        let r = s.strand(st);
        for i in r.start..r.end - 1 {
            let d = (s.points[i] + s.points[i + 1] - center * 2.0).dot(toward) * 0.5;
            segs.push((d, i as u32));
        }
    }
    segs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (_, depth_lo) = to_px(center - toward * 40.0);
    let view_dir = toward;
    let half = (light + view_dir).normalize();
    for &(_, i) in &segs {
        let i = i as usize;
        let (a, b) = (s.points[i], s.points[i + 1]);
        let tan = (b - a).normalize_or_zero();
        let tl = tan.dot(light);
        let diffuse = (1.0 - tl * tl).max(0.0).sqrt();
        let th = tan.dot(half);
        let spec = (1.0 - th * th).max(0.0).sqrt().powf(60.0);
        let (pa, za) = to_px(a);
        let (pb, zb) = to_px(b);
        // Depth cue: hair at the back of the volume is darker.
        let depth = (((za + zb) * 0.5 - depth_lo) / 40.0).clamp(0.0, 1.0);
        let base = Vec3::new(0.16, 0.085, 0.04);
        let c = base * (0.15 + 0.85 * diffuse) * (0.3 + 0.7 * depth)
            + Vec3::splat(0.25 * spec) * (0.3 + 0.7 * depth);
        let len = (pb - pa).length();
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f32 / steps as f32;
            let p = pa.lerp(pb, t);
            let z = za + (zb - za) * t;
            let (fx, fy) = (p.x - 0.5, p.y - 0.5);
            let (x0, y0) = (fx.floor(), fy.floor());
            let (wx, wy) = (fx - x0, fy - y0);
            for (dx, dy, w) in [
                (0, 0, (1.0 - wx) * (1.0 - wy)),
                (1, 0, wx * (1.0 - wy)),
                (0, 1, (1.0 - wx) * wy),
                (1, 1, wx * wy),
            ] {
                let (x, y) = (x0 as i64 + dx, y0 as i64 + dy);
                if x < 0 || y < 0 || x >= W as i64 || y >= H as i64 {
                    continue;
                }
                let idx = y as usize * W + x as usize;
                if z < head_depth[idx] {
                    continue;
                }
                let alpha = 0.45 * w / (steps as f32 / len.max(0.5)).max(1.0);
                color[idx] = color[idx] * (1.0 - alpha) + c * alpha;
            }
        }
    }
    Panel { color, head_depth }
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// Encodes 8-bit RGB as PNG with zlib "stored" (uncompressed) deflate blocks.
fn encode_png(w: usize, h: usize, rgb: &[u8]) -> Vec<u8> {
    let mut raw = Vec::with_capacity(h * (w * 3 + 1));
    for row in rgb.chunks_exact(w * 3) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut z = vec![0x78, 0x01];
    let chunks: Vec<&[u8]> = raw.chunks(65_535).collect();
    for (i, c) in chunks.iter().enumerate() {
        z.push(u8::from(i + 1 == chunks.len()));
        z.extend_from_slice(&(c.len() as u16).to_le_bytes());
        z.extend_from_slice(&(!(c.len() as u16)).to_le_bytes());
        z.extend_from_slice(c);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + u32::from(x)) % 65_521;
        b = (b + a) % 65_521;
    }
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&(w as u32).to_be_bytes());
    ihdr.extend_from_slice(&(h as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &z);
    chunk(b"IEND", &[]);
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let source = args.first().map_or("head", String::as_str);
    let style: Style = args
        .get(1)
        .map_or(Ok(Style::Straight), |s| s.parse())
        .unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(2)
        });
    let strands: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let out = args.get(3).map_or("preview.png", String::as_str);
    let seed: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    // Optional zoom around a point (x, y in scene units) to look at strand detail.
    let zoom: f32 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let focus_y: Option<f32> = args.get(6).and_then(|s| s.parse().ok());
    let t0 = std::time::Instant::now();
    let (set, head) = if source.ends_with(".hair") {
        match hairfile::read_file(Path::new(source)) {
            Ok(s) => (s, None),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1)
            }
        }
    } else {
        let base = if source == "ball" {
            GroomParams::ball()
        } else {
            GroomParams::head()
        };
        let p = GroomParams {
            shape: if source == "ball" {
                HairShape::Ball
            } else {
                HairShape::Head
            },
            style,
            strands,
            seed,
            ..base
        };
        let g = generate(&p);
        (g.strands, g.head)
    };
    eprintln!(
        "{} strands, {} points in {:.3} s",
        set.strand_count(),
        set.points.len(),
        t0.elapsed().as_secs_f64()
    );
    if out == "-" {
        return;
    }
    let (lo, hi) = set.bounds();
    let mut center = (lo + hi) * 0.5;
    let ext = hi - lo;
    let scale = (W as f32 / ext.x.max(ext.z)).min(H as f32 / ext.y) * 0.92 * zoom;
    if let Some(y) = focus_y {
        center.y = y;
    }
    let panels: Vec<Panel> = (0..3)
        .map(|v| render_panel(&set, head, v, center, scale))
        .collect();
    let mut rgb = vec![0u8; 3 * W * H * 3];
    for (pi, p) in panels.iter().enumerate() {
        let _ = &p.head_depth;
        for y in 0..H {
            for x in 0..W {
                let c = p.color[y * W + x];
                let o = (y * 3 * W + pi * W + x) * 3;
                for (j, v) in c.to_array().iter().enumerate() {
                    rgb[o + j] = (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8;
                }
            }
        }
    }
    std::fs::write(out, encode_png(3 * W, H, &rgb)).expect("write png");
    eprintln!("wrote {out}");
}
