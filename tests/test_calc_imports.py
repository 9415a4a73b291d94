"""The calculator path must stay light: no jax, textual or pymunk in sys.modules."""

import json
import subprocess
import sys

HEAVY = ("jax", "textual", "pymunk", "numpy", "gymnasium", "optax")

PROBE = """
import json, sys
from tutor.cli.main import app
from typer.testing import CliRunner
result = CliRunner().invoke(app, ["calc", "clip", "--r", "1.5", "--adv", "2", "--plot"])
assert result.exit_code == 0, result.output
print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))
"""


def test_calc_path_imports_no_heavy_library():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert not loaded & set(HEAVY), loaded & set(HEAVY)


def test_importing_calculators_alone_is_light():
    code = "import calculators, sys, json; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = {m.split(".")[0] for m in json.loads(out.stdout)}
    assert not loaded & set(HEAVY)
