#!/bin/sh
# Open-loop batch runs of the reference plant with `fmpy simulate` (no
# controller): the compliant-wrist plant (15) + wall (2) of CompliantContact.fmu
# driven by the held control force of F_c.csv, for a few wrist designs.
#
#   sh examples/fmpy_batch/run_batch.sh [OUTDIR]      (from the repository root)
#
# F_c.csv is a staircase: a time listed twice is a jump, and fmpy applies the
# value after the jump over the whole step that starts there, so with the
# jumps on the output grid F_c is held exactly as fmu_switch holds it.
# Always pass --output-interval: it is the communication step of a
# co-simulation FMU, and without it fmpy picks a coarse one on its own
# (here 1e-4 s would smear the 0.7 ms contact transients).
set -eu
HERE=$(dirname "$0")
ROOT="$HERE/../.."
OUT=${1:-out/fmpy_batch}
# fmpy of the project's venv (made by `make demo` / `make test`), else the one on PATH
if [ -z "${FMPY:-}" ]; then
  if [ -x "$ROOT/.venv/bin/fmpy" ]; then FMPY="$ROOT/.venv/bin/fmpy"
  elif command -v fmpy >/dev/null 2>&1; then FMPY=fmpy
  else echo "run_batch.sh: fmpy not found: run 'make test' (creates .venv) or set FMPY" >&2; exit 2
  fi
fi
mkdir -p "$OUT"
for b_t in 20 171 500; do
  for k_t in 2e4 5e4; do
    "$FMPY" simulate "$ROOT/fmus/CompliantContact.fmu" \
      --start-values b_t "$b_t" k_t "$k_t" x0 -0.0005 x_t0 -0.0005 \
      --input-file "$HERE/F_c.csv" \
      --stop-time 0.05 --output-interval 1e-5 \
      --output-variables x v F_e x_t v_t F_t \
      --output-file "$OUT/wrist_bt${b_t}_kt${k_t}.csv"
    echo "wrote $OUT/wrist_bt${b_t}_kt${k_t}.csv"
  done
done
# the rigid plant (1)-(2): same input, arm 0.5 mm from the wall
"$FMPY" simulate "$ROOT/fmus/RigidContact.fmu" \
  --start-values x0 -0.0005 b_e 10 \
  --input-file "$HERE/F_c.csv" \
  --stop-time 0.05 --output-interval 1e-5 \
  --output-variables x v F_e \
  --output-file "$OUT/rigid.csv"
echo "wrote $OUT/rigid.csv"
