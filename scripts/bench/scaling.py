#!/usr/bin/env python3
"""How the whole export's time and peak memory grow with the scene: the
exponent of a power law fitted on log-log axes (1 is linear), and a plot.

    scripts/bench/scaling.py SCALING.jsonl OUT.svg

SCALING.jsonl: one JSON object a line with triangles, texels, wall_s and
peak_mb (scripts/bench/run.sh writes it). The fit uses the scenes of 50k
triangles and more (below, the fixed cost of a process dominates); the plot
shows every scene, with a line of slope 1 through the largest for reference.
Prints a Markdown summary. Standard library only."""
import json
import math
import sys


def fit(xs, ys):
    """Least-squares slope and intercept of log y against log x."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    n = len(lx)
    mx, my = sum(lx) / n, sum(ly) / n
    sxx = sum((a - mx) ** 2 for a in lx)
    slope = sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sxx
    return slope, my - slope * mx


def readable(v):
    """10 k, 2 M: two significant digits and a unit prefix."""
    for unit, scale in (("M", 1e6), ("k", 1e3)):
        if v >= 0.95 * scale:
            x = v / scale
            return ("%d" % round(x) if x >= 10 else "%.2g" % x) + " " + unit
    return "%g" % v


def value_label(y):
    """87, 16.4, 3,002: three significant digits at most, no exponent."""
    return "{:,.0f}".format(y) if y >= 100 else "%.3g" % y


def panel(rows, key, label, x0, width, height, fitted):
    """One log-log panel as SVG elements: points, the fit, slope-1 reference."""
    xs = [r["triangles"] for r in rows]
    ys = [r[key] for r in rows]
    lx0, lx1 = math.log10(min(xs)) - 0.2, math.log10(max(xs)) + 0.2
    ly0, ly1 = math.log10(min(ys)) - 0.3, math.log10(max(ys)) + 0.3
    left, top, w, h = x0 + 70, 40, width - 100, height - 110

    def px(x):
        return left + (math.log10(x) - lx0) / (lx1 - lx0) * w

    def py(y):
        return top + h - (math.log10(y) - ly0) / (ly1 - ly0) * h

    clip = "clip%d" % x0
    out = ['<clipPath id="%s"><rect x="%d" y="%d" width="%d" height="%d"/></clipPath>' % (clip, left, top, w, h),
           '<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#444"/>' % (left, top, w, h)]
    for e in range(math.ceil(lx0), math.floor(lx1) + 1):
        x = px(10 ** e)
        out.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (x, top, x, top + h))
        out.append('<text x="%.1f" y="%d" text-anchor="middle">%s</text>' % (x, top + h + 18, readable(10 ** e)))
    for e in range(math.ceil(ly0), math.floor(ly1) + 1):
        y = py(10 ** e)
        out.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/>' % (left, y, left + w, y))
        out.append('<text x="%d" y="%.1f" text-anchor="end">%s</text>' % (left - 6, y + 4, readable(10 ** e)))
    slope, icpt = fitted
    big = max(rows, key=lambda r: r["triangles"])
    fx = [r["triangles"] for r in rows if r["triangles"] >= 50000]
    if fx:
        a, b = min(fx), max(fx)
        out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#c33" stroke-width="2" clip-path="url(#%s)"/>'
                   % (px(a), py(math.exp(icpt) * a ** slope), px(b), py(math.exp(icpt) * b ** slope), clip))
    a = min(xs)
    out.append('<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#888" stroke-dasharray="5,4" clip-path="url(#%s)"/>'
               % (px(a), py(big[key] * a / big["triangles"]), px(big["triangles"]), py(big[key]), clip))
    for x, y in zip(xs, ys):
        out.append('<circle cx="%.1f" cy="%.1f" r="4" fill="#226"/>' % (px(x), py(y)))
        out.append('<text x="%.1f" y="%.1f" font-size="11">%s</text>' % (px(x) + 6, py(y) - 6, value_label(y)))
    out.append('<text x="%.1f" y="%d" text-anchor="middle">triangles</text>' % (left + w / 2, top + h + 40))
    out.append('<text x="%.1f" y="%d" text-anchor="middle" font-weight="bold">%s: exponent %.2f (fit, red; '
               'dashed: linear)</text>' % (left + w / 2, top - 14, label, slope))
    return out


def main():
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    rows.sort(key=lambda r: r["triangles"])
    big = [r for r in rows if r["triangles"] >= 50000]
    if len(big) < 2:
        sys.exit("scaling.py: need two scenes of 50k triangles or more")
    t_fit = fit([r["triangles"] for r in big], [r["wall_s"] for r in big])
    m_fit = fit([r["triangles"] for r in big], [r["peak_mb"] for r in big])
    tx_fit = fit([r["triangles"] for r in big], [r["texels"] for r in big])
    width, height = 520, 380
    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
           % (2 * width, height), '<rect width="100%" height="100%" fill="white"/>']
    svg += panel(rows, "wall_s", "wall time, s", 0, width, height, t_fit)
    svg += panel(rows, "peak_mb", "peak memory, MB", width, width, height, m_fit)
    svg.append('<text x="%d" y="%d" font-size="11" fill="#555">lumitex export, generated boxes, 50 texels/m, '
               '2 threads; fit over scenes of 50k triangles and more</text>' % (70, height - 12))
    svg.append("</svg>")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(svg) + "\n")
    print("Fitted over %s-%s triangles (%d scenes): wall time ~ triangles^%.2f, peak memory ~ triangles^%.2f, "
          "texels ~ triangles^%.2f (1 = linear). Plot: %s"
          % (readable(big[0]["triangles"]), readable(big[-1]["triangles"]), len(big), t_fit[0], m_fit[0], tx_fit[0],
             sys.argv[2]))
    if len(rows) >= 2:
        a, b = rows[-2], rows[-1]
        print("%s -> %s triangles: time x%.2f, memory x%.2f (triangles x%.2f)"
              % (readable(a["triangles"]), readable(b["triangles"]), b["wall_s"] / a["wall_s"],
                 b["peak_mb"] / a["peak_mb"], b["triangles"] / a["triangles"]))


if __name__ == "__main__":
    main()
