# Sourced by the comparison benches: the bench venv (target/bench-venv, pins in
# bench/requirements.txt), made on first use, and a single-threaded BLAS for fair timings.
venv=target/bench-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q -r bench/requirements.txt
fi
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
