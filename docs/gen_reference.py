"""Write the manual's generated reference pages: the configuration reference from the pydantic schema and the
CLI reference from the typer app.

``mkdocs build`` runs this file through the ``gen-files`` plugin (``mkdocs.yml``), so the pages are made from
the code of the checkout being built and cannot fall behind it. Run by hand, it writes the pages to a folder:

    python docs/gen_reference.py --out /tmp/reference

What comes from the code: every section and field, its type, default and allowed range (the model's
constraints, and for the contact laws the names in ``chuteflow.contact.registry``), every command, its
arguments, options, defaults and help text. What does not: a field's unit and its one-line description, kept
in ``FIELDS`` below (a field's own pydantic ``description``, where it has one, is used instead). A field
without a description, or a description of a field that no longer exists, stops the build, so the table
cannot drift from the schema either.
"""

from __future__ import annotations

import argparse
import inspect
import os
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

#: the generated pages, relative to docs/ (tests/test_docs.py treats them as existing files)
CONFIG_PAGE = "reference/configuration.md"
CLI_PAGE = "reference/cli.md"
GENERATED = (CONFIG_PAGE, CLI_PAGE)

# ---------------------------------------------------------------------------------------------------------
# Units and descriptions of the configuration fields, keyed "section.field" ("_partner.field" for the
# contact fields that [walls], [materials.NAME] and [[mixed]] share). Each entry: (unit, description).
# ---------------------------------------------------------------------------------------------------------
_PARTNER = {
    "_partner.friction": ("", "sliding friction coefficient mu of these contacts"),
    "_partner.restitution": ("", "coefficient of restitution e of these contacts"),
    "_partner.k_load": ("N/m or K*", "loading stiffness K1 (walton-braun) or k_n (linear)"),
    "_partner.k_unload": ("N/m or K*", "unloading stiffness K2 (walton-braun; default K1 / e^2)"),
    "_partner.k_tangential": ("N/m or K*", "tangential stiffness K0 (walton) or k_t (linear-history)"),
    "_partner.gamma": ("", "exponent gamma of Walton's tangential stiffness, Eq. (1)"),
}

FIELDS: dict[str, tuple[str, str]] = {
    **_PARTNER,
    # [particles]
    "particles.diameter": ("m", "reference diameter d: per_area, the default cell (10 d), the skin and the "
                                "reduced units use it"),
    "particles.mass": ("kg", "mass of a sphere of diameter d (the default is Walton's 1 mm glass-like sphere); "
                             "other sizes weigh mass (d_i / d)^3"),
    "particles.density": ("kg/m^3", "instead of mass: spheres weigh rho pi d_i^3 / 6 (give mass or density, "
                                    "not both)"),
    "particles.per_area": ("1/d^2", "number of spheres per d^2 of base (Walton's N/d^2, the depth of the bed)"),
    "particles.distribution": ("", "size distribution: monodisperse (the paper's), uniform in "
                                   "[d (1 - spread), d (1 + spread)], lognormal (ln(d_i/d) ~ N(0, spread^2), "
                                   "truncated at 3 spread) or a mixture of sizes"),
    "particles.spread": ("", "width of a uniform (0 < spread < 1) or lognormal (0 < spread <= 1) distribution"),
    "particles.sizes": ("m", "the diameters of a mixture"),
    "particles.fractions": ("", "the share of each size of a mixture (adding up to 1), by number or by volume"),
    "particles.by": ("", "whether a mixture's fractions count spheres or volume"),
    "particles.materials": ("", "names of [materials.NAME] tables: one for every sphere, or one per size of a "
                                "mixture; empty: one material, [contact]'s"),
    # [contact]
    "contact.normal": ("", "normal contact law (physics: the contact laws)"),
    "contact.tangential": ("", "tangential contact law; hertz works only with mindlin"),
    "contact.k_load": ("N/m or K*", "loading stiffness K1 (walton-braun) or k_n (linear); a number in N/m or "
                                    "a reduced stiffness such as \"6840 K*\" (K* = K d/(m g)). Default: "
                                    "Walton's soft spheres, K* ~ 6.8e3"),
    "contact.k_unload": ("N/m or K*", "unloading stiffness K2 of walton-braun; default K1 / e^2, so that a "
                                      "binary impact rebounds at e = sqrt(K1/K2)"),
    "contact.restitution": ("", "coefficient of restitution e (sets K2, the linear dashpot or Hertz's tsuji "
                                "dashpot unless they are given)"),
    "contact.k_tangential": ("N/m or K*", "tangential stiffness K0 (walton) or k_t (linear-history); default "
                                          "2/7 K1, as LAMMPS's default kt = 2/7 kn"),
    "contact.friction": ("", "sliding friction coefficient mu (the Coulomb cap |T| <= mu F_N)"),
    "contact.gamma": ("", "exponent gamma of Walton's tangential stiffness, Eq. (1); 0 gives a linear "
                          "spring with a Coulomb cap"),
    "contact.damping_normal": ("1/s", "linear: gamma_n of the dashpot m* gamma_n v_n (default from "
                                      "restitution); hertz: c of the tsuji dashpot, or eta_0 (1/(m s)) of "
                                      "the viscoelastic one"),
    "contact.damping_tangential": ("1/s", "linear-history: gamma_t (default gamma_n / 2, as LAMMPS); "
                                          "mindlin: x_t, the tangential dashpot as a fraction of the normal "
                                          "one (default 0)"),
    "contact.rolling": ("", "rolling resistance: none, or sds (LAMMPS's rolling sds)"),
    "contact.k_rolling": ("N/m or K*", "rolling spring k_r (default k_tangential; required with hertz)"),
    "contact.damping_rolling": ("N s/m", "rolling dashpot gamma_r (default 0)"),
    "contact.rolling_friction": ("", "rolling friction mu_r, the cap |F_r| <= mu_r |F_N| (required with "
                                     "rolling = sds)"),
    "contact.youngs_modulus": ("Pa", "the spheres' Young's modulus E (hertz only; required there)"),
    "contact.poisson": ("", "the spheres' Poisson ratio nu (hertz only; default 0.3)"),
    "contact.damping_model": ("", "hertz's dashpot: tsuji (default; e at every impact speed) or viscoelastic "
                                  "(LAMMPS's default; e falls with speed)"),
    "contact.impact_speed": ("m/s", "hertz: the impact speed whose contact time sets the auto dt (default "
                                    "10 sqrt(g d))"),
    # [base]
    "base.kind": ("", "the floor: a flat frictional plane at z = 0, or a monolayer of frozen spheres glued on "
                      "it (a rough base)"),
    "base.friction": ("", "mu of contacts with the plane and the frozen spheres (default contact.friction)"),
    "base.restitution": ("", "e of contacts with the base (default contact.restitution)"),
    "base.k_load": ("N/m or K*", "K1 of contacts with the base (default contact.k_load)"),
    "base.k_unload": ("N/m or K*", "K2 of contacts with the base (default: from base.k_load and e)"),
    "base.k_tangential": ("N/m or K*", "K0 of contacts with the base (default 2/7 of its K1)"),
    "base.gamma": ("", "Walton's gamma of contacts with the base (default contact.gamma)"),
    "base.layout": ("", "the frozen monolayer: a saturated random layer, or ordered hexagonal rows"),
    "base.diameter": ("m", "diameter of the frozen spheres (default d): the roughness's size ratio d_base / d"),
    "base.coverage": ("", "share of the monolayer's spheres kept (at random); towards 0 the plane shows "
                          "through"),
    "base.rolling_friction": ("", "the base's mu_r with contact.rolling = sds (default contact.rolling_friction)"),
    "base.youngs_modulus": ("Pa", "the base's Young's modulus with hertz (default the spheres')"),
    "base.poisson": ("", "the base's Poisson ratio with hertz (default the spheres')"),
    # [walls]
    "walls.kind": ("", "side walls: none (periodic in y), or flat planes at y = 0 and y = chute.width"),
    "walls.rolling_friction": ("", "the walls' mu_r with contact.rolling = sds"),
    "walls.youngs_modulus": ("Pa", "the walls' Young's modulus with hertz (default the spheres')"),
    "walls.poisson": ("", "the walls' Poisson ratio with hertz (default the spheres')"),
    # [chute]
    "chute.angle": ("deg", "inclination theta of the chute (the start of a tilt)"),
    "chute.length": ("m", "down-slope (x) period of the cell (default 10 d)"),
    "chute.width": ("m", "cross-slope (y) period of the cell, or the distance between side walls "
                         "(default 10 d)"),
    "chute.gravity": ("m/s^2", "magnitude of gravity g"),
    "chute.tilt_rate": ("deg/s", "a tilt ramp: the angle changes at this rate towards tilt_to"),
    "chute.tilt_step": ("deg", "a tilt in steps of this size, every tilt_every"),
    "chute.tilt_every": ("s", "time between the steps of tilt_step"),
    "chute.tilt_to": ("deg", "the angle a tilt ends at (then held)"),
    # [init]
    "init.solids_fraction": ("", "solids fraction of the random initial packing"),
    "init.mean_velocity": ("m/s", "initial down-slope velocity of every sphere"),
    "init.velocity_spread": ("m/s", "standard deviation of the random initial velocities"),
    "init.seed": ("", "random seed of the packing and the velocities"),
    # [run]
    "run.duration": ("s", "the longest the run may go in simulated time (it ends earlier once steady and "
                          "averaged, accelerating or arrested)"),
    "run.min_duration": ("s", "the shortest the run goes with stop_early: a steady state averaged earlier goes "
                              "on being confirmed to it (an accelerating or arrested verdict still ends the run)"),
    "run.steps": ("", "the longest the run may go in steps; when given it decides and duration is ignored"),
    "run.dt": ("s", "time step: auto (t_c/100) or seconds, at most t_c/10"),
    "run.threads": ("", "numba threads (default one per 1,000 spheres, at most the idle cores)"),
    "run.averaging": ("s", "shortest averaging window after the steady verdict"),
    "run.averaging_samples": ("", "effective samples of the slowest tested series the averaging window must "
                                  "hold"),
    "run.steady_window": ("s", "shortest window of the steady-state test"),
    "run.stop_early": ("", "end the run once the verdict is reached and averaged; false runs to the end"),
    "run.orientations": ("", "integrate each sphere's orientation quaternion; false leaves them at the start "
                             "(as LAMMPS's fix nve/sphere) and saves ~15 % of a step"),
    "run.engine": ("", "cpu (numba threads) or gpu (one NVIDIA GPU through numba.cuda)"),
    # [output]
    "output.timeseries_interval": ("s", "interval of the time series (and of the regime tests and tilt "
                                        "updates)"),
    "output.profile_interval": ("s", "interval of the profile measurements"),
    "output.snapshot_interval": ("s", "interval of the particle snapshots (unset: none)"),
    "output.checkpoint_interval": ("s", "interval of the checkpoints (unset: only on a signal and at the end)"),
    "output.bin_width": ("m", "slab width of the profiles (default d/10)"),
    "output.order": ("", "measure the q6 bond order and the crystal-like fraction in the profiles"),
    "output.plots": ("", "draw fig1.png and timeseries.png at the end"),
    "output.dump": ("", "write LAMMPS-style dumps (OVITO)"),
    "output.vtu": ("", "write VTU files and particles.pvd (ParaView)"),
    "output.dump_columns": ("", "extra per-sphere columns in dumps and VTUs: force (fx fy fz), torque "
                                "(tqx tqy tqz), coordination"),
    "output.contact_dump": ("", "a contact dump (pairs, overlap, forces) beside each snapshot"),
    # [neighbors]
    "neighbors.skin": ("m", "Verlet skin (default 0.1 d; 0.4 d with adaptive)"),
    "neighbors.adaptive": ("", "per-sphere skins from each layer's speeds (CPU engine only)"),
    "neighbors.skin_min": ("m", "smallest per-sphere skin (default skin / 8; only with adaptive)"),
    # [materials.NAME]
    "materials.damping_normal": ("1/s", "the material's normal dashpot (as contact.damping_normal)"),
    "materials.damping_tangential": ("1/s", "the material's tangential dashpot (as contact.damping_tangential)"),
    "materials.k_rolling": ("N/m or K*", "the material's rolling spring"),
    "materials.damping_rolling": ("N s/m", "the material's rolling dashpot"),
    "materials.rolling_friction": ("", "the material's mu_r"),
    "materials.youngs_modulus": ("Pa", "the material's Young's modulus (hertz)"),
    "materials.poisson": ("", "the material's Poisson ratio (hertz)"),
    "materials.density": ("kg/m^3", "spheres of this material weigh rho pi d_i^3 / 6 (default: [particles]' "
                                    "masses)"),
    # [[mixed]]
    "mixed.materials": ("", "the two (different) materials whose contact this entry sets"),
    "mixed.rolling_friction": ("", "mu_r of the pair"),
}

#: the sections whose contact fields take the shared "_partner" descriptions (their docstrings say where unset
#: ones come from)
_PARTNERS = {"base", "walls", "materials", "mixed"}


def _sections():
    """(TOML header, key of FIELDS, model class) of every section of Config, in the schema's order."""
    from chuteflow.config import Config

    out = []
    for name, field in Config.model_fields.items():
        ann = field.annotation
        origin = get_origin(ann)
        if origin is dict:
            out.append((f"[{name}.NAME]", name, get_args(ann)[1]))
        elif origin is list:
            out.append((f"[[{name}]]", name, get_args(ann)[0]))
        else:
            out.append((f"[{name}]", name, ann))
    return out


def _strip_annotated(tp):
    """(the type without Annotated, the constraints found on the way)."""
    found = []
    while get_origin(tp) is typing.Annotated:
        args = get_args(tp)
        for meta in args[1:]:
            found += list(getattr(meta, "metadata", []) or [meta])
        tp = args[0]
    return tp, found


def _type_text(tp) -> tuple[str, list]:
    """A readable type and the constraints inside it (Positive = float > 0 inside Optional or list)."""
    tp, found = _strip_annotated(tp)
    origin = get_origin(tp)
    if origin is Literal:
        return " \\| ".join(f'`"{a}"`' if isinstance(a, str) else f"`{a}`" for a in get_args(tp)), found
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if set(args) == {float, str}:
            return 'float \\| `"<K*> K*"`', found
        parts = []
        for a in args:
            text, inner = _type_text(a)
            parts.append(text)
            found += inner
        return " \\| ".join(parts), found
    if origin is list:
        text, inner = _type_text(get_args(tp)[0])
        return f"list of {text}", found + inner
    if origin is dict:
        return "table", found
    return getattr(tp, "__name__", str(tp)), found


def _range_text(constraints, choices: list[str] | None) -> str:
    """The allowed values: the registry's names, or the bounds of the model's constraints."""
    if choices:
        return "one of " + ", ".join(f'`"{c}"`' for c in choices)
    lo = hi = None
    finite = False
    for c in constraints:
        if getattr(c, "gt", None) is not None:
            lo = ("<", c.gt)
        if getattr(c, "ge", None) is not None:
            lo = ("<=", c.ge)
        if getattr(c, "lt", None) is not None:
            hi = ("<", c.lt)
        if getattr(c, "le", None) is not None:
            hi = ("<=", c.le)
        if getattr(c, "allow_inf_nan", None) is False:
            finite = True
    if lo and hi:
        return f"{lo[1]} {lo[0]} x {hi[0]} {hi[1]}"
    if lo:
        return f"{'>' if lo[0] == '<' else '>='} {lo[1]}" + (", finite" if finite else "")
    if hi:
        return f"{hi[0]} {hi[1]}"
    return "finite" if finite else ""


def _default_text(field) -> str:
    from pydantic_core import PydanticUndefined

    if field.default_factory is not None:
        value = field.default_factory()
    elif field.default is PydanticUndefined:
        return "required"
    else:
        value = field.default
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, (list, dict)) and not value:
        return "`[]`" if isinstance(value, list) else "`{}`"
    return f"`{value!r}`"


def _choices(section: str, name: str) -> list[str] | None:
    """Allowed names of fields checked against a registry rather than a Literal."""
    if section == "contact" and name in ("normal", "tangential", "rolling"):
        from chuteflow.contact import registry

        return list({"normal": registry.NORMAL, "tangential": registry.TANGENTIAL,
                     "rolling": registry.ROLLING}[name])
    return None


def _described(section: str, name: str, field) -> tuple[str, str]:
    key = f"{section}.{name}"
    if key in FIELDS:
        unit, text = FIELDS[key]
    elif f"_partner.{name}" in FIELDS and section in _PARTNERS:
        unit, text = FIELDS[f"_partner.{name}"]
    else:
        raise KeyError(key)
    if field.description:
        text = field.description
    return unit, text


def config_fields() -> list[tuple[str, str]]:
    """Every (section key, field name) of Config's sections: what the configuration reference must list."""
    return [(key, name) for _, key, model in _sections() for name in model.model_fields]


def _plain(text: str) -> str:
    """Escape the * of plain text (K*, m*, E*) outside code spans, so Markdown reads no emphasis into them."""
    parts = re.split(r"(`[^`]*`)", text)
    return "".join(p if p.startswith("`") else p.replace("*", "\\*") for p in parts)


def _markdown(doc: str | None) -> str:
    """A docstring as Markdown: ``literal`` and Sphinx roles (:mod:`x`) as code spans, * as plain text."""
    text = inspect.cleandoc(doc or "")
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"`\1`", text)
    return _plain(re.sub(r"``([^`]+)``", r"`\1`", text))


def _cell(text: str) -> str:
    """Text for a table cell: one line, its pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def _first_paragraph(doc: str | None) -> str:
    return _cell(_markdown(doc).split("\n\n")[0])


def config_reference() -> str:
    """The configuration reference (Markdown) from chuteflow.config.Config and its section models."""
    from chuteflow.config import Config

    missing, used = [], set()
    lines = [
        "# Configuration reference",
        "",
        "<!-- generated by docs/gen_reference.py from chuteflow.config; do not edit -->",
        "",
        "A run's configuration is a TOML file of the sections below. Every field has a default (the base case of "
        "Walton 1993), and `--set section.key=value` on the command line overrides any of them, e.g. "
        "`chuteflow run --set contact.friction=0.5`. In Python, the same tree is "
        "[`chuteflow.Config`](api.md#chuteflow.config.Config). Values are SI (m, kg, s, N/m) unless the unit "
        "column says otherwise; a stiffness may also be given in Walton's reduced form, a string such as "
        '`"6840 K*"` with K* = K d/(m g). *Unset* means the value is derived: the description says from what.',
        "",
        "This page is generated from the schema each time the manual is built: the types, defaults and ranges "
        "are the code's own.",
        "",
        "| section | what |",
        "|---|---|",
    ]
    sections = _sections()
    for header, key, model in sections:
        lines.append(f"| [`{header}`](#{key}) | {_first_paragraph(model.__doc__)} |")
    lines.append("")
    for header, key, model in sections:
        lines += [f"## `{header}` {{#{key}}}", "", _markdown(model.__doc__), ""]
        lines += ["| field | type | default | unit | allowed | description |", "|---|---|---|---|---|---|"]
        for name, field in model.model_fields.items():
            try:
                unit, text = _described(key, name, field)
            except KeyError:
                missing.append(f"{key}.{name}")
                continue
            used.add(f"{key}.{name}" if f"{key}.{name}" in FIELDS else f"_partner.{name}")
            tp, inner = _type_text(field.annotation)
            allowed = _range_text(list(field.metadata) + inner, _choices(key, name))
            if not allowed and tp.startswith("float \\| `\"<K*>"):  # a stiffness: checked when resolved
                allowed = "> 0"
            lines.append(f"| `{name}` | {tp} | {_default_text(field)} | {_cell(_plain(unit))} | {allowed} | "
                         f"{_cell(_plain(text))} |")
        lines.append("")
    stale = sorted(set(FIELDS) - used)
    if missing or stale:
        raise RuntimeError("docs/gen_reference.py FIELDS is out of step with chuteflow.config: "
                           + (f"no description for {', '.join(missing)}" if missing else "")
                           + ("; " if missing and stale else "")
                           + (f"describes fields that do not exist: {', '.join(stale)}" if stale else ""))
    del Config
    return "\n".join(lines).rstrip() + "\n"


# ---------------------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------------------
def cli_commands() -> dict[str, Any]:
    """The commands of ``chuteflow`` (name -> command object), from the typer app itself."""
    import typer.main

    from chuteflow.cli import app

    return dict(typer.main.get_command(app).commands)


def _help_screen(args: list[str]) -> str:
    """What ``chuteflow ARGS --help`` prints, at a fixed width, without colour."""
    from typer.testing import CliRunner

    from chuteflow.cli import app

    env = {"COLUMNS": "100", "TERMINAL_WIDTH": "100", "NO_COLOR": "1", "TERM": "dumb",
           "_TYPER_FORCE_DISABLE_TERMINAL": "1"}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        result = CliRunner().invoke(app, [*args, "--help"], prog_name="chuteflow", color=False)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if result.exit_code != 0:
        raise RuntimeError(f"chuteflow {' '.join(args)} --help exited {result.exit_code}: {result.output}")
    text = "\n".join(line.rstrip() for line in result.output.splitlines())
    return text.strip("\n")


def _param_row(p) -> str:
    is_option = bool(getattr(p, "opts", None)) and p.opts[0].startswith("-")
    if is_option:
        name = ", ".join(f"`{o}`" for o in [*p.opts, *getattr(p, "secondary_opts", [])])
    else:
        name = f"`{(p.name or '').upper()}`"
    flag = bool(getattr(p, "is_flag", False))
    if flag:
        kind = "flag"
    else:
        td = getattr(p, "type_descriptor", None)
        ann = getattr(td, "annotation", None) if td is not None else None
        kind = _type_text(ann)[0] if ann is not None else getattr(getattr(p, "type", None), "name", "")
        kind = kind.replace("Path", "path")
        if getattr(p, "multiple", False):
            kind = kind.removeprefix("list of ") + ", repeatable"
    if getattr(p, "required", False):
        default = "required"
    elif flag:
        default = "off"
    elif p.default is None:
        default = ""
    else:
        default = f"`{p.default}`"
    help_text = _cell(_plain(getattr(p, "help", None) or ""))
    return f"| {name} | {'option' if is_option else 'argument'} | {kind} | {default} | {help_text} |"


def cli_reference() -> str:
    """The CLI reference (Markdown) from the typer app: each command's usage, help, parameters, help screen."""
    import typer.main

    from chuteflow.cli import app

    group = typer.main.get_command(app)
    ctx = group.make_context("chuteflow", [], resilient_parsing=True)
    lines = [
        "# Command-line reference",
        "",
        "<!-- generated by docs/gen_reference.py from chuteflow.cli; do not edit -->",
        "",
        "Generated from the command-line app itself each time the manual is built. `chuteflow COMMAND -h` prints "
        "the same help; `python -m chuteflow` is the same program. A user's mistake (a bad option, an invalid "
        "value) prints one line and exits with status 2.",
        "",
        "```text",
        _help_screen([]),
        "```",
        "",
        "| command | what |",
        "|---|---|",
    ]
    commands = group.commands
    for name, cmd in commands.items():
        lines.append(f"| [`{name}`](#{name}) | {_first_paragraph(cmd.help)} |")
    lines.append("")
    for name, cmd in commands.items():
        sub = cmd.make_context(name, [], parent=ctx, resilient_parsing=True)
        usage = cmd.get_usage(sub).removeprefix("Usage:").strip()
        lines += [f"## `chuteflow {name}` {{#{name}}}", "", f"`{usage}`", "", _markdown(cmd.help), ""]
        params = [p for p in cmd.params if not getattr(p, "hidden", False)]
        if params:
            lines += ["| name | kind | type | default | help |", "|---|---|---|---|---|"]
            lines += [_param_row(p) for p in params]
            lines.append("")
        lines += ["```text", _help_screen([name]), "```", ""]
    return "\n".join(lines).rstrip() + "\n"


def pages() -> dict[str, str]:
    return {CONFIG_PAGE: config_reference(), CLI_PAGE: cli_reference()}


def _write_with_gen_files() -> None:
    import mkdocs_gen_files

    for path, text in pages().items():
        with mkdocs_gen_files.open(path, "w") as f:
            f.write(text)
        mkdocs_gen_files.set_edit_path(path, "gen_reference.py")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder to write the pages to")
    out = parser.parse_args().out
    for path, text in pages().items():
        target = out / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
        print(f"wrote {target}")
elif __name__ == "<run_path>":  # run by the gen-files plugin of mkdocs build (runpy.run_path)
    _write_with_gen_files()
