#!/usr/bin/env python3
"""Extra numbers and plots for docs/studies.md, from the CSVs of `kanegen simulate`.

Usage: python3 docs/figures/make_extra.py out/studies docs/figures
Standard library only; writes two SVGs and prints the tables used in studies.md.
"""
import csv, os, sys

SRC = sys.argv[1] if len(sys.argv) > 1 else "out/studies"
DST = sys.argv[2] if len(sys.argv) > 2 else os.path.dirname(os.path.abspath(__file__))
COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#000000"]


def load(stem):
    rows = list(csv.reader(open(os.path.join(SRC, stem + ".csv"))))
    head = rows[0]
    data = [[float(x) for x in r] for r in rows[1:]]
    return {h: [r[i] for r in data] for i, h in enumerate(head)}


def panel(x0, y0, w, h, series, tmax, title, ylabel="", hline=None):
    """series: list of (label, [(t, y)]); returns SVG elements of one panel."""
    ys = [y for _, pts in series for _, y in pts]
    lo, hi = min(ys + [0.0]), max(ys + [0.0])
    pad = 0.05 * (hi - lo or 1.0)
    lo, hi = lo - pad, hi + pad
    X = lambda t: x0 + w * t / tmax
    Y = lambda y: y0 + h - h * (y - lo) / (hi - lo)
    out = [f'<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="black"/>',
           f'<text x="{x0 + w / 2}" y="{y0 - 6}" text-anchor="middle">{title}</text>',
           f'<line x1="{x0}" y1="{Y(0):.1f}" x2="{x0 + w}" y2="{Y(0):.1f}" stroke="#ccc"/>']
    for v in (lo + pad, hi - pad):
        out.append(f'<text x="{x0 - 4}" y="{Y(v) + 4:.1f}" text-anchor="end" font-size="10">{v:.3g}</text>')
    for k in range(5):
        t = tmax * k / 4
        out.append(f'<text x="{X(t):.1f}" y="{y0 + h + 13}" text-anchor="middle" font-size="10">{t:g}</text>')
    for i, (label, pts) in enumerate(series):
        d = " ".join(f"{'M' if j == 0 else 'L'}{X(t):.1f},{Y(y):.1f}" for j, (t, y) in enumerate(pts))
        out.append(f'<path d="{d}" fill="none" stroke="{COLORS[i]}" stroke-width="1"/>')
    if hline is not None:
        out.append(f'<line x1="{x0}" y1="{Y(hline):.1f}" x2="{x0 + w}" y2="{Y(hline):.1f}" stroke="#888" stroke-dasharray="6,4"/>')
        out.append(f'<text x="{x0 + w - 4}" y="{Y(hline) - 4:.1f}" text-anchor="end" font-size="10">{hline:g}</text>')
    if ylabel:
        out.append(f'<text x="{x0 + 4}" y="{y0 + 12}" font-size="10">{ylabel}</text>')
    return out


def svg(path, w, h, body, legend):
    leg = [f'<text x="{60 + 170 * i}" y="16" fill="{COLORS[i]}">{name}</text>' for i, name in enumerate(legend)]
    with open(path, "w") as f:
        f.write(f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">\n'
                f'<rect width="{w}" height="{h}" fill="white"/>\n' + "\n".join(body + leg) + "\n</svg>\n")


# System A: envelope of |u1| (max over 1 s windows) for the three cases.
cases = ["no_absorber", "absorber", "optimized"]
series = []
for c in cases:
    d = load("bian2017_impact_" + c)
    t, u = d["t"], [abs(v) for v in d["u1"]]
    pts = [(a + 0.5, max(u[i] for i in range(len(t)) if a <= t[i] < a + 1)) for a in range(80)]
    series.append((c, pts))
    print(f"A {c}: max|u1| before 10 s {max(u[i] for i in range(len(t)) if t[i] < 10):.5f}; "
          + " ".join(f"[{a},{a + 5}):{max(u[i] for i in range(len(t)) if a <= t[i] < a + 5):.5f}" for a in range(10, 80, 5)))
    if "s" in d:
        s = [abs(v) for v in d["s"]]
        print(f"  max|s| [10,15): {max(s[i] for i in range(len(t)) if 10 <= t[i] < 15):.5f}, [75,80]: {max(s[i] for i in range(len(t)) if t[i] >= 75):.5f}")
body = panel(70, 50, 820, 300, series, 80.0, "System A: max |u1| over 1 s windows (impulse at t = 10 s); t in s", "m", hline=0.01)
svg(os.path.join(DST, "bian2017_u1_envelopes.svg"), 920, 380, body, cases)

# System B, single-direction loads: largest |q| of each joint coordinate.
joint = ["ax1", "ay1", "az1", "sz1", "ax2", "ay2", "az2", "sz2"]
for sc in ["fx", "fy", "fz", "mx", "my", "mz"]:
    d = load("soft_capture_" + sc)
    print(f"B {sc}: " + " ".join(f"{q}={max(abs(v) for v in d[q]):.2e}" for q in joint))

# System B, six-dimensional load: base rates for c = 0, 1, 5 and rigidity mode.
rates = ["x0_d", "y0_d", "z0_d", "a0_d", "b0_d", "c0_d"]
runs = ["6d_c0", "6d_c1", "6d_c5", "6d_rigid"]
data = {r: load("soft_capture_" + r) for r in runs}
rig = data["6d_rigid"]
print("B rigid: values at t = 0.01 s and 60 s: " + " ".join(f"{q}={rig[q][1]:.5f}/{rig[q][-1]:.5f}" for q in rates))
for r in runs[:3]:
    d, out = data[r], []
    for q in rates:
        dev = [abs(a - b) for a, b in zip(d[q], rig[q])]
        last = max((i for i in range(1, len(dev)) if dev[i] >= 1e-3), default=None)
        # as the program's summaries: a value only if it held for the last 5 % (3 s) of the run
        settled = None if last is None or last + 1 >= len(dev) or d["t"][last + 1] > 57 else d["t"][last + 1]
        out.append(f"{q}:" + (f"always<1e-3 (max {max(dev):.2e})" if last is None else ">60" if settled is None else f"{settled:.2f}"))
    print(f"B {r}: time after which |rate - rigid rate| < 0.001 stays: " + " ".join(out))
body = []
for k, q in enumerate(rates):
    x0, y0 = 60 + (k % 3) * 300, 50 + (k // 3) * 200
    sr = [(r, [(data[r]["t"][i], data[r][q][i]) for i in range(0, len(data[r]["t"]), 10)]) for r in runs]
    body += panel(x0, y0, 240, 140, sr, 60.0, q + " (t in s)")
svg(os.path.join(DST, "soft_capture_6d_base_rates.svg"), 960, 440, body, ["c = 0", "c = 1 (1#)", "c = 5 (2#)", "rigidity"])
