#!/usr/bin/env bash
# Hashes of what cg_solve writes for the default job, a stochastic job, the rimless wheel, the
# default job under `mpirun -n 2` and the refined stochastic config: run it with the binary built
# before a change and with the one after, then `diff BEFORE/hashes.txt AFTER/hashes.txt` says
# whether behaviour changed (docs/architecture.md, "Proving a restructuring changed nothing").
#
#   scripts/behaviour_hashes.sh CG_SOLVE OUT     (about 5 minutes on 2 cores)
#
# OUT/hashes.txt: one line per file, its path under OUT and the first 16 hex digits of its SHA-256.
# run.lock is skipped; in .ini and .json files OUT's path is replaced by "OUT", and in .json files
# keys that measure the machine (seconds, time, threads, host, version, steps_per_second, rss) are
# dropped, so two runs into different folders compare.
set -euo pipefail
[ $# -eq 2 ] || { sed -n '2,12s/^# \{0,1\}//p' "$0"; exit 2; }
cg=$(realpath "$1") out=$(realpath -m "$2")
cd "$(dirname "$0")/.."
rm -rf "$out"
mkdir -p "$out"
for job in default stochastic_slope rimless_wheel refined_stochastic_slope; do
  "$cg" "configs/$job.ini" -o "$out/$job" -j2 > "$out/$job.log" 2>&1
done
mpirun --allow-run-as-root --oversubscribe -n 2 "$cg" configs/default.ini -o "$out/mpi" -j1 > "$out/mpi.log" 2>&1
python3 - "$out" > "$out/hashes.txt" <<'PY'
import hashlib, json, pathlib, sys
out = pathlib.Path(sys.argv[1])
machine = ("seconds", "time", "threads", "host", "version", "steps_per_second", "rss")
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not any(t in k for t in machine)}
    return [strip(v) for v in o] if isinstance(o, list) else o
for f in sorted(p for p in out.rglob("*") if p.is_file() and p.parent != out and p.name != "run.lock"):
    data = f.read_bytes()
    if f.suffix in (".json", ".ini"):
        text = data.decode().replace(str(out), "OUT")
        data = (json.dumps(strip(json.loads(text)), sort_keys=True) if f.suffix == ".json" else text).encode()
    print(f.relative_to(out), hashlib.sha256(data).hexdigest()[:16])
PY
wc -l < "$out/hashes.txt" | xargs echo "files hashed:"
