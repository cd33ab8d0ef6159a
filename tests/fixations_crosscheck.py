#!/usr/bin/python3
"""Cross-check of `selective saliency --fixations` against the independent Python reference
(../shared/tools/fixation-metrics: fixation_eval.py, human_gain.py) on the same maps.

usage: fixations_crosscheck.py SELECTIVE SHARED_DIR WORK_DIR [--stems 1351-1360]

Runs selective on OSIE's pictures (writing the composite maps as EXR), runs both reference
scripts on those EXR files (and with --model centre, humans, oracle), and compares image by
image. Exits 77 (skipped) without numpy, scipy, cv2 or the data, 1 on a disagreement.
Tolerances: NSS, CC, KL, SIM, f and the gains are deterministic: 1e-6 relative. AUC-Judd adds a
random jitter below 1e-7 against ties (each side its own): 2e-3 per image. sAUC draws its
negatives at random (other images, then a subset): 0.02 on the mean over the images."""
import contextlib, io, json, math, os, runpy, subprocess, sys

SKIP = 77
selective, shared, work = sys.argv[1:4]
stems_arg = sys.argv[sys.argv.index('--stems') + 1] if '--stems' in sys.argv else '1351-1360'
try:
    import numpy  # noqa: F401
    import scipy  # noqa: F401
    import cv2  # noqa: F401
except ImportError as e:
    print('skipped: needs Debian python3-numpy, python3-scipy, python3-opencv (%s)' % e)
    sys.exit(SKIP)
osie = os.path.join(shared, 'fixations', 'osie')
tools = os.path.join(shared, 'tools', 'fixation-metrics')
csv = os.path.join(osie, 'fixations.csv')
if not (os.path.exists(csv) and os.path.isdir(os.path.join(osie, 'images')) and os.path.isdir(tools)):
    print('skipped: needs the OSIE fixations and images (Xu et al. 2014) and the reference scripts '
          'in %s (CI puts shared/ beside the clone)' % shared)
    sys.exit(SKIP)

a, b = map(int, stems_arg.split('-'))
stems = [str(s) for s in range(a, b + 1)]
os.makedirs(work, exist_ok=True)
subprocess.run([selective, 'saliency', '--image', os.path.join(osie, 'images'), '--stems', stems_arg,
                '--fixations', csv, '--maps', 'saliency', '--out', work, '--force', '--quiet'],
               check=True, stdout=subprocess.DEVNULL)
cpp = json.load(open(os.path.join(work, 'fixations.json')))
cpp_images = {r['image']: r for r in cpp['images']}


def reference(script, *args):
    """Runs a reference script in this process and returns its globals (full precision)."""
    argv = sys.argv
    sys.argv = [script, csv, work, '--pattern', '{stem}.saliency.exr', '--images', ','.join(stems)] + list(args)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return runpy.run_path(os.path.join(tools, script), run_name='__main__')
    finally:
        sys.argv = argv


failures = []
rows = []


def compare(label, cpp_values, py_values, tol, relative=True, on_mean=False):
    pairs = [(c, p) for c, p in zip(cpp_values, py_values)
             if c is not None and p is not None and math.isfinite(p)]
    if len(pairs) != len(cpp_values):
        failures.append('%s: %d images on one side only or undefined' % (label, len(cpp_values) - len(pairs)))
    diffs = [abs(c - p) / (abs(p) if relative and p != 0 else 1) for c, p in pairs]
    mc = sum(c for c, _ in pairs) / len(pairs)
    mp = sum(p for _, p in pairs) / len(pairs)
    worst = max(diffs)
    measured = abs(mc - mp) if on_mean else worst
    rows.append((label, mc, mp, worst, abs(mc - mp)))
    if measured > tol:
        failures.append('%s: difference %.3g over the tolerance %.3g' % (label, measured, tol))


def cpp_metric(model, key):
    return [cpp_images[s][model][key] if s in cpp_images else None for s in stems]


ev = reference('fixation_eval.py')
assert list(ev['stems']) == stems, 'the reference scored other images'
R = ev['R']
compare('AUC-Judd', cpp_metric('saliency', 'auc_judd'), R[:, 0], 2e-3, relative=False)
compare('sAUC', cpp_metric('saliency', 'sauc'), R[:, 1], 0.02, relative=False, on_mean=True)
for col, key, name in [(2, 'nss', 'NSS'), (3, 'cc', 'CC'), (4, 'kl', 'KL'), (5, 'sim', 'SIM'),
                       (6, 'f', 'f(map)')]:
    compare(name, cpp_metric('saliency', key), R[:, col], 1e-6)
compare('f(humans)', cpp_metric('humans', 'f'), R[:, 7], 1e-6)

ce = reference('fixation_eval.py', '--model', 'centre')['R']
compare('centre AUC-Judd', cpp_metric('centre-baseline', 'auc_judd'), ce[:, 0], 2e-3, relative=False)
compare('centre sAUC', cpp_metric('centre-baseline', 'sauc'), ce[:, 1], 0.02, relative=False, on_mean=True)
for col, key, name in [(2, 'nss', 'NSS'), (3, 'cc', 'CC'), (4, 'kl', 'KL'), (5, 'sim', 'SIM')]:
    compare('centre ' + name, cpp_metric('centre-baseline', key), ce[:, col], 1e-6)
hu = reference('fixation_eval.py', '--model', 'humans')['R']
compare('humans NSS', cpp_metric('humans', 'nss'), hu[:, 2], 1e-6)

for model, args in [('saliency', []), ('centre-baseline', ['--model', 'centre']), ('humans', ['--model', 'oracle'])]:
    res = reference('human_gain.py', *args)['res']
    compare('%s gain linear' % model, cpp_metric(model, 'gain_linear'), res['linear'], 1e-6)
    compare('%s gain sqrt' % model, cpp_metric(model, 'gain_sqrt'), res['sqrt'], 1e-6)

print('%d images (%s), C++ against the Python reference:' % (len(stems), stems_arg))
print('%-22s %10s %10s %12s %12s' % ('metric', 'C++ mean', 'Python', 'worst image', '|mean diff|'))
for label, mc, mp, worst, md in rows:
    print('%-22s %10.6f %10.6f %12.3g %12.3g' % (label, mc, mp, worst, md))
if failures:
    print('\n'.join(['FAILED:'] + failures))
    sys.exit(1)
print('agree within the tolerances')
