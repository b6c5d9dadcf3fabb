"""Write a calibrated setup's fitted values at full precision.

``cvtlab calibrate`` rounds each fitted value to its standard error in the TOML it writes.
Bin 1 (ratio 3.0-2.5) is so sensitive to where the ramp's steep part ends (it puts the
sheave's dwell at the corner on one side or the other of the bin edge at ratio 3.0) that the
rounded file misses the fit's own table by ~20 rpm there (primary.ramp[1].length 3.0847 mm
+- 11 mm is written as 3.1 mm). This rewrites the fitted values from the fit's JSON.

``python research/unround.py FIT.json SETUP.toml``
"""
import json
import re
import sys

fit, path = json.load(open(sys.argv[1])), sys.argv[2]
text = open(path).read()
summary = fit["summary"]
units = dict(zip(fit["meta"]["keys"], fit["meta"]["units"], strict=True))
for key in fit["meta"]["keys"]:
    unit = units.get(key) or ""
    value = summary[f"{key}_{unit}" if unit else key]
    number = f"{value:.6g}"
    new = f'"{number} {unit}"' if unit else number
    entry = re.match(r"^(\w+)\.(\w+)\[(\d+)\]\.(\w+)$", key)
    if entry:
        section, name, index, field = entry.groups()
        starts = [m.start() for m in re.finditer(rf"^\[\[{section}\.{name}\]\]$", text, re.M)]
        start = starts[int(index)]
        end = starts[int(index) + 1] if int(index) + 1 < len(starts) else len(text)
        block = re.sub(rf"^{field} = .*$", f"{field} = {new}", text[start:end], count=1,
                       flags=re.M)
        text = text[:start] + block + text[end:]
    else:
        section, name = key.split(".", 1)
        text, count = re.subn(rf"^(\[{re.escape(section)}\.{name}\]\nvalue = ).*$",
                              rf"\g<1>{new}", text, count=1, flags=re.M)
        assert count == 1, key
open(path, "w").write(text)
print(f"{path}: {len(fit['meta']['keys'])} fitted values at full precision")
