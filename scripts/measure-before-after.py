#!/usr/bin/env python3
"""Alternating rounds of two Penumbra builds (a before and an after), the floor and Bevy (when
its anchor is built) on the reference scene, as ../shared/bench/side-by-side.sh measures one.
Usage, from the project root, after that script has built the anchors once:
  BEFORE=path/to/old/penumbra python3 scripts/measure-before-after.py [ROUNDS] [--no-bevy] [--many]
AFTER defaults to target/release/penumbra. Prints each round and the medians of the per-round
ratios with their range. Run it on an otherwise idle machine."""
import os, re, statistics, subprocess, sys
rounds = int(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].isdigit() else 3
before = os.environ["BEFORE"]
after = os.environ.get("AFTER", "target/release/penumbra")
scene = "examples/scenes/reference.scene.toml"
many = "examples/scenes/reference_many.scene.toml"
cache = os.path.expanduser("~/.cache/penumbra-anchors")
floor = f"{cache}/floor-target/release/floor"
bevy = f"{cache}/bevy-target/release/bevy_anchor"
have_bevy = os.path.exists(bevy) and "--no-bevy" not in sys.argv
def run(cmd, cwd=None):
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd).stdout
def pen(binary, *extra, s=scene, frames=40):
    out = subprocess.run(["/usr/bin/time", "-f", "RSS %M", binary, "bench", s, "--frames", str(frames), *extra], capture_output=True, text=True)
    text = out.stdout + out.stderr
    m = re.search(r"median: ([0-9.]+)", text); r = re.findall(r"RSS ([0-9]+)", text)
    return float(m.group(1)), int(r[-1]) / 1024
def floor_run():
    out = subprocess.run([floor, f"{cache}/floor-png"], capture_output=True, text=True, cwd=cache, env={**os.environ, "FLOOR_QUICK": "1", "FLOOR_ROUNDS": "0"}).stdout
    tail = out[out.index("interleaved"):] if "interleaved" in out else out
    lit = sh = None
    for line in tail.splitlines():
        if line.startswith("1 floor-lit front-to-back"): lit = float(line.split()[-4])
        if line.startswith("3 floor-shadowed"): sh = float(line.split()[-4])
    return lit, sh
def bevy_run(case):
    out = subprocess.run(["/usr/bin/time", "-f", "RSS %M", bevy, case, "--warmup", "10", "--frames", "40"], capture_output=True, text=True)
    m = re.search(r" median=([0-9.]+)", out.stdout); r = re.findall(r"RSS ([0-9]+)", out.stderr)
    return float(m.group(1)), int(r[-1]) / 1024
rows = []
for i in range(rounds):
    row = {}
    row["before_on"], row["before_rss"] = pen(before)
    row["before_off"], _ = pen(before, "--shadows", "off")
    row["after_on"], row["after_rss"] = pen(after)
    row["after_on_noreuse"], _ = pen(after, "--no-shadow-reuse")
    row["after_off"], _ = pen(after, "--shadows", "off")
    row["floor_off"], row["floor_on"] = floor_run()
    if have_bevy:
        row["bevy_on"], row["bevy_rss"] = bevy_run("shadows")
        row["bevy_off"], _ = bevy_run("noshadows")
        if "--many" in sys.argv:
            row["after_many"], _ = pen(after, s=many, frames=20)
            row["after_many_noreuse"], _ = pen(after, "--no-shadow-reuse", s=many, frames=20)
            row["bevy_many"], _ = bevy_run("many")
    rows.append(row); print(i + 1, row, flush=True)
def med(k): 
    v = [r[k] for r in rows if k in r and r[k] is not None]; return statistics.median(v) if v else None
def ratio(a, b):
    v = [r[a] / r[b] for r in rows if r.get(a) and r.get(b)]
    return f"{statistics.median(v):.3f}x (range {min(v):.3f}-{max(v):.3f})" if v else "n/a"
print(f"{len(rows)} rounds, medians:")
for k in rows[0]: print(f"  {k}: {med(k):.1f}")
for a, b in [("before_on","floor_on"),("after_on","floor_on"),("after_on_noreuse","floor_on"),("before_off","floor_off"),("after_off","floor_off"),
             ("before_on","bevy_on"),("after_on","bevy_on"),("after_on_noreuse","bevy_on"),("after_off","bevy_off"),("after_rss","bevy_rss"),("before_rss","bevy_rss"),
             ("after_many","bevy_many"),("after_many_noreuse","bevy_many")]:
    print(f"  {a}/{b}: {ratio(a, b)}")
