"""Cost per step of the plant FMU when fmpy drives it: setReal of the 10 forces, doStep (1 ms),
getReal of y, as a Python master does each step. Median of 5 runs of 5000 steps.
Usage: bench/fmu_fmpy.sh (packages the FMU, uses the test venv)."""

import statistics
import sys
import time

import fmpy
from fmpy.fmi2 import FMU2Slave

fmu = sys.argv[1]
md = fmpy.read_model_description(fmu)
unzipped = fmpy.extract(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
u_refs = [vr[f"u[{i}]"] for i in range(1, 11)]
slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="esaa_plant", instanceName="bench")
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
h, k, steps = 1e-3, 0, 5000
u = [0.3] * 10
runs = []
for _ in range(5):
    t0 = time.perf_counter()
    for _ in range(steps):
        slave.setReal(u_refs, u)
        slave.doStep(k * h, h)
        slave.getReal([vr["y"]])
        k += 1
    runs.append((time.perf_counter() - t0) / steps)
slave.terminate()
slave.freeInstance()
print(f"fmpy exchange (setReal 10, doStep, getReal y), n = 10: median {statistics.median(runs) * 1e6:.2f} us per step "
      f"(runs: {', '.join(f'{r * 1e6:.2f}' for r in runs)})")
