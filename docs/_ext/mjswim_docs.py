"""The pages of the mjswim documentation that are generated from the code when the site builds.

Into ``docs/_generated/`` (not committed; remade every build):

* ``swimmer_keys.md``: the swimmer file's keys, one table per object, from the one table the
  reader itself uses (:data:`mjswim.swimmer_keys.FILE_KEYS`);
* ``swimmer_files.md`` and ``swimmers/NAME.png``: each shipped swimmer file
  (:func:`mjswim.swimmers.example_names`) drawn as it is seen by ``mjswim render`` (along the
  normal of the best-fit plane of its spheres, :func:`mjswim.outputs.video.camera.view_direction`),
  with its description and its counts;
* ``gallery.md`` and ``studies/``: the compare/ studies of :data:`STUDIES`, each run when the
  site builds (``--quick`` where it has one, two at a time on their own processes while the rest
  of the site is read) with its figures, its numbers and its wall time, and the figures of the
  committed full run in ``compare/report/`` (written by ``compare/make_report.py``).

It also checks that every command of the parser (:func:`mjswim.cli.build_parser`) has its
page ``cli/NAME.md``: a command without one is a warning, so an error under ``-W``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from sphinx.util import logging

LOG = logging.getLogger(__name__)
DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"

#: The studies run when the site builds: (script, its arguments, what its figures are).  Each
#: writes into its own folder; its PNGs are shown, its CSVs are linked and summarised, a
#: markdown table it writes is included.
STUDIES = (
    ("fig_loops.py", ["--quick"]),
    ("fig_frequency.py", ["--quick"]),
    ("tables_budget.py", ["--quick"]),
    ("fig_passive_arm.py", ["--quick"]),
    ("stability.py", ["--eps-max", "2.0", "--step", "0.1"]),
)
#: The studies too slow for the build's budget (three minutes on two cores, the whole site):
#: their figures are those of the committed full run in compare/report/ (the same plotting
#: code, run by compare/make_report.py).  fig_relaxation.py and fig_time_series.py integrate
#: from rest in MuJoCo and in the ODE: 40 to 120 s each with --quick on a busy two-core machine.
FROM_REPORT = ("fig_relaxation.py", "fig_time_series.py")
#: How many studies run at once (the build's own process reads the pages beside them).
PARALLEL = int(os.environ.get("MJSWIM_DOCS_JOBS", "2"))
#: Which option names a study's output folder.
OUT_OPTION = {"stability.py": "--out-dir"}


# -- the swimmer file's keys -----------------------------------------------------------------------

SECTION_TITLES = {
    "file": "The file (top level)",
    "sphere": "A sphere (an entry of `spheres`)",
    "prescribed": 'A prescribed arm (an entry of `arms` with `"kind": "prescribed"`)',
    "spring": 'A spring arm (`"kind": "spring"`)',
    "muscle": 'A muscle arm (`"kind": "muscle"`)',
    "bend": "A bend (an entry of `bends`)",
}


def _cell(text: str) -> str:
    """Text for a Markdown table cell: no Markdown read into it."""
    return re.sub(r"([\\`*_|<>\[\]~])", r"\\\1", str(text))


def swimmer_keys_page() -> str:
    from mjswim.swimmer_keys import FILE_KEYS

    missing = set(FILE_KEYS) ^ set(SECTION_TITLES)
    if missing:
        LOG.warning("swimmer file sections without a title in the docs: %s", sorted(missing))
    out = []
    for section, keys in FILE_KEYS.items():
        out += [f"### {SECTION_TITLES.get(section, section)}", "",
                "| key | type | unit | default | rule |", "|---|---|---|---|---|"]
        for k in keys:
            default = "required" if k.required else f"`{json.dumps(k.default)}`"
            out.append(f"| `{k.name}` | {_cell(k.type)} | {_cell(k.unit)} | {default} | "
                       f"{_cell(k.rule)} |")
        out.append("")
    return "\n".join(out)


# -- the shipped swimmer files, drawn ----------------------------------------------------------------

ARM_STYLE = {"prescribed": ("tab:green", "-"), "spring": ("tab:blue", "--"),
             "muscle": ("tab:red", "-")}


def draw_swimmer(spec, png: Path) -> None:
    """The spheres (to scale) and arms of ``spec`` at t* = 0, seen as ``mjswim render`` sees it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from mjswim.outputs.video.camera import view_direction

    x = spec.positions
    forward, right, _ = view_direction(x)
    up = np.cross(right, forward)
    c = x.mean(axis=0)
    uv = np.stack([(x - c) @ right, (x - c) @ up], axis=1)
    fig, ax = plt.subplots(figsize=(4.2, 2.6), dpi=100)
    for arm in spec.arms:
        i, j = arm.spheres
        color, style = ARM_STYLE[arm.kind]
        ax.plot(*uv[[i, j]].T, style, color=color, lw=2.5 if arm.kind == "muscle" else 1.6,
                zorder=1)
    for bend in spec.bends:
        ax.plot(*uv[bend.spheres[1]], marker="o", ms=14, mfc="none", mec="tab:purple", zorder=3)
    for k, (p, a) in enumerate(zip(uv, spec.radii)):
        ax.add_patch(Circle(p, a, fc="0.75", ec="0.2", zorder=2))
        ax.annotate(str(k), p, ha="center", va="center", fontsize=7, zorder=4)
    ax.set_aspect("equal")
    pad = 2 * float(spec.radii.max())
    ax.set_xlim(uv[:, 0].min() - pad, uv[:, 0].max() + pad)
    ax.set_ylim(uv[:, 1].min() - pad, uv[:, 1].max() + pad)
    ax.set_xlabel("along the principal axis (l)", fontsize=8)
    ax.tick_params(labelsize=7)
    kinds = sorted({arm.kind for arm in spec.arms})
    handles = [Line2D([], [], color=ARM_STYLE[k][0], ls=ARM_STYLE[k][1], label=k) for k in kinds]
    if spec.bends:
        handles.append(Line2D([], [], marker="o", mfc="none", mec="tab:purple", ls="", label="bend"))
    ax.legend(handles=handles, fontsize=7, loc="best", frameon=False)
    ax.set_title(f"{spec.name} ({spec.mobility})", fontsize=9)
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)


def swimmer_files_page(folder: Path) -> str:
    from mjswim.swimmers import example_names, example_path, load_swimmer

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in example_names():
        spec = load_swimmer(name)
        draw_swimmer(spec, folder / f"{name}.png")
        kinds = {k: sum(arm.kind == k for arm in spec.arms) for k in ARM_STYLE}
        arms = ", ".join(f"{n} {k}" for k, n in kinds.items() if n)
        rel = "/" + os.path.relpath(Path(str(example_path(name))), DOCS)
        out += [f"### `{name}`", "", _cell(spec.description), "",
                f"{len(spec.spheres)} spheres, arms: {arms}"
                + (f", {len(spec.bends)} bends" if spec.bends else "")
                + f"; mobility `{spec.mobility}`; run it with `--swimmer {name}`.", "",
                f"```{{image}} /_generated/swimmers/{name}.png", f":alt: {name}", "```", "",
                f"```{{literalinclude}} {rel}", ":language: json", "```", ""]
    return "\n".join(out)


# -- the gallery of the compare/ studies -------------------------------------------------------------

def _study_descriptions() -> dict[str, str]:
    """What each script shows, from the table of compare/README.md (one description each)."""
    out = {}
    for line in (ROOT / "compare" / "README.md").read_text().splitlines():
        m = re.match(r"\|\s*`([\w.]+\.py)`\s*\|\s*(.*?)\s*\|\s*$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


class Studies:
    """The studies of :data:`STUDIES`, started together at the start of the build and waited
    for when the gallery page is read."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.pending = list(STUDIES)
        self.running: dict[str, tuple[subprocess.Popen, float, list[str]]] = {}
        self.done: dict[str, dict] = {}
        self.t0 = time.monotonic()

    def _start(self) -> None:
        while self.pending and len(self.running) < PARALLEL:
            script, args = self.pending.pop(0)
            out = self.folder / script[:-3]
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir(parents=True)
            command = [sys.executable, f"compare/{script}", *args,
                       OUT_OPTION.get(script, "--out"), str(out.relative_to(ROOT))]
            log = open(out / "log.txt", "w")
            proc = subprocess.Popen(command, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                                    env={**os.environ, "OMP_NUM_THREADS": "1"})
            self.running[script] = (proc, time.monotonic(), command)

    def start(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        self._start()

    def wait(self) -> None:
        while self.running or self.pending:
            for script, (proc, t0, command) in list(self.running.items()):
                if proc.poll() is None:
                    continue
                del self.running[script]
                out = self.folder / script[:-3]
                shown = " ".join(["python", *command[1:-2]])
                self.done[script] = {"rc": proc.returncode, "wall_s": time.monotonic() - t0,
                                     "command": shown, "out": out}
                if proc.returncode != 0:
                    tail = (out / "log.txt").read_text()[-2000:]
                    LOG.warning("study %s failed (exit %d):\n%s", shown, proc.returncode, tail)
            self._start()
            time.sleep(0.2)

    def page(self) -> str:
        self.wait()
        describe = _study_descriptions()
        out = [f"Built on {os.cpu_count()} cores; the studies took {time.monotonic() - self.t0:.0f} s "
               f"of wall time, {PARALLEL} at a time, while the rest of the site was read.", ""]
        for script, _ in STUDIES:
            run = self.done[script]
            out += [f"## `{script}`", "", _cell(describe.get(script, "")), "",
                    f"Run by this build: `{run['command']}` ({run['wall_s']:.0f} s).", ""]
            for md in sorted(run["out"].glob("*.md")):
                out += [md.read_text().replace("\n# ", "\n### ").replace("\n## ", "\n### "), ""]
            for png in sorted(run["out"].glob("*.png")):
                rel = png.relative_to(DOCS)
                out += [f"```{{figure}} /{rel.as_posix()}", f":alt: {png.stem}", "",
                        f"`{png.name}`", "```", ""]
            for data in sorted(run["out"].glob("*.csv")):
                out += [csv_summary(data), ""]
        report = sorted((ROOT / "compare" / "report").glob("*.png"))
        for script in FROM_REPORT:
            stem = script[len("fig_"):-3]
            shown = [png for png in report if png.name.startswith(stem + "_")]
            out += [f"## `{script}`", "", _cell(describe.get(script, "")), "",
                    f"Not run by this build (too slow for its budget of three minutes on two "
                    f"cores): the figures of the committed full run in `compare/report/`, made by "
                    f"the same plotting code (`python compare/make_report.py`; "
                    f"`python compare/{script} --quick` makes the quick version).", ""]
            for png in shown:
                out += self._report_figure(png)
        stems = tuple(script[len("fig_"):-3] + "_" for script in FROM_REPORT)
        rest = [png for png in report if not png.name.startswith(stems)]
        # the crosscheck's figures are those its report links; every other one is a study's
        linked = set(re.findall(r"\(([\w.-]+\.png)\)", (ROOT / "compare" / "report" / "report.md").read_text()))
        out += ["## The full run (`compare/report/`)", "",
                "The other figures of the committed full `mjswim crosscheck` (all periods and "
                "frequencies; written by `python compare/make_report.py`, the numbers behind them "
                "in `compare/report/results.json`), the full versions of the quick figures above:",
                ""]
        for png in rest:
            if png.name in linked:
                out += self._report_figure(png)
        out += ["## The other committed studies (`compare/report/`)", "",
                "Each made by the command under it, with its numbers in the JSON file of the same "
                "name (the bead chain's cost: `python compare/make_report.py`, from "
                "`bench_beads.json`):", ""]
        for png in rest:
            if png.name not in linked:
                data = png.with_suffix(".json")
                command = (json.loads(data.read_text()).get("command") if data.is_file() else None) \
                    or "python compare/make_report.py"
                out += self._report_figure(png, f"`{command}`")
        return "\n".join(out)

    def _report_figure(self, png: Path, made_by: str = "") -> list[str]:
        """A figure of compare/report/, copied into the site (``made_by``: its command)."""
        target = self.folder / "report" / png.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, target)
        caption = f"`compare/report/{png.name}`" + (f", made by {made_by}" if made_by else "")
        return [f"```{{figure}} /{target.relative_to(DOCS).as_posix()}", f":alt: {png.stem}",
                "", caption, "```", ""]


def csv_summary(path: Path) -> str:
    """One line on a CSV the study wrote: its rows, its columns, the range of each number."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    if not rows:
        return f"`{path.name}`: empty."
    header, body = rows[0], rows[1:]
    ranges = []
    for k, name in enumerate(header[:8]):
        vals = []
        for r in body:
            try:
                v = float(r[k])
            except (ValueError, IndexError):
                continue
            if math.isfinite(v):
                vals.append(v)
        if vals:
            ranges.append(f"{_cell(name)} {min(vals):.4g} to {max(vals):.4g}")
    more = f" (and {len(header) - 8} more columns)" if len(header) > 8 else ""
    return (f"`{path.name}`: {len(body)} rows; " + "; ".join(ranges) + more + ".")


# -- the build's hooks ----------------------------------------------------------------------------

def _check_command_pages(app) -> None:
    from mjswim.cli import build_parser

    for name in build_parser().commands:
        if not (DOCS / "cli" / f"{name}.md").exists():
            LOG.warning("command %r has no page docs/cli/%s.md", name, name)


def builder_inited(app) -> None:
    GENERATED.mkdir(exist_ok=True)
    _check_command_pages(app)
    app.mjswim_studies = Studies(GENERATED / "studies")
    if app.builder.name == "html":
        app.mjswim_studies.start()
    (GENERATED / "swimmer_keys.md").write_text(swimmer_keys_page())
    (GENERATED / "swimmer_files.md").write_text(swimmer_files_page(GENERATED / "swimmers"))


def source_read(app, docname, source) -> None:
    if docname != "gallery":
        return
    if app.builder.name == "html":
        text = app.mjswim_studies.page()
    else:
        text = "The gallery's studies run in the html build."
    (GENERATED / "gallery.md").write_text(text)


def always_reread_gallery(app, env, added, changed, removed):
    """The gallery is remade every build (its studies ran), so it is read every build."""
    return ["gallery"] if "gallery" in env.found_docs else []


def build_finished(app, exception) -> None:
    studies = getattr(app, "mjswim_studies", None)
    for proc, _, _ in (studies.running.values() if studies else ()):
        proc.kill()
        proc.wait()


def setup(app):
    app.connect("builder-inited", builder_inited)
    app.connect("env-get-outdated", always_reread_gallery)
    app.connect("source-read", source_read)
    app.connect("build-finished", build_finished)
    setup_docstrings(app)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}


# -- docstrings as the package writes them ----------------------------------------------------------

_BARS = re.compile(r"(?<![\\`|])\|([^|`\s][^|`\n]*?)\|(?![_|`])")
_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def escape_bars(app, what, name, obj, options, lines) -> None:
    """The package's docstrings write absolute values as ``|x|`` (plain text, as in the paper's
    notation), which reStructuredText would read as a substitution: escape the bars outside
    literals."""
    for k, line in enumerate(lines):
        parts = _LITERAL.split(line)
        lines[k] = "".join(p if i % 2 else _BARS.sub(r"\\|\1\\|", p) for i, p in enumerate(parts))


def resolve_relative(app, env, node, contnode):
    """A Python cross-reference the docstrings write relative to their module (``:mod:`store```
    inside :mod:`mjswim.studies.sweep`, ``:class:`HydroError``` beside it), resolved by trying
    the module and its parents as prefixes; a private name (``_x``, not documented) is shown as
    code without a link.  Anything else stays unresolved (a warning)."""
    from sphinx.util.nodes import make_refnode

    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    domain = env.get_domain("py")
    module = node.get("py:module") or ""
    cls = node.get("py:class")
    prefixes = []
    if cls:
        prefixes.append(f"{module}.{cls}")
    parts = module.split(".")
    prefixes += [".".join(parts[:k]) for k in range(len(parts), 0, -1)]
    prefixes += ["mjswim", "mjswim.errors", "mjswim.settings"]
    for prefix in prefixes:
        full = f"{prefix}.{target}"
        if full in domain.objects:
            obj = domain.objects[full]
            return make_refnode(app.builder, node["refdoc"], obj.docname, obj.node_id, contnode, full)
        if full in domain.modules:
            mod = domain.modules[full]
            return make_refnode(app.builder, node["refdoc"], mod.docname, mod.node_id, contnode, full)
    if any(p.startswith("_") for p in target.split(".")):
        return contnode
    # A full name through a module that imports it (``mjswim.hydro.HydroError``): the object
    # where it is defined, or, for a constant, its module's page.
    if target.startswith("mjswim."):
        import importlib

        parts = target.split(".")
        for k in range(len(parts) - 1, 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:k]))
            except ImportError:
                continue
            owner = obj.__name__
            try:
                for name in parts[k:]:
                    obj = getattr(obj, name)
            except AttributeError:
                break
            real = f"{getattr(obj, '__module__', owner)}.{getattr(obj, '__qualname__', '')}"
            if real in domain.objects:
                entry = domain.objects[real]
                return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                    contnode, real)
            if owner in domain.modules and not hasattr(obj, "__qualname__"):
                entry = domain.modules[owner]
                return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                    contnode, owner)
            break
    # A name imported into the module it is written from (``mjswim.hydro.HydroError``, defined
    # in mjswim.errors): the one documented object of that name.
    # Else the documented objects of that name nearest the module (the longest common prefix),
    # if one is nearest: a method named from a sibling module (``Sweep.fixed``, ``fixed``).
    hits = [name for name in domain.objects if name.endswith("." + target)]
    if hits:
        def shared(name):
            return len(os.path.commonprefix([name.split("."), (module + "." + (cls or "")).split(".")]))
        best = max(shared(h) for h in hits)
        nearest = [h for h in hits if shared(h) == best]
        if len(nearest) == 1:
            obj = domain.objects[nearest[0]]
            return make_refnode(app.builder, node["refdoc"], obj.docname, obj.node_id, contnode,
                                nearest[0])
    # A module constant (no docstring, so no entry of its own): link to its module's page.
    import importlib

    head = target.split(".")[0]
    for prefix in prefixes:
        try:
            mod = importlib.import_module(prefix)
        except ImportError:
            continue
        if hasattr(mod, head):
            owner = getattr(getattr(mod, head), "__module__", None) or prefix
            owner = owner if owner in domain.modules else prefix
            if owner in domain.modules:
                entry = domain.modules[owner]
                return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                    contnode, owner)
    return None


def setup_docstrings(app) -> None:
    app.connect("autodoc-process-docstring", escape_bars)
    app.connect("missing-reference", resolve_relative)
