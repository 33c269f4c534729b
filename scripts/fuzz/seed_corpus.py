#!/usr/bin/env python3
"""Write the seed corpus of the readers' and frame decoders' fuzz targets (fuzz/corpus/).

Each file is one case: its first byte selects the reading options (see
fuzz/harness/readers.rs), the rest is the input. The seeds are the hostile
inputs of issue 7 and the malformed files of the CLI tests, so the replay
test (crates/fogkit/tests/fuzz_corpus.rs) covers them even without a fuzzer
run. Usage: python3 scripts/fuzz/seed_corpus.py
"""
import os
import struct

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "fuzz", "corpus")

TEXT = {
    "plain": b"rate\n1\n2\n3\n",
    "time": b"t,rate\n0,1\n0.01,2\n0.02,3\n",
    "gap": b"t,rate\n0,1\n0.01,2\n1.5,3\n1.51,4\n",
    "backwards_time": b"t,rate\n0,1\n0.02,2\n0.01,3\n",
    "huge": b"rate\n1e308\n-1e308\n1e308\n-1e308\n",
    "max": b"rate\n1.79e308\n1.79e308\n1.79e308\n",
    "overflow": b"rate\n1e309\n2\n",
    "nan": b"rate\n1\nnan\n3\ninf\n-inf\n\n4\n",
    "empty_cells": b"t,rate\n0,\n0.01,2\n0.02,\n",
    "comma_decimal": b"rate\n12,5\n",
    "ragged": b"t,rate\n0,1\n0.01\n0.02,3,4\n",
    "header_only": b"t,rate\n",
    "empty": b"",
    "comments": b"# a comment\n# another\nrate\n1\n# inline\n2\n",
    "lone_cr": b"rate\r1\r2\r3\r",
    "crlf": b"rate\r\n1\r\n2\r\n",
    "bom": b"\xef\xbb\xbfrate\n1\n2\n",
    "escape_header": b"t,\x1b[2J\x1b]0;X\x07x\n0,1\n",
    "invalid_utf8": b"rate\n1\n\xff\xfe2\n",
    "quoted": b'"t","rate"\n"0","1"\n"0.01","2"\n',
    "unterminated_quote": b'rate\n"1\n2\n',
    "tabs": b"t\trate\n0\t1\n0.01\t2\n",
    "spaces": b"t rate\n0   1\n0.01  2\n",
    "many_columns": (",".join("c%d" % i for i in range(5000)) + "\n" + ",".join("1" for _ in range(5000)) + "\n").encode(),
    "long_name": b"rate" + b"x" * 100000 + b"\n1\n",
    "nul": b"rate\n1\x002\n",
    "subnormal": b"rate\n5e-324\n-5e-324\n1e-310\n",
    "hex": b"rate\n0x10\n",
    "signs": b"rate\n+1\n-0\n+0\n--1\n",
    "only_newlines": b"\n\n\n\n",
    "time_only": b"t\n0\n1\n",
    "equal_times": b"t,rate\n0,1\n0,2\n",
    "epoch_times": b"t,rate\n1700000000.00,1\n1700000000.01,2\n1700000000.02,3\n",
    "two_columns_no_rate": b"a,b\n1,2\n3,4\n",
    "numeric_header": b"1,2\n3,4\n",
    "semicolon": b"t;rate\n0;1,5\n0.01;2,5\n",
}

BIN = {
    "f64": struct.pack("<4d", 1.0, 2.0, 3.0, 4.0),
    "f64_nan": struct.pack("<4d", 1.0, float("nan"), 3.0, float("inf")),
    "f64_huge": struct.pack("<4d", 1e308, -1e308, 1.79e308, -1.79e308),
    "f64_trailing": struct.pack("<2d", 1.0, 2.0) + b"\x01\x02\x03",
    "f32": struct.pack("<4f", 1.0, 2.0, 3.0, 4.0),
    "i32": struct.pack("<4i", 1, -2, 2**31 - 1, -(2**31)),
    "i16": struct.pack("<4h", 1, -2, 32767, -32768),
    "empty": b"",
    "one_byte": b"\x00",
    "zeros": b"\x00" * 64,
    "ones": b"\xff" * 64,
    "subnormal": struct.pack("<2d", 5e-324, -5e-324),
}


# argument lists (NUL-separated in the corpus files) for fuzz/cli_args
ARGS = {
    "passes_max": ["compensate", "x.csv", "-o", "o.csv", "--passes", "18446744073709551615"],
    "passes_1e9": ["compensate", "x.csv", "-o", "o.csv", "--passes", "1000000000"],
    "despike_passes": ["compensate", "x.csv", "-o", "o.csv", "--despike-passes", "1000000"],
    "passes_zero": ["compensate", "x.csv", "--passes", "0"],
    "sg_window": ["compensate", "x.csv", "--smooth", "sg:999999999999:2"],
    "sg_bad": ["compensate", "x.csv", "--smooth", "sg:4:7"],
    "segment_zero": ["compensate", "x.csv", "--segment", "0"],
    "despike_window": ["compensate", "x.csv", "--despike-window", "18446744073709551615"],
    "threshold_nan": ["compensate", "x.csv", "--despike-threshold", "nan"],
    "bias_huge": ["simulate", "--duration", "1", "--bias", "1e308"],
    "arw_huge": ["simulate", "--duration", "1", "--arw", "1e308"],
    "drift_huge": ["simulate", "--duration", "1", "--drift", "1e308"],
    "drift_period_huge": ["simulate", "--duration", "1", "--drift", "1", "--drift-period", "1e308"],
    "spikes_huge": ["simulate", "--duration", "1", "--spikes-per-min", "1e308"],
    "duration_huge": ["simulate", "--duration", "1e300", "--sample-rate", "1e300"],
    "dwell_negative": ["simulate", "--positions", "0,90", "--dwell=-1"],
    "filter_nyquist": ["simulate", "--duration", "1", "--filter", "lowpass:1e9"],
    "quantum_tiny": ["simulate", "--duration", "1", "--quantum", "1e-300"],
    "preset_override": ["simulate", "--preset", "mems", "--quantize", "--quantum", "0.1"],
    "time_column_zero": ["stats", "x.csv", "--time-column", "0"],
    "sample_rate_tiny": ["stats", "x.csv", "--sample-rate", "1e-308"],
    "scale_zero": ["allan", "x.csv", "--scale", "0"],
    "unit_bad": ["allan", "x.csv", "--unit", "furlongs"],
    "taus_log0": ["allan", "x.csv", "--taus", "log:0"],
    "taus_list": ["allan", "x.csv", "--taus", "1e-300,1e300,nan"],
    "taus_huge": ["allan", "x.csv", "--taus", "log:4294967295"],
    "ci_out": ["allan", "x.csv", "--ci", "1.5"],
    "delimiter": ["stats", "x.csv", "--delimiter", "\u00e9", "--decimal-comma"],
    "format_bad": ["stats", "x.csv", "--format", "f128le"],
    "column_name": ["stats", "x.csv", "--column", "\x1b[2J"],
    "missing": ["compensate", "x.csv", "--missing", "interpolate", "--output-format", "f64le"],
    "budget_lat": ["budget", "--lat", "95"],
    "budget_heading_nan": ["budget", "--lat", "30", "--heading", "nan", "--method", "two"],
    "budget_multi_zero": ["budget", "--lat", "30", "--method", "multi", "--positions", "0"],
    "budget_noise_no_dwell": ["budget", "--lat", "30", "--noise", "fit.json"],
    "budget_singular": ["budget", "--lat", "89", "--heading", "180", "--method", "two", "--scale-error", "1e300"],
    "help": ["--help"],
    "empty": [],
}


def main():
    for target, cases, selectors in (
        ("read_text", TEXT, [0x00, 0x01, 0x02, 0x24, 0x45, 0x91]),
        ("read_binary", BIN, [0x00, 0x01, 0x02, 0x03, 0x0c, 0x17]),
    ):
        d = os.path.join(ROOT, target)
        os.makedirs(d, exist_ok=True)
        for i, (name, data) in enumerate(sorted(cases.items())):
            sel = selectors[i % len(selectors)]
            with open(os.path.join(d, "seed_%s" % name), "wb") as f:
                f.write(bytes([sel]) + data)


def write_args():
    d = os.path.join(ROOT, "cli_args")
    os.makedirs(d, exist_ok=True)
    for name, argv in sorted(ARGS.items()):
        with open(os.path.join(d, "seed_%s" % name), "wb") as f:
            f.write(b"\x00".join(a.encode("utf-8", "surrogateescape") for a in argv))


def crc32_mpeg2(data):
    """CRC-32/MPEG-2: poly 0x04C11DB7, init 0xFFFFFFFF, no reflection, no final xor."""
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b << 24
        for _ in range(8):
            crc = ((crc << 1) ^ 0x04C11DB7) & 0xFFFFFFFF if crc & 0x80000000 else (crc << 1) & 0xFFFFFFFF
    return crc


assert crc32_mpeg2(b"123456789") == 0x0376E6E7


def kvh(seq, gyro=(0.5, -0.25, 1e-3), accel=(0.0, 0.0, -9.81), status=0x77, temp=25):
    """One kvh1750 frame (fogkit::frames::kvh1750::encode)."""
    b = bytes([0xFE, 0x81, 0xFF, 0x55]) + struct.pack(">6fBBh", *gyro, *accel, status, seq, temp)
    return b + struct.pack(">I", crc32_mpeg2(b))


def flip(b, i, bit=0):
    b = bytearray(b)
    b[i] ^= 1 << bit
    return bytes(b)


FRAMES_KVH = {
    "one": kvh(0),
    "three": kvh(0) + kvh(1) + kvh(2),
    "garbage_first": b"\x00\x81\xffboot" + kvh(0) + kvh(1),
    "bad_crc": kvh(0) + flip(kvh(1), 33) + kvh(2),
    "bad_header": kvh(0) + flip(kvh(1), 1) + kvh(2),
    "truncated": kvh(0) + kvh(1)[:20] + kvh(2),
    "tail": kvh(0) + kvh(1)[:35],
    "header_in_payload": kvh(0, gyro=(struct.unpack(">f", b"\xfe\x81\xff\x55")[0], 0.0, 0.0)) + kvh(1),
    "header_in_payload_bad": flip(kvh(0, gyro=(struct.unpack(">f", b"\xfe\x81\xff\x55")[0], 0.0, 0.0)), 34) + kvh(1),
    "wrap": b"".join(kvh(s % 128) for s in range(125, 131)),
    "gap": kvh(3) + kvh(5) + kvh(5),
    "nan": kvh(0, gyro=(float("nan"), float("inf"), -0.0)),
    "headers_only": bytes([0xFE, 0x81, 0xFF, 0x55]) * 20,
    "empty": b"",
    "dropped_byte": kvh(0) + kvh(1)[:10] + kvh(1)[11:] + kvh(2),
    "inserted_byte": kvh(0) + kvh(1)[:10] + b"\xfe" + kvh(1)[10:] + kvh(2),
}

FRAMES_DSP = {
    "lines": b"0.5 1\r\n-0.25 0\r\n1e-7 1\r\n",
    "fault": b"12.5 0\r\n12.5 0\r\n",
    "banner": b"KVH DSP-3000 v1.2\r\n0.1 1\r\n",
    "bare_lf": b"1 1\n2 1\n",
    "blanks": b"  7 1  \r\n\t8\t1\r\n",
    "bad_status": b"1 2\r\n1 -1\r\n1 1\r\n",
    "nan": b"nan 1\r\ninf 1\r\n1 1\r\n",
    "long": b"1" * 200 + b" 1\r\n2 1\r\n",
    "tail": b"1 1\r\n2 1",
    "empty_lines": b"\r\n\r\n\n1 1\r\n",
    "cr_only": b"1 1\r2 1\r",
    "binary": bytes(range(256)),
    "empty": b"",
}


def spec_frame(v, n, s):
    """A frame of the frames_spec harness spec (fuzz/harness/frames.rs)."""
    b = bytes([0xA5]) + struct.pack(">hBb", v, n, s)
    x = 0
    for c in b:
        x ^= c
    return b + bytes([x])


FRAMES_SPEC = {
    "one": spec_frame(-2, 0, 4),
    "many": b"".join(spec_frame(i * 100, i, -i) for i in range(10)),
    "wrap": b"".join(spec_frame(0, n % 200, 0) for n in range(197, 203)),
    "garbage": b"\x00\xa5\x01" + spec_frame(1, 1, 1) + b"zz",
    "bad_xor": spec_frame(1, 0, 0)[:5] + b"\x00" + spec_frame(2, 1, 0),
    "truncated": spec_frame(1, 0, 0) + spec_frame(2, 1, 0)[:3],
    "headers": b"\xa5" * 40,
    "empty": b"",
    "toml_valid": b"length = 4\nheader = [0xA5]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"sum8\"\nat = 3\n",
    "toml_bad_syntax": b"length = 6\nheader = [0xA5\n",
    "toml_unknown_key": b"lenght = 6\nheader = [1]\n",
    "toml_field_outside": b"length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 5\ntype = \"f64\"\n",
    "toml_huge_offset": b"length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 9223372036854775807\ntype = \"u32\"\n",
    "toml_checksum_range": b"length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"crc32-mpeg2\"\nrange = [-5, 99]\nat = 2\n",
    "toml_escape": b"length = 6\nheader = [1]\n[[field]]\nname = \"\\u001b[2J\"\noffset = 1\ntype = \"i99\"\n",
}


def write_frames():
    for target, cases, selectors in (
        ("frames_kvh1750", FRAMES_KVH, [0x00, 0x06, 0x22, 0x23, 0xFF]),
        ("frames_dsp3000", FRAMES_DSP, [0x00, 0x02, 0x04, 0x10]),
        ("frames_spec", FRAMES_SPEC, [0x00, 0x01, 0x04, 0x05]),
    ):
        d = os.path.join(ROOT, target)
        os.makedirs(d, exist_ok=True)
        for i, (name, data) in enumerate(sorted(cases.items())):
            sel = selectors[i % len(selectors)]
            with open(os.path.join(d, "seed_%s" % name), "wb") as f:
                f.write(bytes([sel]) + data)


if __name__ == "__main__":
    write_args()
    main()
    write_frames()
