# Sourced by the comparison benches: the bench venv (target/bench-venv, pins in
# bench/requirements.txt), made on first use and again when the pins change, and a
# single-threaded BLAS for fair timings.
venv=target/bench-venv
if [ ! -x "$venv/bin/python" ] || ! cmp -s bench/requirements.txt "$venv/.requirements"; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q -r bench/requirements.txt
  cp bench/requirements.txt "$venv/.requirements"
fi
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
