"""Steps controller FMUs side by side in one FMI++ process (FMI++ caches FMUs by their
modelIdentifier), each fed the same measurement y = 0.1 cm, and prints every FMU's u[1] after
each step as JSON. Usage: fmipp_controllers.py STEPS FMU..."""

import json
import re
import sys
import tempfile
import zipfile

import fmipp


def load(path, name):
    identifier = re.search(r'modelIdentifier="([^"]+)"',
                           zipfile.ZipFile(path).read("modelDescription.xml").decode()).group(1)
    uri = fmipp.extractFMU(path, tempfile.mkdtemp())
    fmu = fmipp.FMUCoSimulationV2(uri, identifier, False, 1e-9)
    assert fmu.instantiate(name, 0.0, False, False) == fmipp.statusOK, f"{path}: instantiate"
    assert fmu.initialize(0.0, True, 30.0) == fmipp.statusOK, f"{path}: initialize"
    return fmu


def main():
    steps, paths = int(sys.argv[1]), sys.argv[2:]
    fmus = [load(p, f"controller{i}") for i, p in enumerate(paths)]
    u = [[] for _ in fmus]
    for k in range(steps):
        for fmu, trace in zip(fmus, u):
            fmu.setRealValue("y", 0.1)
            assert fmu.doStep(k * 1e-3, 1e-3, True) == fmipp.statusOK, f"step {k}"
            trace.append(fmu.getRealValue("u[1]"))
    print(json.dumps(u))


if __name__ == "__main__":
    main()
