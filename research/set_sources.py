"""Sources for the tyre geometry values that the calibration took as given (``--set``).

``python research/set_sources.py research/calibrated.toml``
"""
import sys

SOURCES = {
    "vehicle.driven_load_share=0.6": "estimated: a rear-engine, rear-driven SAE Baja car "
    "(typical 55-65 % of the weight on the rear); not weighed on this car",
    "vehicle.cg_height=20 in": "estimated: typical SAE Baja centre-of-mass height with driver "
    "(18-24 in); not measured on this car",
    "vehicle.wheelbase=60 in": "estimated: typical SAE Baja wheelbase (54-64 in); not measured "
    "on this car",
}
path = sys.argv[1]
text = open(path).read()
for given, source in SOURCES.items():
    old = f'source = "--set {given}"'
    if old in text:
        text = text.replace(old, f'source = "{source}"\nestimated = true')
open(path, "w").write(text)
