//! The exported WGSL run on a GPU (Mesa's lavapipe where there is none) against `tress eval`:
//! for every shipped graph and a graph with every map and varying lobe shapes, ≥ 2000 rows of
//! the eval contract (random directions, h, strands, t, root UVs, hairs in front), single and
//! multiple scattering, within 2e-3 relative (denominator floored at 1e-6 of the column max).
//! Its own test target (`cargo test --test export_gpu`); prints the worst error per graph.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROWS: usize = 4096;
const TOLERANCE: f64 = 2e-3;
/// Floats per input row: wo (3), wi (3), h, t, root u, root v, hairs in front, strand bits.
const IN: usize = 12;
/// Floats per output row: single rgb, pad, multiple rgb, pad.
const OUT: usize = 8;

struct Row {
    wo: [f32; 3],
    wi: [f32; 3],
    h: f32,
    strand: u32,
    t: f32,
    uv: [f32; 2],
    n: f32,
}

/// Deterministic rows: directions uniform on the sphere, everything else uniform in its range;
/// every eighth row has no hair in front, every eighth a fraction of one.
fn rows() -> Vec<Row> {
    let mut s = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let dir = |next: &mut dyn FnMut() -> f32| {
        let z = 2.0 * next() - 1.0;
        let a = 2.0 * std::f32::consts::PI * next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        [z, r * a.cos(), r * a.sin()]
    };
    (0..ROWS)
        .map(|k| {
            let wo = dir(&mut next);
            let wi = dir(&mut next);
            let n = match k % 8 {
                0 => 0.0,
                1 => next(),
                _ => 6.0 * next(),
            };
            Row {
                wo,
                wi,
                h: 2.0 * next() - 1.0,
                strand: (next() * 1.0e6) as u32,
                t: next(),
                uv: [next(), next()],
                n,
            }
        })
        .collect()
}

fn csv(rows: &[Row]) -> String {
    let mut s =
        String::from("wo_x,wo_y,wo_z,wi_x,wi_y,wi_z,h,strand,t,root_u,root_v,hairs_in_front\n");
    for r in rows {
        s.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{},{:?},{:?},{:?},{:?}\n",
            r.wo[0],
            r.wo[1],
            r.wo[2],
            r.wi[0],
            r.wi[1],
            r.wi[2],
            r.h,
            r.strand,
            r.t,
            r.uv[0],
            r.uv[1],
            r.n
        ));
    }
    s
}

/// p_r, p_g, p_b of `tress eval --graph` for every row.
fn eval(graph: &Path, input: &Path, multiple: bool) -> Vec<[f64; 3]> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tress"));
    cmd.args(["eval", "--graph"])
        .arg(graph)
        .arg("--input")
        .arg(input);
    if multiple {
        cmd.arg("--multiple");
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').take(3).map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    name: String,
}

fn gpu() -> Gpu {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .expect(
        "no GPU adapter: install Mesa's Vulkan drivers (scripts/setup-debian) or set WGPU_BACKEND",
    );
    let name = format!("{:?}", adapter.get_info());
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("tress export check"),
        ..Default::default()
    }))
    .expect("request_device");
    Gpu {
        device,
        queue,
        name,
    }
}

/// The harness: the exported module plus a compute entry point that calls both functions.
fn harness(module: &str) -> String {
    format!(
        "{module}\n\
@group(0) @binding(0) var<storage, read> rows: array<f32>;\n\
@group(0) @binding(1) var<storage, read_write> results: array<f32>;\n\
@compute @workgroup_size(64)\n\
fn check_main(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
    let k = id.x;\n\
    if k >= arrayLength(&rows) / {IN}u {{ return; }}\n\
    let b = k * {IN}u;\n\
    let wo = vec3<f32>(rows[b], rows[b + 1u], rows[b + 2u]);\n\
    let wi = vec3<f32>(rows[b + 3u], rows[b + 4u], rows[b + 5u]);\n\
    let h = rows[b + 6u];\n\
    let t = rows[b + 7u];\n\
    let uv = vec2<f32>(rows[b + 8u], rows[b + 9u]);\n\
    let n = rows[b + 10u];\n\
    let strand = bitcast<u32>(rows[b + 11u]);\n\
    let s = tress_single(wo, wi, h, strand, t, uv);\n\
    let m = tress_multiple(wo, wi, h, strand, t, uv, n);\n\
    let o = k * {OUT}u;\n\
    results[o] = s.x; results[o + 1u] = s.y; results[o + 2u] = s.z;\n\
    results[o + 4u] = m.x; results[o + 5u] = m.y; results[o + 6u] = m.z;\n\
}}\n"
    )
}

fn run(gpu: &Gpu, module: &str, rows: &[Row]) -> Vec<f32> {
    let mut input = Vec::with_capacity(rows.len() * IN);
    for r in rows {
        input.extend(r.wo);
        input.extend(r.wi);
        input.extend([r.h, r.t, r.uv[0], r.uv[1], r.n, f32::from_bits(r.strand)]);
    }
    dispatch(
        gpu,
        harness(module),
        &input,
        rows.len() * OUT,
        rows.len().div_ceil(64) as u32,
    )
}

/// Runs `check_main` of `source` in `groups` workgroups on `input` (binding 0) and returns the
/// `out_len` floats it wrote to binding 1.
fn dispatch(gpu: &Gpu, source: String, input: &[f32], out_len: usize, groups: u32) -> Vec<f32> {
    use wgpu::util::DeviceExt;
    let d = &gpu.device;
    let shader = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("exported"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &shader,
        entry_point: Some("check_main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let bytes: Vec<u8> = input.iter().flat_map(|v| v.to_le_bytes()).collect();
    let rows_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (out_len * 4) as u64;
    let out_buf = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read_buf = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: rows_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out_buf.as_entire_binding(),
            },
        ],
    });
    let mut enc = d.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out_buf, 0, &read_buf, 0, size);
    gpu.queue.submit([enc.finish()]);
    read_buf.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    d.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    })
    .unwrap();
    let view = read_buf.get_mapped_range(..).unwrap();
    view.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// The worst relative error over the columns p_r, p_g, p_b (denominator floored at 1e-6 of the
/// column's largest magnitude), with the row where it occurs.
fn worst(cpu: &[[f64; 3]], gpu: &[f32], offset: usize) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for c in 0..3 {
        let max = cpu.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        let floor = (1e-6 * max).max(f64::MIN_POSITIVE);
        for (k, r) in cpu.iter().enumerate() {
            let g = f64::from(gpu[k * OUT + offset + c]);
            let e = (g - r[c]).abs() / r[c].abs().max(floor);
            if e.is_nan() || e > worst.0 {
                worst = (if e.is_nan() { f64::INFINITY } else { e }, k, c);
            }
        }
    }
    worst
}

fn graphs() -> Vec<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<PathBuf> = std::fs::read_dir(root.join("graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    // A graph reading the groom's own color cannot be exported (tests/wgsl.rs checks the refusal).
    v.retain(|p| {
        !std::fs::read_to_string(p)
            .unwrap()
            .contains("\"strand_color\"")
    });
    v.push(root.join("crates/tress-export/tests/data/varying.json"));
    // TRESS_EXPORT_GPU_ONLY=name,name picks graphs (for a quick look; CI runs them all).
    if let Ok(only) = std::env::var("TRESS_EXPORT_GPU_ONLY") {
        v.retain(|p| {
            only.split(',')
                .any(|o| p.file_stem().is_some_and(|s| s == o))
        });
    }
    v
}

#[test]
fn exported_wgsl_matches_eval_on_the_gpu() {
    let gpu = gpu();
    eprintln!("adapter: {}", gpu.name);
    let rows = rows();
    let dir = std::env::temp_dir().join(format!("tress-export-gpu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("rows.csv");
    std::fs::write(&input, csv(&rows)).unwrap();
    let mut failures = Vec::new();
    for g in graphs() {
        let module = tress_export::export_file(&g, tress_export::Format::Wgsl, "x.wgsl")
            .map(|o| o.text)
            .unwrap_or_else(|e| panic!("{e}"));
        let start = std::time::Instant::now();
        let out = run(&gpu, &module, &rows);
        eprintln!(
            "{}: GPU compile and run {:.1} s",
            g.display(),
            start.elapsed().as_secs_f64()
        );
        let name = g.file_name().unwrap().to_string_lossy().to_string();
        for (multiple, offset) in [(false, 0), (true, 4)] {
            let cpu = eval(&g, &input, multiple);
            assert_eq!(cpu.len(), rows.len());
            let (e, k, c) = worst(&cpu, &out, offset);
            let what = if multiple { "multiple" } else { "single" };
            eprintln!(
                "{name:<24} {what:<8} worst relative error {e:.2e} (row {k}, channel {c}: cpu {:.6e}, gpu {:.6e})",
                cpu[k][c],
                out[k * OUT + offset + c]
            );
            if e.is_nan() || e > TOLERANCE {
                failures.push(format!("{name} {what}: {e:.3e} at row {k}"));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "GPU vs CPU beyond {TOLERANCE}: {failures:?}"
    );
}

/// The physical dual-scattering table as the GPU reads it, row by row, bit for bit against the
/// table the CPU builds (a GPU compiler once read rows 0..=112 of a 193-case switch as row 113).
#[test]
fn exported_physical_table_reads_back_exactly_on_the_gpu() {
    use tress_shading::dual::PhysicalTables;
    use tress_shading::material::Material;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let g = root.join("graphs/physical_brown.json");
    let compiled = tress_graph::compile_file(&g).unwrap();
    let Material::Physical { params, .. } = compiled.template() else {
        panic!("{} is not a physical graph", g.display());
    };
    let table = PhysicalTables::build(params);
    let module = tress_export::export_file(&g, tress_export::Format::Wgsl, "x.wgsl")
        .map(|o| o.text)
        .unwrap_or_else(|e| panic!("{e}"));
    let source = format!(
        "{module}\n\
@group(0) @binding(0) var<storage, read> rows: array<f32>;\n\
@group(0) @binding(1) var<storage, read_write> results: array<f32>;\n\
fn put3(o: u32, v: vec3<f32>) {{ results[o] = v.x; results[o + 1u] = v.y; results[o + 2u] = v.z; }}\n\
@compute @workgroup_size(1)\n\
fn check_main(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
    // The row offset read from the input keeps the binding (it is 0).\n\
    let k = id.x + u32(rows[0]);\n\
    let r = tress_physical_row(k);\n\
    for (var l = 0u; l < 4u; l = l + 1u) {{\n\
        let o = k * 44u + 11u * l;\n\
        put3(o, r.back[l]);\n\
        put3(o + 3u, r.forward[l]);\n\
        results[o + 6u] = r.shift[l];\n\
        results[o + 7u] = r.var_[l];\n\
        put3(o + 8u, r.scatter[l]);\n\
    }}\n\
}}\n"
    );
    let n = table.rows.len();
    let gpu_rows = dispatch(&gpu(), source, &[0.0; 4], n * 44, n as u32);
    let mut wrong = Vec::new();
    for (k, r) in table.rows.iter().enumerate() {
        let mut cpu = Vec::with_capacity(44);
        for l in 0..4 {
            cpu.extend(r.back[l].to_array());
            cpu.extend(r.forward[l].to_array());
            cpu.extend([r.shift[l], r.var[l]]);
            cpu.extend(r.scatter[l].to_array());
        }
        if cpu
            .iter()
            .zip(&gpu_rows[k * 44..k * 44 + 44])
            .any(|(a, b)| a.to_bits() != b.to_bits())
        {
            wrong.push(k);
        }
    }
    assert!(
        wrong.is_empty(),
        "GPU table rows differing from the CPU's: {wrong:?}"
    );
}
