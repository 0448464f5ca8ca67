#!/usr/bin/env python3
"""Writes the hand-made seed inputs of corpus/ (the .npy seeds are copies of
tests/io/data). Inputs the fuzzers found are added to corpus/ by hand, with a
regression test in tests/io or tests/drivers."""
import json
import os
import shutil
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
C = os.path.join(HERE, "corpus")
DATA = os.path.join(HERE, "..", "io", "data")


def w(d, name, data):
    os.makedirs(os.path.join(C, d), exist_ok=True)
    with open(os.path.join(C, d, name), "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)


for n in sorted(os.listdir(DATA)):
    if n.endswith(".npy"):
        os.makedirs(os.path.join(C, "npy"), exist_ok=True)
        shutil.copy(os.path.join(DATA, n), os.path.join(C, "npy", n))

# meta.json: the fixture and one variant per layout. The capture-folder target
# puts meta.json beside a uint16 raw.npy [3, 2, 4] and intensity.npy.
fixture = open(os.path.join(DATA, "capture_u16", "meta.json")).read()
base = json.loads(fixture)
w("meta_json", "fixture_u16.json", fixture)
w("capture_folder", "fixture_u16.json", json.dumps(base, indent=2))
m = dict(base, intensity="intensity.npy", full_well_e=1e6, read_noise_e=3.0)
w("capture_folder", "with_intensity.json", json.dumps(m, indent=2))
s = base["subframes"]
cb = dict(base, layout="checkerboard",
          subframes=[dict(s[0], plane=0, pixels="even"), dict(s[1], plane=0, pixels="odd"),
                     dict(s[2], plane=1, pixels="even")])
w("meta_json", "checkerboard.json", json.dumps(cb))
w("capture_folder", "checkerboard.json", json.dumps(cb))
ds = dict(base, layout="dual_sensor", registration=[[1, 0, 0.5], [0, 1, -0.5]],
          subframes=[dict(x, sensor=i % 2) for i, x in enumerate(s)])
w("meta_json", "dual_sensor.json", json.dumps(ds, indent=1))
full = dict(base, illumination={"frequency_hz": 3e7, "harmonics": [[1, 0], [0.1, 0.5]]},
            sensor_harmonics=[[1, 0]], noise_free=True, adc_step_e=2.0,
            dark_current_e_per_s=0.5, x_extra={"a": [1, 2, {"b": None}]})
w("meta_json", "every_key.json", json.dumps(full))
w("meta_json", "nonfinite.json", '{"format": "dtof-capture", "exposure_s": NaN, "width": 1e999}')
w("meta_json", "deep.json", '{"version": ' + "[" * 70 + "]" * 70 + "}")
w("meta_json", "tiny_exponent.json",
  json.dumps(base).replace('"reference_time_s": 0.0', '"reference_time_s": 1e-99999999999999999999'))

# result.json as `dtof reconstruct` writes it, and an empty one.
res = {"plan": {"name": "paper", "subframes": 3}, "estimator": "closed_form",
       "options": {"denoise": False, "threads": 1}, "version": "0.1.0",
       "timings_s": {"total": 0.5}, "errors": {"velocity_rmse_mps": None}}
w("result_folder", "result.json", json.dumps(res, indent=2) + "\n")
w("result_folder", "empty.json", "{}\n")

# calibration.json of the fuzz target's 3 x 2 paper calibration (degree 1), and an empty one.
sub = [{"sensor_frequency_hz": 30000666.666666668, "phase_rad": 0.0, "start_s": 0.0, "plane": 0},
       {"sensor_frequency_hz": 30000000.0, "phase_rad": 0.0, "start_s": 0.0, "plane": 1}]
cal = {"format": "dtof-calibration", "version": 1, "method": "paper",
       "created_utc": "2026-12-15T08:00:00Z",
       "plan": {"width": 3, "height": 2, "layout": "sequential", "illumination_hz": 3e7,
                "exposure_s": 0.0015, "reference_time_s": 0.0, "subframes": sub},
       "rig": {"correlation_harmonics": [[1.0, 0.0], [0.05, 0.5]], "exposure_s": 0.0015,
               "reference_leak": [[1e-5, 0.3]]},
       "paper": {"static_offsets": [{"subframe": 0, "per_magnitude": [0.1, 0.2]}],
                 "polynomial_degree": 1},
       "steps": [{"phase_offset_rad": 0.0, "frequency_offset_hz": 0.0, "depth_rms_m": 0.001,
                  "velocity_rms_mps": None, "uncalibrated_depth_rms_m": 0.01,
                  "uncalibrated_velocity_rms_mps": 0.3}],
       "residuals": {"normalised_rms": None, "rms_e": 2.0, "readings": 12, "pixels": 6}}
w("calibration_folder", "calibration.json", json.dumps(cal, indent=2) + "\n")
w("calibration_folder", "empty.json", "{}\n")


def dev_dep_in(tag, payload, eom=True, size=None):
    """DEV_DEP_MSG_IN: MsgID 2, bTag, ~bTag, 0, TransferSize, attributes, 0, 0, 0, payload, padding."""
    n = len(payload) if size is None else size
    b = bytes([2, tag, (~tag) & 0xFF, 0]) + struct.pack("<I", n) + bytes([1 if eom else 0, 0, 0, 0])
    b += payload
    return b + bytes((-len(b)) % 4)


idn = b"Keysight Technologies,33622A,MY53000001,A.02.03-3.15-2.01\n"
# usbtmc_header: byte 0 selects the rules, then one transfer.
w("usbtmc_header", "idn.bin", bytes([0]) + dev_dep_in(1, idn))
w("usbtmc_header", "no_eom.bin", bytes([0]) + dev_dep_in(7, b"+3.00000000000000E+07", eom=False))
w("usbtmc_header", "undercount.bin", bytes([0x01]) + dev_dep_in(9, idn, size=52))
w("usbtmc_header", "bulk_out.bin",
  bytes([0, 1, 5, 0xFA, 0]) + struct.pack("<I", 6) + bytes([1, 0, 0, 0]) + b"*IDN?\n\0\0")


def transfer(frame, op=1):
    """One bulk-IN transfer of the usbtmc_device target (odd op: the request's bTag is patched in)."""
    return bytes([op]) + struct.pack("<H", len(frame)) + frame


# usbtmc_device: byte 0 quirks, byte 1 sizes, then per action a selector byte
# followed by the transfers and control answers it consumes.
w("usbtmc_device", "idn.bin", bytes([0, 0x0E, 0]) + transfer(dev_dep_in(0, idn)))
w("usbtmc_device", "split.bin",
  bytes([0x01, 0x05, 0]) + transfer(dev_dep_in(0, idn)[:64]) + transfer(dev_dep_in(0, idn)[64:], 0))
w("usbtmc_device", "timeout_abort.bin",
  bytes([0, 0x0E, 0, 0xFF, 2, 0x01, 0x00, 2, 0x01, 0x00, 8, 0x01, 0, 0, 0, 0, 0, 0, 0]))
w("usbtmc_device", "clear.bin",
  bytes([0, 0x0E, 2, 1, 0x01, 2, 0x02, 0x01]) + transfer(b"", 0) + bytes([2, 0x01, 0]))
w("usbtmc_device", "capabilities.bin",
  bytes([0, 0x0E, 3, 24, 0x01, 0, 0x00, 0x01, 0x04, 0x01] + [0] * 6 + [0x00, 0x01, 0x04, 0x0F] + [0] * 8))

# Responses of the supported generators, and three that were once misread.
responses = [
    "+3.00006666666667E+07", "3.000067E+07",
    "C2:BSWV WVTP,SINE,FRQ,30000666.666667HZ,PERI,3.33326e-08S,AMP,1V,AMPVRMS,0.353553Vrms,"
    "OFST,0V,HLEV,0.5V,LLEV,-0.5V,PHSE,180",
    "Keysight Technologies,33622A,MY53000001,A.02.03-3.15-2.01",
    "RIGOL TECHNOLOGIES,DG1062Z,DG1ZA000000001,00.01.14", "*IDN SDG,SDG2122X,SDG2XCA000001,2.01.01.35R3",
    "Siglent Technologies,SDG1062X,SDG1XDCC6R0512,1.01.01.33R1B6", '+0,"No error"',
    '-113,"Undefined header"', "C1:OUTP ON,LOAD,HZ,PLRT,NOR", "+9.90000000000000E+37",
    "MODE PHASE-LOCKED", "ROSC INT,10MOUT,ON", "SIN", "1", "INF", "0E400", "0.0E-2147483648", "0x1A",
]
for i, r in enumerate(responses):
    w("scpi_responses", "r%02d.txt" % i, r + "\n")
