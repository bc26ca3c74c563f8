#!/usr/bin/env python3
"""Writes a corpus of malformed model files and a manifest of what each must be refused with.

Every file starts from a valid model made by `fsrl-runtime make-model` and breaks one thing:
structure (missing, extra, wrong type, wrong shape), values (NaN, Inf, absurd sizes), HDF5
features the format refuses (links, external storage, virtual datasets, filters, variable-length
strings), or the bytes themselves (empty, not HDF5, truncated, bit flips).

manifest.json: [{"file", "expect" (a regular expression the message must match), "structured"
(true: the in-process reader must refuse it too), "may_pass"}]. Truncations and bit flips are only
checked out of process, where a crash of libhdf5 is a clean rejection; a bit flip may land in
padding or in a weight's low mantissa bits and leave a valid model ("may_pass": the check must
then still end in time, and loading must agree with it).
"""
import argparse
import itertools
import json
import os
import random
import shutil
import subprocess

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    shutil.rmtree(args.out, ignore_errors=True)
    os.makedirs(args.out)
    base = os.path.join(args.out, "base.h5")
    subprocess.run([args.cli, "make-model", "-o", base, "--kernel", "epanechnikov", "--seed", "3",
                    "--golden", "4"], check=True, stdout=subprocess.DEVNULL)
    # A layout of 8 features (one discrete dimension): within the format's bounds an agent may then
    # declare 2^25 actions x 16 outputs, 2^29 doubles, more bytes than a 32-bit size_t counts.
    small = os.path.join(args.out, "small.h5")
    with open(os.path.join(args.out, "small.json"), "w") as layout:
        json.dump({"state": [{"name": "d", "values": 8}],
                   "agents": [{"name": "a", "unit": "m", "min": 0, "max": 1, "actions": 2}]}, layout)
    subprocess.run([args.cli, "make-model", "-o", small, "--layout", layout.name, "--kernel",
                    "epanechnikov", "--golden", "4"], check=True, stdout=subprocess.DEVNULL)
    # Version 2: agent "a" observes x alone, "b" everything.
    own = os.path.join(args.out, "own.h5")
    with open(os.path.join(args.out, "own.json"), "w") as layout:
        json.dump({"state": [{"name": "x", "min": 0, "max": 1, "cores": 5},
                             {"name": "y", "min": 0, "max": 1, "cores": 4}],
                   "agents": [{"name": "a", "min": -1, "max": 1, "actions": 3, "observes": ["x"]},
                              {"name": "b", "min": -1, "max": 1, "actions": 2}]}, layout)
    subprocess.run([args.cli, "make-model", "-o", own, "--layout", layout.name, "--kernel",
                    "epanechnikov", "--golden", "4"], check=True, stdout=subprocess.DEVNULL)
    manifest = []

    def case(name, edit, expect, structured=True, start=base):
        path = os.path.join(args.out, name + ".h5")
        shutil.copy(start, path)
        with h5py.File(path, "r+") as f:
            edit(f, path)
        manifest.append({"file": path, "expect": expect, "structured": structured,
                         "may_pass": False})

    def replace(group, name, data, dtype=None):
        del group[name]
        group.create_dataset(name, data=data, dtype=dtype)

    def set_weight(agent, row, col, value):
        def edit(f, _):
            w = f["agents"][str(agent)]["weights"]
            w[row, col] = value
        return edit

    fixed = lambda values: np.array(values, dtype="S")

    # --- structure: missing and extra fields
    for group in ["state", "basis", "agents", "provenance", "golden"]:
        case(f"missing_{group}", lambda f, _, g=group: f.__delitem__(g), f"/{group}: missing group")
    for ds in ["name", "unit", "kind", "min", "max", "count"]:
        case(f"missing_state_{ds}", lambda f, _, d=ds: f["state"].__delitem__(d),
             f"/state/{ds}: missing dataset")
    for attr in ["kernel", "sigma", "width", "normalised"]:
        case(f"missing_basis_{attr}", lambda f, _, a=attr: f["basis"].attrs.__delitem__(a),
             f"/basis.{attr}: missing attribute")
    case("missing_weights", lambda f, _: f["agents/1"].__delitem__("weights"),
         "/agents/1/weights: missing dataset")
    case("missing_schema", lambda f, _: f.attrs.__delitem__("schema"), r"/\.schema: missing attribute")
    case("extra_root_group", lambda f, _: f.create_group("extras"), "/extras: unexpected group")
    case("extra_state_dataset", lambda f, _: f["state"].create_dataset("colour", data=[1.0]),
         "/state/colour: unexpected dataset")
    case("extra_agent_group", lambda f, _: f["agents"].create_group("3"), "/agents/3/action_values: missing dataset")
    case("extra_basis_attribute", lambda f, _: f["basis"].attrs.create("bandwidth", 2.0),
         r"/basis\.bandwidth: unexpected attribute")
    case("attribute_on_dataset", lambda f, _: f["golden/states"].attrs.create("note", 1),
         r"/golden/states\.note: unexpected attribute")
    case("agent_gap", lambda f, _: f.move("agents/2", "agents/5"), "/agents/2: missing group")
    # --- schema
    case("wrong_schema", lambda f, _: f.attrs.__setitem__("schema", np.bytes_("fsrl.value")),
         "'fsrl.value' is not 'fsrl.policy'")
    case("schema_version_3", lambda f, _: f.attrs.__setitem__("schema_version", np.int32(3)),
         "unknown schema version 3")
    case("schema_version_2_without_observes", lambda f, _: f.attrs.__setitem__("schema_version", np.int32(2)),
         "/agents/0/observes: missing dataset")
    case("schema_version_negative", lambda f, _: f.attrs.__setitem__("schema_version", np.int32(-1)),
         "unknown schema version -1")
    case("schema_version_float", lambda f, _: f.attrs.__setitem__("schema_version", 1.0),
         r"/\.schema_version: must be an integer")
    # --- wrong types
    case("min_as_int", lambda f, _: replace(f["state"], "min", [0, -70, -90, 0], "i4"),
         "/state/min: stored type is not IEEE float64")
    case("min_as_float32", lambda f, _: replace(f["state"], "min", [0, -70, -90, 0], "f4"),
         "/state/min: stored type is not IEEE float64")
    case("count_as_float", lambda f, _: replace(f["state"], "count", [15.0, 11, 13, 2]),
         "/state/count: stored type is not int32")
    case("weights_as_float64",
         lambda f, _: replace(f["agents/0"], "weights", np.zeros((4290, 16))),
         "/agents/0/weights: stored type is not IEEE float32")
    case("weights_as_float16",
         lambda f, _: replace(f["agents/0"], "weights", np.zeros((4290, 16)), "f2"),
         "/agents/0/weights: stored type is not IEEE float32")
    case("names_as_numbers", lambda f, _: replace(f["state"], "name", [1.0, 2.0, 3.0, 4.0]),
         "/state/name: must hold strings")
    case("kernel_as_number", lambda f, _: f["basis"].attrs.__setitem__("kernel", 3.0),
         r"/basis\.kernel: must be a string")
    case("vlen_string_attribute",
         lambda f, _: f["basis"].attrs.create("kernel", "cosine", dtype=h5py.string_dtype()),
         r"/basis\.kernel: variable-length strings are not allowed")
    case("vlen_string_dataset",
         lambda f, _: replace(f["state"], "unit", ["mm", "deg", "deg", ""], h5py.string_dtype()),
         "/state/unit: variable-length strings are not allowed")
    case("compound_weights",
         lambda f, _: replace(f["agents/0"], "weights",
                              np.zeros((4290, 16), dtype=[("a", "f4"), ("b", "f4")])),
         "/agents/0/weights: stored type is not IEEE float32")
    # --- wrong shapes
    case("weights_short_row", lambda f, _: replace(f["agents/0"], "weights", np.zeros((4290, 15), "f4")),
         r"/agents/0/weights: shape \(4290, 15\), expected \(4290, 16\)")
    case("weights_missing_rows", lambda f, _: replace(f["agents/2"], "weights", np.zeros((4289, 17), "f4")),
         r"/agents/2/weights: shape \(4289, 17\), expected \(4290, 17\)")
    case("weights_rank_3", lambda f, _: replace(f["agents/0"], "weights", np.zeros((2, 2145, 16), "f4")),
         r"/agents/0/weights: rank 3, expected 2")
    case("state_max_short", lambda f, _: replace(f["state"], "max", [800.0, 70.0, 90.0]),
         r"/state/max: shape \(3\), expected \(4\)")
    case("golden_q_wrong_width", lambda f, _: replace(f["golden"], "q_values", np.zeros((4, 47))),
         r"/golden/q_values: shape \(4, 47\), expected \(4, 48\)")
    case("scalar_names", lambda f, _: replace(f["state"], "name", np.bytes_("rho")),
         "/state/name: must be an array of rank 1")
    case("no_golden_examples", lambda f, _: replace(f["golden"], "states", np.zeros((0, 4))),
         "/golden/states: 0 examples, expected 1 to 1024")
    # --- values
    case("nan_weight", set_weight(0, 100, 3, np.nan), r"/agents/0/weights\[1603\]: value nan is not finite")
    case("inf_weight", set_weight(1, 0, 0, np.inf), r"/agents/1/weights\[0\]: value inf is not finite")
    case("minus_inf_weight", set_weight(2, 4289, 16, -np.inf),
         r"/agents/2/weights\[72929\]: value -inf is not finite")
    case("nan_action_value", lambda f, _: f["agents/1/action_values"].__setitem__((3, 0), np.nan),
         r"/agents/1/action_values\[3\]: value nan is not finite")
    case("nan_state_min", lambda f, _: f["state/min"].__setitem__(1, np.nan),
         r"/state/min\[1\]: value nan is not finite")
    case("inf_state_max", lambda f, _: f["state/max"].__setitem__(0, np.inf),
         r"/state/max\[0\]: value inf is not finite")
    case("nan_sigma", lambda f, _: f["basis"].attrs.__setitem__("sigma", np.nan),
         r"/basis\.sigma: nan is not a positive finite number")
    case("zero_width", lambda f, _: f["basis"].attrs.__setitem__("width", 0.0),
         r"/basis\.width: 0 is not a positive finite number")
    case("negative_count", lambda f, _: f["state/count"].__setitem__(1, -11),
         r"/state/count\[1\]: continuous dimension 'gamma' has -11 cores")
    case("zero_values", lambda f, _: f["state/count"].__setitem__(3, 0),
         r"/state/count\[3\]: discrete dimension 'phaseType' has 0 values")
    case("absurd_count", lambda f, _: f["state/count"].__setitem__(0, 2**31 - 1),
         "/state/count: the product of counts exceeds 16777216 features")
    case("absurd_product", lambda f, _: f["state/count"].__setitem__(slice(0, 3), [4096, 4096, 13]),
         "/state/count: the product of counts exceeds 16777216 features")
    case("max_below_min", lambda f, _: f["state/max"].__setitem__(2, -100.0),
         r"/state/max\[2\]: -100 is not above min -90")
    case("unknown_kind", lambda f, _: replace(f["state"], "kind", fixed(["continuous"] * 3 + ["fuzzy"])),
         r"/state/kind\[3\]: 'fuzzy' is neither 'continuous' nor 'discrete'")
    case("duplicate_name", lambda f, _: replace(f["state"], "name", fixed(["rho", "rho", "phi", "phaseType"])),
         r"/state/name\[1\]: duplicate 'rho'")
    case("empty_name", lambda f, _: replace(f["state"], "name", fixed(["", "gamma", "phi", "phaseType"])),
         r"/state/name\[0\]: '' is not a name")
    case("normalised_7", lambda f, _: f["basis"].attrs.__setitem__("normalised", np.int32(7)),
         r"/basis\.normalised: 7 is neither 0 nor 1")
    case("golden_bad_action", lambda f, _: f["golden/actions"].__setitem__((0, 2), 17),
         r"/golden/actions\[0\]\[2\]: 17 is not an action of agent 'vtheta'")
    case("golden_bad_phase", lambda f, _: f["golden/states"].__setitem__((1, 3), 0.5),
         r"/golden/states\[1\]\[3\]: 0.5 is not a value of discrete dimension 'phaseType'")
    case("golden_wrong_q", lambda f, _: f["golden/q_values"].__setitem__((0, 0), 1e6),
         r"the model expects 1000000")
    case("huge_weight", set_weight(0, 0, 0, 3e38),
         r"/agents/0/weights\[0\]: value 3\.00000\d*e\+38 exceeds the limit of 1e\+15")
    # --- resource bombs: sizes the file does not hold, derived values that overflow
    def no_storage(f, _):
        del f["agents/0"]["weights"]
        f["agents/0"].create_dataset("weights", shape=(4290, 16), dtype="<f4")  # never written
    case("weights_no_storage", no_storage, r"/agents/0/weights: has no stored values")
    def action_values_bomb(f, _):
        agent = f["agents/0"]
        replace(agent, "outputs", fixed([f"o{i}" for i in range(16)]))
        replace(agent, "output_units", fixed(["m"] * 16))
        del agent["action_values"]
        agent.create_dataset("action_values", shape=(2**25, 16), dtype="<f8")  # never written
    # Refused before any allocation: on 64 bits for its missing storage, on 32 bits (i686) because
    # its size does not fit a size_t (counted in 64 bits, so it cannot wrap).
    case("action_values_bomb", action_values_bomb,
         r"/agents/0/action_values: (has no stored values|536870912 values do not fit in this machine's memory)",
         start=small)
    def observes_bomb(f, _):
        del f["agents/0/observes"]
        f["agents/0"].create_dataset("observes", shape=(2**30,), dtype="S8")  # never written
    case("observes_bomb", observes_bomb, r"/agents/0/observes: 1073741824 names, expected 1 to 2",
         start=own)
    case("observes_vlen", lambda f, _: replace(f["agents/0"], "observes", ["x"], h5py.string_dtype()),
         "/agents/0/observes: variable-length strings are not allowed", start=own)
    case("observes_as_numbers", lambda f, _: replace(f["agents/0"], "observes", np.array([0], dtype="<i4")),
         "/agents/0/observes: must hold strings", start=own)
    case("observes_log_injection",
         lambda f, _: replace(f["agents/0"], "observes", fixed([b"x\n[info] deployed"])),
         # escaped once in process, once more on its way out of the isolated check
         r"/agents/0/observes\[0\]: 'x\\+n\[info\] deployed' is not a state dimension", start=own)
    def padded_views(f, _):
        # 8 dimensions of 8 cores and 64 one-action agents on the largest subsets: 2^25.3
        # weights (within the format's 2^28) whose views' rows, padded to 16 floats, would take
        # 2.5 GiB. The weights have no storage: the check must come before they are read.
        st = f["state"]
        for key, value in (("name", fixed([f"d{i}" for i in range(8)])), ("unit", fixed([""] * 8)),
                           ("kind", fixed(["continuous"] * 8)), ("min", np.zeros(8)),
                           ("max", np.ones(8)), ("count", np.full(8, 8, dtype="<i4"))):
            replace(st, key, value)
        del f["agents"]
        agents = f.create_group("agents")
        subsets = [list(range(8))]
        for drop in range(1, 4):
            for gone in itertools.combinations(range(8), drop):
                subsets.append([i for i in range(8) if i not in gone])
        for k, seen in enumerate(subsets[:64]):
            g = agents.create_group(str(k))
            g.attrs["name"] = np.bytes_(f"a{k}")
            g.create_dataset("outputs", data=fixed([f"a{k}"]))
            g.create_dataset("output_units", data=fixed([""]))
            g.create_dataset("action_values", data=np.zeros((1, 1)))
            g.create_dataset("observes", data=fixed([f"d{i}" for i in seen]))
            g.create_dataset("weights", shape=(8 ** len(seen), 1), dtype="<f4")  # never written
        replace(f["golden"], "states", np.zeros((1, 8)))
        replace(f["golden"], "q_values", np.zeros((1, 64)))
        replace(f["golden"], "actions", np.zeros((1, 64), dtype="<i4"))
    case("padded_views_bomb", padded_views,
         r"/agents: the fused weights of the agents' views would take 668467200 floats with each "
         r"view's rows padded to 16, more than the limit of 536870912", start=own)
    case("observes_in_version_1", lambda f, _: f.attrs.__setitem__("schema_version", np.int32(1)),
         "/agents/0/observes: unexpected dataset", start=own)
    case("range_overflow", lambda f, _: (f["state/min"].__setitem__(0, -1e308), f["state/max"].__setitem__(0, 1e308)),
         r"/state/max\[0\]: the range -1e\+308 \.\. 1e\+308 over 15 cores has no finite, positive spacing")
    # --- untrusted text: every reader must see the same strings, and no log line or JSON breaks
    case("unit_not_utf8", lambda f, _: replace(f["state"], "unit", fixed([b"mm\xff", b"deg", b"deg", b""])),
         r"/state/unit\[0\]: not clean text: byte 2 is not valid UTF-8")
    case("unit_newline", lambda f, _: replace(f["state"], "unit", fixed([b"mm\n[info] deployed", b"deg", b"deg", b""])),
         r"/state/unit\[0\]: not clean text: byte 2 is a control character \(0x0a\)")
    case("kernel_embedded_nul",
         lambda f, _: f["basis"].attrs.__setitem__("kernel", np.bytes_(b"epanechnikov\x00cosine")),
         r"/basis\.kernel: string has an embedded NUL at byte 12")
    case("name_embedded_nul", lambda f, _: replace(f["state"], "name", fixed([b"rho\x00x", b"gamma", b"phi", b"phaseType"])),
         r"/state/name\[0\]: string has an embedded NUL at byte 3")
    case("provenance_escape_codes",
         lambda f, _: f["provenance"].attrs.__setitem__("note", np.bytes_(b"\x1b[2J\x1b[31mowned")),
         r"/provenance\.note: not clean text: byte 0 is a control character \(0x1b\)")
    case("provenance_seed_string", lambda f, _: f["provenance"].attrs.__setitem__("seed", np.bytes_("x")),
         r"/provenance\.seed: must be an integer")
    case("provenance_array", lambda f, _: f["provenance"].attrs.__setitem__("note", [1, 2]),
         r"/provenance\.note: attribute must be a scalar")
    case("provenance_dataset", lambda f, _: f["provenance"].create_dataset("log", data=[1]),
         "/provenance/log: unexpected dataset")
    # --- HDF5 features the format refuses
    case("soft_link", lambda f, _: (f.__delitem__("golden"), f.__setitem__("golden", h5py.SoftLink("/state"))),
         "/golden' is a soft link")
    case("external_link",
         lambda f, p: (f.__delitem__("golden"),
                       f.__setitem__("golden", h5py.ExternalLink(os.path.basename(base), "/golden"))),
         "/golden' is an external link")
    case("compressed_weights",
         lambda f, _: (lambda w: (f["agents/0"].__delitem__("weights"),
                                  f["agents/0"].create_dataset("weights", data=w, compression="gzip")))(
             f["agents/0/weights"][()]),
         "/agents/0/weights: storage layout must be contiguous or compact")
    case("chunked_min",
         lambda f, _: (lambda v: (f["state"].__delitem__("min"),
                                  f["state"].create_dataset("min", data=v, chunks=(2,))))(f["state/min"][()]),
         "/state/min: storage layout must be contiguous or compact")

    def external_storage(f, path):
        raw = path + ".raw"
        f["state/min"][()].astype("<f8").tofile(raw)
        del f["state"]["min"]
        f["state"].create_dataset("min", shape=(4,), dtype="<f8", external=[(raw, 0, 32)])
    case("external_storage", external_storage, "/state/min: external storage is not allowed")

    def virtual(f, path):
        layout = h5py.VirtualLayout(shape=(4,), dtype="f8")
        layout[:] = h5py.VirtualSource(base, "state/min", shape=(4,))
        del f["state"]["min"]
        f["state"].create_virtual_dataset("min", layout)
    case("virtual_dataset", virtual, "/state/min: storage layout must be contiguous or compact")
    case("dataset_where_group", lambda f, _: (f.__delitem__("basis"), f.create_dataset("basis", data=[1])),
         "/basis: is not a group")
    case("group_where_dataset", lambda f, _: (f["state"].__delitem__("min"), f["state"].create_group("min")),
         "/state/min: is not a dataset")

    # --- bytes
    def raw_case(name, data, expect, structured=True, may_pass=False):
        path = os.path.join(args.out, name + ".h5")
        with open(path, "wb") as out:
            out.write(data)
        manifest.append({"file": path, "expect": expect, "structured": structured,
                         "may_pass": may_pass})

    blob = open(base, "rb").read()
    raw_case("empty", b"", "the file is empty")
    raw_case("text", b"rho,gamma,phi,phaseType\n1,2,3,0\n", "no HDF5 signature")
    raw_case("zeros", bytes(4096), "no HDF5 signature")
    raw_case("signature_only", blob[:8], "not a model file|cannot open as HDF5|corrupt or truncated")
    for frac in [0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.999]:
        raw_case(f"truncated_{int(frac * 1000):03d}", blob[:int(len(blob) * frac)], ".+", structured=False)
    rng = random.Random(1234)
    header = 2048  # superblock and early object headers
    for i in range(12):
        data = bytearray(blob)
        pos = rng.randrange(8, header) if i < 8 else rng.randrange(header, len(blob))
        data[pos] ^= 1 << rng.randrange(8)
        raw_case(f"bitflip_{i:02d}", bytes(data), ".+", structured=False, may_pass=True)

    # --- the classes of the HDF Group's public CVE corpus (github HDFGroup/cve_hdf5), made here:
    # corrupt v1 B-tree nodes (TREE: node type, level, entries used, sibling addresses), bad
    # local heap offsets (HEAP: data segment size, free-list offset, data address), corrupt
    # symbol-table nodes (SNOD), bad superblock addresses, and object headers cut short. Each
    # must end in a refusal by the isolated check, never a signal of this process.
    def at_signatures(sig):
        out, i = [], blob.find(sig)
        while i >= 0:
            out.append(i)
            i = blob.find(sig, i + 1)
        return out

    def patched(pos, value):
        data = bytearray(blob)
        data[pos:pos + len(value)] = value
        return bytes(data)

    ones, zeros = b"\xff" * 8, b"\x00" * 8
    huge = (2**62).to_bytes(8, "little")
    for n, pos in enumerate(at_signatures(b"TREE")[:4]):
        raw_case(f"btree_{n}_type", patched(pos + 4, b"\x07"), ".+", structured=False, may_pass=True)
        raw_case(f"btree_{n}_level", patched(pos + 5, b"\xff"), ".+", structured=False, may_pass=True)
        raw_case(f"btree_{n}_entries", patched(pos + 6, b"\xff\xff"), ".+", structured=False, may_pass=True)
        raw_case(f"btree_{n}_left_sibling", patched(pos + 8, huge), ".+", structured=False, may_pass=True)
        raw_case(f"btree_{n}_right_sibling", patched(pos + 16, ones), ".+", structured=False, may_pass=True)
        raw_case(f"btree_{n}_child", patched(pos + 32, huge), ".+", structured=False, may_pass=True)
    for n, pos in enumerate(at_signatures(b"HEAP")[:4]):
        raw_case(f"heap_{n}_size", patched(pos + 8, huge), ".+", structured=False, may_pass=True)
        raw_case(f"heap_{n}_free_list", patched(pos + 16, ones), ".+", structured=False, may_pass=True)
        raw_case(f"heap_{n}_address", patched(pos + 24, huge), ".+", structured=False, may_pass=True)
        raw_case(f"heap_{n}_zero", patched(pos + 8, zeros + zeros + zeros), ".+", structured=False, may_pass=True)
    for n, pos in enumerate(at_signatures(b"SNOD")[:3]):
        raw_case(f"symbol_node_{n}_count", patched(pos + 6, b"\xff\xff"), ".+", structured=False, may_pass=True)
        raw_case(f"symbol_node_{n}_name", patched(pos + 8, huge), ".+", structured=False, may_pass=True)
        raw_case(f"symbol_node_{n}_header", patched(pos + 16, huge), ".+", structured=False, may_pass=True)
    for n, pos in enumerate([24, 32, 40, 48, 64, 72]):  # superblock v0: addresses and root entry
        raw_case(f"superblock_address_{n}", patched(pos, huge), ".+", structured=False, may_pass=True)
    for n, pos in enumerate((at_signatures(b"TREE")[:2] + at_signatures(b"HEAP")[:2] + at_signatures(b"SNOD")[:2])):
        raw_case(f"cut_in_structure_{n}", blob[:pos + 12], ".+", structured=False)

    with open(os.path.join(args.out, "manifest.json"), "w") as out:
        json.dump(manifest, out, indent=1)
    print(f"hostile corpus: {len(manifest)} files in {args.out}")


if __name__ == "__main__":
    main()
