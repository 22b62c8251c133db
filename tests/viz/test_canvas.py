"""Figures leave the user's matplotlib alone: no backend chosen, no pyplot, one PNG writer."""

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pendolo.viz.canvas import figure, figure_png, subplots

SRC = Path(__file__).resolve().parents[2] / "src" / "pendolo"

# Draws every kind of figure pendolo makes (a run, a filmstrip, Nyquist curves, a result
# drawn into a given figure) and one PNG of each, then reports the backend and the figures
# pyplot holds (python-control imports pyplot, so pyplot itself may be loaded). The run is
# built by hand: what is tested is the drawing.
SCRIPT = """
import json, sys
import matplotlib
if sys.argv[1] != "unset":
    matplotlib.use(sys.argv[1])
before = matplotlib.get_backend()
import numpy as np
from pendolo.viz import animation, nyquist, plots
from pendolo.design.nyquist import nyquist_analysis
from pendolo.design.zpk import LoopFunction
from pendolo.sim.trajectory import Trajectory

t = np.arange(400) * 0.005
theta = np.pi + 0.05 * np.cos(4.0 * t)
x = 0.05 * np.sin(2.0 * t)
traj = Trajectory(t=t, x=x, x_dot=np.gradient(x, t), theta=theta,
                  theta_dot=np.gradient(theta, t), duty=0.5 * np.sin(3.0 * t),
                  x_ticks=np.zeros(t.size, dtype=np.int64),
                  phi_ticks=np.zeros(t.size, dtype=np.int64), mode=["RUN"] * t.size,
                  meta={"scenario": "tilt:3", "gains": "theory", "T_s": 0.005})
L = LoopFunction(np.array([-1.0 + 0j]), np.array([1.0 + 0j, -2.0, -3.0]), 20.0)

class Drawn:
    def plot(self, fig):
        return fig, fig.subplots(1, 1).plot([0, 1], [1, 0])

figures = [plots.plot_trajectory(traj)[0], animation.filmstrip(traj, n=3)[0],
           nyquist.plot_loops([nyquist_analysis(L)])[0], plots.new_figure(2)[0]]
pngs = [plots.figure_png(f, dpi=40) for f in figures] + [plots.render_png(Drawn(), dpi=40)]
print(json.dumps({"before": before, "after": matplotlib.get_backend(),
                  "pyplot_figures": sys.modules["matplotlib.pyplot"].get_fignums()
                  if "matplotlib.pyplot" in sys.modules else [],
                  "png": [p[:8] == b"\\x89PNG\\r\\n\\x1a\\n" for p in pngs]}))
"""


def _draw_everything(backend: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    proc = subprocess.run([sys.executable, "-W", "error", "-c", SCRIPT, backend],
                          capture_output=True, text=True, env=env, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("backend", ["svg", "pdf"])
def test_a_backend_the_user_chose_is_kept(backend):
    out = _draw_everything(backend)
    assert out["before"] == out["after"] == backend
    assert out["pyplot_figures"] == []
    assert out["png"] == [True] * 5


def test_with_no_backend_chosen_none_is_forced():
    out = _draw_everything("unset")
    assert out["after"] == out["before"]
    assert out["pyplot_figures"] == []


def _calls(path: Path) -> list[str]:
    """``matplotlib.use``, ``pyplot`` imports and ``savefig`` / ``print_png`` calls in a file."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names]
            module = node.module or "" if isinstance(node, ast.ImportFrom) else ""
            if "matplotlib.pyplot" in names or module == "matplotlib.pyplot" \
                    or (module == "matplotlib" and "pyplot" in names):
                found.append("import pyplot")
        elif isinstance(node, ast.Attribute) and node.attr in ("use", "savefig", "print_png"):
            base = node.value
            if node.attr != "use" or (isinstance(base, ast.Name) and base.id == "matplotlib"):
                found.append(node.attr)
    return found


def test_the_library_never_touches_pyplot_or_the_backend_and_has_one_png_writer():
    calls = {str(p.relative_to(SRC)): _calls(p) for p in SRC.rglob("*.py")}
    # one window on a screen: the live plot of `pendolo rig monitor --plot`, a command's,
    # which needs pyplot's interactive event loop (and never sets the backend)
    assert {p: c for p, c in calls.items() if "import pyplot" in c or "use" in c} == {
        "cli/rig.py": ["import pyplot"]}
    assert {p: c for p, c in calls.items() if "savefig" in c or "print_png" in c} == \
        {"viz/canvas.py": ["savefig"]}


def test_figures_are_on_an_agg_canvas_and_outside_pyplot():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig, axes = subplots(2, 1, width=4.0, height=3.0, sharex=True)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert len(axes) == 2 and axes[0].get_shared_x_axes().joined(axes[0], axes[1])
    assert fig.get_size_inches() == pytest.approx((4.0, 3.0))
    assert figure(2.0, 1.0, layout=None).get_layout_engine() is None


def test_the_png_has_the_size_asked_and_no_version_stamp():
    fig = figure(3.0, 2.0)
    fig.subplots().plot(np.arange(5), np.arange(5) ** 2)
    png = figure_png(fig, dpi=50)
    from io import BytesIO

    from PIL import Image

    with Image.open(BytesIO(png)) as img:
        assert img.size == (150, 100)            # 3 x 2 inches at 50 dots per inch
        assert "Software" not in img.info
    assert figure_png(fig, dpi=50) == png        # same figure, same bytes
