#!/usr/bin/env python3
"""Ground truth for tress's physical look: the scenes of tests/data/groundtruth/scenes.json rendered by
Mitsuba 3 (path tracing, the Chiang/pbrt hair BSDF on B-spline curves) and by tress from the same
strands, camera, lights and physical material, and the metrics that compare them.

  gt.py make [NAME...]            writes each scene's tress inputs (scene.json, physical.json) into
                                  tests/data/groundtruth/NAME/ and its strands (hair.hair, curves.txt)
                                  into the work folder; the hair balls' .hair files are committed under
                                  tests/data/groundtruth/hair/, the head is tress's own seeded groom
  gt.py ref [NAME...] [--spp 512] renders NAME/ref.exr with Mitsuba and records how in NAME/ref.json
  gt.py noise [NAME...]           renders Mitsuba at 16 and 64 spp (other seeds), measures them against
                                  the reference and their time, into NAME/mitsuba.json
  gt.py compare [NAME...] [--record]
                                  renders each scene with tress, prints the metrics against the reference
                                  and against Mitsuba at 16/64 spp, and the speed at equal error; --record
                                  writes them to NAME/tress.json, the bounds tests/groundtruth.rs holds
  gt.py lights [NAME...] [--spp 64]
                                  one light at a time: Mitsuba's full and direct light (max_depth 2) and
                                  tress's render with its AOVs, into the work folder (not committed); prints
                                  per light the direct, indirect and total ratios (mean and thirds) and the
                                  share of the path tracer's light that is indirect. Two lights' errors can
                                  cancel in the scene's own metrics; this shows each one
  gt.py metrics A.exr B.exr       the metrics of A against the reference B, one JSON line

NAME defaults to every scene. Options: --tress BIN (default target/release/tress), --work DIR (default: a
folder in the OS temp space). Needs numpy and OpenEXR (pip install numpy openexr); ref and noise also need
Mitsuba (pip install mitsuba; the scalar_rgb variant works as installed, about 0.5-1 s per spp at 256x256
on 2 cores). tests/groundtruth.rs checks the committed references without any of this installed.

Matching the two renderers: Mitsuba's `directional.direction` is the travel direction, tress's points to
the light; both take irradiance at normal incidence. Mitsuba's `fov` is horizontal, tress's vertical: the
images are square, so the numbers agree. The .hair thickness is a diameter, Mitsuba's curve radius a radius.
The B-spline gets phantom end points so that it spans root to tip. The head is a diffuse ellipsoid of
albedo 0.5 in both (tress's scene `head.color`).
"""
import argparse, json, math, os, struct, subprocess, sys, tempfile, time
import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
DATA = os.path.join(REPO, 'tests', 'data', 'groundtruth')
HEAD_ALBEDO = 0.5
# scalar_rgb works as installed; llvm_ad_rgb is faster but needs LLVM >= 17 (DRJIT_LIBLLVM_PATH).
VARIANT = os.environ.get('TRESS_GT_VARIANT', 'llvm_ad_rgb' if os.environ.get('DRJIT_LIBLLVM_PATH') else 'scalar_rgb')
HEAD_ELLIPSOID = {'center': [0.0, 0.0, 0.0], 'radii': [7.5, 10.0, 9.0]}  # tress_hair::Ellipsoid::HEAD
BALL_CORE = 1.0

# ---------------------------------------------------------------------------------------------- strands
def ball_strands(n, seed, n_pts=16, length=1.5, r_root=0.004, r_tip=0.002, gravity=0.08, noise=0.06):
    """A dense hair ball: n strands from the unit sphere, bent by gravity and noise (the kit's groom)."""
    rng = np.random.default_rng(seed)
    roots = rng.normal(size=(n, 3)); roots /= np.linalg.norm(roots, axis=1, keepdims=True)
    step = length / (n_pts - 1); pts = np.empty((n, n_pts, 3)); pts[:, 0] = roots; d = roots.copy()
    g = np.array([0.0, -gravity, 0.0])
    for k in range(1, n_pts):
        d = d + g + noise * rng.normal(size=(n, 3)); d /= np.linalg.norm(d, axis=1, keepdims=True)
        p = pts[:, k - 1] + step * d; r = np.linalg.norm(p, axis=1, keepdims=True)
        pts[:, k] = np.where(r < 1.01, p / r * 1.01, p)
    return pts, np.tile(np.linspace(2 * r_root, 2 * r_tip, n_pts), (n, 1))

def slab_strands(n, seed, n_pts=16, width=2.4, depth=0.5, length=3.0, d_root=0.008, d_tip=0.006):
    """A curtain of straight, parallel, vertical strands (the layered model's own geometry, and
    dense: about 40 hairs deep seen from the front)."""
    rng = np.random.default_rng(seed)
    x, z = rng.uniform(-width / 2, width / 2, n), rng.uniform(-depth / 2, depth / 2, n)
    pts = np.zeros((n, n_pts, 3)); pts[:, :, 0] = x[:, None]; pts[:, :, 2] = z[:, None]
    pts[:, :, 1] = np.linspace(length / 2, -length / 2, n_pts)[None, :]
    return pts, np.tile(np.linspace(d_root, d_tip, n_pts), (n, 1))

def write_hair(path, pts, thick):
    n, m, _ = pts.shape
    hdr = b'HAIR' + struct.pack('<IIII', n, n * m, 1 | 2 | 4, m - 1) + struct.pack('<f', float(thick[0, 0])) \
        + struct.pack('<f', 0.0) + struct.pack('<fff', 1, 1, 1) + b'tress ground-truth hair ball'.ljust(88, b'\0')
    with open(path, 'wb') as f:
        f.write(hdr); f.write(np.full(n, m - 1, '<u2').tobytes())
        f.write(pts.reshape(-1, 3).astype('<f4').tobytes()); f.write(thick.reshape(-1).astype('<f4').tobytes())

def read_hair(path):
    """Strands of a .hair file as a list of (points [k,3], diameters [k])."""
    b = open(path, 'rb').read()
    assert b[:4] == b'HAIR', path + ': not a .hair file'
    nh, npt, flags, dseg = struct.unpack('<IIII', b[4:20]); dthick, = struct.unpack('<f', b[20:24])
    o = 128
    if flags & 1:
        segs = np.frombuffer(b, '<u2', nh, o).astype(int); o += 2 * nh
    else:
        segs = np.full(nh, dseg)
    pts = np.frombuffer(b, '<f4', 3 * npt, o).reshape(-1, 3); o += 12 * npt
    th = np.frombuffer(b, '<f4', npt, o) if flags & 4 else np.full(npt, dthick)
    out, i = [], 0
    for s in segs:
        out.append((pts[i:i + s + 1].astype(float), th[i:i + s + 1].astype(float))); i += s + 1
    return out

def write_curves(path, strands):
    with open(path, 'w') as f:  # phantom ends: the uniform B-spline then spans root..tip
        for p, d in strands:
            r = 0.5 * d
            p2 = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
            r2 = np.concatenate([[2 * r[0] - r[1]], r, [2 * r[-1] - r[-2]]]).clip(1e-5)
            f.write('\n'.join('%.6f %.6f %.6f %.6f' % (a[0], a[1], a[2], q) for a, q in zip(p2, r2)) + '\n\n')

# ---------------------------------------------------------------------------------------------- scenes
def load_scenes():
    return json.load(open(os.path.join(DATA, 'scenes.json')))

def pick(cfg, names):
    scenes = {s['name']: s for s in cfg['scenes']}
    for n in names:
        if n not in scenes:
            sys.exit('gt.py: no scene %r (scenes: %s)' % (n, ', '.join(scenes)))
    return [scenes[n] for n in names] if names else cfg['scenes']

def ball_file(s):
    """The committed hair file of a generated groom (hair balls and slabs)."""
    g = s['groom']
    return os.path.join(DATA, 'hair', '%s_%d_%d.hair' % (g['kind'], g['strands'], g['seed']))

def head_of(s):
    """The head occluder: tress's head ellipsoid, the ball's core, or none for a slab."""
    kind = s['groom']['kind']
    if kind == 'head':
        return HEAD_ELLIPSOID
    return {'center': [0, 0, 0], 'radii': [BALL_CORE] * 3} if kind == 'ball' else None

def hair_path(s, work):
    return os.path.join(work, s['name'], 'hair.hair') if s['groom']['kind'] == 'head' else ball_file(s)

def tress_scene(s):
    c = s['camera']
    return {'camera': {'eye': c['eye'], 'target': c['target'], 'up': [0, 1, 0], 'fov_y_deg': c['fov_deg']},
            'lights': [{'type': 'directional', 'direction': l['direction'], 'color': [1, 1, 1],
                        'intensity': l['intensity']} for l in s['lights']],
            'background': [0, 0, 0], 'head': dict(head_of(s), color=[HEAD_ALBEDO] * 3) if head_of(s) else None}

def tress_graph(s):
    m = s['material']
    return {'format': 'tress-material', 'version': 1, 'name': 'ground truth: ' + s['name'],
            'nodes': [{'id': 'fiber', 'type': 'physical_hair', 'inputs': {
                'eumelanin': m['eumelanin'], 'pheomelanin': m['pheomelanin'], 'eta': 1.55, 'beta_m': m['beta_m'],
                'beta_n': m['beta_n'], 'alpha': 2, 'multiple': {'from': 'ms'}}},
                {'id': 'ms', 'type': 'dual_scattering', 'inputs': {}}]}

def tress_single_graph(s):
    """The same fiber with single scattering only (checked against Mitsuba's direct light)."""
    g = tress_graph(s)
    g['name'] = 'ground truth, single scattering: ' + s['name']
    g['nodes'] = [dict(g['nodes'][0], inputs={k: v for k, v in g['nodes'][0]['inputs'].items() if k != 'multiple'})]
    return g

def make(a, cfg):
    for s in pick(cfg, a.names):
        d = os.path.join(DATA, s['name']); w = os.path.join(a.work, s['name'])
        os.makedirs(d, exist_ok=True); os.makedirs(w, exist_ok=True)
        json.dump(tress_scene(s), open(os.path.join(d, 'scene.json'), 'w'), indent=1)
        json.dump(tress_graph(s), open(os.path.join(d, 'physical.json'), 'w'), indent=1)
        json.dump(tress_single_graph(s), open(os.path.join(d, 'single.json'), 'w'), indent=1)
        g = s['groom']
        if g['kind'] in ('ball', 'slab'):
            if not os.path.exists(ball_file(s)):
                os.makedirs(os.path.dirname(ball_file(s)), exist_ok=True)
                grow = ball_strands if g['kind'] == 'ball' else slab_strands
                write_hair(ball_file(s), *grow(g['strands'], g['seed']))
        else:
            subprocess.run([a.tress, 'hair', 'generate', '--shape', 'head', '--strands', str(g['strands']),
                            '--seed', str(g['seed']), '-o', hair_path(s, a.work)], check=True, stdout=subprocess.DEVNULL)
        write_curves(os.path.join(w, 'curves.txt'), read_hair(hair_path(s, a.work)))
        print('made', s['name'])

# ---------------------------------------------------------------------------------------------- Mitsuba
def mitsuba_render(s, work, spp, seed, cfg):
    import mitsuba as mi
    mi.set_variant(VARIANT)
    T = mi.ScalarTransform4f; c = s['camera']; m = s['material']; h = head_of(s); size = cfg['size']
    sd = {'type': 'scene', 'integrator': {'type': 'path', 'max_depth': cfg['max_depth']},
          'sensor': {'type': 'perspective', 'fov': c['fov_deg'],
                     'to_world': T().look_at(origin=c['eye'], target=c['target'], up=[0, 1, 0]),
                     'film': {'type': 'hdrfilm', 'width': size, 'height': size, 'rfilter': {'type': 'box'},
                              'pixel_format': 'rgb'},
                     'sampler': {'type': 'independent', 'sample_count': spp, 'seed': seed}},
          'hair': {'type': 'bsplinecurve', 'filename': os.path.join(work, s['name'], 'curves.txt'),
                   'bsdf': {'type': 'hair', 'eumelanin': m['eumelanin'], 'pheomelanin': m['pheomelanin'],
                            'longitudinal_roughness': m['beta_m'], 'azimuthal_roughness': m['beta_n'],
                            'scale_tilt': 2.0, 'int_ior': 1.55}}}
    if h:
        sd['head'] = {'type': 'obj', 'filename': ellipsoid_obj(work, h),
                      'bsdf': {'type': 'diffuse', 'reflectance': {'type': 'rgb', 'value': [HEAD_ALBEDO] * 3}}}
    for i, l in enumerate(s['lights']):
        sd['light%d' % i] = {'type': 'directional', 'direction': [-x for x in l['direction']],
                             'irradiance': {'type': 'rgb', 'value': [l['intensity']] * 3}}
    scene = mi.load_dict(sd)
    # Passes of at most 64 spp (the LLVM variant holds a whole pass's paths in memory), averaged.
    t0 = time.perf_counter(); acc, left, k = 0.0, spp, 0
    while left > 0:
        n = min(64, left)
        acc = acc + n * np.asarray(mi.render(scene, spp=n, seed=seed * 1000 + k), float)[..., :3]
        left -= n; k += 1
    return acc / spp, time.perf_counter() - t0, mi.__version__ + ' ' + VARIANT

def ellipsoid_obj(work, e, n_lat=192, n_lon=384):
    """The head as a fine triangle mesh with smooth normals (Mitsuba's sphere takes no non-uniform scale)."""
    path = os.path.join(work, 'head_%s.obj' % '_'.join('%g' % r for r in e['radii']))
    c, r = np.array(e['center'], float), np.array(e['radii'], float)
    th = np.linspace(0, math.pi, n_lat + 1)[:, None]; ph = np.linspace(0, 2 * math.pi, n_lon + 1)[None, :]
    u = np.stack([np.sin(th) * np.cos(ph), np.cos(th) + 0 * ph, np.sin(th) * np.sin(ph)], -1).reshape(-1, 3)
    nrm = u / r; nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    idx = lambda i, j: i * (n_lon + 1) + j + 1
    with open(path, 'w') as f:
        f.write(''.join('v %.6f %.6f %.6f\n' % tuple(c + r * p) for p in u))
        f.write(''.join('vn %.6f %.6f %.6f\n' % tuple(q) for q in nrm))
        for i in range(n_lat):
            for j in range(n_lon):
                a, b, cc, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
                f.write('f %d//%d %d//%d %d//%d\nf %d//%d %d//%d %d//%d\n' % (a, a, cc, cc, b, b, a, a, d, d, cc, cc))
    return path

def write_exr(path, img):
    import OpenEXR
    tmp = path + '.tmp'
    with OpenEXR.File({'compression': OpenEXR.ZIP_COMPRESSION, 'type': OpenEXR.scanlineimage},
                      {'RGB': np.ascontiguousarray(img.astype(np.float32))}) as f:
        f.write(tmp)
    os.replace(tmp, path)

def ref(a, cfg):
    # --direct: light reaching the hair straight from the lights only (max_depth 2), the
    # reference of single scattering.
    depth, stem, flag = (2, 'ref_direct', ' --direct') if a.direct else (cfg['max_depth'], 'ref', '')
    for s in pick(cfg, a.names):
        img, t, ver = mitsuba_render(s, a.work, a.spp, 0, dict(cfg, max_depth=depth))
        d = os.path.join(DATA, s['name']); write_exr(os.path.join(d, stem + '.exr'), img)
        json.dump({'renderer': 'mitsuba ' + ver + ', path, max_depth %d' % depth,
                   'spp': a.spp, 'seed': 0, 'seconds': round(t, 1),
                   'command': 'scripts/groundtruth/gt.py make %s && scripts/groundtruth/gt.py ref %s --spp %d%s'
                              % (s['name'], s['name'], a.spp, flag)},
                  open(os.path.join(d, stem + '.json'), 'w'), indent=1)
        print('%s: %s, %d spp in %.1f s' % (s['name'], stem, a.spp, t))

def noise(a, cfg):
    for s in pick(cfg, a.names):
        d = os.path.join(DATA, s['name']); r = load_exr(os.path.join(d, 'ref.exr')); out = {}
        for spp in (16, 64):
            img, t, _ = mitsuba_render(s, a.work, spp, spp, cfg)
            out['spp%d' % spp] = dict(metrics(img, r), seconds=round(t, 2))
        json.dump(out, open(os.path.join(d, 'mitsuba.json'), 'w'), indent=1)
        print(s['name'], json.dumps(out))

# ---------------------------------------------------------------------------------------------- metrics
def load_exr(path):
    import OpenEXR
    with OpenEXR.File(path) as f:
        ch = f.channels()
        if 'RGB' in ch: return np.asarray(ch['RGB'].pixels, float)[..., :3]
        if 'RGBA' in ch: return np.asarray(ch['RGBA'].pixels, float)[..., :3]
        return np.stack([np.asarray(ch[k].pixels, float) for k in ('R', 'G', 'B')], -1)

def lum(x):
    return x @ np.array([0.2126, 0.7152, 0.0722])

def metrics(a, r):
    """The same measures as tests/groundtruth.rs: RMSE, RMSE of 8x8 block means, channel and thirds ratios."""
    assert a.shape == r.shape, 'sizes differ: %s vs %s' % (a.shape, r.shape)
    h, w, _ = a.shape
    def blocks(x, k=8):
        return x[:h // k * k, :w // k * k].reshape(h // k, k, w // k, k, 3).mean((1, 3))
    th = [float(lum(a[i * h // 3:(i + 1) * h // 3]).mean() / lum(r[i * h // 3:(i + 1) * h // 3]).mean()) for i in range(3)]
    return {'rmse': float(np.sqrt(((a - r) ** 2).mean())),
            'block8_rmse': float(np.sqrt(((blocks(a) - blocks(r)) ** 2).mean())),
            'channel_ratio': [float(a[..., c].mean() / r[..., c].mean()) for c in range(3)],
            'luminance_ratio': float(lum(a).mean() / lum(r).mean()), 'thirds_luminance_ratio': th}

def tress_render(a, s, graph='physical.json'):
    d = os.path.join(DATA, s['name']); out = os.path.join(a.work, s['name'], 'tress_' + graph.replace('.json', '.exr'))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    cmd = [a.tress, 'render', os.path.join(d, graph), '--hair', hair_path(s, a.work),
           '--scene', os.path.join(d, 'scene.json'), '--size', '%dx%d' % (256, 256), '-o', out]
    t0 = time.perf_counter(); subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return load_exr(out), time.perf_counter() - t0

def load_layers(path):
    """Every layer of a tress EXR with AOVs: {'RGBA': ..., 'back': ..., ...} (RGB only)."""
    import OpenEXR
    with OpenEXR.File(path) as f:
        return {k: np.asarray(v.pixels, float)[..., :3] for k, v in f.channels().items() if k != 'depth.Z'}

def lights(a, cfg):
    def thirds(x):
        h = x.shape[0]; return [float(lum(x[i * h // 3:(i + 1) * h // 3]).mean()) for i in range(3)]
    def ratio(x, r):
        return 'mean %.2f  thirds %s' % (lum(x).mean() / lum(r).mean(),
                                         '/'.join('%.2f' % (p / q) for p, q in zip(thirds(x), thirds(r))))
    spp = a.spp if a.spp != 512 else 64
    for s in pick(cfg, a.names):
        d = os.path.join(DATA, s['name']); w = os.path.join(a.work, s['name']); os.makedirs(w, exist_ok=True)
        scene = json.load(open(os.path.join(d, 'scene.json')))
        for i, l in enumerate(s['lights']):
            one = dict(s, lights=[l])
            full, _, _ = mitsuba_render(one, a.work, spp, 7, cfg)
            direct, _, _ = mitsuba_render(one, a.work, spp, 8, dict(cfg, max_depth=2))
            sc = os.path.join(w, 'light%d.json' % i); json.dump(dict(scene, lights=[scene['lights'][i]]), open(sc, 'w'))
            out = os.path.join(w, 'tress_light%d.exr' % i)
            subprocess.run([a.tress, 'render', os.path.join(d, 'physical.json'), '--hair', hair_path(s, a.work),
                            '--scene', sc, '--size', '256x256', '--aovs', '-o', out], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            t = load_layers(out)
            # tress's layers: direct lobes, the head (lit through the hair), back and forward scattering.
            t_ind = t['back'] + t['forward']
            t_dir = sum(t[k] for k in ('r', 'tt', 'trt', 'glint', 'head') if k in t)
            print('%s light %d %s: indirect is %.0f%% of the path tracer\'s light' % (
                s['name'], i, l['direction'], 100 * lum(full - direct).mean() / lum(full).mean()))
            print('  total     ' + ratio(t['RGBA'], full))
            print('  direct    ' + ratio(t_dir, direct) + '   (tress counts the head\'s light through hair here)')
            print('  indirect  ' + ratio(t_ind, full - direct))

def fmt(m):
    return 'block8 %.4f  rmse %.4f  rgb %.2f/%.2f/%.2f  thirds %.2f/%.2f/%.2f' % (
        m['block8_rmse'], m['rmse'], *m['channel_ratio'], *m['thirds_luminance_ratio'])

def compare(a, cfg):
    rows = []
    for s in pick(cfg, a.names):
        d = os.path.join(DATA, s['name']); r = load_exr(os.path.join(d, 'ref.exr'))
        if s['groom']['kind'] == 'head' and not os.path.exists(hair_path(s, a.work)):
            a.names = [s['name']]; make(a, cfg)
        img, t = tress_render(a, s); m = metrics(img, r)
        rec = dict(m, seconds=round(t, 2))
        print('%s%s  (tress %.2f s)' % (s['name'], ' [held out]' if s.get('held_out') else '', t))
        print('  tress      ' + fmt(m))
        rd = os.path.join(d, 'ref_direct.exr')
        if os.path.exists(rd):
            single, _ = tress_render(a, s, 'single.json'); ms = metrics(single, load_exr(rd))
            print('  single scattering vs Mitsuba direct light: ' + fmt(ms))
            rec['single'] = ms
        if a.record:
            json.dump(rec, open(os.path.join(d, 'tress.json'), 'w'), indent=1)
        mj = os.path.join(d, 'mitsuba.json')
        if os.path.exists(mj):
            mit = json.load(open(mj))
            for k in ('spp16', 'spp64'):
                print('  mitsuba %s ' % k[3:].ljust(3) + fmt(mit[k]) + '  (%.1f s)' % mit[k]['seconds'])
            # Mitsuba's error falls as 1/sqrt(time): the time it needs to reach tress's error.
            k64 = mit['spp64']['rmse'] * math.sqrt(mit['spp64']['seconds'])
            kb = mit['spp16']['block8_rmse'] * math.sqrt(mit['spp16']['seconds'])
            full, block = (k64 / m['rmse']) ** 2 / t, (kb / m['block8_rmse']) ** 2 / t
            print('  speed at equal error: %.0fx full resolution, %.1fx block level' % (full, block))
            ok = (m['block8_rmse'] <= mit['spp16']['block8_rmse'] and m['rmse'] <= mit['spp64']['rmse']
                  and all(abs(c - 1) <= 0.05 for c in m['channel_ratio'])
                  and all(abs(c - 1) <= 0.15 for c in m['thirds_luminance_ratio']))
            print('  targets: ' + ('met' if ok else 'NOT met'))
        rows.append((s['name'], m, t))
    return rows

def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('cmd', choices=['make', 'ref', 'noise', 'compare', 'lights', 'metrics'])
    ap.add_argument('names', nargs='*')
    ap.add_argument('--spp', type=int, default=512)
    ap.add_argument('--direct', action='store_true',
                    help='ref: render direct light only (max_depth 2) into NAME/ref_direct.exr')
    ap.add_argument('--record', action='store_true',
                    help='compare: write each scene\'s metrics to NAME/tress.json (the bounds of tests/groundtruth.rs)')
    ap.add_argument('--tress', default=os.path.join(REPO, 'target', 'release', 'tress'))
    ap.add_argument('--work', default=os.path.join(tempfile.gettempdir(), 'tress-groundtruth'))
    a = ap.parse_args(); cfg = load_scenes()
    if a.cmd == 'metrics':
        print(json.dumps(metrics(load_exr(a.names[0]), load_exr(a.names[1])))); return
    {'make': make, 'ref': ref, 'noise': noise, 'compare': compare, 'lights': lights}[a.cmd](a, cfg)

if __name__ == '__main__':
    main()
