"""Probe: the straight section of the inferred ramp (beyond the scanned steep part) in two
straight pieces, the first ``L2`` mm at angle ``A2``, the rest at the calibrated angle. The
ramp there is unmeasured (docs: "Measure the ramp"), so a shape with one more degree of
freedom is a legitimate question: does the start of the shift (bin 1) want a different
flyweight law from the rest? Same primary for both tunes.

``python ramp_split_probe.py SETUP.toml``
"""
import sys

from runs import table

path = sys.argv[1]
base = open(path).read()
marker = '[[primary.ramp]]\nkind = "linear"\nlength = "32.66 mm"\n'
assert marker in base
angle = base.split(marker)[1].split("\n")[0]  # angle = "-21.177 deg"
for length, a2 in ((None, None), (3.0, -17.0), (3.0, -24.0), (6.0, -18.0), (6.0, -24.0)):
    head = '[[primary.ramp]]\nkind = "linear"\n'
    block = marker + angle + "\n"
    text = base if length is None else base.replace(block, (
        head + f'length = "{length} mm"\nangle = "{a2} deg"\n\n'
        + head + f'length = "{32.66 - length:g} mm"\n' + angle + "\n"))
    with open("/tmp/ramp_split.toml", "w") as f:
        f.write(text)
    lines, _, _ = table("/tmp/ramp_split.toml")
    print(f"first {length} mm of the straight at {a2} deg |", " || ".join(lines), flush=True)
