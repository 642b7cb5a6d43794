#!/usr/bin/python3
"""One labelled strip of the same crop of several renders, for docs/BENCHMARKS.md:
what a change does where it matters, next to the reference.

    /usr/bin/python3 scripts/bench/compare_crops.py OUT.png X0,Y0,X1,Y1 SCALE \\
        LABEL=RENDER.png [LABEL=RENDER.png ...]

The crop is X0..X1, Y0..Y1 in pixels of the renders (all the same size, e.g.
render.py's reference.png and LABEL.png), enlarged SCALE times with nearest
neighbour (so pixels stay pixels), side by side, each with its label above.
With a label ending in '+err', the crop is followed by the absolute difference
from the first render, x8 (black: equal; white: 32 levels or more); with
'+diff', only that difference is shown.
"""
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFont

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    out, box, scale = argv[0], [int(v) for v in argv[1].split(",")], int(argv[2])
    x0, y0, x1, y1 = box
    items = []
    for a in argv[3:]:
        label, _, path = a.partition("=")
        items.append((label, np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)[y0:y1, x0:x1]))
    ref = items[0][1]
    tiles = []
    for label, crop in items:
        if label.endswith("+diff"):
            err = np.clip(np.abs(crop - ref).mean(axis=2) * 8, 0, 255)
            tiles.append((label[:-5] + ": |difference| x8", np.stack([err] * 3, axis=2)))
        elif label.endswith("+err"):
            label = label[:-4]
            tiles.append((label, crop))
            err = np.clip(np.abs(crop - ref).mean(axis=2) * 8, 0, 255)
            tiles.append((label + ": |difference| x8", np.stack([err] * 3, axis=2)))
        else:
            tiles.append((label, crop))
    try:
        font = ImageFont.truetype(FONT, 14)
    except OSError:
        font = ImageFont.load_default()
    w, h = (x1 - x0) * scale, (y1 - y0) * scale
    head, gap = 22, 4
    sheet = Image.new("RGB", (len(tiles) * (w + gap) - gap, h + head), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    for k, (label, crop) in enumerate(tiles):
        img = Image.fromarray(crop.astype(np.uint8)).resize((w, h), Image.NEAREST)
        sheet.paste(img, (k * (w + gap), head))
        draw.text((k * (w + gap) + 4, 3), label, fill=(0, 0, 0), font=font)
    sheet.save(out)
    print("wrote %s (%d x %d)" % (out, sheet.size[0], sheet.size[1]))


if __name__ == "__main__":
    main(sys.argv[1:])
