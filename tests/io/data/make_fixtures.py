#!/usr/bin/python3
"""Writes the NumPy-made fixtures of the I/O tests into this folder.

Run with a Python that has NumPy:  /usr/bin/python3 make_fixtures.py
The tests compare what dtof reads against the literal values below, and what
dtof writes against these bytes, so the files must come from NumPy itself.
"""
import json
import os

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))


def save(name, a, **kw):
    path = os.path.join(here, name)
    if kw:
        with open(path, "wb") as f:
            np.lib.format.write_array(f, a, **kw)
    else:
        np.save(path, a)


nan, inf = float("nan"), float("inf")

# float32, 3-D, with special values; 1e-45 rounds to the smallest denormal.
save("f4_3d.npy", np.array([[[0.0, 1.5, -2.25], [0.1, nan, inf]],
                            [[-inf, 1e-45, 65504.0], [-0.0, 7.0, -3.0e10]]], dtype="<f4"))
save("f8_2d.npy", np.array([[0.1, -1e-300, 2.5], [1e300, 3.141592653589793, -0.0]], dtype="<f8"))
save("u2_2d.npy", np.array([[0, 1, 65535], [1234, 4096, 7]], dtype="<u2"))
save("u1_1d.npy", np.array([0, 7, 255], dtype="|u1"))
save("f4_1d_v2.npy", np.array([1.0, -2.0, 3.5], dtype="<f4"), version=(2, 0))
save("f4_empty.npy", np.zeros((0,), dtype="<f4"))
save("f4_0d.npy", np.array(2.5, dtype="<f4"))
# Must be rejected:
save("be_f4.npy", np.array([1.0, 2.0], dtype=">f4"))
save("fortran_f4.npy", np.asfortranarray(np.arange(6, dtype="<f4").reshape(2, 3)))
save("i4.npy", np.array([1, 2], dtype="<i4"))
# Fortran order on a single row is the same bytes as C order: accepted.
save("fortran_row_f4.npy", np.asfortranarray(np.array([[1.0, 2.0, 3.0]], dtype="<f4")))

# A capture folder as another tool would write it with json and NumPy alone:
# uint16 digital numbers, electrons = gain * (dn - offset).
cap = os.path.join(here, "capture_u16")
os.makedirs(cap, exist_ok=True)
T = 0.0015
k = 45000
meta = {
    "format": "dtof-capture",
    "version": 1,
    "width": 4,
    "height": 2,
    "exposure_s": T,
    "illumination": {"frequency_hz": k / T},
    "layout": "sequential",
    "reference_time_s": 0.0,
    "subframes": [
        {"sensor_frequency_hz": (k + 1) / T, "phase_rad": 0.0, "start_s": 0.0, "plane": 0},
        {"sensor_frequency_hz": k / T, "phase_rad": 0.0, "start_s": 0.003, "plane": 1,
         "note": "nested unknown keys are ignored"},
        {"sensor_frequency_hz": k / T, "phase_rad": np.pi / 2, "start_s": 0.006, "plane": 2},
    ],
    "camera": {"focal_px": 3.5, "cx": 1.5, "cy": 0.5},
    "raw": "raw.npy",
    "gain_e_per_dn": 2.0,
    "offset_dn": 100.0,
    "operator": {"tool": "numpy", "run": 7},
}
with open(os.path.join(cap, "meta.json"), "w") as f:
    json.dump(meta, f, indent=2, allow_nan=False)
dn = (100 + np.arange(24, dtype=np.int64).reshape(3, 2, 4) * 10).astype("<u2")
dn[2, 1, 3] = 0  # below the offset: negative electrons
np.save(os.path.join(cap, "raw.npy"), dn)
