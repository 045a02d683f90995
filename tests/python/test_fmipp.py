"""FMI++ (fmipp) caches FMUs by modelIdentifier: a second controller FMU of the same identifier
in one process silently ran the first one's scenario. Packages of different scenarios have
different GUIDs, and `esaa fmu --controller --identifier` gives each its own identifier, which
FMI++ then loads apart: each runs its own scenario, as it does alone."""

import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
STEPS = 200


def package(esaa, out, scenario, *extra):
    subprocess.run([esaa, "fmu", "--controller", "--scenario", scenario, "--out", out, *extra],
                   check=True, capture_output=True)
    return str(out)


def guid(path):
    md = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    return re.search(r'guid="([^"]+)"', md).group(1)


def fmipp_run(*paths):
    """u[1] of each FMU stepped together in one fresh FMI++ process."""
    out = subprocess.run([sys.executable, HERE / "fmipp_controllers.py", str(STEPS), *paths],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def packages(esaa, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmipp")
    return {
        "case4": package(esaa, d / "case4.fmu", "paper-case4"),
        "case5": package(esaa, d / "case5.fmu", "paper-case5"),
        "case5-own": package(esaa, d / "case5-own.fmu", "paper-case5",
                             "--identifier", "esaa_control_case5"),
    }


def test_packages_of_different_scenarios_have_different_guids(packages):
    assert guid(packages["case4"]) != guid(packages["case5"])


def test_two_controller_fmus_with_their_own_identifiers_run_apart_in_one_fmipp_process(packages):
    alone4, = fmipp_run(packages["case4"])
    alone5, = fmipp_run(packages["case5-own"])
    assert alone4 != alone5  # R = 0.01 against R = 1: other commands
    together = fmipp_run(packages["case4"], packages["case5-own"])
    assert together == [alone4, alone5]
    # The identifier is the only difference: alone, the renamed package is case 5's.
    assert fmipp_run(packages["case5"]) == [alone5]


def test_two_controller_fmus_of_one_identifier_share_fmippss_cache(packages):
    """What the identifier is for: under one identifier FMI++ runs the first package twice.
    This documents FMI++'s cache (docs/controller-fmu.md); when FMI++ stops caching by
    identifier this test says so."""
    alone4, = fmipp_run(packages["case4"])
    together = fmipp_run(packages["case4"], packages["case5"])
    assert together == [alone4, alone4]
