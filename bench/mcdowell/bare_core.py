"""The McDowell & Li spec without asperities: the tetrahedral core alone, of the same core size.

[bonds] is an error for grains without asperities, so it goes; the grain diameter becomes the
equal-volume diameter of the core union alone (6.571e-7 m3), so that the core keeps its size.
"""
import re


def write_bare_core_spec(spec_text, path):
    text = re.sub(r"\n\[bonds\]\n(?:[^\[\n].*\n)*", "\n", spec_text)
    text = text.replace('"mcdowell_tetra10_a8"', '"mcdowell_tetra10"').replace("diameter_m = 0.011\n", "diameter_m = 0.010787\n")
    with open(path, "w") as f:
        f.write(text)
    return path
