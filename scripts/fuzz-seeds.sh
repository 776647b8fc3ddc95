#!/usr/bin/env bash
# Writes the seed inputs of the fuzz targets (fuzz/corpus/<target>/seed-*)
# from our own outputs: a tiny store (gist generate --preset ci-small), five
# frames of it rendered (gist render), its map bundle (gist map), routes'
# instructions (gist route), the shipped presets and query set, and the fuzz
# targets' own template capture and bundle (`--write-templates`, with a
# small posemap.bin). Large files are cut down to a few frames, rows or list
# entries, so the corpora stay a few hundred KB. Inputs the fuzzer found
# (other names) are kept.
#
#   scripts/fuzz-seeds.sh [BUILD_DIR]   # default build/rel; needs its
#                                       # bin/gist and fuzz/gist_fuzz_replay
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/rel}
gist=$build/bin/gist
replay=$build/fuzz/gist_fuzz_replay
for f in "$gist" "$replay"; do
  if [ ! -x "$f" ]; then
    echo "fuzz-seeds: $f is missing: cmake --build $build --target gist gist_fuzz_replay" >&2
    exit 1
  fi
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== our own outputs (in $work)"
"$gist" -q generate --preset ci-small --seed 9 --out "$work/store"
"$gist" -q render "$work/store" --every 30 --frames 5 --out "$work/cap"
"$gist" -q map "$work/cap" --out "$work/map"
"$replay" --write-templates "$work/template"
# Route instructions as gist route writes them, on the template bundle
# (whose products are sharp, so they are searched), by both writers.
for to in "Swad Basmati Rice" "Laxmi Chana Dal"; do
  for method in gist naive; do
    "$gist" -q route "$work/template/map" --to "$to" --method $method --json |
      python3 -c 'import json, sys; print(json.load(sys.stdin)["instruction"])' \
        >>"$work/instructions.txt"
  done
done

echo "== seeds"
python3 - "$work" fuzz/corpus <<'PY'
import glob, json, os, sys

work, corpus = sys.argv[1], sys.argv[2]


def read(path):
    with open(path, "rb") as f:
        return f.read()


def shrink(value, keep=2):
    # Every list cut to its first `keep` entries, recursively: still valid
    # JSON of the same shape, a fraction of the size.
    if isinstance(value, list):
        return [shrink(v, keep) for v in value[:keep]]
    if isinstance(value, dict):
        return {k: shrink(v, keep) for k, v in value.items()}
    return value


def json_bytes(value):
    return json.dumps(value, indent=1).encode()


def lines(data, n):
    return b"\n".join(data.split(b"\n")[:n]) + b"\n"


seeds = {}


def add(target, name, data, limit=32768):
    if len(data) <= limit:
        seeds.setdefault(target, {})["seed-" + name] = data


cap, tmpl, tmap = work + "/cap", work + "/template/capture", work + "/template/map"
# Capture tables: ours (a few rows) and the template's.
for t in ("odometry_csv",):
    add(t, "render-odometry", lines(read(cap + "/odometry.csv"), 4))
    add(t, "template-odometry", read(tmpl + "/odometry.csv"))
add("camera_matrix_csv", "render", read(cap + "/camera_matrix.csv"))
add("camera_matrix_csv", "template", read(tmpl + "/camera_matrix.csv"))
# The capture folder: selector byte, then a file of the template.
files = ["odometry.csv", "camera_matrix.csv", "imu.csv", "rgb/000000.jpg",
         "depth/000000.png", "confidence/000000.png", "rgb/000001.jpg",
         "depth/000001.png", "confidence/000001.png"]
for i, f in enumerate(files):
    if os.path.exists(tmpl + "/" + f):
        add("capture_folder", "template-%d" % i, bytes([i]) + read(tmpl + "/" + f))
add("capture_folder", "template-remove-imu", bytes([0x80 | 2]))
if os.path.exists(cap + "/imu.csv"):
    add("capture_folder", "render-imu", bytes([2]) + lines(read(cap + "/imu.csv"), 20))
# Scene and spec JSON.
scene = json.loads(read(work + "/store/scene.json"))
add("scene_json", "ci-small-shrunk", json_bytes(shrink(scene, 2)))
add("scene_json", "ci-small-shrunk4", json_bytes(shrink(scene, 4)))
for p in sorted(glob.glob("scenes/data/presets/*.json")):
    name = os.path.basename(p)[:-5]
    add("store_spec_json", name, read(p))
add("store_spec_json", "ci-small-set",
    read("scenes/data/presets/ci-small.json") + b"\0seed=3\nstore.width_m=20")
# The map bundle: selector byte, then a file of the template bundle; and our
# map.json cut down.
for i, f in enumerate(["map.json", "occupancy.yaml", "occupancy.pgm", "zones_index.png"]):
    add("map_bundle", "template-%d" % i, bytes([i]) + read(tmap + "/" + f))
add("map_bundle", "map-shrunk", bytes([0]) + json_bytes(shrink(json.loads(read(work + "/map/map.json")), 2)))
add("map_bundle", "map-yaml", bytes([1]) + read(work + "/map/occupancy.yaml"))
add("posemap", "template", read(tmap + "/posemap.bin"))
if os.path.exists(work + "/map/posemap.bin"):
    add("posemap", "map", read(work + "/map/posemap.bin"), limit=16384)
# Search queries: the shipped query set's, with the default options byte.
queries = json.loads(read("scenes/data/queries/grocery.json"))
texts = []
def collect(v):
    if isinstance(v, dict):
        if isinstance(v.get("text"), str):
            texts.append(v["text"])
        for x in v.values():
            collect(x)
    elif isinstance(v, list):
        for x in v:
            collect(x)
collect(queries)
for i, q in enumerate(texts[:40]):
    add("search_query", "grocery-%02d" % i, b"\0" + q.encode())
# Instructions: gist route's (above), and phrasings the judge's lexicons know.
with open(work + "/instructions.txt") as f:
    instructions = [l.strip() for l in f if l.strip()]
instructions += [
    "Walk straight for about 10 meters, then turn left at the second aisle. "
    "The rice is on your right, past the red sign.",
    "Head north 5 m. Turn right after the cooler; it is on the bottom shelf ahead.",
    "Go forward three steps, turn around, and look for the Swad Basmati Rice on your left.",
]
for i, t in enumerate(instructions[:12]):
    add("instruction", "route-%02d" % i, t.encode())
# Web requests (fuzz/web_app_fuzz.cc's text form).
requests = [
    "GET\n/\n\n", "GET\n/app.js\n\n", "GET\n/map.png\n\n", "GET\n/api/map\n\n",
    "GET\n/api/search\nq=chana dal\n\n", "GET\n/api/search\nq=basmati rice\nfrom=1,1\n\n",
    "GET\n/api/route\nto=Swad Basmati Rice\n\n", "GET\n/api/route\nto=Laxmi Chana Dal\nfrom=0.5,0.5\n\n",
    "POST\n/api/localize\n\napplication/json\n{\"frame\": 0}",
    "POST\n/api/localize\n\napplication/json\n{\"image_base64\": \"iVBORw0KGgo=\"}",
]
for i, r in enumerate(requests):
    add("web_app", "request-%02d" % i, r.encode())
add("web_app", "request-png", b"POST\n/api/localize\n\nimage/png\n" + read(tmap + "/zones_index.png"))

for target, files in sorted(seeds.items()):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    for old in glob.glob(os.path.join(d, "seed-*")):
        os.remove(old)
    for name, data in files.items():
        with open(os.path.join(d, name), "wb") as f:
            f.write(data)
    print("   %-18s %3d seeds, %6d bytes" % (target, len(files), sum(map(len, files.values()))))
PY
